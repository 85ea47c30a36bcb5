//! Compares `magpile::measure::alpha_shape` with CGAL 5.5's
//! `Alpha_shape_2<Regular_triangulation_2<Epick>>` (program `ctests/cgal/alpha_reference.cpp`).
//!
//! (a) Always: every case in `ctests/cgal/reference/` (`NAME.in` input, `NAME.out` CGAL output)
//!     must give identical hidden disks, boundary vertices and boundary edges.
//! (b) When CGAL's headers are installed (`/usr/include/CGAL`), the reference program is
//!     compiled with the `cc` crate's compiler and run live on more generated cases.
//! (c) With `MAGPILE_REQUIRE_CGAL=1`, missing CGAL headers fail the test instead of skipping.
//!
//! Regenerate the committed references with
//! `MAGPILE_REGENERATE_CGAL=1 cargo test --release --test alpha_shape_cgal`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use magpile::measure::alpha_shape::{default_alpha, AlphaMode, AlphaShape};
use magpile::measure::Disk;

/// Small deterministic generator (SplitMix64) so the cases do not depend on the engine.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// The paper's grain size distribution: mean of 4 uniform draws in [0.7, 0.9] mm.
    fn diameter(&mut self) -> f64 {
        let s: f64 = (0..4).map(|_| 0.7 + 0.2 * self.uniform()).sum();
        s / 4.0 * 1e-3
    }
}

/// A heap built by dropping disks: each new disk falls at a random x and settles on the first
/// contact (disk or floor), then rolls down to the lowest of the two positions touching two
/// supports.  Produces a triangle-ish pile on a base row of touching disks.
fn pile(seed: u64, n: usize) -> Vec<Disk> {
    let mut rng = Rng(seed);
    let mut disks: Vec<Disk> = Vec::new();
    let base_d = 0.8e-3;
    let width = 40.0 * base_d;
    let mut x = base_d / 2.0;
    while x < width {
        disks.push(Disk {
            x,
            y: base_d / 2.0,
            radius: base_d / 2.0,
        });
        x += base_d;
    }
    while disks.len() < n {
        let r = rng.diameter() / 2.0;
        // triangular target profile: drop near the middle more often
        let u = (rng.uniform() + rng.uniform()) / 2.0;
        let px = r + u * (width - 2.0 * r);
        // rest height on each existing disk below
        let mut best_y = r;
        let mut support = None;
        for (k, d) in disks.iter().enumerate() {
            let dx = (px - d.x).abs();
            let s = d.radius + r;
            if dx < s {
                let y = d.y + (s * s - dx * dx).sqrt();
                if y > best_y {
                    best_y = y;
                    support = Some(k);
                }
            }
        }
        let (mut cx, mut cy) = (px, best_y);
        if let Some(k) = support {
            // roll: place tangent to the support and its best neighbour, on the lower side
            let s = disks[k];
            let mut best: Option<(f64, f64)> = None;
            for (m, d) in disks.iter().enumerate() {
                if m == k {
                    continue;
                }
                let (r1, r2) = (s.radius + r, d.radius + r);
                let (dx, dy) = (d.x - s.x, d.y - s.y);
                let l2 = dx * dx + dy * dy;
                let l = l2.sqrt();
                if l >= r1 + r2 || l < 1e-12 {
                    continue;
                }
                let a = (r1 * r1 - r2 * r2 + l2) / (2.0 * l);
                let h2 = r1 * r1 - a * a;
                if h2 <= 0.0 {
                    continue;
                }
                let h = h2.sqrt();
                for sgn in [-1.0, 1.0] {
                    let qx = s.x + a * dx / l - sgn * h * dy / l;
                    let qy = s.y + a * dy / l + sgn * h * dx / l;
                    if qy < s.y.min(d.y) || (qx - px).abs() > 3.0 * r {
                        continue;
                    }
                    let free = disks
                        .iter()
                        .all(|o| (o.x - qx).hypot(o.y - qy) >= o.radius + r - 1e-12);
                    if free && best.is_none_or(|b| qy < b.1) {
                        best = Some((qx, qy));
                    }
                }
            }
            if let Some((qx, qy)) = best {
                cx = qx;
                cy = qy;
            }
        }
        disks.push(Disk {
            x: cx,
            y: cy,
            radius: r,
        });
    }
    // A DEM pile under gravity has small overlaps (Hertz contacts), and exactly tangent disks
    // would put every contact edge at alpha_min = 0 exactly, a rounding tie (see module doc of
    // alpha_shape): inflate the radii by 0.1 %.
    for d in &mut disks {
        d.radius *= 1.001;
    }
    disks
}

fn random_disks(seed: u64, n: usize, rmin: f64, rmax: f64) -> Vec<Disk> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| Disk {
            x: rng.uniform() * 0.02,
            y: rng.uniform() * 0.02,
            radius: rmin + (rmax - rmin) * rng.uniform(),
        })
        .collect()
}

fn lattice(nx: usize, ny: usize, d: f64, r: f64) -> Vec<Disk> {
    let mut v = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            v.push(Disk {
                x: i as f64 * d,
                y: j as f64 * d,
                radius: r,
            });
        }
    }
    v
}

