//! Speed benchmark (issue #6): steady piles of the paper's set (a) at f = 0, 6 and 25.
//!
//! ```text
//! cargo run --release --example bench                  # all piles, 20 000 steps, best of 3
//! cargo run --release --example bench -- --steps 5000 --repeats 1 --only 6
//! cargo run --release --example bench -- --refresh 1,10,20 --only 6   # multiple time steps
//! cargo run --release --example bench -- --updates bounded           # one dipole update
//! cargo run --release --example bench -- --regenerate   # rebuild benches/data/ (minutes)
//! ```
//!
//! Each pile `benches/data/pile_f<f>.txt` is loaded into a world with
//! `Config::paper(PaperSet::A, f)` (insertion every 3000 steps and removal on the right, as in
//! the paper, with the removal rule the piles were grown with, `Removal::BeyondCutoff`) and
//! run for `--steps` steps, once per dipole update of `--updates` (default both): the bounded
//! update (the default of the engine, its default bound), and the exact one, every step, or
//! every k steps with `--refresh k` (the multiple-time-step mode, exact update only). Reported per pile: ns per particle-step (wall time of
//! `World::step` over Σ grains × steps, best repeat; also the thread's CPU time, which on a
//! shared machine leaves out the waits for a core), dipole pairs within the cutoff (mean of
//! samples taken every 1000 steps, outside the timing) and pairs per second, and the process's
//! peak resident memory (VmHWM, cumulative over the piles run so far). See `benches/README.md`
//! for recorded results.
//!
//! The loading, the timing and the readings are `src/cli/bench.rs`, the same code as
//! `magpile bench` (one pile per run, text or `--json`).
#[path = "../src/cli/bench.rs"]
#[allow(dead_code)]
mod bench;

use bench::{committed_pile, committed_pile_name, pile_config as bench_config, FORCE_RATIOS};
use magpile::{Config, DipoleUpdate, World};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::exit;
use std::time::Instant;

/// `benches/data/pile_f<f>.txt` in the source tree, where `--regenerate` writes.
fn data_path(f: f64) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(committed_pile_name(f))
}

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

/// Stops with a message and exit status 2.
fn fail(m: &str) -> ! {
    eprintln!("bench: {m}");
    exit(2)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        let i = args.iter().position(|a| a == name)?;
        let v = args
            .get(i + 1)
            .unwrap_or_else(|| fail(&format!("{name} needs a value")));
        Some(v.as_str())
    };
    let number = |name: &str, default: f64| match value(name) {
        Some(v) => v
            .parse::<f64>()
            .unwrap_or_else(|_| fail(&format!("{name}: `{v}` is not a number"))),
        None => default,
    };
    let steps = number("--steps", 20_000.0) as u64;
    let repeats = number("--repeats", 3.0) as usize;
    if steps == 0 || repeats == 0 {
        fail("--steps and --repeats must be at least 1");
    }
    let ratios: Vec<f64> = match value("--only") {
        Some(_) => vec![number("--only", 0.0)],
        None => FORCE_RATIOS.to_vec(),
    };
    if args.iter().any(|a| a == "--regenerate") {
        let fast = number("--fill", 1000.0) as u64;
        let slow = number("--settle", 100.0) as u64;
        for &f in &ratios {
            regenerate(f, fast, slow);
        }
        return;
    }
    let refresh: Vec<u64> = match value("--refresh") {
        Some(v) => v
            .split(',')
            .map(|k| {
                k.trim()
                    .parse()
                    .unwrap_or_else(|_| fail(&format!("--refresh: `{k}` is not a count")))
            })
            .collect(),
        None => vec![1],
    };
    let updates: Vec<DipoleUpdate> = match value("--updates") {
        Some(v) => v
            .split(',')
            .map(|u| match u.trim() {
                "bounded" => DipoleUpdate::Bounded,
                "exact" => DipoleUpdate::Exact,
                other => fail(&format!("--updates: `{other}` is not bounded or exact")),
            })
            .collect(),
        None => vec![DipoleUpdate::Bounded, DipoleUpdate::Exact],
    };
    if let Err(m) = magpile::check_simd_request() {
        fail(&m);
    }
    let piles: Vec<_> = ratios
        .iter()
        .map(|&f| (f, committed_pile(f).unwrap_or_else(|e| fail(&e))))
        .collect();
    println!(
        "{steps} steps per pile, best of {repeats}, dipole pass on {}\n",
        magpile::instruction_set()
    );
    println!(
        "| f | update | k | grains | ns / particle-step | (CPU time) | dipole pairs | dipole pairs / s | peak RSS |"
    );
    println!("|---:|---|---:|---:|---:|---:|---:|---:|---:|");
    // The bounded update (the default) first, then the exact one at each k of --refresh.
    let mut cases: Vec<(DipoleUpdate, u64)> = Vec::new();
    if refresh.contains(&1) && updates.contains(&DipoleUpdate::Bounded) {
        cases.push((DipoleUpdate::Bounded, 1));
    }
    if updates.contains(&DipoleUpdate::Exact) {
        cases.extend(refresh.iter().map(|&k| (DipoleUpdate::Exact, k)));
    }
    for (f, grains) in &piles {
        let f = *f;
        for &(update, k) in &cases {
            // At f = 0 there are no dipoles: one row.
            if f == 0.0 && (k > 1 || update != cases[0].0) {
                continue;
            }
            let cfg = Config {
                magnetic_refresh_interval: k,
                dipole_update: update,
                ..bench_config(f)
            };
            let best = bench::best_of(&cfg, grains, steps, repeats)
                .unwrap_or_else(|e| fail(&format!("f = {f}, k = {k}: {e}")));
            if std::env::var_os("MAGPILE_BENCH_LISTS").is_some() {
                let [rc, rd, lc, ld] = best.lists;
                eprintln!(
                    "f = {f}: {steps} steps, contact list rebuilt {rc} times ({lc} pairs), \
                     dipole list {rd} times ({ld} pairs)"
                );
            }
            println!(
                "| {f} | {} | {k} | {} | {:.1} | {:.1} | {:.0} | {:.3e} | {:.1} MiB |",
                update.name(),
                best.grains,
                best.ns_per_particle_step(),
                best.cpu_ns_per_particle_step(),
                best.dipole_pairs(),
                best.dipole_pairs_per_second(),
                bench::peak_rss_mib().unwrap_or(0.0)
            );
        }
    }
}
