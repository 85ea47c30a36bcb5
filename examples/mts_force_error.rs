//! How large is the error of a held magnetic force (issue #6, multiple-time-step mode)?
//!
//! ```text
//! cargo run --release --example mts_force_error                       # f = 6 and 25, k = 2, 5, 10, 20
//! cargo run --release --example mts_force_error -- --only 25 --k 2,3,5,10 --steps 30000
//! cargo run --release --example mts_force_error -- --extrapolate   # a scheme the engine lacks
//! ```
//!
//! With `magnetic_refresh_interval = k` the engine evaluates the magnetic forces every k steps
//! and holds them in between (also refreshing them at once when a grain is added, removed or
//! frozen). The error a held force makes is its difference from the force at the current
//! positions, F(x(t)) − F(x(t_refresh)). This program measures that *local* error along the exact
//! (k = 1) trajectory of a steady pile of `benches/data/` run with the paper's insertion: at
//! every step it evaluates the dipole forces from the grains' positions (the paper's Eq. (1) by
//! brute force over pairs within the cutoff, independent of the engine's kernels), keeps for each
//! k the forces of that k's last refresh, following the engine's rule, and compares. The forces
//! are measured in units of each grain's weight m·g. Reported per k, over the grain-steps of the
//! grains that are not frozen: the root mean square of |ΔF|/(m g), the same over the grains that
//! move (speed above 1 cm/s: grains at rest make no error), its 99.9th percentile and maximum,
//! and the RMS of the magnetic force itself for scale. Also the work the error does,
//! Σ (F_held − F_now)·v Δt, per second of simulated time in units of m g D̄ (lifting a grain of
//! the mean diameter by one diameter), on the grains over the bottom and on those beyond its
//! right end (falling off): a negative work is energy the held forces take out of the motion.
//! To first order, a force held for a lag τ errs by τ H v (H the Hessian of the magnetic energy,
//! v the grains' velocities), so its work is τ vᵀ H v, whatever the sign of v: negative (a drag)
//! for motion along which the energy is concave, as along the line of two attracting
//! head-to-tail dipoles (U ∝ −1/r³), positive for motion along which it is convex, as between
//! two repelling side-by-side ones. Which wins in a pile is what the columns measure.
//!
//! `--extrapolate` measures a scheme the engine does not have: between refreshes, the force
//! extrapolated linearly from the last two refreshes, F₁ + (a/gap)·(F₁ − F₀) (pairwise
//! opposite like the held force, so momentum would still be conserved), falling back to the
//! held force after grains were added or removed.
//!
//! What it shows is how the error scales with k and f, so that a k validated by pile statistics
//! at one f (k = 10 at f = 6, `docs/multiple_time_step.md`) can be translated to another f as
//! "the k that makes no larger force error". That is a criterion, not a proof: the pile
//! statistics are the test. Results: `docs/multiple_time_step.md`.
#[path = "../src/cli/bench.rs"]
#[allow(dead_code)]
mod bench;

use magpile::interactions::dipole;
use magpile::World;

/// Speed (m/s) above which a grain counts as moving.
const MOVING_SPEED: f64 = 0.01;

/// Magnetic force on every grain (N) from the grains' positions, moments `s` (A·m²) and cutoff
/// `cut` (m): the pair force of Eq. (1), summed over pairs closer than the cutoff. Grains are
/// visited in order of x so that each one's partners are the next ones within `cut` in x.
fn magnetic_forces(
    x: &[f64],
    y: &[f64],
    s: &[f64],
    cut: f64,
    order: &mut Vec<usize>,
) -> Vec<[f64; 2]> {
    let n = x.len();
    order.clear();
    order.extend(0..n);
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut f = vec![[0.0; 2]; n];
    for (a, &i) in order.iter().enumerate() {
        for &j in &order[a + 1..] {
            let dx = x[j] - x[i];
            if dx >= cut {
                break;
            }
            let dy = y[j] - y[i];
            if dx * dx + dy * dy >= cut * cut {
                continue;
            }
            let (fx, fy) = dipole::force_on_second(dx, dy, s[i], s[j]);
            f[j][0] += fx;
            f[j][1] += fy;
            f[i][0] -= fx;
            f[i][1] -= fy;
        }
    }
    f
}

