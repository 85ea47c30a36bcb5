//! Compares magpile with the peer codes (LAMMPS, LIGGGHTS, YADE) through the C programs in
//! `ctests/peers/`, which run magpile's C API on the benchmarks of `docs/peers.md` and check
//! the results against the committed reference data in `ctests/peers/reference/`. No peer is
//! needed here: `python3 ctests/peers/run_peers.py` regenerates the references where the peers
//! are installed.
//!
//! The build steps follow `tests/ctests.rs` (the `cc` crate's compiler, the static library
//! built by cargo for this profile); they are repeated here so this file stands alone.

mod common;

use common::*;
use std::path::Path;
use std::process::Command;

/// Compiles `ctests/peers/<name>.c` as C99 with warnings as errors, links libmagpile, runs it
/// on the committed reference directory and returns its standard output.
fn build_and_run(name: &str) -> String {
    build_and_run_with(name, &[])
}

/// As [`build_and_run`], with extra arguments after the reference directory.
fn build_and_run_with(name: &str, args: &[&str]) -> String {
    build_and_run_as(name, name, args)
}

/// As [`build_and_run_with`], the program built as `exe_name`: tests that run one program side
/// by side each build their own copy, so that none links over another's running executable.
fn build_and_run_as(name: &str, exe_name: &str, args: &[&str]) -> String {
    let source = format!("ctests/peers/{name}.c");
    let exe = build_c(
        exe_name,
        &[&source],
        false,
        &["-std=c99", "-Wall", "-Werror"],
    );
    let mut run = Command::new(&exe);
    run.arg(root().join("ctests/peers/reference")).args(args);
    let out = run_checked(run, name);
    println!("{out}");
    out
}

#[test]
fn collisions_match_the_peers() {
    let out = build_and_run("peer_collisions");
    assert!(out.contains("peer_collisions: all checks passed"), "{out}");
}

/// 8 × 200 000 steps of 171 grains: the four heaps at magpile's γ_t and at LAMMPS's slip
/// damping at rest (≈ 20 s of CPU in a release build).
#[test]
fn static_pile_matches_lammps_statistically() {
    let out = build_and_run("peer_static");
    assert!(out.contains("peer_static: all checks passed"), "{out}");
}

#[test]
fn dipole_forces_match_lammps() {
    let out = build_and_run("peer_dipoles");
    assert!(out.contains("peer_dipoles: all checks passed"), "{out}");
}

/// Reads "x y r" lines (m), skipping `#` lines.
fn read_disks(path: &Path) -> Vec<magpile::measure::Disk> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            magpile::measure::Disk {
                x: v[0],
                y: v[1],
                radius: v[2],
            }
        })
        .collect()
}

/// The paper's angle of repose (degrees) of a snapshot: weighted alpha shape with α = D̄²,
/// top-surface selection, line fit (`magpile::measure`).
fn angle_of_repose(disks: &[magpile::measure::Disk]) -> f64 {
    use magpile::measure::alpha_shape::{default_alpha, AlphaMode, AlphaShape};
    use magpile::measure::surface::{measure_surface, PileGeometry, SurfaceInput, SurfaceOptions};
    let shape = AlphaShape::new(disks, default_alpha(disks), AlphaMode::General).unwrap();
    let input = SurfaceInput {
        disks,
        frozen: None,
        in_flight: None,
        geometry: PileGeometry {
            left_wall_x: 0.0,
            bottom_y: 0.0,
            bottom_length: 51.25 * 0.8e-3,
        },
    };
    measure_surface(
        &input,
        &shape.boundary_vertices(),
        &SurfaceOptions::default(),
    )
    .unwrap()
    .angle_deg
}

/// The pile (benchmark 4) at f = 0, set (a) (fired grains) and set (b) (gentle insertion),
/// against LAMMPS, YADE and LIGGGHTS: six magpile seeds of 1000 insertions each (3 M steps,
/// ≈ 1 min of CPU per seed in a release build), the cases every peer ran, so they run by
/// default, one test per set so that the two run side by side. Besides the C program's checks,
/// the angle of repose of the final snapshots (magpile's seeds and the peers' runs) is measured
/// with magpile's own analysis and printed; YADE's and LIGGGHTS's are checked one-sided
/// (steeper, flatter).
#[test]
fn pile_of_set_a_at_f_0_matches_the_peers() {
    check_pile_cases(&[("a", "0")]);
}

/// See [`pile_of_set_a_at_f_0_matches_the_peers`].
#[test]
fn pile_of_set_b_at_f_0_matches_the_peers() {
    check_pile_cases(&[("b", "0")]);
}

/// The pile of set (a) at f = 6 (benchmark 5: LAMMPS with its dipole torque removed; 600
/// insertions): the dipoles make magpile's seeds several minutes of CPU each, so not run by
/// default: `cargo test --release --test peers -- --ignored`.
#[test]
#[ignore]
fn pile_at_f_6_matches_lammps() {
    check_pile_cases(&[("a", "6")]);
}

