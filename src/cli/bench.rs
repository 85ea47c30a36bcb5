//! The speed benchmark on the committed steady piles (issues #6 and #36): loading the piles,
//! the timed step loop and the machine readings, shared by `magpile bench` (src/bin/magpile.rs)
//! and `examples/bench.rs` (its markdown table, which `ctests/peers/run_peers.py --bench cost`
//! reads) so that the two measure the same thing the same way.
//!
//! Std and the `magpile` library only: the file is included as a module both by the program
//! and by the examples (`#[path = "../src/cli/bench.rs"] mod bench;`).

use std::path::Path;
use std::time::Instant;

use magpile::{Config, PaperSet, ParticleState, Removal, World};

/// The force ratios of the committed piles, `benches/data/pile_f{0,6,25}.txt`.
pub const FORCE_RATIOS: [f64; 3] = [0.0, 6.0, 25.0];

/// The removal rule the committed piles were grown with, and the one the peer harness's LAMMPS
/// emulates on the same piles (the paper's sentence read word for word), so that runs from
/// them compare the same simulation. The default rule differs only for grains above the
/// corner's level; the cost of a step does not depend on it.
pub const REMOVAL: Removal = Removal::BeyondCutoff;

/// Steps timed between two counts of the dipole pairs (which are outside the timing).
pub const CHUNK_STEPS: u64 = 1000;

/// The paper's set (a) at `f`, with the piles' removal rule: the configuration of a bench run
/// before any setting of the command line.
pub fn pile_config(f: f64) -> Config {
    Config {
        removal: REMOVAL,
        ..Config::paper(PaperSet::A, f)
    }
}

/// The committed pile's path relative to the repository, `benches/data/pile_f<f>.txt`.
pub fn committed_pile_name(f: f64) -> String {
    format!("benches/data/pile_f{f}.txt")
}

/// The text of the committed pile at `f`, built into the program (so an installed `magpile`
/// has them too); `None` for a force ratio without a committed pile.
fn committed_text(f: f64) -> Option<&'static str> {
    if f == 0.0 {
        Some(include_str!("../../benches/data/pile_f0.txt"))
    } else if f == 6.0 {
        Some(include_str!("../../benches/data/pile_f6.txt"))
    } else if f == 25.0 {
        Some(include_str!("../../benches/data/pile_f25.txt"))
    } else {
        None
    }
}

/// The committed pile at force ratio `f` (0, 6 or 25).
pub fn committed_pile(f: f64) -> Result<Vec<ParticleState>, String> {
    let text = committed_text(f).ok_or_else(|| {
        let there: Vec<String> = FORCE_RATIOS.iter().map(|f| f.to_string()).collect();
        format!(
            "no committed pile for f = {f} (benches/data/ has f = {})",
            there.join(", ")
        )
    })?;
    parse_pile(text, &committed_pile_name(f))
}

/// Reads a pile file (see [`parse_pile`]).
pub fn read_pile(path: &Path) -> Result<Vec<ParticleState>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_pile(&text, &path.display().to_string())
}

/// A pile as text: `#` comment lines and blank lines, then one grain per line, `x y vx vy omega
/// diameter frozen` (SI; frozen 0 or 1). Ids are the grains' order, from 0. `source` names the
/// text in the messages, which give the line number.
pub fn parse_pile(text: &str, source: &str) -> Result<Vec<ParticleState>, String> {
    let mut grains = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let v = line
            .split_whitespace()
            .map(|t| {
                t.parse::<f64>()
                    .map_err(|_| format!("{source}, line {}: `{t}` is not a number", n + 1))
            })
            .collect::<Result<Vec<f64>, String>>()?;
        if v.len() != 7 {
            return Err(format!(
                "{source}, line {}: {} columns, expected 7 (x y vx vy omega diameter frozen)",
                n + 1,
                v.len()
            ));
        }
        grains.push(ParticleState {
            id: grains.len() as u64,
            x: v[0],
            y: v[1],
            vx: v[2],
            vy: v[3],
            omega: v[4],
            diameter: v[5],
            fx: 0.0,
            fy: 0.0,
            frozen: v[6] != 0.0,
        });
    }
    if grains.is_empty() {
        return Err(format!("{source}: no grains"));
    }
    Ok(grains)
}

/// Pairs of grains closer than the magnetic cutoff (brute force, outside the timing).
pub fn dipole_pairs(w: &World) -> u64 {
    let cut = w.config().magnetic_cutoff();
    let (x, y) = (w.x(), w.y());
    let mut pairs = 0;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            pairs += (dx * dx + dy * dy < cut * cut) as u64;
        }
    }
    pairs
}

/// CPU time (s) this thread has run, from /proc/thread-self/schedstat (Linux; 0 elsewhere).
/// On a shared machine it excludes the time the thread waited for a core.
pub fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

/// Peak resident memory of the process (MiB): VmHWM of /proc/self/status (Linux; `None`
/// elsewhere), since the start or the last reset through /proc/self/clear_refs.
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// The CPU's model from /proc/cpuinfo (its first processor): "model name" with the "cpu
/// family" and "model" numbers, which tell the generation where a virtual machine's name
/// says only "AMD EPYC" (e.g. `AMD EPYC (family 25, model 1)`); "unknown" without it.
pub fn cpu_model() -> String {
    let Ok(info) = std::fs::read_to_string("/proc/cpuinfo") else {
        return "unknown".into();
    };
    let first = info.split("\n\n").next().unwrap_or("");
    let field = |name: &str| {
        first.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            (k.trim() == name).then(|| v.trim().to_string())
        })
    };
    let numbers = match (field("cpu family"), field("model")) {
        (Some(fam), Some(model)) => format!(" (family {fam}, model {model})"),
        _ => String::new(),
    };
    match field("model name") {
        Some(name) => format!("{name}{numbers}"),
        None if numbers.is_empty() => "unknown".into(),
        None => format!("CPU{numbers}"),
    }
}

