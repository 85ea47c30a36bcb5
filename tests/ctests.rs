//! Compiles the C, C++ and Fortran programs in `ctests/` against `include/magpile.h` (and
//! `include/magpile.f90`), links them with the static library cargo built for this test run,
//! runs them and checks their exit codes and output.
//!
//! The C and C++ compilers come from the `cc` crate's discovery (honouring `CC`/`CXX`); the
//! Fortran compiler is `$FC` or `gfortran`. A missing compiler is a test failure with a message
//! saying what to install: `.ci/run` installs them.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `target/<profile>/`: the test binary lives in `target/<profile>/deps/`.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().to_path_buf()
}

/// `cargo test` builds the library only as an rlib for the tests, so the static library is
/// built here, once per test process, with the same profile and target directory; cargo's
/// own change tracking makes this a no-op when it is up to date.
fn static_lib() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let dir = profile_dir();
            let profile = dir.file_name().unwrap().to_str().unwrap().to_string();
            let profile = if profile == "debug" {
                "dev".to_string()
            } else {
                profile
            };
            let status = Command::new(env!("CARGO"))
                .current_dir(root())
                .args(["build", "--lib", "--profile", &profile, "--target-dir"])
                .arg(dir.parent().unwrap())
                .status()
                .expect("cannot run cargo to build the static library");
            assert!(status.success(), "building libmagpile.a failed");
            let lib = dir.join("libmagpile.a");
            assert!(
                lib.exists(),
                "{} not found after cargo build",
                lib.display()
            );
            lib
        })
        .clone()
}

fn out_dir() -> PathBuf {
    let d = profile_dir().join("ctests");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// System libraries a Rust static library needs on this platform.
const NATIVE_LIBS: &[&str] = &["-lpthread", "-ldl", "-lm", "-lrt", "-lgcc_s", "-lc"];

fn compiler(cpp: bool) -> cc::Tool {
    let target = format!(
        "{}-unknown-{}-gnu",
        std::env::consts::ARCH,
        std::env::consts::OS
    );
    cc::Build::new()
        .cpp(cpp)
        .target(&target)
        .host(&target)
        .opt_level(2)
        .cargo_metadata(false)
        .try_get_compiler()
        .expect("no C/C++ compiler found: install gcc and g++ (see .ci/run)")
}

fn run_checked(mut cmd: Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run {cmd:?}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{what} failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
        out.status
    );
    stdout
}

/// Compiles `sources` (relative to the repository) into an executable and links libmagpile.
fn build_c(name: &str, sources: &[&str], cpp: bool, extra: &[&str]) -> PathBuf {
    let tool = compiler(cpp);
    let exe = out_dir().join(name);
    let mut cmd = tool.to_command();
    cmd.args(extra)
        .arg("-I")
        .arg(root().join("include"))
        .arg("-I")
        .arg(root().join("ctests"));
    for s in sources {
        cmd.arg(root().join(s));
    }
    cmd.arg(static_lib()).args(NATIVE_LIBS).arg("-o").arg(&exe);
    run_checked(cmd, &format!("compiling {name}"));
    exe
}

fn run(exe: &Path) -> String {
    run_checked(Command::new(exe), &exe.display().to_string())
}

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