fn hex_lattice(nx: usize, ny: usize, d: f64) -> Vec<Disk> {
    let mut v = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            v.push(Disk {
                x: i as f64 * d + if j % 2 == 1 { d / 2.0 } else { 0.0 },
                y: j as f64 * d * 3f64.sqrt() / 2.0,
                radius: d / 2.0,
            });
        }
    }
    v
}

struct Case {
    name: String,
    disks: Vec<Disk>,
    alpha: f64,
    mode: AlphaMode,
}

fn case(name: &str, disks: Vec<Disk>, alpha: Option<f64>, mode: AlphaMode) -> Case {
    let alpha = alpha.unwrap_or_else(|| default_alpha(&disks));
    Case {
        name: name.to_string(),
        disks,
        alpha,
        mode,
    }
}

/// The committed cases: realistic piles plus the adversarial ones.
fn committed_cases() -> Vec<Case> {
    use AlphaMode::{General as G, Regularized as R};
    let d = 0.8e-3;
    let mut v = vec![
        case("pile_300_general", pile(1, 300), None, G),
        case("pile_300_regularized", pile(1, 300), None, R),
        case("pile_600_general", pile(2, 600), None, G),
        case(
            "random_200_general",
            random_disks(3, 200, 0.2e-3, 0.6e-3),
            None,
            G,
        ),
        case(
            "random_200_regularized",
            random_disks(3, 200, 0.2e-3, 0.6e-3),
            None,
            R,
        ),
        case(
            "random_varied_radii",
            random_disks(4, 150, 1e-6, 2e-3),
            Some(1e-6),
            G,
        ),
        case("square_lattice", lattice(8, 6, d, d / 2.0), None, G),
        case("square_lattice_reg", lattice(8, 6, d, d / 2.0), None, R),
        case("hex_lattice", hex_lattice(9, 7, d), None, G),
        case("collinear_row", lattice(10, 1, d, d / 2.0), None, G),
        case("one_disk", lattice(1, 1, d, d / 2.0), None, G),
        case("two_disks", lattice(2, 1, d, d / 2.0), None, G),
        case("alpha_zero", pile(5, 120), Some(0.0), G),
        case("alpha_zero_reg", pile(5, 120), Some(0.0), R),
        case("alpha_huge", pile(5, 120), Some(1.0), G),
        case("alpha_huge_reg", pile(5, 120), Some(1.0), R),
    ];
    // duplicates (equal and unequal weights) inside a pile
    let mut dup = pile(6, 150);
    for k in [10usize, 20, 30, 40] {
        let mut c = dup[k];
        if k % 20 == 0 {
            c.radius *= 1.1;
        }
        dup.push(c);
    }
    dup.push(dup[50]);
    dup.push(dup[50]);
    v.push(case("duplicates", dup, None, G));
    // hidden disks: small disks inside big ones
    let mut hid = random_disks(7, 80, 0.3e-3, 0.5e-3);
    for k in 0..20 {
        let b = hid[k];
        hid.push(Disk {
            x: b.x + 0.3 * b.radius,
            y: b.y - 0.2 * b.radius,
            radius: 0.2 * b.radius,
        });
    }
    v.push(case("hidden", hid, None, G));
    v
}

/// Extra cases for the live comparison only.
fn live_cases() -> Vec<Case> {
    let mut v = Vec::new();
    for s in 0..8u64 {
        let mode = if s % 2 == 0 {
            AlphaMode::General
        } else {
            AlphaMode::Regularized
        };
        v.push(case(
            &format!("live_pile_{s}"),
            pile(100 + s, 400),
            None,
            mode,
        ));
        v.push(case(
            &format!("live_random_{s}"),
            random_disks(200 + s, 300, 0.1e-3, 0.9e-3),
            Some(0.3e-6 * (s + 1) as f64),
            mode,
        ));
    }
    v.push(case(
        "live_lattice_r",
        lattice(12, 12, 1e-3, 0.45e-3),
        Some(0.3e-6),
        AlphaMode::General,
    ));
    v
}

fn input_text(c: &Case) -> String {
    let mut s = String::new();
    let mode = match c.mode {
        AlphaMode::General => "general",
        AlphaMode::Regularized => "regularized",
    };
    // `{:e}` prints the shortest representation that parses back to the same f64
    writeln!(s, "{:e} {mode}", c.alpha).unwrap();
    for d in &c.disks {
        writeln!(s, "{:e} {:e} {:e}", d.x, d.y, d.radius).unwrap();
    }
    s
}

fn parse_input(text: &str) -> Case {
    let mut lines = text.lines();
    let mut head = lines.next().unwrap().split_whitespace();
    let alpha: f64 = head.next().unwrap().parse().unwrap();
    let mode = match head.next().unwrap() {
        "general" => AlphaMode::General,
        _ => AlphaMode::Regularized,
    };
    let disks = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            Disk {
                x: f[0],
                y: f[1],
                radius: f[2],
            }
        })
        .collect();
    Case {
        name: String::new(),
        disks,
        alpha,
        mode,
    }
}

