//! The committed steady piles of `benches/data/` (set (a) at f = 0, 6, 25), shared by the
//! examples that start from them (`bench`, `mts_force_error`).
use magpile::{Config, PaperSet, ParticleState, Removal};
use std::path::PathBuf;

/// The removal rule the committed piles were grown with, and the one the peer harness's LAMMPS
/// emulates on the same piles (the paper's sentence read word for word), so that runs from
/// them compare the same simulation. The default rule differs only for grains above the
/// corner's level; the cost of a step does not depend on it.
pub const REMOVAL: Removal = Removal::BeyondCutoff;

/// The paper's set (a) at `f`, with the piles' removal rule.
pub fn pile_config(f: f64) -> Config {
    Config {
        removal: REMOVAL,
        ..Config::paper(PaperSet::A, f)
    }
}

/// `benches/data/pile_f<f>.txt`.
pub fn data_path(f: f64) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("benches")
        .join("data")
        .join(format!("pile_f{f}.txt"))
}

/// Reads the pile at force ratio `f` (columns, SI: x y vx vy omega diameter frozen).
pub fn load(f: f64) -> Vec<ParticleState> {
    let path = data_path(f);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (cargo run --release --example bench -- --regenerate)",
            path.display()
        )
    });
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .enumerate()
        .map(|(i, l)| {
            let v: Vec<f64> = l
                .split_whitespace()
                .map(|t| {
                    t.parse()
                        .unwrap_or_else(|e| panic!("{}: bad number {t:?}: {e}", path.display()))
                })
                .collect();
            assert_eq!(v.len(), 7, "{}: bad line {l:?}", path.display());
            ParticleState {
                id: i as u64,
                x: v[0],
                y: v[1],
                vx: v[2],
                vy: v[3],
                omega: v[4],
                diameter: v[5],
                fx: 0.0,
                fy: 0.0,
                frozen: v[6] != 0.0,
            }
        })
        .collect()
}
