//! Why the avalanche flow levels off above f ≈ 4: how fast, and how close together, grains
//! cross the removal circle.
//!
//! `cargo run --release --example outflow_kinematics -- RUN_DIR [INSERTIONS] [WARMUP]`
//!
//! Loads the run's `final.txt` (positions, diameters, frozen flags; the grains start at rest)
//! into the run's configuration (its `config.txt`, read with `Config::from_parameter_text`:
//! set, f, seed, multiple-time-step interval and the rest), then goes on inserting INSERTIONS grains (default 400) on the paper's schedule.
//! Before every step it keeps the state of the grains near the outlet, so that for every grain
//! removed it knows where and how fast it left. A grain leaves in one of two ways (the paper's
//! rule: farther than the cutoff 6.25 D̄ from the bottom's right end, on the right): through the
//! circle of radius 6.25 D̄ around the end, or, if it is higher than that at the end of the
//! pile, through the vertical line x = L the moment it passes it. Events in the first WARMUP
//! insertions (default 50) are dropped: the loaded pile starts at rest.
//!
//! An avalanche's flow is grains per time. Grains crossing a line one behind the other at speed
//! v_n (the component normal to the line), spaced ℓ apart along their path, give v_n/ℓ per
//! second: a single file of touching grains (ℓ = D̄) at v_n gives v_n/D̄, whatever the chain's
//! length. Reported, over the events inside avalanches of two grains or more (gap below 3000
//! steps, as the paper defines them):
//!
//! * the flow Σ(s − 1)/Στ (reading (B) of the report);
//! * the share that left through x = L above the circle;
//! * the mean speed |v| and its normal part v_n at the crossing (also apart for the circle and
//!   for the vertical line), and where the grains cross
//!   (the angle seen from the bottom's end: −90° straight down, 0° level, above 50° through
//!   the vertical line);
//! * the spacing of consecutive grains along the flow, v_n·Δt/D̄ (Δt the gap to the previous
//!   event of the same avalanche): its median and the share below 0.7 D̄, i.e. grains side by
//!   side rather than one behind the other;
//! * the number of lanes Φ·D̄/⟨v_n⟩: how many single files of touching grains at the mean
//!   crossing speed would carry the measured flow.
//!
//! With `--csv FILE` every kept event is written out (`step,id,dx_m,y_m,vx_m_per_s,vy_m_per_s`,
//! dx from the bottom's right end); `--from-csv FILE` summarizes such a file instead of
//! simulating. `--param NAME=VALUE` (repeatable) changes a parameter of the run's
//! configuration, e.g. `--param removal=below_bottom` for the other reading of the removal rule
//! (`magpile::Removal`). `--final FILE` writes the grains at the end as a run's `final.txt` does
//! (`magpile surface --svg OUT FILE` draws it).
//!
//! With `--starts FILE` it also writes, for every kept event, where the grain set off:
//! `step,id,start_step,start_dx_m,start_y_m,rested,go_step,go_dx_m,go_y_m`. Every 20 steps
//! (0.1 ms at 5 µs) each grain slower than 5 mm/s is marked at rest there and then; a grain's
//! start is its last such mark before it left (`rested = 1`). 5 mm/s is a diameter in about
//! 0.16 s, slow beside the 0.3 m/s of a falling grain, and falling from rest a grain passes it
//! within 0.5 ms. A grain that never was that slow since it was inserted (it rolled straight
//! through) has its first sample as its start (`rested = 0`). A grain that stops for a moment
//! on its way down starts again from there. `go` is the same with 50 mm/s (a fall from rest
//! passes it within 5 ms, 0.13 mm down): the last moment the grain was still slow, i.e. where
//! its final run-out began, which may be well after a slow creep from its rest.

use magpile::measure::avalanches::PAPER_GAP_THRESHOLD_STEPS;
use magpile::measure::snapshot::read_snapshot;
use magpile::{Config, World};
use std::collections::HashMap;
use std::io::Write;

/// Where and when a grain was last slower than a speed (at rest, or not yet running; see
/// `--starts`); `rested` is false if it never was since it was inserted.
#[derive(Clone, Copy)]
struct Start {
    step: u64,
    dx: f64,
    y: f64,
    rested: bool,
}

/// Steps between the samples of `--starts` (0.1 ms at the paper's 5 µs).
const START_SAMPLE_STEPS: u64 = 20;
/// Below this speed (m/s) a grain counts as at rest for `--starts`.
const REST_SPEED: f64 = 5e-3;
/// Below this speed (m/s) a grain has not yet begun its run-out (`go` of `--starts`).
const GO_SPEED: f64 = 5e-2;

