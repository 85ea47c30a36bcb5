//! Runs a pile of the paper's set (a) and prints what happens.
//! `cargo run --release --example pile -- [f] [insertions]`
use magpile::{Config, PaperSet, World};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let f: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(6.0);
    let insertions: u64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(800);
    let mut cfg = Config::paper(PaperSet::A, f);
    cfg.insertion_count = insertions;
    let mut world = World::new(cfg).unwrap();
    let t0 = Instant::now();
    let chunk = 3000 * 50;
    let total = insertions * 3000;
    let mut particle_steps = 0u64;
    while world.step_count() < total {
        world.step(chunk).unwrap();
        particle_steps += chunk * world.particle_count() as u64;
        println!(
            "t = {:6.2} s  n = {:5}  frozen = {:4}  out = {:5}  postponed = {:?}  wall {:.1} s",
            world.time(),
            world.particle_count(),
            world.frozen_count(),
            world.outflow_total(),
            world.insertion_stats(),
            t0.elapsed().as_secs_f64()
        );
    }
    println!(
        "~{:.0} ns per particle-step",
        t0.elapsed().as_nanos() as f64 / particle_steps as f64
    );
}
