//! How large is the force error of the bounded dipole update, and what does it save?
//!
//! ```text
//! cargo run --release --example dipole_force_error                   # f = 6, 25; five bounds
//! cargo run --release --example dipole_force_error -- --only 6 --bounds 5e-4,1e-3 --steps 60000
//! ```
//!
//! From each committed steady pile of `benches/data/` (set (a), f = 6 and 25), the program runs
//! the bounded mode (`dipole_update = bounded`) with the paper's insertion for `--steps` steps
//! (30 000, ten fired grains, by default) at each displacement bound δ of `--bounds` (in mean
//! diameters D̄). At every step it compares the magnetic forces the step uses with the exact
//! model's at the same positions (`World::dipole_force_check`), in units of each grain's weight
//! m·g, over the grain-steps of the grains that are not frozen, as `examples/mts_force_error.rs`
//! does for the multiple-time-step mode (so the two tables compare column by column): the RMS
//! of |ΔF|/(m g), the same over the moving grains (faster than 1 cm/s), its 99.9th percentile,
//! and the maximum. It also reports what the bound saves: the share of grains that move their
//! reference per step, and the pair evaluations per grain and step (the exact mode evaluates
//! every pair within the cutoff, ≈ 52 per grain, every step), and the full evaluations (pair
//! list rebuilds, insertions, removals, freezing). Deterministic: the same table on every run
//! of the same engine. Results: `docs/dipole_update.md`.
#[path = "../src/cli/bench.rs"]
#[allow(dead_code)]
mod bench;

use magpile::{DipoleUpdate, World};

/// Speed (m/s) above which a grain counts as moving (as in `mts_force_error`).
const MOVING_SPEED: f64 = 0.01;

struct Row {
    rms_mobile: f64,
    rms_moving: f64,
    p999_moving: f64,
    max: f64,
    moved_share: f64,
    evaluations_per_grain_step: f64,
    full_evaluations: u64,
}

fn measure(f: f64, bound_diameters: f64, steps: u64) -> Row {
    let mut cfg = bench::pile_config(f);
    cfg.dipole_update = DipoleUpdate::Bounded;
    cfg.dipole_displacement_bound = bound_diameters * cfg.mean_diameter();
    let (g, rho) = (cfg.gravity, cfg.density);
    let pile = bench::committed_pile(f).unwrap_or_else(|e| panic!("{e}"));
    let mut w = World::from_snapshot(cfg, &pile).unwrap();
    let (mut sum2_mobile, mut n_mobile, mut sum2_moving) = (0.0, 0u64, 0.0);
    let mut moving = Vec::new();
    let mut max = 0.0f64;
    let mut grain_steps = 0u64;
    let start = w.dipole_update_stats();
    for _ in 0..steps {
        let [ux, uy, ex, ey] = w.dipole_force_check();
        let (vx, vy) = w.velocities();
        for i in 0..w.particle_count() {
            if w.is_frozen(i) {
                continue;
            }
            let r = w.radii()[i];
            let mg = rho * std::f64::consts::PI * (2.0 * r).powi(3) / 6.0 * g;
            let e = (ux[i] - ex[i]).hypot(uy[i] - ey[i]) / mg;
            sum2_mobile += e * e;
            n_mobile += 1;
            max = max.max(e);
            if vx[i].hypot(vy[i]) > MOVING_SPEED {
                sum2_moving += e * e;
                moving.push(e);
            }
        }
        grain_steps += w.particle_count() as u64;
        w.step(1).unwrap();
    }
    let s = w.dipole_update_stats();
    moving.sort_by(f64::total_cmp);
    let p999 = moving
        .get(((moving.len() as f64) * 0.999) as usize)
        .or(moving.last())
        .copied()
        .unwrap_or(0.0);
    Row {
        rms_mobile: (sum2_mobile / n_mobile as f64).sqrt(),
        rms_moving: (sum2_moving / moving.len().max(1) as f64).sqrt(),
        p999_moving: p999,
        max,
        moved_share: (s.moved_references - start.moved_references) as f64 / grain_steps as f64,
        evaluations_per_grain_step: (s.pair_evaluations - start.pair_evaluations) as f64
            / grain_steps as f64,
        full_evaluations: s.full_evaluations - start.full_evaluations,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let list = |v: String, what: &str| -> Vec<f64> {
        v.split(',')
            .map(|x| {
                x.parse().unwrap_or_else(|_| {
                    eprintln!("dipole_force_error: {what}: `{x}` is not a number");
                    std::process::exit(2)
                })
            })
            .collect()
    };
    let steps: u64 = value("--steps").map_or(30_000, |v| {
        v.parse().unwrap_or_else(|_| {
            eprintln!("dipole_force_error: --steps N");
            std::process::exit(2)
        })
    });
    let ratios = value("--only").map_or(vec![6.0, 25.0], |v| list(v, "--only"));
    let bounds = value("--bounds").map_or(vec![1e-4, 2.5e-4, 5e-4, 1e-3, 2e-3], |v| {
        list(v, "--bounds")
    });
    println!(
        "{steps} steps (bounded mode) from each pile of benches/data, paper's insertion; forces \
         in units of the grain's weight m g\n"
    );
    println!(
        "| f | δ / D̄ | RMS \\|ΔF\\|/mg, mobile grains | RMS, moving grains | 99.9 % of moving | \
         max | references moved per grain-step | pair evaluations per grain-step | full \
         evaluations |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &f in &ratios {
        for &b in &bounds {
            let r = measure(f, b, steps);
            println!(
                "| {f} | {b:e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.4} | {:.2} | {} |",
                r.rms_mobile,
                r.rms_moving,
                r.p999_moving,
                r.max,
                r.moved_share,
                r.evaluations_per_grain_step,
                r.full_evaluations
            );
        }
    }
}
