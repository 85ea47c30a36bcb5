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
/// not installed (`.ci/run` installs it).
#[test]
fn c_api_error_model_is_clean_under_valgrind() {
    if Command::new("valgrind").arg("--version").output().is_err() {
        eprintln!("valgrind not installed: skipping the memcheck leg");
        return;
    }
    let exe = build_c(
        "test_api_vg",
        &["ctests/test_api.c"],
        false,
        &["-std=c99", "-g"],
    );
    let mut cmd = Command::new("valgrind");
    cmd.args([
        "--error-exitcode=99",
        "--leak-check=full",
        "--errors-for-leak-kinds=definite,indirect",
        "-q",
    ])
    .arg(&exe);
    let out = run_checked(cmd, "test_api under valgrind");
    assert!(out.contains("test_api: all checks passed"));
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
