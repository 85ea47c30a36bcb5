//! Why magpile's static heaps of benchmark 3 (docs/peers.md) still move after 1 s when the
//! peers' are at rest: follows the heaps for longer, at the default slip viscosity γ_t and at
//! others, and looks at the contacts of the fastest grain.
//!
//! ```text
//! cargo run --release --example static_creep -- [SECONDS] [GAMMA_T,...]
//! ```
//!
//! Loads `ctests/peers/reference/static_initial_<k>.txt` (k = 0..3: `x y diameter base` lines)
//! into the benchmark's world (set (a) materials, gravity, left wall, sticky bottom 51 D̄ long,
//! no insertion, no removal; the same as `ctests/peers/peer_static.c`) and steps it for SECONDS
//! (default 4) with each γ_t (kg/s; default 0.02, the paper's model, and 0.005, 0.08). Every
//! 0.5 s it prints, over the mobile grains still above the bottom: the largest speed (m/s),
//! that grain's displacement over the last 200 steps divided by their time (m/s; equal to the
//! speed for a grain that creeps, ≈ 0 for one that chatters in place), the kinetic energy (J),
//! and the fastest grain's contacts' |F_t|/(μ F_n) (1 = sliding on the Coulomb branch, below
//! 1 = the viscous branch, where a contact carrying F_t slips at |F_t|/γ_t) and that slip.

use magpile::{Config, PaperSet, ParticleState, World};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).map_or(4.0, |s| s.parse().expect("SECONDS"));
    let gammas: Vec<f64> = args.get(2).map_or(vec![0.02, 0.005, 0.08], |s| {
        s.split(',').map(|g| g.parse().expect("GAMMA_T")).collect()
    });
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/ctests/peers/reference");
    println!(
        "# k gamma_t(kg/s) t(s) max_speed(m/s) its_displacement_rate(m/s) rest|creep|chatter|mixed \
         kinetic_energy(J) fastest_id contacts |Ft|/(mu Fn) of its contacts ; |Ft|/gamma_t (m/s)"
    );
    for &gamma in &gammas {
        for k in 0..4 {
            let path = format!("{dir}/static_initial_{k}.txt");
            let snapshot = magpile::measure::snapshot::read_snapshot(std::path::Path::new(&path))
                .unwrap_or_else(|e| panic!("{e}"));
            // This file's third column is the diameter, and its fourth the base flag.
            let grains: Vec<ParticleState> = snapshot
                .grains_at_rest()
                .into_iter()
                .map(|g| ParticleState {
                    diameter: 0.5 * g.diameter,
                    frozen: false,
                    ..g
                })
                .collect();
            let mut cfg = Config::paper(PaperSet::A, 0.0);
            cfg.insertion_count = 0;
            cfg.removal = magpile::Removal::Off;
            cfg.bottom_length_diameters = 51.0;
            cfg.tangential_viscosity = gamma;
            // Grains that roll off the base's end fall for ever (removal off, as in the
            // benchmark) and pass the default 50 m/s guard after 5.1 s.
            cfg.max_speed = 1e3;
            let mut world = World::from_snapshot(cfg.clone(), &grains).expect("world");
            let chunk = (0.5 / cfg.time_step).round() as u64;
            let chunks = (seconds / 0.5).round() as u64;
            for c in 1..=chunks {
                // The last LOOK steps of each chunk tell creep from chatter: a creeping grain
                // moves by its speed × time, a chattering one (velocity flipping sign every
                // step, γ_t too large for dt: docs/tangential_stability.md) stays in place.
                world.step(chunk - LOOK).expect("step");
                let before: Vec<(u64, f64, f64)> = (0..world.particle_count())
                    .map(|i| (world.ids()[i], world.x()[i], world.y()[i]))
                    .collect();
                world.step(LOOK).expect("step");
                report(&world, &cfg, k, gamma, c as f64 * 0.5, &before);
            }
        }
    }
}

/// Steps over which the fastest grain's displacement is measured.
const LOOK: u64 = 200;

fn report(world: &World, cfg: &Config, k: usize, gamma: f64, t: f64, before: &[(u64, f64, f64)]) {
    let (vx, vy) = world.velocities();
    let (x, y, r) = (world.x(), world.y(), world.radii());
    let mut fastest = None;
    let mut kinetic = 0.0;
    for i in 0..world.particle_count() {
        if world.is_frozen(i) || y[i] < 0.0 || x[i] > world.bottom_length() + r[i] {
            continue;
        }
        let v2 = vx[i] * vx[i] + vy[i] * vy[i];
        let mass = cfg.density * std::f64::consts::PI * 4.0 / 3.0 * r[i].powi(3);
        kinetic += 0.5 * mass * v2;
        if fastest.is_none_or(|(_, w2)| v2 > w2) {
            fastest = Some((i, v2));
        }
    }
    let Some((i, v2)) = fastest else { return };
    let id = world.ids()[i];
    let drift = before
        .iter()
        .find(|b| b.0 == id)
        .map_or(f64::NAN, |b| (x[i] - b.1).hypot(y[i] - b.2))
        / (LOOK as f64 * cfg.time_step);
    let mut ratios = Vec::new();
    let mut slips = Vec::new();
    for c in world.contacts() {
        if c.a != id && c.b != id {
            continue;
        }
        let mu = if c.b == magpile::WALL_LEFT || c.b == magpile::WALL_BOTTOM {
            cfg.friction_wall
        } else {
            cfg.friction_particle
        };
        ratios.push(format!(
            "{:.3}",
            c.tangential_force.abs() / (mu * c.normal_force)
        ));
        slips.push(format!("{:.2e}", c.tangential_force.abs() / gamma));
    }
    let speed = v2.sqrt();
    // Rest: below 1 nm/s (the peers' heaps reach 1e-13 m/s, where positions stop changing in
    // their last bits); creep: it moved at ≥ half its speed; chatter: at < 1 % of it.
    let motion = if speed < 1e-9 {
        "rest"
    } else if drift >= 0.5 * speed {
        "creep"
    } else if drift < 0.01 * speed {
        "chatter"
    } else {
        "mixed"
    };
    println!(
        "{k} {gamma} {t:.1} {speed:.3e} {drift:.3e} {motion} {kinetic:.3e} {id} {} {} ; {}",
        ratios.len(),
        ratios.join(","),
        slips.join(",")
    );
}