/// Our answer in the reference program's output format.
fn our_output(c: &Case) -> String {
    let a = AlphaShape::new(&c.disks, c.alpha, c.mode).unwrap();
    let mut s = String::new();
    writeln!(s, "dim {}", a.dimension()).unwrap();
    for i in 0..c.disks.len() {
        if a.is_hidden(i) {
            writeln!(s, "h {i}").unwrap();
        }
    }
    for v in a.boundary_vertices() {
        writeln!(s, "v {v}").unwrap();
    }
    for (i, j) in a.boundary_edges() {
        writeln!(s, "e {i} {j}").unwrap();
    }
    s
}

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("ctests/cgal/reference")
}

fn difference(name: &str, ours: &str, cgal: &str) -> Option<String> {
    if ours != cgal {
        let diff: Vec<String> = {
            let a: std::collections::BTreeSet<&str> = ours.lines().collect();
            let b: std::collections::BTreeSet<&str> = cgal.lines().collect();
            a.symmetric_difference(&b)
                .map(|l| {
                    if a.contains(l) {
                        format!("ours only: {l}")
                    } else {
                        format!("CGAL only: {l}")
                    }
                })
                .collect()
        };
        return Some(format!("{name}: differs from CGAL:\n{}", diff.join("\n")));
    }
    None
}

/// Target triple of the machine running the test (cc needs one outside build scripts).
fn host_triple() -> String {
    let arch = std::env::consts::ARCH;
    match std::env::consts::OS {
        "macos" => format!("{arch}-apple-darwin"),
        os => format!("{arch}-unknown-{os}-gnu"),
    }
}

fn build_reference_program() -> Option<PathBuf> {
    if !Path::new("/usr/include/CGAL").exists() {
        if std::env::var("MAGPILE_REQUIRE_CGAL").as_deref() == Ok("1") {
            panic!("MAGPILE_REQUIRE_CGAL=1 but /usr/include/CGAL is missing (apt-get install libcgal-dev)");
        }
        eprintln!("CGAL headers not found: live comparison skipped");
        return None;
    }
    let out_dir = std::env::temp_dir().join(format!("magpile_cgal_{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    let exe = out_dir.join("alpha_reference");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("ctests/cgal/alpha_reference.cpp");
    let compiler = cc::Build::new()
        .cpp(true)
        .opt_level(2)
        .target(&host_triple())
        .host(&host_triple())
        .cargo_metadata(false)
        .get_compiler();
    let status = compiler
        .to_command()
        .arg("-O2")
        .arg(&src)
        .arg("-o")
        .arg(&exe)
        .arg("-lgmp")
        .arg("-lmpfr")
        .status()
        .expect("C++ compiler runs");
    assert!(status.success(), "compiling {} failed", src.display());
    Some(exe)
}

fn run_reference(exe: &Path, input: &str, tag: &str) -> String {
    let path = exe.with_file_name(format!("{tag}.in"));
    std::fs::write(&path, input).unwrap();
    let out = Command::new(exe).arg(&path).output().unwrap();
    assert!(out.status.success(), "{tag}: reference program failed");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn committed_references_match() {
    let dir = reference_dir();
    if std::env::var("MAGPILE_REGENERATE_CGAL").as_deref() == Ok("1") {
        let exe = build_reference_program().expect("regeneration needs CGAL");
        for c in committed_cases() {
            let input = input_text(&c);
            let out = run_reference(&exe, &input, &c.name);
            std::fs::write(dir.join(format!("{}.in", c.name)), &input).unwrap();
            std::fs::write(dir.join(format!("{}.out", c.name)), &out).unwrap();
        }
    }
    let mut n = 0;
    let mut failures = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "in"))
        .collect();
    entries.sort();
    for input_path in entries {
        let name = input_path
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .to_string();
        let input = std::fs::read_to_string(&input_path).unwrap();
        let cgal = std::fs::read_to_string(input_path.with_extension("out")).unwrap();
        let c = parse_input(&input);
        failures.extend(difference(&name, &our_output(&c), &cgal));
        n += 1;
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        n >= committed_cases().len(),
        "reference files missing in {}",
        dir.display()
    );
}

#[test]
fn committed_inputs_are_current() {
    // The generators are deterministic: the committed inputs are what they produce, so a
    // change of generator is noticed (and the references regenerated with CGAL).
    let dir = reference_dir();
    for c in committed_cases() {
        let committed = std::fs::read_to_string(dir.join(format!("{}.in", c.name)))
            .unwrap_or_else(|_| panic!("{}: missing reference input", c.name));
        assert!(
            committed == input_text(&c),
            "{}: the generator no longer produces the committed input",
            c.name
        );
    }
}

#[test]
fn live_cgal_comparison() {
    let Some(exe) = build_reference_program() else {
        return;
    };
    let mut failures = Vec::new();
    for c in live_cases().into_iter().chain(committed_cases()) {
        let input = input_text(&c);
        let cgal = run_reference(&exe, &input, &c.name);
        failures.extend(difference(&c.name, &our_output(&c), &cgal));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
