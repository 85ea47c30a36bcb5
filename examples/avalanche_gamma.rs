//! How the stretched exponent γ of the avalanche size and duration distributions depends on
//! the analysis choices the paper leaves open (issue #5: our γ at f = 0 against its 0.43).
//!
//! `cargo run --release --example avalanche_gamma -- RUN_DIR... > runs/gamma/gamma.md`
//!
//! Each RUN_DIR is a finished `magpile run` folder (`summary.json`, `outflow.csv`). The
//! outflow events of the steady part of each run (from `steady_state_start_step`) are cut
//! into avalanches again with each gap threshold, the avalanches of all runs of one paper set
//! are pooled, and `P(x) = P0·exp[−(x/x0)^γ]` is fitted by maximum likelihood to the
//! log-binned sizes and durations (`fit_stretched_exponential_histogram`, the fit of
//! `magpile report`) for
//!
//! * the gap threshold: 1500, 3000 (the paper's) and 6000 steps;
//! * the smallest size kept, s_min = 1, 2, 3, 5 (single-grain avalanches are most of them,
//!   and a duration distribution has none: their duration is 0);
//! * 5 (the report's) or 20 bins per decade;
//! * durations: all positive ones (the report's fit), and only those at least one gap
//!   threshold long. Below the threshold the duration density is flat with a hump at
//!   2–15 ms (an avalanche of two grains lasts less than one gap by definition, so short
//!   durations are sums of sub-threshold gaps), a shape P0·exp[−(τ/τ0)^γ] cannot follow.
//!
//! The deviance per degree of freedom says whether the form fits at all: for a form that
//! fits, it is ≈ 1; a γ that moves with the range is the sign of one that does not.

use std::collections::BTreeMap;
use std::path::Path;

use magpile::measure::avalanches::{detect_avalanches, Avalanche, AvalancheOptions, OutflowEvent};
use magpile::measure::statistics::{
    duration_distribution, fit_stretched_exponential_histogram, size_distribution,
    StretchedExponentialFit,
};

/// A number of a flat `summary.json`, or a text value without its quotes.
fn summary_value(text: &str, key: &str) -> Option<String> {
    let at = text.find(&format!("\"{key}\""))?;
    let rest = text[at..].split_once(':')?.1.trim_start();
    let end = rest.find([',', '\n', '}']).unwrap_or(rest.len());
    Some(rest[..end].trim().trim_matches('"').to_string())
}

/// The run's set and its steady outflow events (steps at or after the steady start).
fn load(dir: &Path) -> Result<(String, u64, Vec<OutflowEvent>), String> {
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .map_err(|e| format!("{}: summary.json: {e}", dir.display()))?;
    let set = summary_value(&summary, "set").ok_or("summary.json without set")?;
    let f: f64 = summary_value(&summary, "f")
        .and_then(|v| v.parse().ok())
        .ok_or("summary.json without f")?;
    if f != 0.0 {
        return Err(format!(
            "{}: f = {f}, this analysis is for f = 0",
            dir.display()
        ));
    }
    let start: u64 = summary_value(&summary, "steady_state_start_step")
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .map(|v| v as u64)
        .ok_or_else(|| format!("{}: no steady state", dir.display()))?;
    let text = std::fs::read_to_string(dir.join("outflow.csv"))
        .map_err(|e| format!("{}: outflow.csv: {e}", dir.display()))?;
    let mut events = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let (id, step) = line
            .split_once(',')
            .ok_or_else(|| format!("{}: outflow.csv line {}", dir.display(), n + 1))?;
        let parse = |v: &str| {
            v.trim()
                .parse::<u64>()
                .map_err(|e| format!("{}: outflow.csv line {}: {e}", dir.display(), n + 1))
        };
        let step = parse(step)?;
        if step >= start {
            events.push(OutflowEvent {
                particle_id: parse(id)?,
                step,
            });
        }
    }
    Ok((set, start, events))
}

fn cell(fit: &Result<StretchedExponentialFit, impl std::fmt::Display>) -> String {
    match fit {
        Ok(x) => format!(
            "{:.3} ± {:.3} | {:.2}",
            x.gamma,
            x.gamma_error,
            x.chi2 / x.dof.max(1) as f64
        ),
        Err(e) => format!("n/a ({e}) | —"),
    }
}

