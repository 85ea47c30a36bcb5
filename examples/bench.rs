//! Speed benchmark (issue #6): steady piles of the paper's set (a) at f = 0, 6 and 25.
//!
//! ```text
//! cargo run --release --example bench                  # all piles, 20 000 steps, best of 3
//! cargo run --release --example bench -- --steps 5000 --repeats 1 --only 6
//! cargo run --release --example bench -- --refresh 1,10,20 --only 6   # multiple time steps
//! cargo run --release --example bench -- --regenerate   # rebuild benches/data/ (minutes)
//! ```
//!
//! Each pile is loaded from `benches/data/pile_f<f>.txt` into a world with
//! `Config::paper(PaperSet::A, f)` (insertion every 3000 steps and removal on the right, as in
//! the paper, with the removal rule the piles were grown with, `Removal::BeyondCutoff` (`common/bench_piles.rs`); dipoles computed every step, or every k steps with `--refresh k`, the
//! multiple-time-step mode) and run for `--steps` steps. Reported per pile: ns
//! per particle-step (wall time of `World::step` over Σ grains × steps, best repeat; also the
//! thread's CPU time, which on a shared machine leaves out the waits for a core), dipole
//! pairs within the cutoff (mean of samples taken every 1000 steps, outside the timing) and
//! pairs per second, and the process's peak resident memory (VmHWM, cumulative over the piles
//! run so far). See `benches/README.md` for recorded results.
#[path = "common/bench_piles.rs"]
mod bench_piles;

use bench_piles::{data_path, load, pile_config as bench_config};
use magpile::{Config, ParticleState, World};
use std::fmt::Write as _;
use std::time::Instant;

const FORCE_RATIOS: [f64; 3] = [0.0, 6.0, 25.0];

/// Grows a pile at force ratio `f` until it is steady, and writes it.
///
/// Phase 1 inserts quickly (every 1000 steps) to fill the box; phase 2 continues at the
/// paper's rate (every 3000 steps) so the surface relaxes into the paper's steady state; the
/// snapshot is the state at the end of phase 2, moving grains included.
fn regenerate(f: f64, fast: u64, slow: u64) {
    let mut cfg = bench_config(f);
    cfg.insertion_interval = 1000;
    cfg.insertion_count = fast;
    let mut w = World::new(cfg).unwrap();
    let t0 = Instant::now();
    let report = |w: &World, phase: &str| {
        eprintln!(
            "f = {f:>4}  {phase}  step {:>8}  n = {:>4}  frozen = {:>3}  out = {:>5}  {:.0} s",
            w.step_count(),
            w.particle_count(),
            w.frozen_count(),
            w.outflow_total(),
            t0.elapsed().as_secs_f64()
        );
    };
    while w.step_count() < fast * 1000 {
        w.step(50_000).unwrap();
        report(&w, "fill  ");
    }
    let mut cfg = bench_config(f);
    cfg.insertion_count = slow;
    let mut w = World::from_snapshot(cfg, &w.particles()).unwrap();
    while w.step_count() < slow * 3000 {
        w.step(60_000).unwrap();
        report(&w, "settle");
    }
    let mut out = String::new();
    writeln!(
        out,
        "# Pile of Config::paper(PaperSet::A, {f}): {fast} insertions every 1000 steps, then \
         {slow} every 3000 steps, during which {} grains left (steady when about {slow}).",
        w.outflow_total()
    )
    .unwrap();
    writeln!(
        out,
        "# Regenerate: cargo run --release --example bench -- --regenerate --only {f} \
         (bits depend on the engine version)."
    )
    .unwrap();
    writeln!(
        out,
        "# {} grains, {} frozen. Columns (SI): x y vx vy omega diameter frozen",
        w.particle_count(),
        w.frozen_count()
    )
    .unwrap();
    for s in w.particles() {
        writeln!(
            out,
            "{:e} {:e} {:e} {:e} {:e} {:e} {}",
            s.x, s.y, s.vx, s.vy, s.omega, s.diameter, s.frozen as u8
        )
        .unwrap();
    }
    let path = data_path(f);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, out).unwrap();
    eprintln!("wrote {}", path.display());
}

