//! Measures how large the viscous regularization γ_t of the tangential force can be at the
//! paper's dt = 5 µs before explicit integration misbehaves, to justify the default.
//!
//! `cargo run --release --example tangential_stability`
//!
//! For each γ_t it builds a small pile (set (a), f = 0, 14 D bottom, 250 fired insertions),
//! lets it settle for 0.5 s, and reports whether the run stayed stable, the kinetic energy per
//! grain of the settled pile (a resting pile should have almost none; explicit-integration
//! chatter of the friction force shows up as a floor of spurious motion), and the largest spin.
//! Linear stability of the viscous branch for one contact needs
//! γ_t·dt·(1/m_a + 1/m_b + R_a²/I_a + R_b²/I_b) < 2, i.e. γ_t < 2 m / (7 dt) ≈ 0.077 kg/s for
//! the smallest grains (0.7 mm);
//! a grain with several contacts sees several such terms, so the practical bound is lower.

use magpile::{Config, PaperSet, World};

fn main() {
    let gammas = [0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32, 0.64];
    println!("Median over seeds 1, 2, 3 of each settled pile's numbers.\n");
    println!("| γ_t (kg/s) | stable runs | settled KE per grain (J) | max |ω| (rad/s) | max speed (m/s) |");
    println!("|---|---|---|---|---|");
    for &gamma in &gammas {
        let mut stable = 0;
        let (mut kes, mut oms, mut vs) = (Vec::new(), Vec::new(), Vec::new());
        let mut failure = String::new();
        for seed in 1..=3 {
            let cfg = Config {
                seed,
                tangential_viscosity: gamma,
                bottom_length_diameters: 14.0,
                insertion_count: 250,
                ..Config::paper(PaperSet::A, 0.0)
            };
            let mut w = World::new(cfg).unwrap();
            match w.step(250 * 3000 + 100_000) {
                Ok(()) => {
                    stable += 1;
                    kes.push(w.energies().kinetic / w.particle_count() as f64);
                    oms.push(
                        w.angular_velocities()
                            .iter()
                            .fold(0.0f64, |a, &b| a.max(b.abs())),
                    );
                    let (vx, vy) = w.velocities();
                    vs.push(
                        vx.iter()
                            .zip(vy)
                            .fold(0.0f64, |a, (x, y)| a.max(x.hypot(*y))),
                    );
                }
                Err(e) => failure = format!(" ({e})"),
            }
        }
        let median = |v: &mut Vec<f64>| {
            if v.is_empty() {
                return f64::NAN;
            }
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        println!(
            "| {gamma} | {stable}/3{failure} | {:.2e} | {:.2e} | {:.2e} |",
            median(&mut kes),
            median(&mut oms),
            median(&mut vs)
        );
    }
}