/// Runs `peer_pile` with six magpile seeds for each (set, f) case and checks the angles of
/// repose of the final snapshots (see [`pile_of_set_a_at_f_0_matches_the_peers`]).
fn check_pile_cases(cases: &[(&str, &str)]) {
    let dir = profile_dir().join("ctests-peers");
    std::fs::create_dir_all(&dir).unwrap();
    let reference = root().join("ctests/peers/reference");
    // Every case runs even if an earlier one fails; the failures are reported together.
    let mut failed = Vec::new();
    for &(set, f) in cases {
        let fsuffix = if f == "0" {
            String::new()
        } else {
            format!("-f{f}")
        };
        let prefix = dir.join(format!("pile_{set}{fsuffix}_magpile"));
        let args = ["6", prefix.to_str().unwrap(), set, f];
        let exe_name = format!("peer_pile_{set}{fsuffix}");
        let out = match std::panic::catch_unwind(|| build_and_run_as("peer_pile", &exe_name, &args))
        {
            Ok(out) if out.contains("peer_pile: all checks passed") => out,
            _ => {
                failed.push(format!("set ({set}) f = {f}"));
                continue;
            }
        };
        if out.contains("compared nothing") {
            continue;
        }
        let angles: Vec<f64> = (1..=6)
            .map(|s| {
                let disks = read_disks(&dir.join(format!("pile_{set}{fsuffix}_magpile_{s}.txt")));
                angle_of_repose(&disks)
            })
            .collect();
        let n = angles.len() as f64;
        let mean = angles.iter().sum::<f64>() / n;
        let sd = (angles.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        println!(
            "set ({set}) f = {f} angle of repose (deg): magpile seeds {:?}, mean {mean:.2} +- {sd:.2}",
            angles.iter().map(|a| format!("{a:.2}")).collect::<Vec<_>>()
        );
        // The peers' final snapshots, with the direction peer_pile.c expects: YADE's static
        // friction makes a steeper pile, LIGGGHTS's weak slip damping a flatter one; those two
        // are checked one-sided: the mean of a peer's k draws (`_draw<k>` files beside draw 1's)
        // against 3 sd of magpile's seeds times sqrt(1/k + 1/n), the standard error of the
        // difference of the two means. A single snapshot's angle scatters with the avalanches;
        // the LAMMPS runs share magpile's friction law and are printed only (docs/peers.md,
        // benchmark 4).
        for (peer, expect) in [
            ("lammps-gs", 0),
            ("lammps", 0),
            ("yade", 1),
            ("liggghts", -1),
        ] {
            let peer_angles: Vec<f64> = (1..=8)
                .map(|k| {
                    let draw = if k == 1 {
                        String::new()
                    } else {
                        format!("_draw{k}")
                    };
                    reference.join(format!("pile_{set}_{peer}{fsuffix}{draw}_final.txt"))
                })
                .filter(|file| file.exists())
                .map(|file| angle_of_repose(&read_disks(&file)))
                .collect();
            if peer_angles.is_empty() {
                continue;
            }
            let k = peer_angles.len() as f64;
            let angle = peer_angles.iter().sum::<f64>() / k;
            println!(
                "set ({set}) f = {f} angle of repose (deg): {peer} {:?}, mean {angle:.2}",
                peer_angles
                    .iter()
                    .map(|a| format!("{a:.2}"))
                    .collect::<Vec<_>>()
            );
            let tol = 3.0 * sd * (1.0 / k + 1.0 / n).sqrt();
            let ok = match expect {
                1 => angle >= mean - tol,
                -1 => angle <= mean + tol,
                _ => true,
            };
            if !ok {
                println!(
                    "  {peer}: {angle:.2} deg against magpile's {mean:.2} +- {sd:.2}: \
                     not {} (tolerance {tol:.2})",
                    if expect > 0 { "steeper" } else { "flatter" }
                );
                failed.push(format!("set ({set}) f = {f} angle of repose of {peer}"));
            }
        }
    }
    assert!(
        failed.is_empty(),
        "peer_pile failed for {failed:?} (output above)"
    );
}

/// The avalanches of the pile (benchmark 4, set (a), f = 0): LAMMPS's outflow events
/// (`PEERS_PILE_REMOVAL_EVERY=100`, 3000 insertions) and magpile's, both through magpile's
/// avalanche detector, compared statistically (`ctests/peers/peer_avalanches.c`, which says why
/// eight seeds). Eight magpile seeds of 9 M steps each, ≈ 35 min of CPU in a release build, so
/// not run by default: `cargo test --release --test peers -- --ignored pile_avalanches`.
#[test]
#[ignore]
fn pile_avalanches_match_lammps_statistically() {
    let out = build_and_run_with("peer_avalanches", &["8"]);
    assert!(!out.contains("compared nothing"), "{out}");
    assert!(out.contains("peer_avalanches: all checks passed"), "{out}");
}

/// Measures the angle of repose of "x y r" snapshot files with magpile's analysis:
/// `PEERS_SNAPSHOTS=a.txt:b.txt cargo test --release --test peers -- --ignored
/// angle_of_repose_of_snapshots --nocapture` (default: every committed peer pile snapshot).
#[test]
#[ignore]
fn angle_of_repose_of_snapshots() {
    let list = std::env::var("PEERS_SNAPSHOTS").unwrap_or_else(|_| {
        let mut files: Vec<String> = std::fs::read_dir(root().join("ctests/peers/reference"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("pile_") && n.ends_with("_final.txt"))
            })
            .map(|p| p.to_string_lossy().into_owned())
            .collect();
        files.sort();
        files.join(":")
    });
    for file in list.split(':').filter(|f| !f.is_empty()) {
        let disks = read_disks(Path::new(file));
        println!(
            "{file}: {} grains, angle of repose {:.2} deg",
            disks.len(),
            angle_of_repose(&disks)
        );
    }
}