#[derive(Clone, Copy)]
struct Crossing {
    step: u64,
    id: u64,
    dx: f64,
    y: f64,
    vx: f64,
    vy: f64,
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let csv_path = take_flag(&mut args, "--csv");
    let from_csv = take_flag(&mut args, "--from-csv");
    let final_path = take_flag(&mut args, "--final");
    let starts_path = take_flag(&mut args, "--starts");
    let mut params = Vec::new();
    while let Some(p) = take_flag(&mut args, "--param") {
        params.push(p);
    }
    let positional = args;
    let Some(dir) = positional.first() else {
        eprintln!("usage: outflow_kinematics RUN_DIR [INSERTIONS] [WARMUP] [--param NAME=VALUE]... [--csv FILE] [--starts FILE] [--final FILE] | RUN_DIR --from-csv FILE");
        std::process::exit(2)
    };
    let insertions: u64 = positional
        .get(1)
        .map_or(400, |s| s.parse().expect("INSERTIONS"));
    let warmup: u64 = positional.get(2).map_or(50, |s| s.parse().expect("WARMUP"));
    let mut cfg = Config::from_parameter_text(
        &std::fs::read_to_string(format!("{dir}/config.txt")).expect("config.txt"),
    )
    .unwrap_or_else(|e| panic!("{dir}/config.txt: {e}"));
    for p in &params {
        let (name, value) = p
            .split_once('=')
            .unwrap_or_else(|| panic!("--param wants NAME=VALUE, got {p}"));
        cfg.set_parameter(name.trim(), value.trim())
            .unwrap_or_else(|e| panic!("--param {p}: {e}"));
    }
    let f = cfg.force_ratio;
    cfg.insertion_count = insertions;
    if let Some(path) = from_csv {
        let kept = read_crossings(&path);
        summarize(
            dir,
            f,
            &kept,
            cfg.mean_diameter(),
            cfg.time_step,
            &format!("the events of {path}"),
        );
        return;
    }
    let grains = read_snapshot(std::path::Path::new(&format!("{dir}/final.txt")))
        .unwrap_or_else(|e| panic!("{e}"))
        .grains_at_rest();
    let mut world = World::from_snapshot(cfg.clone(), &grains).expect("snapshot");
    let l = world.bottom_length();
    let d_mean = world.mean_diameter();
    let dt = cfg.time_step;
    let total_steps = insertions * cfg.insertion_interval;
    let first_kept = warmup * cfg.insertion_interval;
    // Grains leave through the circle or, above it, through the vertical line x = L (a grain
    // at the right end of the pile higher than the cutoff is out as soon as it passes x = L).
    // No grain moves 1 mm in one step (that is 200 m/s at 5 µs): keep every grain within 1 mm
    // of the region.
    let margin = 1e-3;
    let mut near: HashMap<u64, Crossing> = HashMap::new();
    let mut kept: Vec<Crossing> = Vec::new();
    let mut last_rest: HashMap<u64, Start> = HashMap::new();
    let mut last_slow: HashMap<u64, Start> = HashMap::new();
    let mut kept_starts: Vec<(Start, Start)> = Vec::new();
    for _ in 0..total_steps {
        near.clear();
        let (vx, vy) = world.velocities();
        if starts_path.is_some() && world.step_count().is_multiple_of(START_SAMPLE_STEPS) {
            let step = world.step_count();
            for (i, &id) in world.ids().iter().enumerate() {
                let here = Start {
                    step,
                    dx: world.x()[i] - l,
                    y: world.y()[i],
                    rested: true,
                };
                let speed = vx[i].hypot(vy[i]);
                for (map, below) in [
                    (&mut last_rest, speed < REST_SPEED),
                    (&mut last_slow, speed < GO_SPEED),
                ] {
                    if below {
                        map.insert(id, here);
                    } else {
                        map.entry(id).or_insert(Start {
                            rested: false,
                            ..here
                        });
                    }
                }
            }
        }
        for (i, &id) in world.ids().iter().enumerate() {
            let (dx, y) = (world.x()[i] - l, world.y()[i]);
            if dx > -margin || y < margin {
                near.insert(
                    id,
                    Crossing {
                        step: 0,
                        id,
                        dx,
                        y,
                        vx: vx[i],
                        vy: vy[i],
                    },
                );
            }
        }
        world.step(1).expect("step");
        let pending = world.pending_outflow().len();
        for e in world.take_outflow(pending) {
            let start = last_rest.remove(&e.id).zip(last_slow.remove(&e.id));
            if e.step < first_kept {
                continue;
            }
            if starts_path.is_some() {
                // Every grain is sampled at step 0 and then every 20 steps, and a grain
                // inserted is sampled within 20 steps; one that left sooner has no start.
                kept_starts.push(start.unwrap_or_else(|| {
                    panic!("grain {} left without a sample of its start", e.id)
                }));
            }
            let mut c = *near
                .get(&e.id)
                .unwrap_or_else(|| panic!("grain {} left from farther than 1 mm", e.id));
            c.step = e.step;
            kept.push(c);
        }
    }
    if let Some(path) = final_path {
        // The layout of a run's final.txt, for `magpile surface --svg`.
        let mut out = std::io::BufWriter::new(std::fs::File::create(&path).expect("final"));
        writeln!(
            out,
            "# x y r frozen id (m, m, m, 0/1, id): state at the end"
        )
        .unwrap();
        for g in world.particles() {
            writeln!(
                out,
                "{:e} {:e} {:e} {} {}",
                g.x,
                g.y,
                0.5 * g.diameter,
                g.frozen as u8,
                g.id
            )
            .unwrap();
        }
    }
    if let Some(path) = csv_path {
        let mut out = std::io::BufWriter::new(std::fs::File::create(&path).expect("csv"));
        writeln!(out, "step,id,dx_m,y_m,vx_m_per_s,vy_m_per_s").unwrap();
        for c in &kept {
            writeln!(
                out,
                "{},{},{},{},{},{}",
                c.step, c.id, c.dx, c.y, c.vx, c.vy
            )
            .unwrap();
        }
    }
    if let Some(path) = starts_path {
        let mut out = std::io::BufWriter::new(std::fs::File::create(&path).expect("starts"));
        writeln!(
            out,
            "step,id,start_step,start_dx_m,start_y_m,rested,go_step,go_dx_m,go_y_m"
        )
        .unwrap();
        for (c, (s, g)) in kept.iter().zip(&kept_starts) {
            writeln!(
                out,
                "{},{},{},{},{},{},{},{},{}",
                c.step, c.id, s.step, s.dx, s.y, s.rested as u8, g.step, g.dx, g.y
            )
            .unwrap();
        }
    }
    summarize(
        dir,
        f,
        &kept,
        d_mean,
        dt,
        &format!("{} insertions kept", insertions - warmup),
    );
}

