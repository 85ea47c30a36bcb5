//! Measures how large the viscous regularization γ_t of the tangential force can be at the
//! paper's dt = 5 µs, to justify the default.
//!
//! `cargo run --release --example tangential_stability`
//!
//! The tangential law is F_t = −min(γ_t|u|, μF_n)·sign(u). On its viscous branch an explicit
//! step multiplies the slip u of one contact by (1 − γ_t·dt·κ), with κ = 1/m_a + 1/m_b +
//! R_a²/I_a + R_b²/I_b = 7/m for two equal grains: the slip relaxes smoothly for γ_t·dt·κ < 1,
//! overshoots and flips sign every step for 1 < γ_t·dt·κ < 2, and for γ_t·dt·κ > 2 it would
//! grow without bound; the Coulomb cap turns that growth into *chatter*: the friction force
//! jumps between +μF_n and −μF_n from one step to the next, the contact no longer sticks, and
//! the pile is held by noise rather than by friction. A grain with several contacts couples
//! their slips, so the bound in a pile is lower than the single-contact one
//! (γ_t < 2m/(7dt) = 0.077 kg/s for two of the smallest, 0.7 mm grains).
//!
//! For each γ_t this builds the same kind of pile (set (a), f = 0, 14 D bottom, 250 fired
//! insertions, then 0.25 s of settling) and, over the next 2000 steps, counts for every
//! contact that persists from one step to the next whether its tangential force changed sign
//! while |F_t| was above half its Coulomb limit: the *chatter fraction*. It also reports how
//! many contacts sit at the Coulomb limit (sliding) and the grains' largest speed.

use std::collections::HashMap;

use magpile::{Config, PaperSet, World};

fn main() {
    let gammas = [0.0025, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32];
    println!("| γ_t (kg/s) | γ_t·dt·7/m (mean grain) | chatter fraction | contacts at Coulomb limit | max speed (m/s) |");
    println!("|---|---|---|---|---|");
    let m_mean = Config::default().mass_of(0.8e-3);
    for &gamma in &gammas {
        let cfg = Config {
            tangential_viscosity: gamma,
            bottom_length_diameters: 14.0,
            insertion_count: 250,
            ..Config::paper(PaperSet::A, 0.0)
        };
        let mu = cfg.friction_particle;
        let mut w = World::new(cfg).unwrap();
        if let Err(e) = w.step(250 * 3000 + 50_000) {
            println!("| {gamma} | | unstable: {e} | | |");
            continue;
        }
        let mut previous: HashMap<(u64, u64), f64> = HashMap::new();
        let (mut pairs, mut flips, mut sliding, mut total) = (0u64, 0u64, 0u64, 0u64);
        let mut vmax: f64 = 0.0;
        for _ in 0..2000 {
            w.step(1).unwrap();
            let mut now = HashMap::with_capacity(previous.len());
            for c in w.contacts() {
                if c.b >= magpile::WALL_BOTTOM {
                    continue;
                }
                total += 1;
                let limit = mu * c.normal_force;
                if c.tangential_force.abs() >= limit * (1.0 - 1e-12) && limit > 0.0 {
                    sliding += 1;
                }
                if let Some(&ft) = previous.get(&(c.a, c.b)) {
                    pairs += 1;
                    if ft * c.tangential_force < 0.0 && c.tangential_force.abs() > 0.5 * limit {
                        flips += 1;
                    }
                }
                now.insert((c.a, c.b), c.tangential_force);
            }
            previous = now;
            let (vx, vy) = w.velocities();
            vmax = vx.iter().zip(vy).fold(vmax, |a, (x, y)| a.max(x.hypot(*y)));
        }
        println!(
            "| {gamma} | {:.2} | {:.4} | {:.3} | {vmax:.2e} |",
            gamma * 5e-6 * 7.0 / m_mean,
            flips as f64 / pairs.max(1) as f64,
            sliding as f64 / total.max(1) as f64
        );
    }
}