/// One k's held forces and error sums.
struct Held {
    k: u64,
    forces: Vec<[f64; 2]>,
    /// The refresh before `forces`, `gap` steps earlier (for `--extrapolate`), when the grains'
    /// indices have not changed since.
    previous: Option<(Vec<[f64; 2]>, u64)>,
    age: u64,
    stale: bool,
    /// The grains were added or removed since the last refresh (indices changed).
    renumbered: bool,
    /// Σ(|ΔF|/mg)² and count, over mobile grains and over moving grains.
    sum2_mobile: f64,
    count_mobile: u64,
    sum2_moving: f64,
    count_moving: u64,
    /// |ΔF|/mg of every moving grain-step (for the percentile).
    moving: Vec<f64>,
    /// Work of the error, Σ (F_held − F_now)·v Δt (J), over mobile grains on the bottom
    /// (x ≤ L) and beyond its right end (x > L, the grains falling off): negative when the held
    /// forces take energy out of the grains' motion that the exact forces would not.
    work_pile: f64,
    work_edge: f64,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].clone())
    };
    let steps: u64 = value("--steps").map_or(30_000, |v| v.parse().expect("--steps N"));
    let ratios: Vec<f64> = value("--only").map_or(vec![6.0, 25.0], |v| {
        v.split(',')
            .map(|f| f.parse().expect("--only F,F"))
            .collect()
    });
    let extrapolate = args.iter().any(|a| a == "--extrapolate");
    let ks: Vec<u64> = value("--k").map_or(vec![2, 5, 10, 20], |v| {
        v.split(',').map(|k| k.parse().expect("--k K,K")).collect()
    });
    println!(
        "{steps} steps (exact mode) from each pile of benches/data, paper's insertion; forces in \
         units of the grain's weight m g\n"
    );
    println!(
        "| f | k | RMS \\|ΔF\\|/mg, mobile grains | RMS, moving grains | 99.9 % of moving | max | \
         RMS \\|F_mag\\|/mg | moving share | error work on the pile (m g D̄ per s) | beyond \
         the edge |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &f in &ratios {
        // The exact (k = 1) trajectory.
        let cfg = magpile::Config {
            dipole_update: magpile::DipoleUpdate::Exact,
            ..bench::pile_config(f)
        };
        let magnetization = dipole::magnetization_from_force_ratio(
            cfg.force_ratio,
            cfg.density,
            cfg.force_ratio_gravity,
            cfg.mean_diameter(),
        );
        let (cut, g) = (cfg.magnetic_cutoff(), cfg.gravity);
        let (bottom, dt) = (cfg.bottom_length(), cfg.time_step);
        // Energy unit: lifting a grain of the mean diameter by one mean diameter (J).
        let lift = cfg.mass_of(cfg.mean_diameter()) * g * cfg.mean_diameter();
        let mut w = World::from_snapshot(
            cfg.clone(),
            &bench::committed_pile(f).unwrap_or_else(|e| panic!("{e}")),
        )
        .unwrap();
        let mut held: Vec<Held> = ks
            .iter()
            .map(|&k| Held {
                k,
                forces: Vec::new(),
                previous: None,
                age: 0,
                stale: true,
                renumbered: true,
                sum2_mobile: 0.0,
                count_mobile: 0,
                sum2_moving: 0.0,
                count_moving: 0,
                moving: Vec::new(),
                work_pile: 0.0,
                work_edge: 0.0,
            })
            .collect();
        let (mut magnetic_sum2, mut grain_steps) = (0.0, 0u64);
        let mut order = Vec::new();
        for _ in 0..steps {
            let (x, y, r) = (w.x(), w.y(), w.radii());
            let (vx, vy) = w.velocities();
            let s: Vec<f64> = r
                .iter()
                .map(|&ri| dipole::dipole_moment(magnetization, 2.0 * ri))
                .collect();
            let now = magnetic_forces(x, y, &s, cut, &mut order);
            for h in &mut held {
                // The engine's rule: refresh when k steps have passed or the grains changed.
                if h.stale || h.age >= h.k {
                    let previous = std::mem::replace(&mut h.forces, now.clone());
                    h.previous = (!h.renumbered).then_some((previous, h.age));
                    h.age = 0;
                    h.stale = false;
                    h.renumbered = false;
                }
                h.age += 1;
            }
            for i in 0..x.len() {
                if w.is_frozen(i) {
                    continue;
                }
                let weight = cfg.mass_of(2.0 * r[i]) * g;
                magnetic_sum2 += (now[i][0].hypot(now[i][1]) / weight).powi(2);
                grain_steps += 1;
                let moving = vx[i].hypot(vy[i]) > MOVING_SPEED;
                for h in &mut held {
                    let mut used = h.forces[i];
                    if let (true, Some((previous, gap))) = (extrapolate, &h.previous) {
                        // F(t₁ + a) ≈ F₁ + (a/gap)·(F₁ − F₀), a the steps since the refresh.
                        let a = (h.age - 1) as f64 / *gap as f64;
                        for c in 0..2 {
                            used[c] += a * (h.forces[i][c] - previous[i][c]);
                        }
                    }
                    let e = (now[i][0] - used[0]).hypot(now[i][1] - used[1]) / weight;
                    let work = ((used[0] - now[i][0]) * vx[i] + (used[1] - now[i][1]) * vy[i]) * dt;
                    if x[i] > bottom {
                        h.work_edge += work;
                    } else {
                        h.work_pile += work;
                    }
                    h.sum2_mobile += e * e;
                    h.count_mobile += 1;
                    if moving {
                        h.sum2_moving += e * e;
                        h.count_moving += 1;
                        h.moving.push(e);
                    }
                }
            }
            let (count, frozen) = (w.particle_count(), w.frozen_count());
            w.step(1).unwrap();
            if w.particle_count() != count || w.frozen_count() != frozen {
                for h in &mut held {
                    h.stale = true;
                    h.renumbered |= w.particle_count() != count;
                }
            }
        }
        for h in &mut held {
            h.moving.sort_by(f64::total_cmp);
            let quantile = |q: f64| {
                h.moving
                    .get(((h.moving.len() as f64 - 1.0) * q).round() as usize)
                    .copied()
                    .unwrap_or(0.0)
            };
            println!(
                "| {f} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2} | {:.3} | {:.3} | {:.3} |",
                h.k,
                (h.sum2_mobile / h.count_mobile as f64).sqrt(),
                (h.sum2_moving / h.count_moving.max(1) as f64).sqrt(),
                quantile(0.999),
                quantile(1.0),
                (magnetic_sum2 / grain_steps as f64).sqrt(),
                h.count_moving as f64 / h.count_mobile as f64,
                h.work_pile / lift / (steps as f64 * dt),
                h.work_edge / lift / (steps as f64 * dt),
            );
        }
    }
}