/// Removes `--name VALUE` from the arguments and returns VALUE.
fn take_flag(args: &mut Vec<String>, name: &str) -> Option<String> {
    let i = args.iter().position(|a| a == name)?;
    if i + 1 >= args.len() {
        eprintln!("{name} needs a file name");
        std::process::exit(2)
    }
    let value = args.remove(i + 1);
    args.remove(i);
    Some(value)
}

/// The events written by `--csv`.
fn read_crossings(path: &str) -> Vec<Crossing> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<&str> = line.split(',').collect();
            assert_eq!(v.len(), 6, "{path}: expected 6 columns in {line:?}");
            let num = |k: usize| -> f64 { v[k].parse().unwrap_or_else(|e| panic!("{path}: {e}")) };
            Crossing {
                step: v[0].parse().unwrap_or_else(|e| panic!("{path}: {e}")),
                id: v[1].parse().unwrap_or_else(|e| panic!("{path}: {e}")),
                dx: num(2),
                y: num(3),
                vx: num(4),
                vy: num(5),
            }
        })
        .collect()
}

/// Whether the grain left through the vertical line x = L above the circle: the step before,
/// it was still left of the bottom's end and above its level. (Left of the end and below it,
/// under the bottom, it crosses the circle.)
fn through_side(c: &Crossing) -> bool {
    c.dx <= 0.0 && c.y > 0.0
}

/// The speed normal to the boundary crossed (m/s): x̂ for the vertical line, the radial
/// direction for the circle.
fn normal_speed(c: &Crossing) -> f64 {
    if through_side(c) {
        c.vx
    } else {
        (c.vx * c.dx + c.vy * c.y) / c.dx.hypot(c.y)
    }
}

/// The spacing along the flow of two consecutive grains of an avalanche, `[previous, next]`:
/// v_n·Δt of the later one, in mean diameters.
fn spacing(w: &[Crossing], d_mean: f64, dt: f64) -> f64 {
    normal_speed(&w[1]) * (w[1].step - w[0].step) as f64 * dt / d_mean
}

