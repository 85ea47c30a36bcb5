//! Why set (c) builds a tower along the left wall at f > 0: a force budget of the tower and
//! what happens to it when one ingredient is switched off.
//!
//! `cargo run --release --example side_wall_tower -- runs/2026-12-15-k10/f12_setc_seed1 [SECONDS]`
//!
//! Loads the run's `final.txt` (positions, diameters, frozen flags; the grains start at rest)
//! into the run's own configuration (its `config.txt`, read with
//! `Config::from_parameter_text`), with insertion off and the dipoles computed every step, and follows it for SECONDS (default 0.5 s) of simulated time in four variants:
//!
//! * `as run`: set (c), η = 4 %, the run's f;
//! * `no side walls`: η = 0 (set (a)'s physics), same f;
//! * `no magnetism`: η = 4 %, f = 0.
//!
//! Reported every tenth of the run for the *tower*, the moving grains within 5 mm of the left
//! wall and higher than 10 D̄: their number, highest top, mean vertical velocity, the share of
//! their weight carried by the plates (Σ vertical side-wall force / Σ m g), the share the
//! Coulomb caps μ_w·η·Σ|F_n| would allow, and the fraction of tower grains whose plate
//! friction is on its viscous branch (γ_t·|v| below the cap: the plates act as a drag).

use magpile::interactions::side_walls::side_wall_force;
use magpile::world::{ParticleState, WALL_BOTTOM, WALL_LEFT};
use magpile::{Config, World};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = args.next().unwrap_or_else(|| {
        eprintln!("usage: side_wall_tower RUN_DIR [SECONDS]");
        std::process::exit(2)
    });
    let seconds: f64 = args.next().map_or(0.5, |s| s.parse().expect("SECONDS"));
    let run_config = Config::from_parameter_text(
        &std::fs::read_to_string(format!("{dir}/config.txt")).expect("config.txt"),
    )
    .unwrap_or_else(|e| panic!("{dir}/config.txt: {e}"));
    let f = run_config.force_ratio;
    let grains = read_final(&format!("{dir}/final.txt"));
    println!(
        "# {dir}: {} grains, f = {f}, {seconds} s of simulated time per variant\n",
        grains.len()
    );
    for (name, eta, f_variant) in [
        ("as run", 0.04, f),
        ("no side walls", 0.0, f),
        ("no magnetism", 0.04, 0.0),
    ] {
        let mut cfg = run_config.clone();
        cfg.force_ratio = f_variant;
        cfg.magnetic_refresh_interval = 1;
        cfg.insertion_count = 0;
        cfg.side_wall_fraction = eta;
        let mut world = World::from_snapshot(cfg.clone(), &grains).expect("snapshot");
        println!("## {name} (η = {eta}, f = {f_variant})\n");
        println!("| t (s) | grains | tower grains | tower top (mm) | tower mean v_y (mm/s) | weight on the plates | Coulomb caps allow | viscous branch |");
        println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
        let chunks = 10;
        let dt = cfg.time_step;
        let steps_per_chunk = ((seconds / chunks as f64) / dt).round() as u64;
        report(&world, &cfg, eta);
        for _ in 0..chunks {
            world.step(steps_per_chunk).expect("step");
            report(&world, &cfg, eta);
        }
        println!();
    }
}

fn read_final(path: &str) -> Vec<ParticleState> {
    magpile::measure::snapshot::read_snapshot(std::path::Path::new(path))
        .unwrap_or_else(|e| panic!("{e}"))
        .grains_at_rest()
}

/// Σ|F_n| of every grain's contacts (grains and walls), by index.
fn normal_sums(world: &World) -> Vec<f64> {
    let index: std::collections::HashMap<u64, usize> = world
        .ids()
        .iter()
        .enumerate()
        .map(|(i, &id)| (id, i))
        .collect();
    let mut sums = vec![0.0; world.ids().len()];
    for c in world.contacts() {
        sums[index[&c.a]] += c.normal_force;
        if c.b != WALL_LEFT && c.b != WALL_BOTTOM {
            sums[index[&c.b]] += c.normal_force;
        }
    }
    sums
}

/// The plates' force on every grain (N), recomputed from the reported velocities and contacts.
fn side_forces(world: &World, cfg: &Config, eta: f64) -> Vec<(f64, f64)> {
    let (vx, vy) = world.velocities();
    let sums = normal_sums(world);
    let gamma = cfg.tangential_viscosity;
    (0..sums.len())
        .map(|i| {
            if world.is_frozen(i) {
                return (0.0, 0.0);
            }
            side_wall_force(vx[i], vy[i], sums[i], eta, gamma, cfg.friction_wall)
        })
        .collect()
}

fn report(world: &World, cfg: &Config, eta: f64) {
    let d = world.mean_diameter();
    let (x, y, r) = (world.x(), world.y(), world.radii());
    let (vx, vy) = world.velocities();
    let forces = side_forces(world, cfg, eta);
    let sums = normal_sums(world);
    let (mut count, mut top, mut vsum, mut weight, mut carried, mut cap, mut viscous) =
        (0usize, 0.0f64, 0.0, 0.0, 0.0, 0.0, 0usize);
    for i in 0..x.len() {
        if world.is_frozen(i) || x[i] > 5e-3 || y[i] < 10.0 * d {
            continue;
        }
        let m = cfg.mass_of(2.0 * r[i]);
        count += 1;
        top = top.max(y[i] + r[i]);
        vsum += vy[i];
        weight += m * cfg.gravity;
        carried += forces[i].1;
        let grain_cap = cfg.friction_wall * eta * sums[i];
        cap += grain_cap;
        viscous += usize::from(cfg.tangential_viscosity * vx[i].hypot(vy[i]) < grain_cap);
    }
    let share = |v: f64| {
        if weight > 0.0 {
            format!("{:.2}", v / weight)
        } else {
            "—".into()
        }
    };
    println!(
        "| {:.3} | {} | {count} | {:.1} | {} | {} | {} | {} |",
        world.time(),
        x.len(),
        top * 1e3,
        if count > 0 {
            format!("{:.3}", vsum / count as f64 * 1e3)
        } else {
            "—".into()
        },
        share(carried),
        share(cap),
        if count > 0 {
            format!("{:.2}", viscous as f64 / count as f64)
        } else {
            "—".into()
        },
    );
}
