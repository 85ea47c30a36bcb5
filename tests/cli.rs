//! The `magpile` command-line program: `surface` on external snapshots (JSON, exit 2 on
//! malformed input naming the line), `run` writing its summary and data files, and `bench`
//! (one JSON object; bad input exits 2).

use std::process::Command;

fn magpile() -> Command {
    Command::new(env!("CARGO_BIN_EXE_magpile"))
}

/// Fails with the program's stderr unless it exited successfully.
fn assert_ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("magpile-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A triangular-lattice heap cut along a line at `theta` degrees (radii 0.1 % larger than
/// touching, like a real pile's Hertz overlaps), as `x y r frozen` lines.
fn heap(theta: f64) -> String {
    let d = 0.8e-3;
    let (t, dy, l) = (theta.to_radians().tan(), 3f64.sqrt() / 2.0 * d, 51.25 * d);
    let mut s = String::from("# x y r frozen\n");
    for row in 0..100 {
        let y = d / 2.0 + row as f64 * dy;
        for col in 0..100 {
            let x = if row % 2 == 1 { d } else { d / 2.0 } + col as f64 * d;
            if x > l - d / 2.0 || y > 20.0 * d - x * t {
                break;
            }
            s += &format!("{x:e} {y:e} {:e} {}\n", 0.5005 * d, (row == 0) as u8);
        }
    }
    s
}

fn json_number(json: &str, key: &str) -> f64 {
    let i = json
        .find(&format!("\"{key}\":"))
        .unwrap_or_else(|| panic!("no {key} in {json}"));
    let rest = &json[i + key.len() + 3..];
    let end = rest.find([',', '\n', '}']).unwrap();
    rest[..end].trim().parse().unwrap_or(f64::NAN)
}

#[test]
fn surface_of_a_known_heap() {
    let dir = tmp("surface");
    let file = dir.join("heap.txt");
    std::fs::write(&file, heap(25.0)).unwrap();
    let out = magpile().arg("surface").arg(&file).output().unwrap();
    assert_ok(&out);
    let json = String::from_utf8(out.stdout).unwrap();
    for key in [
        "\"boundary\"",
        "\"surface\"",
        "\"angle_deg\"",
        "\"roughness_d\"",
    ] {
        assert!(json.contains(key), "{key} missing in {json}");
    }
    // Stair-step surface of a lattice cut at 25°: within 2° (see ctests/test_measure.c).
    let angle = json_number(&json, "angle_deg");
    assert!((angle - 25.0).abs() < 2.0, "angle {angle}");
    // Regularized mode and an explicit alpha are accepted.
    let out = magpile()
        .args(["surface", "--mode", "regularized", "--alpha", "6.4e-7"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(out.status.success());
}

fn json_list(json: &str, key: &str) -> Vec<u64> {
    let i = json.find(&format!("\"{key}\": [")).unwrap();
    let rest = &json[i + key.len() + 5..];
    rest[..rest.find(']').unwrap()]
        .split(',')
        .filter_map(|v| v.trim().parse().ok())
        .collect()
}

#[test]
fn a_lammps_dump_gives_the_same_analysis_as_plain_columns() {
    let dir = tmp("dump");
    let rows: Vec<Vec<f64>> = heap(22.0)
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    let mut plain = String::new();
    let mut dump = format!(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n\
         ITEM: ATOMS id type x y z radius\n1 1 0.5 0.5 0 0.0004\n\
         ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n\
         ITEM: ATOMS id type x y z radius vx\n",
        rows.len()
    );
    for (i, r) in rows.iter().enumerate() {
        plain += &format!("{:e} {:e} {:e}\n", r[0], r[1], r[2]);
        dump += &format!("{} 1 {:e} {:e} 0 {:e} 0.0\n", i + 1, r[0], r[1], r[2]);
    }
    std::fs::write(dir.join("plain.txt"), plain).unwrap();
    std::fs::write(dir.join("dump.lammpstrj"), dump).unwrap();
    let run = |f: &str| {
        let out = magpile().arg("surface").arg(dir.join(f)).output().unwrap();
        assert_ok(&out);
        String::from_utf8(out.stdout).unwrap()
    };
    let (a, b) = (run("plain.txt"), run("dump.lammpstrj"));
    // The last snapshot of the dump is the heap: identical analysis.
    assert_eq!(a, b);
    let boundary = json_list(&a, "boundary");
    let surface = json_list(&a, "surface");
    assert!(
        boundary.windows(2).all(|w| w[0] < w[1]),
        "boundary ascending"
    );
    assert!(surface.windows(2).all(|w| w[0] < w[1]), "surface ascending");
    assert!(surface.iter().all(|i| boundary.contains(i)));
    // A truncated dump names the line.
    let bad =
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: ATOMS id x y radius\n1 0 0 1e-3\n";
    std::fs::write(dir.join("bad.dump"), bad).unwrap();
    let out = magpile()
        .arg("surface")
        .arg(dir.join("bad.dump"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("file ends after 1 of 3 atoms"));
}

#[test]
fn malformed_snapshots_exit_2_naming_the_line() {
    let dir = tmp("bad");
    for (content, needle) in [
        (
            "1e-3 1e-3 4e-4\n2e-3 oops 4e-4\n",
            ":2: column 2 is not a number",
        ),
        ("# header\n1e-3 1e-3\n", ":2: expected 3 to 5 columns"),
        ("1e-3 1e-3 -4e-4\n", ":1: radius must be > 0"),
        (
            "1e-3 1e-3 4e-4 1\n2e-3 1e-3 4e-4\n",
            ":2: every line must have the same number",
        ),
        ("1e-3 1e-3 4e-4 7\n", ":1: frozen flag must be 0 or 1"),
        ("1e-3 nan 4e-4\n", ":1: column 2 is not finite"),
    ] {
        let f = dir.join("bad.txt");
        std::fs::write(&f, content).unwrap();
        let out = magpile().arg("surface").arg(&f).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{content:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{content:?}: {err}");
    }
    let out = magpile()
        .args(["surface", "/nonexistent/file"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = magpile()
        .args(["surface", "--mode", "weird", "x"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn run_writes_a_summary_and_its_data() {
    let dir = tmp("run");
    let out = magpile()
        .args([
            "run",
            "--f",
            "2",
            "--set",
            "b",
            "--insertions",
            "40",
            "--seed",
            "3",
            "--quiet",
        ])
        .args(["--param", "bottom_length_diameters=10", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    for key in [
        "f",
        "set",
        "seed",
        "insertions",
        "steps",
        "wall_seconds",
        "particles_mean",
        "angle_of_repose_deg",
        "angle_of_repose_err_deg",
        "roughness_d",
        "roughness_err_d",
        "avalanche_count",
        "avalanche_flow_per_s",
        "magpile_version",
    ] {
        assert!(
            summary.contains(&format!("\"{key}\":")),
            "{key} missing:\n{summary}"
        );
    }
    assert_eq!(json_number(&summary, "f"), 2.0);
    assert_eq!(json_number(&summary, "seed"), 3.0);
    assert_eq!(json_number(&summary, "steps"), 40.0 * 3000.0);
    // The default removal rule, named in the summary.
    assert!(
        summary.contains("\"removal\": \"below_bottom\""),
        "{summary}"
    );
    assert!(summary.contains("\"set\": \"b\""));
    for f in [
        "config.txt",
        "counts.csv",
        "surface.csv",
        "outflow.csv",
        "avalanches.csv",
        "final.txt",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    // The series files are the record the summary was computed from: one count per 500
    // steps, and the steady-state angle is the mean of surface.csv's angles from the steady
    // start on (a plain mean of the same f64 values in the same order, so equal to rounding).
    let counts = std::fs::read_to_string(dir.join("counts.csv")).unwrap();
    assert_eq!(counts.lines().count(), 1 + 40 * 3000 / 500);
    assert_eq!(
        json_number(&summary, "outflow_total") as usize,
        std::fs::read_to_string(dir.join("outflow.csv"))
            .unwrap()
            .lines()
            .count()
            - 1
    );
    let start = json_number(&summary, "steady_state_start_step");
    let angles: Vec<f64> = std::fs::read_to_string(dir.join("surface.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap())
                .collect::<Vec<f64>>()
        })
        .filter(|v| v[0] >= start)
        .map(|v| v[1])
        .collect();
    assert!(angles.len() > 10, "{} steady surface samples", angles.len());
    let mean = angles.iter().sum::<f64>() / angles.len() as f64;
    let reported = json_number(&summary, "angle_of_repose_deg");
    assert!(
        (mean - reported).abs() < 1e-9 * reported,
        "{mean} vs {reported}"
    );
    let config = std::fs::read_to_string(dir.join("config.txt")).unwrap();
    assert!(config.contains("bottom_length_diameters = 10"));
    assert!(config.contains("insertion_mode = gentle"));
    // The final snapshot is readable by `surface`.
    let out = magpile()
        .arg("surface")
        .arg(dir.join("final.txt"))
        .output()
        .unwrap();
    assert_ok(&out);

    // `report` tells a heap from a tower: the same run, once as it is and once with one grain
    // placed 2 bottom lengths (20 D̄) up at the wall, so that the 41 grains fill about 0.3 of
    // the triangle under the line from that top to the bottom's end (a heap fills ≈ 1).
    let sweep = tmp("report-sweep");
    // A copy of the run's files a report reads, as a run directory `to`.
    let copy_run = |to: &std::path::Path| {
        std::fs::create_dir_all(to).unwrap();
        for f in [
            "summary.json",
            "config.txt",
            "avalanches.csv",
            "outflow.csv",
            "final.txt",
        ] {
            std::fs::copy(dir.join(f), to.join(f)).unwrap();
        }
    };
    for name in ["heap_run", "tower_run"] {
        copy_run(&sweep.join(name));
    }
    let mut tower = std::fs::read_to_string(dir.join("final.txt")).unwrap();
    tower.push_str("4e-3 16e-3 4e-4 0 99999\n");
    std::fs::write(sweep.join("tower_run/final.txt"), tower).unwrap();
    let report_sweep = || {
        magpile()
            .arg("report")
            .arg(&sweep)
            .arg("--out")
            .arg(sweep.join("report"))
            .output()
            .unwrap()
    };
    assert_ok(&report_sweep());
    let report = std::fs::read_to_string(sweep.join("report/report.md")).unwrap();
    let row = |name: &str| {
        report
            .lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row for {name}:\n{report}"))
            .to_string()
    };
    assert!(!row("heap_run").contains("tower"), "{}", row("heap_run"));
    assert!(
        row("tower_run").contains("**tower**"),
        "{}",
        row("tower_run")
    );
    assert!(report.contains("left out of every fit and figure below: tower_run."));

    // Several sweep folders make one report: each folder's runs appear once, a symbolic link
    // to a run already given counts once, and two different runs of one name are refused.
    let second = tmp("report-second");
    copy_run(&second.join("other_run"));
    std::os::unix::fs::symlink(sweep.join("heap_run"), second.join("heap_run")).unwrap();
    let both = second.join("both");
    let report_both = || {
        magpile()
            .arg("report")
            .arg(&sweep)
            .arg(&second)
            .arg("--out")
            .arg(&both)
            .output()
            .unwrap()
    };
    let out = report_both();
    assert_ok(&out);
    let report = std::fs::read_to_string(both.join("report.md")).unwrap();
    for name in ["heap_run", "tower_run", "other_run"] {
        let rows = report
            .lines()
            .filter(|l| l.starts_with(&format!("| {name} |")))
            .count();
        assert_eq!(rows, 1, "{name}:\n{report}");
    }
    assert!(report.contains("from 3 runs in"), "{report}");
    // Without --out, several folders have no obvious place for the report.
    let out = magpile()
        .arg("report")
        .arg(&sweep)
        .arg(&second)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs --out"));
    // A different run under a name already taken.
    std::fs::remove_file(second.join("heap_run")).unwrap();
    copy_run(&second.join("heap_run"));
    let out = report_both();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("two different runs are named heap_run"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A corrupt event file is named with its line, not skipped (input error: exit 2).
    std::fs::write(
        sweep.join("heap_run/outflow.csv"),
        "particle_id,step\n12,40000\n13,4x000\n",
    )
    .unwrap();
    let out = report_sweep();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("heap_run/outflow.csv:3: not PARTICLE_ID,STEP"),
        "{stderr}"
    );
}

/// `magpile status` tells done, running, stopped (with a checkpoint, or a stale lock) and
/// restarting runs apart, with the steps reached of the run's total.
#[test]
fn status_tells_the_state_of_each_run() {
    let sweep = tmp("status");
    let done = sweep.join("done_run");
    let out = magpile()
        .args(["run", "--f", "0", "--insertions", "3", "--quiet"])
        .args(["--param", "bottom_length_diameters=10", "--out"])
        .arg(&done)
        .output()
        .unwrap();
    assert_ok(&out);
    let config = std::fs::read_to_string(done.join("config.txt")).unwrap();
    // Fabricated folders: the configuration of a 3-insertion run (9000 steps), counts up to
    // step 1500, with or without a checkpoint file and a lock.
    let make = |name: &str, checkpoint: bool, lock: Option<String>| {
        let d = sweep.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("config.txt"), &config).unwrap();
        std::fs::write(d.join("counts.csv"), "step,particles\n1000,1\n1500,2\n").unwrap();
        if checkpoint {
            std::fs::write(d.join("checkpoint.bin"), "x").unwrap();
        }
        if let Some(l) = lock {
            std::fs::write(d.join("lock"), l).unwrap();
        }
    };
    make(
        "running_run",
        true,
        Some(format!("{}\n", std::process::id())),
    );
    // A running process's progress file: 7500 steps left at 7500/7530 steps/s, updated now,
    // is 7530 s, 2 h 5.5 min, left (the few seconds this test takes keep it above 2 h 5 min).
    // A progress file older than the lock is an earlier process's and is not read.
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs();
    let progress = format!(
        "step = 1500\ntotal_steps = 9000\nsteps_per_second = {}\nupdated_unix_seconds = {now}\n",
        7500.0 / 7530.0
    );
    make("timed_run", true, Some(format!("{}\n", std::process::id())));
    std::fs::write(sweep.join("timed_run/progress.txt"), &progress).unwrap();
    // The progress file is ahead of the count series (flushed less often): its step is shown,
    // and 4500 steps left at the same rate are 4518 s, 75.3 min.
    make("ahead_run", true, Some(format!("{}\n", std::process::id())));
    std::fs::write(
        sweep.join("ahead_run/progress.txt"),
        progress.replace("step = 1500", "step = 4500"),
    )
    .unwrap();
    make("old_progress_run", true, None);
    std::fs::write(sweep.join("old_progress_run/progress.txt"), &progress).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    std::fs::write(
        sweep.join("old_progress_run/lock"),
        format!("{}\n", std::process::id()),
    )
    .unwrap();
    make("stopped_run", true, None);
    make("stale_run", true, Some("4294967294\n".into()));
    make("restart_run", false, None);
    let out = magpile().arg("status").arg(&sweep).output().unwrap();
    assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    let line = |name: &str| {
        text.lines()
            .find(|l| l.contains(&format!("{name}:")))
            .unwrap_or_else(|| panic!("no line for {name}:\n{text}"))
            .to_string()
    };
    let running = format!("running, process {}", std::process::id());
    for (name, expected) in [
        ("done_run", "done (step 9000 of 9000 (100 %)"),
        ("running_run", running.as_str()),
        ("running_run", "step 1500 of 9000 (17 %)"),
        (
            "timed_run",
            "(step 1500 of 9000 (17 %)), 1 steps/s, about 2 h 5 min left",
        ),
        ("old_progress_run", "running, process"),
        ("old_progress_run", "step 1500 of 9000"),
        (
            "ahead_run",
            "(step 4500 of 9000 (50 %)), 1 steps/s, about 75 min left",
        ),
        ("stopped_run", "resumes from its last checkpoint"),
        ("stale_run", "stale lock of process 4294967294"),
        ("restart_run", "no checkpoint: starts again"),
    ] {
        assert!(line(name).contains(expected), "{name}: {expected}\n{text}");
    }
    assert!(!line("running_run").contains("left"), "{text}");
    assert!(!line("old_progress_run").contains("left"), "{text}");
    // One run folder given directly; a folder without runs; a flag is refused.
    let out = magpile().arg("status").arg(&done).output().unwrap();
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
    let empty = tmp("status-empty");
    let out = magpile().arg("status").arg(&empty).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("no run folder"));
    let out = magpile().args(["status", "--all"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// `magpile flow` on a fabricated run folder whose flows are known exactly: avalanches of
/// s = 2..=11 grains whose events are 100 steps apart, at a time step of 10 µs (config.txt),
/// so every avalanche has τ = (s − 1)·1 ms: flow (A) = (B) = 1000 /s with a zero error, and
/// (C) = Σs/Σ(s − 1)·1000.
#[test]
fn flow_reads_a_runs_avalanches_and_its_outlet_corner() {
    let dir = tmp("flow").join("run");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("config.txt"),
        "# magpile 0.2.1 configuration (set b); rerun with --param NAME=VALUE\n\
         seed = 7\ntime_step = 0.00001\nforce_ratio = 4\n",
    )
    .unwrap();
    let mut outflow = String::from("particle_id,step\n");
    for (i, s) in (2u64..=11).enumerate() {
        // Starts 10 000 steps apart: every gap between avalanches is above 3000 steps.
        let start = 10_000 * (i as u64 + 1);
        for e in 0..s {
            outflow += &format!("{},{}\n", 100 * i as u64 + e, start + 100 * e);
        }
    }
    std::fs::write(dir.join("outflow.csv"), &outflow).unwrap();
    // The steady state from step 30 000: the avalanches of s = 4..=11 (Σs = 60, Σ(s − 1) = 52).
    std::fs::write(
        dir.join("summary.json"),
        "{\n  \"set\": \"b\",\n  \"steps\": 200000,\n  \"steady_state_start_step\": 30000\n}\n",
    )
    .unwrap();
    // D̄ = 0.8 mm and L = 51.25 D̄ (the defaults): two frozen grains within 3 D̄ of the end (one
    // under the bottom's level), one frozen farther back, one free grain near the end.
    let (d, l) = (0.8e-3, 51.25 * 0.8e-3);
    let grain = |x: f64, y: f64, frozen: u8| {
        format!("{:e} {:e} {:e} {frozen}\n", l + x * d, y * d, d / 2.0)
    };
    let final_state = String::from("# x y r frozen\n")
        + &grain(-2.5, 0.5, 1)
        + &grain(-4.0, 0.5, 1)
        + &grain(-1.0, 1.4, 0)
        + &grain(0.2, -0.47, 1);
    std::fs::write(dir.join("final.txt"), final_state).unwrap();

    let flow = |args: &[&str]| {
        let out = magpile().arg("flow").args(args).arg(&dir).output().unwrap();
        assert_ok(&out);
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let text = flow(&[]);
    assert!(
        text.contains("f = 4, set b, seed 7, k = 1, finished (200000 steps)"),
        "{text}"
    );
    assert!(
        text.contains("[30000, 100001) (from the steady state's start): 8, 8 of size ≥ 2"),
        "{text}"
    );
    assert!(
        text.contains("flow (A), inverse slope of ⟨τ⟩(s) over s ≥ 2: 1000 ± 0 /s"),
        "{text}"
    );
    assert!(
        text.contains("flow (B), Σ(s − 1)/Στ over s ≥ 2: 1000 ± 0 /s (8 avalanches)"),
        "{text}"
    );
    // 60/52·1000 = 1153.8; the spread of s/τ about the ratio gives its error.
    assert!(
        text.contains("flow (C), Σs/Στ over s ≥ 2: 1154 ±"),
        "{text}"
    );
    assert!(text.contains("within 3 D̄ of the bottom's end"), "{text}");
    assert!(
        text.contains(": 2\n    -2.500 +0.500 1.000\n    +0.200 -0.470 1.000\n"),
        "{text}"
    );
    // --json: the same numbers, one object per folder in an array (two folders here).
    let out = magpile()
        .args(["flow", "--json", "--parts", "2"])
        .arg(&dir)
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    let json = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        json.starts_with("[\n{") && json.ends_with("}\n]\n"),
        "{json}"
    );
    assert_eq!(json.matches("\"run\":").count(), 2, "{json}");
    assert_eq!(json_number(&json, "f"), 4.0);
    assert!(json.contains("\"set\": \"b\"") && json.contains("\"finished\": true"));
    assert_eq!(json_number(&json, "from_step"), 30000.0);
    assert_eq!(json_number(&json, "to_step"), 100001.0);
    assert_eq!(json_number(&json, "avalanches_from_size_2"), 8.0);
    for key in ["flow_a_per_s", "flow_b_per_s"] {
        assert!(
            (json_number(&json, key) - 1000.0).abs() < 1e-9,
            "{key}: {json}"
        );
    }
    assert!((json_number(&json, "flow_c_per_s") - 60.0 / 52.0 * 1000.0).abs() < 1e-9);
    assert!(json.contains("\"flow_b_error\": null"), "{json}");
    // The parts: [30000, 65000) and [65000, 100001), 1000 /s each, four avalanches each.
    let parts = &json[json.find("\"parts\": [").unwrap()..];
    let parts = &parts[..parts.find("}]").unwrap() + 2];
    assert!(
        parts.starts_with("\"parts\": [{\"from_step\": 30000, \"to_step\": 65000, ")
            && parts.contains("{\"from_step\": 65000, \"to_step\": 100001, "),
        "{parts}"
    );
    assert!(
        (json_number(parts, "flow_b_per_s") - 1000.0).abs() < 1e-9,
        "{parts}"
    );
    assert_eq!(parts.matches("\"avalanches\": 4,").count(), 2, "{parts}");
    // The corner in mean diameters: the two frozen grains within 3 D̄, by x.
    let corner = &json[json.find("\"corner_grains_d\": [[").unwrap()..];
    let corner = &corner[..corner.find("]]").unwrap() + 2];
    let values: Vec<f64> = corner
        .trim_start_matches("\"corner_grains_d\": ")
        .split(|c: char| "[], ".contains(c))
        .filter(|v| !v.is_empty())
        .map(|v| v.parse().unwrap())
        .collect();
    let expected = [-2.5, 0.5, 1.0, 0.2, -0.47, 1.0];
    assert_eq!(values.len(), expected.len(), "{corner}");
    for (v, e) in values.iter().zip(expected) {
        assert!((v - e).abs() < 1e-9, "{corner}");
    }
    assert!(json.contains("\"corner_source\": \"final.txt\""), "{json}");

    // A --to beyond the record ends the range at the record's last avalanche.
    let text = flow(&["--to", "18446744073709551615"]);
    assert!(
        text.contains("[30000, 100001) (from the steady state's start): 8,"),
        "{text}"
    );
    assert!(
        text.contains("[30000, 53333): 1000 ± 0 /s (3 avalanches)"),
        "{text}"
    );
    // From step 20 000 (s = 3..=11), in two parts by start step: [20000, 60000) holds the
    // avalanches starting at 20 000, 30 000, 40 000 and 50 000, the second part the other five.
    let text = flow(&["--parts", "2", "--from", "20000", "--corner-width", "5"]);
    assert!(
        text.contains("[20000, 100001) (from --from): 9, 9 of size ≥ 2"),
        "{text}"
    );
    assert!(
        text.contains("[20000, 60000): 1000 ± 0 /s (4 avalanches)"),
        "{text}"
    );
    assert!(
        text.contains("[60000, 100001): 1000 ± 0 /s (5 avalanches)"),
        "{text}"
    );
    assert!(
        text.contains("within 5 D̄ of the bottom's end") && text.contains(": 3\n"),
        "{text}"
    );

    // A run still going: no summary.json, a last line being written (no newline yet). The
    // partial line and the last avalanche (it may still grow) are left out.
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    std::fs::write(dir.join("outflow.csv"), outflow.clone() + "5000,1200").unwrap();
    let text = flow(&["--parts", "1"]);
    assert!(
        text.contains("set b, seed 7, k = 1, not finished"),
        "{text}"
    );
    assert!(
        text.contains("(no steady state known yet: the whole record): 9, 9 of size ≥ 2"),
        "{text}"
    );
    assert!(!text.contains("parts of equal step width"), "{text}");
    let out = magpile()
        .args(["flow", "--json"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    let json = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        json.contains("\"finished\": false") && json.contains("\"steps\": null"),
        "{json}"
    );
    assert_eq!(json_number(&json, "avalanches"), 9.0);

    // Bad input: exit 2 with the reason, nothing printed for the other folders.
    std::fs::write(
        dir.join("outflow.csv"),
        outflow.replace("\n1,10100\n", "\n1;10100\n"),
    )
    .unwrap();
    let out = magpile().arg("flow").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("outflow.csv:3: not PARTICLE_ID,STEP"));
    assert!(out.stdout.is_empty());
    std::fs::write(dir.join("outflow.csv"), "particle_id,step\n1,100\n2,50\n").unwrap();
    let out = magpile().arg("flow").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not in step order"));
    for args in [
        &["flow"][..],
        &["flow", "--parts", "0", "x"],
        &["flow", "--from", "5", "--to", "5", "x"],
        &["flow", "--corner-width", "-1", "x"],
        &["flow", "--frm", "5", "x"],
        &["flow", "no/such/run"],
    ] {
        let out = magpile().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn every_command_answers_help() {
    for command in [
        "run", "sweep", "report", "surface", "status", "flow", "bench",
    ] {
        for flag in ["--help", "-h"] {
            let out = magpile().args([command, flag]).output().unwrap();
            assert_ok(&out);
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(text.contains("USAGE"), "{command} {flag}: {text}");
        }
    }
}

#[test]
fn bad_run_options_exit_2() {
    for args in [
        &["run", "--f", "-1"][..],
        &["run", "--set", "d"],
        &["run", "--param", "nonsense=1"],
        &["run", "--param", "time_step=0"],
        &["run", "--insertions", "many"],
        &["frobnicate"],
    ] {
        let out = magpile().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
    // A mistyped instruction-set request is refused, not silently replaced by another path.
    let out = magpile()
        .env("MAGPILE_SIMD", "avx9")
        .args(["run", "--insertions", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("MAGPILE_SIMD=`avx9`"));
    let out = magpile().args(["run", "--list-params"]).output().unwrap();
    let listed = String::from_utf8_lossy(&out.stdout);
    assert!(listed.contains("tangential_viscosity = 0.02"));
    // With its comments (unit and meaning), the list reads back as the defaults.
    assert!(listed.contains("# kg/s"), "{listed}");
    assert_eq!(
        magpile::Config::from_parameter_text(&listed).unwrap(),
        magpile::Config::default()
    );
}

fn files_without_timing(dir: &std::path::Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for f in [
        "summary.json",
        "counts.csv",
        "surface.csv",
        "outflow.csv",
        "avalanches.csv",
        "final.txt",
        "config.txt",
        "snapshots.dump",
    ] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        let kept: Vec<&str> = text
            .lines()
            // Measurements of the machine, not results: time and peak memory.
            .filter(|l| {
                !l.contains("wall_seconds")
                    && !l.contains("ns_per_particle_step")
                    && !l.contains("peak_rss_mib")
            })
            .collect();
        out.push((f.to_string(), kept.join("\n")));
    }
    out
}

#[test]
fn a_killed_run_resumes_from_its_checkpoint_bit_identically() {
    let args = |dir: &std::path::Path| {
        let mut c = magpile();
        c.args(["run", "--f", "3", "--insertions", "120", "--quiet"])
            .args([
                "--param",
                "bottom_length_diameters=10",
                "--checkpoint-every",
                "20000",
            ])
            .args(["--snapshot-every", "30000"])
            .arg("--out")
            .arg(dir);
        c
    };
    let straight = tmp("straight");
    assert!(args(&straight).output().unwrap().status.success());
    assert!(
        !straight.join("checkpoint.bin").exists(),
        "removed once the run is complete"
    );

    let killed = tmp("killed");
    let mut child = args(&killed).spawn().unwrap();
    let ckpt = killed.join("checkpoint.bin");
    let t0 = std::time::Instant::now();
    while !ckpt.exists() && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(ckpt.exists(), "no checkpoint was written");
    assert!(
        !killed.join("summary.json").exists(),
        "killed before the end"
    );

    // `magpile flow` reads the outlet corner of a run not finished from its checkpoint. Frozen
    // grains never move and the trajectory is the straight run's, so every frozen grain the
    // checkpoint lists is in the straight run's final corner too.
    let corner_lines = |dir: &std::path::Path| {
        let out = magpile().arg("flow").arg(dir).output().unwrap();
        assert_ok(&out);
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let start = text.find("outlet corner").expect("a corner listing");
        let lines: Vec<String> = text[start..].lines().skip(1).map(String::from).collect();
        (text[start..].lines().next().unwrap().to_string(), lines)
    };
    let (head, at_checkpoint) = corner_lines(&killed);
    assert!(
        head.contains("frozen grains of checkpoint.bin (step "),
        "{head}"
    );
    let (head, at_end) = corner_lines(&straight);
    assert!(head.contains("frozen grains of final.txt"), "{head}");
    assert!(!at_checkpoint.is_empty() && at_checkpoint.len() <= at_end.len());
    for line in &at_checkpoint {
        assert!(at_end.contains(line), "{line} not in {at_end:?}");
    }

    // A corrupt checkpoint: a clear error, exit 2, and the file is left alone.
    let good = std::fs::read(&ckpt).unwrap();
    let mut bad = good.clone();
    bad.truncate(good.len() / 2);
    std::fs::write(&ckpt, &bad).unwrap();
    let out = args(&killed).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("truncated"), "{err}");
    assert_eq!(std::fs::read(&ckpt).unwrap(), bad);
    // `magpile flow` still gives the flows, and says why the corner is unknown.
    let out = magpile().arg("flow").arg(&killed).output().unwrap();
    assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("outlet corner: unknown (") && text.contains("truncated"),
        "{text}"
    );
    assert_eq!(std::fs::read(&ckpt).unwrap(), bad);

    std::fs::write(&ckpt, &good).unwrap();

    // The time series are on disk beside the checkpoint, which records their lengths and
    // hashes: a series file changed before the checkpoint's mark is refused, naming the file,
    // and nothing is touched. (The killed run may have written past the mark: that tail is
    // cut off on resume and written again.)
    let counts = killed.join("counts.csv");
    let original = std::fs::read_to_string(&counts).unwrap();
    assert!(
        original.lines().count() > 2,
        "the counts were written as the run went"
    );
    let edited = original.replacen("step,particles\n500,", "step,particles\n500,9", 1);
    assert_ne!(edited, original);
    std::fs::write(&counts, &edited).unwrap();
    let out = args(&killed).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("counts.csv") && err.contains("changed"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&counts).unwrap(), edited);
    assert_eq!(std::fs::read(&ckpt).unwrap(), good);
    std::fs::write(&counts, &original).unwrap();

    // Restored, the run resumes and ends exactly as the uninterrupted one.
    let out = args(&killed).output().unwrap();
    assert_ok(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("resuming from"));
    assert_eq!(
        files_without_timing(&straight),
        files_without_timing(&killed)
    );
}

/// The same run on every instruction set of this machine (`MAGPILE_SIMD` narrows the choice):
/// bit-identical final states, so a trajectory does not depend on the machine's vector width.
/// f = 6, 60 insertions on a 20 D̄ bottom: every step runs the dipole kernel (the scalar path, with the C
/// library's fma, takes a few seconds).
#[test]
fn every_instruction_set_gives_the_same_trajectory() {
    for update in ["exact", "bounded"] {
        let mut finals = Vec::new();
        for simd in ["default", "avx2", "scalar"] {
            let dir = tmp(&format!("simd-{update}-{simd}"));
            let mut cmd = magpile();
            if simd != "default" {
                cmd.env("MAGPILE_SIMD", simd);
            }
            let out = cmd
                .args([
                    "run",
                    "--f",
                    "6",
                    "--insertions",
                    "60",
                    "--seed",
                    "3",
                    "--quiet",
                ])
                .args(["--param", "bottom_length_diameters=20", "--param"])
                .arg(format!("dipole_update={update}"))
                .arg("--out")
                .arg(&dir)
                .output()
                .unwrap();
            assert_ok(&out);
            finals.push(std::fs::read_to_string(dir.join("final.txt")).unwrap());
        }
        assert!(finals[0].lines().count() > 20);
        assert_eq!(
            finals[0], finals[1],
            "{update}: AVX2 differs from the default path"
        );
        assert_eq!(
            finals[0], finals[2],
            "{update}: the scalar path differs from the default path"
        );
    }
}

/// One process per run directory: a live process's `lock` refuses a second run (exit 2, the
/// directory untouched); a lock left by a process that no longer exists is taken over and
/// removed at the end. A sweep runs its f values in the order given, and a run whose
/// directory is locked is skipped, not failed.
#[test]
fn a_run_directory_is_locked_and_sweeps_keep_their_order() {
    let run = |dir: &std::path::Path| {
        magpile()
            .args(["run", "--f", "0", "--insertions", "3", "--quiet"])
            .args(["--param", "bottom_length_diameters=10", "--out"])
            .arg(dir)
            .output()
            .unwrap()
    };
    let dir = tmp("locked");
    // This test's own process is alive: the lock is held.
    std::fs::write(dir.join("lock"), format!("{}\n", std::process::id())).unwrap();
    let out = run(&dir);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("in use by process"), "{err}");
    assert!(!dir.join("summary.json").exists() && !dir.join("counts.csv").exists());
    // The same live process id, with this boot's id: held.
    let boot = std::fs::read_to_string("/proc/sys/kernel/random/boot_id").unwrap();
    let me = std::process::id();
    std::fs::write(dir.join("lock"), format!("{me} {}\n", boot.trim())).unwrap();
    assert_eq!(run(&dir).status.code(), Some(2));
    // A live process id from another boot (the id may have been reused since): stale. The run
    // takes the lock over and writes its own (process id and this boot's id) while it runs.
    std::fs::write(dir.join("lock"), format!("{me} an-earlier-boot\n")).unwrap();
    assert_ok(&run(&dir));
    assert!(dir.join("summary.json").exists());
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    // A process id above Linux's limit (2^22) has no /proc entry: a stale lock.
    std::fs::write(dir.join("lock"), "4294967294\n").unwrap();
    assert_ok(&run(&dir));
    assert!(dir.join("summary.json").exists());
    assert!(
        !dir.join("lock").exists(),
        "the lock is removed when the run ends"
    );

    let sweep = tmp("sweep-order");
    let busy = sweep.join("f2_seta_seed1");
    std::fs::create_dir_all(&busy).unwrap();
    std::fs::write(busy.join("lock"), format!("{}\n", std::process::id())).unwrap();
    let out = magpile()
        .args(["sweep", "--f", "3,1,2", "--jobs", "1", "--insertions", "3"])
        .args(["--param", "bottom_length_diameters=10", "--out"])
        .arg(&sweep)
        .output()
        .unwrap();
    assert_ok(&out);
    let log = String::from_utf8_lossy(&out.stderr);
    let started: Vec<&str> = log.lines().filter(|l| l.ends_with(": started")).collect();
    assert_eq!(
        started,
        [
            "f3_seta_seed1: started",
            "f1_seta_seed1: started",
            "f2_seta_seed1: started"
        ],
        "{log}"
    );
    assert!(log.contains("f2_seta_seed1: skipped:"), "{log}");
    assert!(!busy.join("summary.json").exists());
}

/// A JSON value of a flat object (what `magpile bench --json` prints).
#[derive(Debug, PartialEq)]
enum Flat {
    Num(f64),
    Str(String),
    Bool(bool),
    Null,
}

/// Parses `text` as exactly one flat JSON object (values: numbers, strings, booleans, null),
/// panicking with the text on anything else.
fn flat_json_object(text: &str) -> std::collections::BTreeMap<String, Flat> {
    fn string(s: &mut std::iter::Peekable<std::str::Chars>) -> Option<String> {
        if s.next()? != '"' {
            return None;
        }
        let mut out = String::new();
        loop {
            match s.next()? {
                '"' => return Some(out),
                '\\' => match s.next()? {
                    'n' => out.push('\n'),
                    'u' => {
                        let hex: String = (0..4).filter_map(|_| s.next()).collect();
                        out.push(char::from_u32(u32::from_str_radix(&hex, 16).ok()?)?);
                    }
                    c => out.push(c),
                },
                c => out.push(c),
            }
        }
    }
    fn skip(s: &mut std::iter::Peekable<std::str::Chars>) {
        while s.peek().is_some_and(|c| c.is_whitespace()) {
            s.next();
        }
    }
    let parse = || -> Option<std::collections::BTreeMap<String, Flat>> {
        let mut s = text.chars().peekable();
        let mut map = std::collections::BTreeMap::new();
        skip(&mut s);
        if s.next()? != '{' {
            return None;
        }
        loop {
            skip(&mut s);
            let key = string(&mut s)?;
            skip(&mut s);
            if s.next()? != ':' {
                return None;
            }
            skip(&mut s);
            let value = if *s.peek()? == '"' {
                Flat::Str(string(&mut s)?)
            } else {
                let mut word = String::new();
                while s
                    .peek()
                    .is_some_and(|c| !matches!(c, ',' | '}') && !c.is_whitespace())
                {
                    word.push(s.next()?);
                }
                match word.as_str() {
                    "null" => Flat::Null,
                    "true" => Flat::Bool(true),
                    "false" => Flat::Bool(false),
                    w => Flat::Num(w.parse().ok()?),
                }
            };
            if map.insert(key, value).is_some() {
                return None;
            }
            skip(&mut s);
            match s.next()? {
                ',' => continue,
                '}' => break,
                _ => return None,
            }
        }
        skip(&mut s);
        s.next().is_none().then_some(map)
    };
    parse().unwrap_or_else(|| panic!("not one flat JSON object:\n{text}"))
}

#[test]
fn bench_prints_one_json_object() {
    let out = magpile()
        .args([
            "bench",
            "--f",
            "6",
            "--steps",
            "200",
            "--repeats",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert_ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    let json = flat_json_object(&text);
    let num = |key: &str| match json.get(key) {
        Some(Flat::Num(v)) => *v,
        v => panic!("{key}: {v:?} in\n{text}"),
    };
    let string = |key: &str| match json.get(key) {
        Some(Flat::Str(s)) => s.clone(),
        v => panic!("{key}: {v:?} in\n{text}"),
    };
    assert_eq!(num("f"), 6.0);
    assert_eq!(num("steps"), 200.0);
    assert_eq!(num("repeats"), 1.0);
    assert_eq!(num("refresh"), 1.0);
    // The committed f = 6 pile (benches/README.md).
    assert_eq!(num("grains"), 992.0);
    let (wall, cpu) = (num("ns_per_particle_step"), num("ns_per_particle_step_cpu"));
    assert!(wall > 0.0 && wall.is_finite(), "{text}");
    assert!(cpu >= 0.0 && cpu.is_finite(), "{text}");
    // ≈ 52 pairs per grain within the 6.25 D̄ cutoff in that pile.
    let pairs = num("dipole_pairs_per_grain");
    assert!((30.0..80.0).contains(&pairs), "{text}");
    // The engine's default dipole update and the bounded update's default bound (m).
    assert_eq!(string("dipole_update"), "exact");
    assert_eq!(
        num("dipole_displacement_bound"),
        magpile::config::DEFAULT_DIPOLE_DISPLACEMENT_BOUND
    );
    assert!(!string("instruction_set").is_empty());
    assert!(!string("cpu_model").is_empty());
    assert_eq!(string("magpile_version"), env!("CARGO_PKG_VERSION"));
    if cfg!(target_os = "linux") {
        assert!(num("peak_rss_mib") > 0.0, "{text}");
    }

    // The settings reach the configuration; the text form names them.
    let out = magpile()
        .args(["bench", "--f", "25", "--steps", "100", "--repeats", "1"])
        .args(["--refresh", "10", "--param", "magnetic_cutoff_diameters=4"])
        .output()
        .unwrap();
    assert_ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("pile_f25.txt (1100 grains)"), "{text}");
    assert!(text.contains("every 10 steps"), "{text}");
    assert!(text.contains("ns / particle-step"), "{text}");
    assert!(text.contains("within 4 D̄"), "{text}");

    // Any pile file, at any f.
    let dir = tmp("bench");
    let pile = dir.join("pile.txt");
    std::fs::write(
        &pile,
        "# two grains\n1e-3 4e-4 0 0 0 8e-4 1\n2e-3 4e-4 0 0 0 8e-4 0\n",
    )
    .unwrap();
    let out = magpile()
        .args([
            "bench",
            "--f",
            "3",
            "--steps",
            "10",
            "--repeats",
            "1",
            "--json",
        ])
        .arg("--pile")
        .arg(&pile)
        .output()
        .unwrap();
    assert_ok(&out);
    let json = flat_json_object(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(json["grains"], Flat::Num(2.0));
    assert_eq!(json["f"], Flat::Num(3.0));
}

#[test]
fn bad_bench_input_exits_2() {
    let dir = tmp("bench-bad");
    let short = dir.join("short.txt");
    std::fs::write(&short, "# header\n1e-3 4e-4 0 0 0 8e-4 1\n1e-3 4e-4 0\n").unwrap();
    let word = dir.join("word.txt");
    std::fs::write(&word, "1e-3 4e-4 0 0 zero 8e-4 1\n").unwrap();
    let missing = dir.join("missing.txt");
    let path = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--pile".into(), path(&missing)], "missing.txt"),
        (vec!["--pile".into(), path(&short)], "line 3"),
        (vec!["--pile".into(), path(&word)], "`zero`"),
        (vec!["--steps".into(), "many".into()], "--steps"),
        (vec!["--steps".into(), "0".into()], "--steps"),
        (vec!["--repeats".into(), "0".into()], "--repeats"),
        (vec!["--steps".into()], "--steps"),
        (vec!["--frobnicate".into()], "--frobnicate"),
        (vec!["--f".into(), "3".into()], "--pile"),
        (vec!["--f".into(), "-1".into()], "--f"),
        (vec!["--param".into(), "nonsense=1".into()], "nonsense"),
        (vec!["--param".into(), "time_step".into()], "NAME=VALUE"),
        (
            vec!["--refresh".into(), "0".into()],
            "magnetic_refresh_interval",
        ),
        (vec!["--bound".into(), "far".into()], "--bound"),
        (
            vec!["--dipole-update".into(), "sometimes".into()],
            "dipole_update",
        ),
    ];
    for (args, said) in cases {
        // Short runs in case a bad setting were taken: the case's own flags come last.
        let out = magpile()
            .args(["bench", "--steps", "10", "--repeats", "1"])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(said), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// `--pile` starts a run from given grains: the built-in steady pile at f = 0 (659 grains, of
/// which 39 frozen) keeps its grains at the start (the first sample counts them all), the
/// summary and config.txt name the source, and an unknown built-in pile or an unreadable file
/// is refused with exit 2 before anything is written.
#[test]
fn a_run_can_start_from_a_built_in_or_given_pile() {
    let dir = tmp("from-pile");
    let out = magpile()
        .args([
            "run",
            "--f",
            "0",
            "--insertions",
            "3",
            "--pile",
            "builtin:f0",
            "--quiet",
        ])
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(
        summary.contains("\"initial_pile\": \"builtin:f0\""),
        "{summary}"
    );
    let config = std::fs::read_to_string(dir.join("config.txt")).unwrap();
    assert!(
        config.contains("# started from the 659 grains of --pile builtin:f0"),
        "{config}"
    );
    // 9000 steps are far too few for 659 grains to leave: the pile is still there.
    let finals = std::fs::read_to_string(dir.join("final.txt")).unwrap();
    let grains = finals.lines().filter(|l| !l.starts_with('#')).count();
    assert!(
        (640..=665).contains(&grains),
        "{grains} grains in final.txt"
    );
    for bad in ["builtin:f7", "/nonexistent/pile.txt"] {
        let dir = tmp("from-bad-pile");
        let out = magpile()
            .args([
                "run",
                "--insertions",
                "3",
                "--pile",
                bad,
                "--quiet",
                "--out",
            ])
            .arg(&dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}");
        assert!(!String::from_utf8_lossy(&out.stderr).trim().is_empty());
        assert!(
            !dir.join("config.txt").exists(),
            "{bad}: nothing is written"
        );
    }
}

/// Issue #31, defect 2 (CLI): a dump whose `NUMBER OF ATOMS` is absurd (10^12, 2^64 − 1,
/// beyond u64) is malformed input, exit 2 naming the line; it used to abort the process on
/// the allocation (exit 134) or panic (exit 101).
#[test]
fn a_dump_announcing_absurdly_many_atoms_exits_2() {
    let dir = tmp("huge_dump");
    for count in [
        "1000000000000",
        "18446744073709551615",
        "18446744073709551616",
    ] {
        let dump = format!(
            "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{count}\nITEM: BOX BOUNDS pp pp pp\n\
             0 1\n0 1\n0 1\nITEM: ATOMS id type x y z radius\n1 1 0.5 0.5 0 0.0004\n"
        );
        let f = dir.join("huge.lammpstrj");
        std::fs::write(&f, dump).unwrap();
        let out = magpile().arg("surface").arg(&f).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{count}: {err}");
        assert!(err.contains(":4:"), "{count}: {err}");
    }
}

/// Issue #31, defect 6: `magpile run --out DIR` on a folder holding a finished run's
/// `summary.json` is refused (exit 2) and leaves every file of that run as it was, instead of
/// starting over it (a run killed midway then left a folder mixing two runs that `magpile
/// status` called done).
#[test]
fn run_refuses_a_folder_holding_a_finished_run() {
    let dir = tmp("finished");
    let run = |seed: &str| {
        magpile()
            .args([
                "run",
                "--set",
                "b",
                "--insertions",
                "5",
                "--interval",
                "200",
            ])
            .args([
                "--seed",
                seed,
                "--snapshot-every",
                "500",
                "--quiet",
                "--out",
            ])
            .arg(&dir)
            .output()
            .unwrap()
    };
    assert_ok(&run("3"));
    let before = files_without_timing(&dir);
    let summary = std::fs::read(dir.join("summary.json")).unwrap();
    let out = run("4");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("finished run"), "{err}");
    assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), summary);
    assert_eq!(files_without_timing(&dir), before);
    let status = magpile().arg("status").arg(&dir).output().unwrap();
    assert_ok(&status);
    assert!(String::from_utf8_lossy(&status.stdout).contains("done"));
}
