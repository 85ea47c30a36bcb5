//! The dipole forces magpile's engine puts on a fixed configuration, for a grain-by-grain
//! comparison with a peer (`ctests/peers/lammps/forces.py`, docs/peers.md benchmark 4):
//!
//! ```text
//! cargo run --release --example peer_forces -- STATE [F] > magpile_forces.txt
//! ```
//!
//! STATE holds "x y r [frozen]" lines (m; `#` lines skipped), e.g. a committed final snapshot
//! `ctests/peers/reference/pile_a_lammps-gs-f6_final.txt`; without the fourth column a grain
//! counts as frozen when it touches the sticky bottom (y − r ≤ 1 µm, 0 ≤ x ≤ L). The world is
//! the paper's set (a) at force ratio F (default 6) with gravity off, every grain at rest;
//! after one step, forces(F) − forces(0) is the dipole force alone (the contact forces of the
//! two worlds are the same to the bit). Prints "fx fy" (N) per grain, in the file's order.

use magpile::{Config, PaperSet, ParticleState, World};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: peer_forces STATE [F]");
        std::process::exit(2);
    };
    let f: f64 = args.get(2).map_or(6.0, |s| s.parse().expect("F: a number"));
    let snapshot = magpile::measure::snapshot::read_snapshot(std::path::Path::new(path))
        .unwrap_or_else(|e| panic!("{e}"));
    let bottom = Config::default().bottom_length_diameters * Config::default().mean_diameter();
    let mut grains: Vec<ParticleState> = snapshot.grains_at_rest();
    for (k, g) in grains.iter_mut().enumerate() {
        // The file's order is the output's order: ids are line indices.
        g.id = k as u64;
        if snapshot.frozen.is_none() {
            let r = 0.5 * g.diameter;
            g.frozen = g.y - r <= 1e-6 && (0.0..=bottom).contains(&g.x);
        }
    }
    let forces = |ratio: f64| {
        let mut c = Config::paper(PaperSet::A, ratio);
        c.gravity = 0.0;
        c.insertion_count = 0;
        c.removal = magpile::Removal::Off;
        let mut w = World::from_snapshot(c, &grains).unwrap();
        w.step(1).unwrap();
        let (fx, fy) = w.forces();
        let mut out = vec![(0.0, 0.0); grains.len()];
        for (i, &id) in w.ids().iter().enumerate() {
            out[id as usize] = (fx[i], fy[i]);
        }
        out
    };
    let (with, without) = (forces(f), forces(0.0));
    for (a, b) in with.iter().zip(&without) {
        println!("{:.17e} {:.17e}", a.0 - b.0, a.1 - b.1);
    }
}