/// One timed run of a pile.
#[derive(Clone, Debug)]
pub struct Timing {
    /// Grains at the start and at the end (insertion and removal go on during the run).
    pub grains: usize,
    pub grains_end: usize,
    /// Σ over the steps of the grains in the system.
    pub particle_steps: u64,
    /// Wall time and thread CPU time of the `World::step` calls (s).
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    /// The dipole pairs within the cutoff, counted before every chunk of [`CHUNK_STEPS`]
    /// steps when f > 0: their sum over the counts, the grains' sum over the same counts,
    /// the number of counts, and Σ pairs × steps of the chunk.
    pub pairs_sum: u64,
    pub pairs_grains_sum: u64,
    pub pair_counts: u64,
    pub pair_steps: u64,
    /// `World::pair_list_stats()` at the end: contact list rebuilds, dipole list rebuilds,
    /// contact pairs, dipole pairs.
    pub lists: [u64; 4],
}

impl Timing {
    /// Wall ns per particle-step.
    pub fn ns_per_particle_step(&self) -> f64 {
        self.wall_seconds * 1e9 / self.particle_steps as f64
    }

    /// Thread CPU ns per particle-step.
    pub fn cpu_ns_per_particle_step(&self) -> f64 {
        self.cpu_seconds * 1e9 / self.particle_steps as f64
    }

    /// Mean dipole pairs within the cutoff (0 at f = 0).
    pub fn dipole_pairs(&self) -> f64 {
        if self.pair_counts == 0 {
            return 0.0;
        }
        self.pairs_sum as f64 / self.pair_counts as f64
    }

    /// Dipole pairs within the cutoff per grain (0 at f = 0).
    pub fn dipole_pairs_per_grain(&self) -> f64 {
        if self.pairs_grains_sum == 0 {
            return 0.0;
        }
        self.pairs_sum as f64 / self.pairs_grains_sum as f64
    }

    /// Dipole pairs × steps per second of wall time.
    pub fn dipole_pairs_per_second(&self) -> f64 {
        self.pair_steps as f64 / self.wall_seconds
    }
}

/// Runs `grains` with `cfg` for `steps` steps, timing the `World::step` calls in chunks of
/// [`CHUNK_STEPS`] steps (wall `Instant` and the thread's CPU time); the dipole pairs are
/// counted between the chunks, outside the timing. Fails if the world cannot be built from
/// the pile or a step fails.
pub fn time_run(cfg: &Config, grains: &[ParticleState], steps: u64) -> magpile::Result<Timing> {
    let mut w = World::from_snapshot(cfg.clone(), grains)?;
    let magnetic = cfg.force_ratio > 0.0;
    let mut t = Timing {
        grains: grains.len(),
        grains_end: 0,
        particle_steps: 0,
        wall_seconds: 0.0,
        cpu_seconds: 0.0,
        pairs_sum: 0,
        pairs_grains_sum: 0,
        pair_counts: 0,
        pair_steps: 0,
        lists: [0; 4],
    };
    let mut done = 0;
    while done < steps {
        let pairs = if magnetic { dipole_pairs(&w) } else { 0 };
        if magnetic {
            t.pairs_sum += pairs;
            t.pairs_grains_sum += w.particle_count() as u64;
            t.pair_counts += 1;
        }
        let n = CHUNK_STEPS.min(steps - done);
        let (start, cpu) = (Instant::now(), thread_cpu_seconds());
        for _ in 0..n {
            t.particle_steps += w.particle_count() as u64;
            w.step(1)?;
        }
        t.wall_seconds += start.elapsed().as_secs_f64();
        t.cpu_seconds += thread_cpu_seconds() - cpu;
        t.pair_steps += pairs * n;
        done += n;
    }
    t.grains_end = w.particle_count();
    t.lists = w.pair_list_stats();
    Ok(t)
}

/// The best of `repeats` (≥ 1) runs of [`time_run`]: the one with the lowest wall time per
/// particle-step (its CPU time is that run's).
pub fn best_of(
    cfg: &Config,
    grains: &[ParticleState],
    steps: u64,
    repeats: usize,
) -> magpile::Result<Timing> {
    let mut best: Option<Timing> = None;
    for _ in 0..repeats.max(1) {
        let t = time_run(cfg, grains, steps)?;
        if best
            .as_ref()
            .is_none_or(|b| t.ns_per_particle_step() < b.ns_per_particle_step())
        {
            best = Some(t);
        }
    }
    Ok(best.expect("at least one repeat"))
}

/// A parameter's value as `Config::parameters()` gives it, `None` for a name the engine does
/// not have (so that a bench reads parameters newer than the code it was written with).
pub fn parameter(cfg: &Config, name: &str) -> Option<String> {
    cfg.parameters()
        .into_iter()
        .find(|(k, _)| *k == name)
        .map(|(_, v)| v)
}

/// How the dipole forces are updated (`dipole_update`: `exact` or `bounded`; `exact` for an
/// engine without the parameter) and the bound on the displacement (m) of the bounded update,
/// when the engine has it.
pub fn dipole_update(cfg: &Config) -> (String, Option<f64>) {
    let update = parameter(cfg, "dipole_update").unwrap_or_else(|| "exact".into());
    let bound = parameter(cfg, "dipole_displacement_bound").and_then(|v| v.parse().ok());
    (update, bound)
}