/// The quantities of the table over a set of avalanches (each of two grains or more):
/// flow (1/s), share through x = L, mean |v| and mean v_n (m/s), mean v_n through the circle
/// and through x = L (NaN if none), share of spacings below 0.7 D̄, lanes.
fn quantities(avalanches: &[&[Crossing]], d_mean: f64, dt: f64) -> [f64; 8] {
    let tau: f64 = avalanches
        .iter()
        .map(|a| (a[a.len() - 1].step - a[0].step) as f64 * dt)
        .sum();
    let gaps: usize = avalanches.iter().map(|a| a.len() - 1).sum();
    let flow = gaps as f64 / tau;
    let inside: Vec<&Crossing> = avalanches.iter().flat_map(|a| a.iter()).collect();
    let n = inside.len() as f64;
    let side_share = inside.iter().filter(|c| through_side(c)).count() as f64 / n;
    let speed = inside.iter().map(|c| c.vx.hypot(c.vy)).sum::<f64>() / n;
    let v_n = inside.iter().map(|c| normal_speed(c)).sum::<f64>() / n;
    let close = avalanches
        .iter()
        .flat_map(|a| a.windows(2))
        .filter(|w| spacing(w, d_mean, dt) < 0.7)
        .count() as f64
        / gaps as f64;
    let mean_of = |side: bool| {
        let v: Vec<f64> = inside
            .iter()
            .filter(|c| through_side(c) == side)
            .map(|c| normal_speed(c))
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    [
        flow,
        side_share,
        speed,
        v_n,
        mean_of(false),
        mean_of(true),
        close,
        flow * d_mean / v_n,
    ]
}

fn summarize(dir: &str, f: f64, kept: &[Crossing], d_mean: f64, dt: f64, what: &str) {
    // Avalanches: maximal runs with consecutive gaps below the threshold.
    let mut avalanches: Vec<&[Crossing]> = Vec::new();
    let mut start = 0;
    for i in 1..=kept.len() {
        if i == kept.len() || kept[i].step - kept[i - 1].step >= PAPER_GAP_THRESHOLD_STEPS {
            avalanches.push(&kept[start..i]);
            start = i;
        }
    }
    let big: Vec<&[Crossing]> = avalanches.into_iter().filter(|a| a.len() >= 2).collect();
    let all = quantities(&big, d_mean, dt);
    // Errors: delete-one-block jackknife over 10 consecutive blocks of avalanches (the
    // avalanches are nearly independent, the grains inside one are not).
    let blocks = 10.min(big.len());
    let mut err = [f64::NAN; 8];
    if blocks >= 2 {
        let bounds: Vec<usize> = (0..=blocks).map(|b| b * big.len() / blocks).collect();
        let leave_one_out: Vec<[f64; 8]> = (0..blocks)
            .map(|b| {
                let rest: Vec<&[Crossing]> = big[..bounds[b]]
                    .iter()
                    .chain(&big[bounds[b + 1]..])
                    .copied()
                    .collect();
                quantities(&rest, d_mean, dt)
            })
            .collect();
        for (k, e) in err.iter_mut().enumerate() {
            let m = leave_one_out.iter().map(|q| q[k]).sum::<f64>() / blocks as f64;
            let ss: f64 = leave_one_out.iter().map(|q| (q[k] - m).powi(2)).sum();
            *e = ((blocks - 1) as f64 / blocks as f64 * ss).sqrt();
        }
    }
    let mut spacing: Vec<f64> = big
        .iter()
        .flat_map(|a| a.windows(2).map(|w| spacing(w, d_mean, dt)))
        .collect();
    spacing.sort_unstable_by(f64::total_cmp);
    let mut angles: Vec<f64> = big
        .iter()
        .flat_map(|a| a.iter())
        .map(|c| c.y.atan2(c.dx).to_degrees())
        .collect();
    angles.sort_unstable_by(f64::total_cmp);
    let median = |v: &[f64]| v.get(v.len() / 2).copied().unwrap_or(f64::NAN);
    let pm = |k: usize, digits: usize| match (all[k].is_nan(), err[k].is_nan()) {
        (true, _) => "—".to_string(),
        (false, true) => format!("{:.*}", digits, all[k]),
        (false, false) => format!("{:.*} ± {:.*}", digits, all[k], digits, err[k]),
    };
    println!("# {dir}");
    println!(
        "f = {f}; {what}: {} grains left, {} of them in {} avalanches of two or more; errors: jackknife over {blocks} blocks of avalanches",
        kept.len(),
        angles.len(),
        big.len()
    );
    println!("| f | flow Σ(s−1)/Στ (1/s) | through x = L above the circle | mean |v| (m/s) | mean v_n (m/s) | v_n through the circle (m/s) | v_n through x = L (m/s) | median angle (deg) | median spacing v_n·Δt (D̄) | spacing < 0.7 D̄ | lanes Φ·D̄/⟨v_n⟩ |");
    println!(
        "| {f} | {} | {} | {} | {} | {} | {} | {:.0} | {:.2} | {} | {} |",
        pm(0, 0),
        pm(1, 2),
        pm(2, 3),
        pm(3, 3),
        pm(4, 3),
        pm(5, 3),
        median(&angles),
        median(&spacing),
        pm(6, 2),
        pm(7, 2)
    );
}
