//! Compiles the C, C++ and Fortran programs in `ctests/` against `include/magpile.h` (and
//! `include/magpile.f90`), links them with the static library cargo built for this test run,
//! runs them and checks their exit codes and output.
//!
//! The C and C++ compilers come from the `cc` crate's discovery (honouring `CC`/`CXX`); the
//! Fortran compiler is `$FC` or `gfortran`. A missing compiler is a test failure with a message
//! saying what to install: `.ci/run` installs them.

mod common;

use common::*;
use std::process::Command;

#[test]
fn header_compiles_as_strict_c99() {
    let exe = build_c(
        "header_c99",
        &["ctests/header_c99.c"],
        false,
        &["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror"],
    );
    run(&exe);
}

#[test]
fn header_compiles_as_cxx() {
    let exe = build_c(
        "header_cxx",
        &["ctests/header_cxx.cpp"],
        true,
        &["-std=c++11", "-pedantic", "-Wall", "-Wextra", "-Werror"],
    );
    run(&exe);
}

#[test]
fn c_api_error_model() {
    let exe = build_c(
        "test_api",
        &["ctests/test_api.c"],
        false,
        &["-std=c99", "-Wall", "-Werror"],
    );
    assert!(run(&exe).contains("test_api: all checks passed"));
}

/// The error paths of the C API under valgrind's memcheck: no invalid read or write, no leak
/// (every handle freed, nothing the caller must free). Skipped with a message when valgrind is
/// not installed, unless `MAGPILE_REQUIRE_SANITIZERS` is set (`.ci/run` sets it and installs
/// valgrind), where a missing valgrind is a failure.
#[test]
fn c_api_error_model_is_clean_under_valgrind() {
    if !valgrind_available() {
        return;
    }
    let exe = build_c(
        "test_api_vg",
        &["ctests/test_api.c"],
        false,
        &["-std=c99", "-g"],
    );
    let out = run_checked(valgrind(&exe), "test_api under valgrind");
    assert!(out.contains("test_api: all checks passed"));
}

/// Whether valgrind can run; without it, a skip with a message, or a failure when
/// `MAGPILE_REQUIRE_SANITIZERS` is set.
fn valgrind_available() -> bool {
    if Command::new("valgrind").arg("--version").output().is_ok() {
        return true;
    }
    assert!(
        std::env::var_os("MAGPILE_REQUIRE_SANITIZERS").is_none(),
        "valgrind not installed but MAGPILE_REQUIRE_SANITIZERS is set: install valgrind"
    );
    eprintln!("valgrind not installed: skipping the memcheck leg");
    false
}

fn valgrind(exe: &std::path::Path) -> Command {
    let mut cmd = Command::new("valgrind");
    cmd.args([
        "--error-exitcode=99",
        "--leak-check=full",
        "--errors-for-leak-kinds=definite,indirect",
        "-q",
    ])
    .arg(exe);
    cmd
}

/// Builds a C program with AddressSanitizer and UndefinedBehaviorSanitizer (the C side is
/// instrumented; the library's copies of caller memory go through the intercepted memcpy),
/// or returns None when the compiler cannot (a failure under `MAGPILE_REQUIRE_SANITIZERS`).
fn build_sanitized(name: &str, sources: &[&str], extra: &[&str]) -> Option<std::path::PathBuf> {
    let flags = [
        "-fsanitize=address,undefined",
        "-fno-sanitize-recover=all",
        "-fno-omit-frame-pointer",
        "-g",
    ];
    let probe = {
        let tool = compiler(false);
        let dir = out_dir().join("asan_probe");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("probe.c"), "int main(void) { return 0; }\n").unwrap();
        let mut cmd = tool.to_command();
        cmd.args(flags)
            .arg(dir.join("probe.c"))
            .arg("-o")
            .arg(dir.join("probe"));
        cmd.output().map(|o| o.status.success()).unwrap_or(false)
    };
    if !probe {
        assert!(
            std::env::var_os("MAGPILE_REQUIRE_SANITIZERS").is_none(),
            "the C compiler cannot build with -fsanitize=address,undefined but \
             MAGPILE_REQUIRE_SANITIZERS is set: install libasan/libubsan (gcc)"
        );
        eprintln!("no AddressSanitizer in the C compiler: skipping the ASan leg of {name}");
        return None;
    }
    let mut all: Vec<&str> = extra.to_vec();
    all.extend(flags);
    Some(build_c(name, sources, false, &all))
}

/// Runs a sanitized program: any sanitizer report is fatal (non-zero exit) and is printed.
fn run_sanitized(exe: &std::path::Path, args: &[&str]) -> String {
    let mut cmd = Command::new(exe);
    cmd.args(args)
        // Leak checking needs ptrace, which containers often forbid; valgrind checks leaks.
        .env(
            "ASAN_OPTIONS",
            "detect_leaks=0:abort_on_error=0:halt_on_error=1",
        )
        .env("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1");
    run_checked(cmd, &exe.display().to_string())
}