/// The table of fits for the avalanches of these runs (one slice of steady outflow events per
/// run; an avalanche never spans two runs), for every gap threshold, s_min and binning.
fn table<'a>(runs: impl Iterator<Item = &'a [OutflowEvent]> + Clone) {
    println!("| gap (steps) | s_min | bins/decade | avalanches | size: γ | dev/dof | duration τ > 0: γ | dev/dof | with τ ≥ gap | duration τ ≥ gap: γ | dev/dof |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for gap in [1500u64, 3000, 6000] {
        let options = AvalancheOptions {
            gap_threshold_steps: gap,
            ..AvalancheOptions::default()
        };
        let all: Vec<Avalanche> = runs
            .clone()
            .flat_map(|ev| detect_avalanches(ev, &options).expect("sorted events"))
            .collect();
        for s_min in [1u64, 2, 3, 5] {
            let kept: Vec<Avalanche> = all.iter().copied().filter(|a| a.size >= s_min).collect();
            for bins in [5.0, 20.0] {
                let size_fit = size_distribution(&kept, bins)
                    .and_then(|h| fit_stretched_exponential_histogram(&h));
                let duration_fit = duration_distribution(&kept, bins)
                    .and_then(|h| fit_stretched_exponential_histogram(&h));
                let tail: Vec<Avalanche> = kept
                    .iter()
                    .copied()
                    .filter(|a| a.duration_steps >= gap)
                    .collect();
                let tail_fit = duration_distribution(&tail, bins)
                    .and_then(|h| fit_stretched_exponential_histogram(&h));
                println!(
                    "| {gap} | {s_min} | {bins} | {} | {} | {} | {} | {} |",
                    kept.len(),
                    cell(&size_fit),
                    cell(&duration_fit),
                    tail.len(),
                    cell(&tail_fit)
                );
            }
        }
    }
}

fn main() {
    let dirs: Vec<String> = std::env::args().skip(1).collect();
    if dirs.is_empty() {
        eprintln!("usage: avalanche_gamma RUN_DIR...   (finished f = 0 runs)");
        std::process::exit(2);
    }
    // Per set: (run name, steady start, events of that run). Runs are kept apart so that
    // an avalanche never spans two runs.
    let mut by_set: BTreeMap<String, Vec<(String, Vec<OutflowEvent>)>> = BTreeMap::new();
    for d in &dirs {
        let dir = Path::new(d);
        match load(dir) {
            Ok((set, _, events)) => by_set
                .entry(set)
                .or_default()
                .push((d.trim_end_matches('/').to_string(), events)),
            Err(e) => {
                eprintln!("avalanche_gamma: {e}");
                std::process::exit(1);
            }
        }
    }
    println!("# Stretched exponent γ at f = 0 against the analysis choices\n");
    println!(
        "Command: `cargo run --release --example avalanche_gamma -- {}`\n",
        dirs.join(" ")
    );
    println!("Cells: γ ± its error (inverse Fisher matrix) | Poisson deviance per degree of freedom (≈ 1 when the form fits).\n");
    for (set, runs) in &by_set {
        println!("## Set ({set}): {} runs\n", runs.len());
        for (name, events) in runs {
            println!("* `{name}`: {} steady outflow events", events.len());
        }
        println!();
        table(runs.iter().map(|(_, ev)| ev.as_slice()));
        println!();
    }
    // The paper fits one γ to "our simulation data" after noting that the three sets
    // "gave no qualitative difference": the sets pooled, each run's avalanches its own.
    if by_set.len() > 1 {
        let names: Vec<String> = by_set.keys().map(|s| format!("({s})")).collect();
        let n: usize = by_set.values().map(|r| r.len()).sum();
        println!("## Sets {} pooled: {n} runs\n", names.join(", "));
        table(
            by_set
                .values()
                .flat_map(|runs| runs.iter().map(|(_, ev)| ev.as_slice())),
        );
        println!();
    }
}
