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
//! insertions (surface every 500 steps, as in a run), with the standard error of the mean from
//! the library's blocking analysis (the one `magpile run` uses), and the grains in the system at
//! the end. If the whole pile keeps its angle and
//! the regrown one does not, the memory is in the core; if both keep it, in the base.

use magpile::measure::snapshot::read_snapshot;
use magpile::measure::statistics::block_average_owned;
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
        let average = |v: Vec<f64>| {
            block_average_owned(v).unwrap_or_else(|e| {
                eprintln!("pile_memory: {name}: cannot average the surface samples: {e}");
                std::process::exit(1)
            })
        };
        let angle = average(samples.iter().map(|s| s.angle_deg).collect());
        let rough = average(samples.iter().map(|s| s.roughness_d).collect());
        let (angle, angle_err, rough, rough_err) =
            (angle.mean, angle.std_error, rough.mean, rough.std_error);
        println!(
            "| {name} | {} | {} | {angle:.2} ± {angle_err:.2} | {rough:.3} ± {rough_err:.3} | {} |",
            start.len(),
            world.particle_count(),
            samples.len()
        );
    }
}