/// Issue #31, defects 2, 3, 4, 5 and 7: each a section of `ctests/test_hardening.c`.
#[test]
fn c_api_hardening_defects() {
    let exe = build_c(
        "test_hardening",
        &["ctests/test_hardening.c"],
        false,
        &["-std=c99", "-Wall", "-Werror"],
    );
    let out = run(&exe);
    assert!(out.contains("test_hardening: all checks passed"), "{out}");
    if valgrind_available() {
        let exe = build_c(
            "test_hardening_vg",
            &["ctests/test_hardening.c"],
            false,
            &["-std=c99", "-g"],
        );
        let out = run_checked(valgrind(&exe), "test_hardening under valgrind");
        assert!(out.contains("test_hardening: all checks passed"), "{out}");
    }
}

/// The queries of a harness comparing codes (torques, contact stiffness, a grain's force and
/// torque, const handles) and the walls (rigid, placement in contact, on the sticky bottom).
#[test]
fn c_queries_and_walls() {
    let exe = build_c(
        "test_queries",
        &["ctests/test_queries.c"],
        false,
        &["-std=c99", "-Wall", "-Werror"],
    );
    let out = run(&exe);
    assert!(out.contains("test_queries: all checks passed"), "{out}");
}

/// Four simulations in four threads at once, each bit-identical to the same run alone; the
/// last-error message is per thread.
#[test]
fn c_four_simulations_in_four_threads_are_bit_identical() {
    let exe = build_c(
        "test_threads",
        &["ctests/test_threads.c"],
        false,
        &["-std=c99", "-Wall", "-Werror", "-pthread"],
    );
    let out = run(&exe);
    assert!(out.contains("test_threads: all checks passed"), "{out}");
}

/// A copy of today's header whose `magpile_config` lacks its last fields (from
/// `dipole_displacement_bound` on) and whose `magpile_analysis_options` lacks its last two:
/// what a program compiled against an older header sees.
fn old_header_dir() -> std::path::PathBuf {
    let h = std::fs::read_to_string(root().join("include/magpile.h")).unwrap();
    let cut = |h: &str, open: &str, first_cut_field: &str, close: &str| -> String {
        let start = h
            .find(open)
            .unwrap_or_else(|| panic!("{open} not in magpile.h"));
        let field = start
            + h[start..]
                .find(first_cut_field)
                .unwrap_or_else(|| panic!("{first_cut_field} not in {open}"));
        // From the doc comment of that field to the end of the struct.
        let from = h[..field].rfind("/**").unwrap();
        let to = field + h[field..].find(close).unwrap();
        format!("{}{}", &h[..from], &h[to..])
    };
    let h = cut(
        &h,
        "typedef struct magpile_config {",
        "double dipole_displacement_bound;",
        "} magpile_config;",
    );
    let h = cut(
        &h,
        "typedef struct magpile_analysis_options {",
        "int32_t use_paper_alpha;",
        "} magpile_analysis_options;",
    );
    let dir = out_dir().join("abi_old");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("magpile_old.h"), h).unwrap();
    dir
}

/// ABI evolution: a program built against an older, shorter header runs against this
/// library cleanly, plainly, under valgrind and under ASan/UBSan; a struct from a newer
/// header is accepted with zero extra bytes and refused otherwise.
#[test]
fn c_abi_skew_old_header_is_clean_under_valgrind_and_asan() {
    let dir = old_header_dir();
    let inc = format!("-I{}", dir.display());
    let exe = build_c(
        "test_abi_skew",
        &["ctests/test_abi_skew.c"],
        false,
        &["-std=c99", "-Wall", "-Werror", "-g", &inc],
    );
    let out = run(&exe);
    assert!(out.contains("test_abi_skew: all checks passed"), "{out}");
    let full = std::fs::read_to_string(root().join("include/magpile.h")).unwrap();
    assert!(
        full.contains("double dipole_displacement_bound;"),
        "the cut header must differ from the full one"
    );
    if valgrind_available() {
        let out = run_checked(valgrind(&exe), "test_abi_skew under valgrind");
        assert!(out.contains("test_abi_skew: all checks passed"), "{out}");
    }
    if let Some(asan) = build_sanitized("test_abi_skew_asan", &["ctests/test_abi_skew.c"], &[&inc])
    {
        let out = run_sanitized(&asan, &[]);
        assert!(out.contains("test_abi_skew: all checks passed"), "{out}");
    }
}

#[test]
fn c_collisions_match_hertz() {
    let exe = build_c(
        "test_collisions",
        &["ctests/test_collisions.c"],
        false,
        &["-std=c99", "-Wall", "-Werror"],
    );
    assert!(run(&exe).contains("test_collisions: all checks passed"));
}

#[test]
fn c_dipoles_momentum_and_sticky_bottom() {
    let exe = build_c(
        "test_dipoles",
        &["ctests/test_dipoles.c"],
        false,
        &["-std=c99", "-Wall", "-Werror"],
    );
    assert!(run(&exe).contains("test_dipoles: all checks passed"));
}

