//! The harness shared by the integration tests that compile C, C++ and Fortran programs
//! against `include/magpile.h` and link the static library (`tests/ctests.rs`,
//! `tests/peers.rs`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `target/<profile>/`: the test binary lives in `target/<profile>/deps/`.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().to_path_buf()
}

/// `cargo test` builds the library only as an rlib for the tests, so the static library is
/// built here, once per test process, with the same profile and target directory; cargo's
/// own change tracking makes this a no-op when it is up to date.
pub fn static_lib() -> PathBuf {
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

pub fn out_dir() -> PathBuf {
    let d = profile_dir().join("ctests");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// System libraries a Rust static library needs on this platform.
pub const NATIVE_LIBS: &[&str] = &["-lpthread", "-ldl", "-lm", "-lrt", "-lgcc_s", "-lc"];

pub fn compiler(cpp: bool) -> cc::Tool {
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

pub fn run_checked(mut cmd: Command, what: &str) -> String {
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
pub fn build_c(name: &str, sources: &[&str], cpp: bool, extra: &[&str]) -> PathBuf {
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

pub fn run(exe: &Path) -> String {
    run_checked(Command::new(exe), &exe.display().to_string())
}
