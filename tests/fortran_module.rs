//! `include/magpile.f90` mirrors `include/magpile.h`: every constant with the same value,
//! every struct with the same fields in the same order and matching kinds, every function
//! bound by name. (The Fortran programs in `ctests/` check that it also compiles and works.)

use std::collections::BTreeMap;

fn read(path: &str) -> String {
    std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap()
}

fn strip_c_comments(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some(i) = rest.find("/*") {
        out.push_str(&rest[..i]);
        rest = &rest[i + 2..];
        let j = rest.find("*/").unwrap();
        rest = &rest[j + 2..];
    }
    out.push_str(rest);
    out.lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// Header structs: name → [(C type, field)].
fn c_structs(h: &str) -> BTreeMap<String, Vec<(String, String)>> {
    let mut out = BTreeMap::new();
    let mut rest = h;
    while let Some(i) = rest.find("typedef struct ") {
        rest = &rest[i + "typedef struct ".len()..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let after = &rest[name.len()..];
        if !after.trim_start().starts_with('{') {
            continue; // opaque
        }
        let body = &after[after.find('{').unwrap() + 1..after.find('}').unwrap()];
        let fields = body
            .split(';')
            .map(str::trim)
            .filter(|f| !f.is_empty())
            .map(|f| {
                let mut parts = f.split_whitespace();
                (
                    parts.next().unwrap().to_string(),
                    parts.next().unwrap().to_string(),
                )
            })
            .collect();
        out.insert(name, fields);
    }
    out
}

/// Fortran bind(c) types: name → [(kind, field)].
fn f_types(f: &str) -> BTreeMap<String, Vec<(String, String)>> {
    let mut out = BTreeMap::new();
    let mut current: Option<(String, Vec<(String, String)>)> = None;
    for line in f.lines() {
        let l = line.split('!').next().unwrap().trim();
        if let Some(name) = l.strip_prefix("type, bind(c) :: ") {
            current = Some((name.trim().to_string(), Vec::new()));
        } else if l.starts_with("end type") {
            if let Some((n, fields)) = current.take() {
                out.insert(n, fields);
            }
        } else if let Some((_, fields)) = current.as_mut() {
            if let Some((kind, names)) = l.split_once("::") {
                for name in names.split(',') {
                    fields.push((kind.trim().to_string(), name.trim().to_string()));
                }
            }
        }
    }
    out
}

#[test]
fn fortran_module_mirrors_the_header() {
    let h = strip_c_comments(&read("include/magpile.h"));
    let f = read("include/magpile.f90");
    let lower = f.to_lowercase();

    // Constants.
    for line in h.lines().filter(|l| l.starts_with("#define MAGPILE_")) {
        let mut parts = line.splitn(3, ' ').skip(1);
        let (name, value) = (parts.next().unwrap(), parts.next().unwrap_or("").trim());
        if name == "MAGPILE_H" {
            continue;
        }
        let expected = match value {
            "UINT64_MAX" => "-1_c_int64_t".to_string(),
            "(UINT64_MAX - 1)" => "-2_c_int64_t".to_string(),
            v => v.to_string(),
        };
        let decl = format!("{name} = {expected}").to_lowercase();
        assert!(
            lower.contains(&decl),
            "magpile.f90 lacks `{name} = {expected}`"
        );
    }

    // Structs.
    let kind = |c: &str| match c {
        "uint64_t" | "int64_t" => "integer(c_int64_t)",
        "int32_t" => "integer(c_int32_t)",
        "double" => "real(c_double)",
        other => panic!("no Fortran mirror for C type {other}"),
    };
    let cs = c_structs(&h);
    let fs = f_types(&f);
    assert!(cs.len() >= 10, "parsed {} structs", cs.len());
    for (name, fields) in &cs {
        let ff = fs
            .get(name)
            .unwrap_or_else(|| panic!("magpile.f90 has no bind(c) type {name}"));
        let want: Vec<(String, String)> = fields
            .iter()
            .map(|(t, n)| (kind(t).to_string(), n.clone()))
            .collect();
        assert_eq!(
            ff, &want,
            "fields of {name} differ between magpile.h and magpile.f90"
        );
    }

    // Functions.
    for line in h.lines() {
        let Some(i) = line.find(" magpile_") else {
            continue;
        };
        if !line.contains('(') || line.starts_with(' ') || line.starts_with('#') {
            continue;
        }
        let name: String = line[i + 1..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        assert!(
            f.contains(&format!("name=\"{name}\"")),
            "magpile.f90 has no interface bound to {name}"
        );
    }
}