/// Pairs of grains closer than the magnetic cutoff (brute force, outside the timing).
fn dipole_pairs(w: &World) -> u64 {
    let cut = w.config().magnetic_cutoff();
    let (x, y) = (w.x(), w.y());
    let mut pairs = 0;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            pairs += (dx * dx + dy * dy < cut * cut) as u64;
        }
    }
    pairs
}

/// CPU time (s) this thread has run, from /proc/thread-self/schedstat (Linux; 0 elsewhere).
/// On a shared machine it excludes the time the thread waited for a core.
fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

fn peak_memory_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

struct Run {
    grains: usize,
    ns_per_particle_step: f64,
    cpu_ns_per_particle_step: f64,
    pairs: f64,
    pairs_per_second: f64,
}

fn run(f: f64, refresh: u64, grains: &[ParticleState], steps: u64) -> Run {
    let cfg = Config {
        magnetic_refresh_interval: refresh,
        ..bench_config(f)
    };
    let mut w = World::from_snapshot(cfg, grains).unwrap();
    let chunk = 1000;
    let (mut seconds, mut cpu_seconds) = (0.0, 0.0);
    let (mut particle_steps, mut pair_steps) = (0u64, 0u64);
    let mut samples = (0u64, 0u64);
    let mut done = 0;
    while done < steps {
        let pairs = if f > 0.0 { dipole_pairs(&w) } else { 0 };
        samples = (samples.0 + pairs, samples.1 + 1);
        let n = chunk.min(steps - done);
        let (t, cpu) = (Instant::now(), thread_cpu_seconds());
        for _ in 0..n {
            particle_steps += w.particle_count() as u64;
            w.step(1).unwrap();
        }
        seconds += t.elapsed().as_secs_f64();
        cpu_seconds += thread_cpu_seconds() - cpu;
        pair_steps += pairs * n;
        done += n;
    }
    if std::env::var_os("MAGPILE_BENCH_LISTS").is_some() {
        let [rc, rd, lc, ld] = w.pair_list_stats();
        eprintln!(
            "f = {f}: {steps} steps, contact list rebuilt {rc} times ({lc} pairs), dipole list \
             {rd} times ({ld} pairs)"
        );
    }
    Run {
        grains: grains.len(),
        ns_per_particle_step: seconds * 1e9 / particle_steps as f64,
        cpu_ns_per_particle_step: cpu_seconds * 1e9 / particle_steps as f64,
        pairs: samples.0 as f64 / samples.1 as f64,
        pairs_per_second: pair_steps as f64 / seconds,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].parse::<f64>().unwrap())
    };
    let steps = value("--steps").unwrap_or(20_000.0) as u64;
    let repeats = value("--repeats").unwrap_or(3.0) as usize;
    let ratios: Vec<f64> = match value("--only") {
        Some(f) => vec![f],
        None => FORCE_RATIOS.to_vec(),
    };
    if args.iter().any(|a| a == "--regenerate") {
        let fast = value("--fill").unwrap_or(1000.0) as u64;
        let slow = value("--settle").unwrap_or(100.0) as u64;
        for &f in &ratios {
            regenerate(f, fast, slow);
        }
        return;
    }
    let refresh: Vec<u64> = match args.iter().position(|a| a == "--refresh") {
        Some(i) => args[i + 1].split(',').map(|k| k.parse().unwrap()).collect(),
        None => vec![1],
    };
    if let Err(m) = magpile::check_simd_request() {
        eprintln!("bench: {m}");
        std::process::exit(2);
    }
    println!(
        "{steps} steps per pile, best of {repeats}, dipole pass on {}\n",
        magpile::instruction_set()
    );
    println!(
        "| f | k | grains | ns / particle-step | (CPU time) | dipole pairs | dipole pairs / s | peak RSS |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &f in &ratios {
        let grains = load(f);
        for &k in &refresh {
            if f == 0.0 && k > 1 {
                continue;
            }
            let best = (0..repeats)
                .map(|_| run(f, k, &grains, steps))
                .min_by(|a, b| a.ns_per_particle_step.total_cmp(&b.ns_per_particle_step))
                .unwrap();
            println!(
                "| {f} | {k} | {} | {:.1} | {:.1} | {:.0} | {:.3e} | {:.1} MiB |",
                best.grains,
                best.ns_per_particle_step,
                best.cpu_ns_per_particle_step,
                best.pairs,
                best.pairs_per_second,
                peak_memory_kib() as f64 / 1024.0
            );
        }
    }
}
