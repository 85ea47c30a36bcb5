//! Where a pile keeps the memory that makes its seeds differ (issue #5).
//!
//! `cargo run --release --example pile_memory -- RUN_DIR [INSERTIONS] [SEED]`
//!
//! Paper-length f = 0 runs of set (a) with different seeds differ in their time-averaged angle
//! of repose by far more than their within-run errors (17.79 ± 0.11°, 20.10 ± 0.11°,
//! 22.09 ± 0.11° for seeds 1–3, each steady over the whole run), so each pile keeps something
//! for the whole run. Candidates: the grains frozen on the sticky bottom (fixed for good), and
//! the static core under the flowing surface layer. This loads the run's final state
//! (`final.txt`: positions, diameters, frozen flags; the grains start at rest) into the run's
//! configuration (its `config.txt`) with a *new* insertion seed, and runs INSERTIONS
//! insertions (default 2000) in two variants:
//!
//! * `whole pile`: every grain of the final state;
//! * `base only`: only the frozen grains; the pile regrows on the same base.
//!
//! Each prints the time-averaged angle of repose and roughness over the second half of its
//! insertions (surface every 500 steps, as in a run), with the standard error of the mean of
//! 10 blocks, and the grains in the system at the end. If the whole pile keeps its angle and
//! the regrown one does not, the memory is in the core; if both keep it, in the base.

use magpile::measure::snapshot::read_snapshot;
use magpile::observe::{ObserverOptions, PileObserver};
use magpile::{Config, PaperSet, World};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = args.next().unwrap_or_else(|| {
        eprintln!("usage: pile_memory RUN_DIR [INSERTIONS] [SEED]");
        std::process::exit(2)
    });
    let insertions: u64 = args.next().map_or(2000, |s| s.parse().expect("INSERTIONS"));
    let seed: u64 = args.next().map_or(1001, |s| s.parse().expect("SEED"));
    let run_config = Config::from_parameter_text(
        &std::fs::read_to_string(format!("{dir}/config.txt")).expect("config.txt"),
    )
    .unwrap_or_else(|e| panic!("{dir}/config.txt: {e}"));
    let f = run_config.force_ratio;
    let summary = std::fs::read_to_string(format!("{dir}/summary.json")).expect("summary.json");
    let set = if summary.contains("\"set\": \"b\"") {
        PaperSet::B
    } else if summary.contains("\"set\": \"c\"") {
        PaperSet::C
    } else {
        PaperSet::A
    };
    let grains = read_snapshot(std::path::Path::new(&format!("{dir}/final.txt")))
        .unwrap_or_else(|e| panic!("{e}"))
        .grains_at_rest();
    println!(
        "# {dir}: {} grains ({} frozen), f = {f}, {set:?}, {insertions} insertions with seed {seed}\n",
        grains.len(),
        grains.iter().filter(|g| g.frozen).count()
    );
    println!("| variant | grains at the start | grains at the end | angle (deg) | roughness (D̄) | samples |");
    println!("|---|---:|---:|---:|---:|---:|");
    for (name, keep_mobile) in [("whole pile", true), ("base only", false)] {
        let start: Vec<_> = grains
            .iter()
            .copied()
            .filter(|g| keep_mobile || g.frozen)
            .collect();
        let mut cfg = run_config.clone();
        cfg.seed = seed;
        cfg.insertion_count = insertions;
        let steps = insertions * cfg.insertion_interval;
        let mut world = World::from_snapshot(cfg.clone(), &start).expect("snapshot");
        let mut observer =
            PileObserver::new(ObserverOptions::default(), cfg.time_step, false).expect("observer");
        observer.advance(&mut world, steps).expect("run");
        let samples: Vec<_> = observer
            .analysis()
            .surface_samples()
            .iter()
            .filter(|s| s.step >= steps / 2)
            .copied()
            .collect();
        let (angle, angle_err) =
            mean_and_block_error(&samples.iter().map(|s| s.angle_deg).collect::<Vec<_>>());
        let (rough, rough_err) =
            mean_and_block_error(&samples.iter().map(|s| s.roughness_d).collect::<Vec<_>>());
        println!(
            "| {name} | {} | {} | {angle:.2} ± {angle_err:.2} | {rough:.3} ± {rough_err:.3} | {} |",
            start.len(),
            world.particle_count(),
            samples.len()
        );
    }
}

/// Mean and the standard error of the mean of 10 consecutive blocks.
fn mean_and_block_error(v: &[f64]) -> (f64, f64) {
    let blocks = 10;
    let len = v.len() / blocks;
    if len == 0 {
        return (f64::NAN, f64::NAN);
    }
    let means: Vec<f64> = (0..blocks)
        .map(|b| v[b * len..(b + 1) * len].iter().sum::<f64>() / len as f64)
        .collect();
    let m = means.iter().sum::<f64>() / blocks as f64;
    let var = means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (blocks - 1) as f64;
    (m, (var / blocks as f64).sqrt())
}