#[test]
fn c_measurement_layer() {
    let exe = build_c(
        "test_measure",
        &["ctests/test_measure.c"],
        false,
        &["-std=c99", "-Wall", "-Werror"],
    );
    let out = run(&exe);
    assert!(out.contains("test_measure: all checks passed"), "{out}");
}

#[test]
fn cxx_short_pile() {
    let exe = build_c(
        "test_pile_cxx",
        &["ctests/test_pile.cpp"],
        true,
        &["-std=c++11", "-Wall", "-Werror"],
    );
    let out = run(&exe);
    assert!(out.contains("test_pile (C++): all checks passed"), "{out}");
}

#[test]
fn fortran_short_pile() {
    let fc = std::env::var("FC").unwrap_or_else(|_| "gfortran".into());
    let dir = out_dir().join("fortran");
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join("test_pile_f90");
    let mut cmd = Command::new(&fc);
    cmd.current_dir(&dir)
        .args(["-std=f2008", "-Wall", "-Werror", "-O2", "-J"])
        .arg(&dir)
        .arg(root().join("include/magpile.f90"))
        .arg(root().join("ctests/test_pile.f90"))
        .arg(static_lib())
        .args(NATIVE_LIBS)
        .arg("-o")
        .arg(&exe);
    if Command::new(&fc).arg("--version").output().is_err() {
        panic!("Fortran compiler `{fc}` not found: install gfortran (see .ci/run)");
    }
    run_checked(cmd, "compiling the Fortran test");
    let out = run(&exe);
    assert!(
        out.contains("test_pile (Fortran): all checks passed"),
        "{out}"
    );
}

#[test]
fn c_example_builds_and_runs() {
    let exe = build_c(
        "example_pile_c",
        &["examples/pile.c"],
        false,
        &["-std=c99", "-Wall", "-Werror"],
    );
    // 60 insertions: the pile starts; the example must run and report.
    let out = run_checked(
        {
            let mut c = Command::new(&exe);
            c.args(["6", "60"]);
            c
        },
        "examples/pile.c",
    );
    assert!(out.contains("particles"), "{out}");
}

#[test]
fn fortran_example_builds_and_runs() {
    let fc = std::env::var("FC").unwrap_or_else(|_| "gfortran".into());
    let dir = out_dir().join("fortran_example");
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join("example_pile_f90");
    let mut cmd = Command::new(&fc);
    cmd.current_dir(&dir)
        .args(["-std=f2008", "-Wall", "-Werror", "-O2", "-J"])
        .arg(&dir)
        .arg(root().join("include/magpile.f90"))
        .arg(root().join("examples/pile.f90"))
        .arg(static_lib())
        .args(NATIVE_LIBS)
        .arg("-o")
        .arg(&exe);
    run_checked(cmd, "compiling examples/pile.f90");
    let mut run_cmd = Command::new(&exe);
    run_cmd.arg("60");
    let out = run_checked(run_cmd, "examples/pile.f90");
    assert!(out.contains("highest grain"), "{out}");
}

/// The C API fuzzer (`ctests/fuzz_api.c`): seeded random call sequences with hostile values,
/// each in a forked child, built with ASan and UBSan. Fails on any signal, sanitizer report,
/// `MAGPILE_PANIC`, unknown status, OK with a non-finite output or hang. The number of
/// sequences is `MAGPILE_FUZZ_SEQUENCES` (default 2000, about a minute on 2 cores), the first
/// seed `MAGPILE_FUZZ_SEED` (default 1); the counts are printed (`--nocapture`).
#[test]
fn c_api_fuzzer_finds_nothing() {
    let Some(exe) = build_sanitized("fuzz_api", &["ctests/fuzz_api.c"], &["-std=c99", "-O1"])
    else {
        return;
    };
    let seed = std::env::var("MAGPILE_FUZZ_SEED").unwrap_or_else(|_| "1".into());
    let count = std::env::var("MAGPILE_FUZZ_SEQUENCES").unwrap_or_else(|_| "2000".into());
    let mut cmd = Command::new(&exe);
    cmd.args([&seed, &count])
        .env(
            "ASAN_OPTIONS",
            "detect_leaks=0:halt_on_error=1:exitcode=86:allocator_may_return_null=0",
        )
        .env(
            "UBSAN_OPTIONS",
            "print_stacktrace=1:halt_on_error=1:exitcode=87",
        );
    let started = std::time::Instant::now();
    let out = cmd.output().expect("cannot run fuzz_api");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Written to the process's stderr itself, not through `println!`, which the test harness
    // captures: the counts show in every run of `cargo test`, CI's included.
    {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "C API fuzzer: {}(in {:.0} s)",
            stdout.trim_end_matches('\n').to_string() + " ",
            started.elapsed().as_secs_f64()
        );
    }
    assert!(
        out.status.success() && stdout.contains(" 0 failed"),
        "the fuzzer found failures:\n{stdout}\n--- stderr (first 20000 bytes)\n{}",
        &stderr[..stderr.len().min(20000)]
    );
}
