//! `magpile flow RUN_DIR...`: a run's average avalanche flow over a range of steps, in the
//! three readings of the report, split into parts to show a drift, with the outlet corner (the
//! grains the sticky bottom froze near its end) that sets a pile's flow.
//!
//! It reads the run folder's `outflow.csv`, so it also works on a run that is still going (or
//! stopped with a checkpoint): the avalanches are found again from the events with the gap rule
//! the run uses (the paper's 3000 steps), which gives exactly the run's `avalanches.csv`.

use std::fmt::Write as _;
use std::path::Path;

use magpile::measure::avalanches::{
    detect_avalanches, Avalanche, AvalancheOptions, OutflowEvent, PAPER_GAP_THRESHOLD_STEPS,
};
use magpile::measure::statistics::{
    avalanche_flow_ratio, average_avalanche_flow, FlowCount, FlowRatio,
};

use super::report::{parse_flat_json, Run};

/// What `magpile flow` was asked for.
pub struct FlowOptions {
    /// First step of the range (steps): avalanches that start at or after it count. `None`:
    /// the run's steady-state start from its `summary.json`, or step 0 without one.
    pub from_step: Option<u64>,
    /// End of the range (steps, exclusive): avalanches that start before it count. `None`, or
    /// a step beyond the record: up to the end of the record (the last avalanche's start).
    pub to_step: Option<u64>,
    /// Parts of equal step width the range is split into for flow (B) by part (≥ 1).
    pub parts: u64,
    /// The corner listing reaches this far back from the bottom's end (mean diameters D̄).
    pub corner_width_d: f64,
}

/// The flow report of the run in `dir`, as text.
///
/// # Errors
/// When `outflow.csv` cannot be read, lacks its header or has a malformed complete line (named
/// by its number), or the events are not in step order: no event may be dropped silently.
pub fn flow_text(dir: &Path, opts: &FlowOptions) -> Result<String, String> {
    let summary = std::fs::read_to_string(dir.join("summary.json")).ok();
    let finished = summary.is_some();
    let run = Run::new(
        dir.display().to_string(),
        dir.to_path_buf(),
        summary.as_deref().map(parse_flat_json).unwrap_or_default(),
    );
    let mut out = String::new();
    let label = |k: &str| {
        let v = run.text(k);
        if v.is_empty() {
            "?".to_string()
        } else {
            v
        }
    };
    let config = run.config();
    // The set: from the summary, or from the first line of config.txt, "# magpile V
    // configuration (set X); ...", for a run not finished.
    let set = match label("set") {
        s if s != "?" => s,
        _ => std::fs::read_to_string(dir.join("config.txt"))
            .ok()
            .and_then(|t| {
                let rest = t.lines().next()?.split_once("(set ")?.1;
                Some(rest.split_once(')')?.0.to_string())
            })
            .unwrap_or_else(|| "?".into()),
    };
    let (f, seed, k) = match config {
        Ok(c) => (
            c.force_ratio.to_string(),
            c.seed.to_string(),
            c.magnetic_refresh_interval.to_string(),
        ),
        Err(_) => (label("f"), label("seed"), "?".into()),
    };
    let _ = writeln!(
        out,
        "{}: f = {f}, set {set}, seed {seed}, k = {k}, {}",
        dir.display(),
        if finished {
            format!("finished ({} steps)", label("steps"))
        } else {
            "not finished (its last avalanche is left out: it may still grow)".into()
        }
    );

    if let Err(e) = config {
        let _ = writeln!(
            out,
            "  {e}: durations use the paper's time step of 5 µs, the corner is unknown"
        );
    }
    let events = read_outflow(dir, finished)?;
    let options = AvalancheOptions {
        gap_threshold_steps: PAPER_GAP_THRESHOLD_STEPS,
        dt_s: run.time_step_s(),
    };
    let mut avalanches = detect_avalanches(&events, &options)
        .map_err(|e| format!("{}: {e}", dir.join("outflow.csv").display()))?;
    if !finished {
        avalanches.pop();
    }

    let steady = run.num("steady_state_start_step");
    let (from, from_words) = match opts.from_step {
        Some(s) => (s, "from --from"),
        None if steady.is_finite() => (steady as u64, "from the steady state's start"),
        None if finished => (0, "no steady state reached: the whole record"),
        None => (0, "no steady state known yet: the whole record"),
    };
    let last_start = avalanches.last().map_or(from, |a| a.start_step);
    // A --to beyond the record ends at the record: the parts then split what was recorded.
    let to = opts
        .to_step
        .map_or(last_start + 1, |t| t.min(last_start + 1))
        .max(from);
    let chosen = starting_in(&avalanches, from, to);
    let _ = writeln!(
        out,
        "  avalanches starting in steps [{from}, {to}) ({from_words}): {}, {} of size ≥ 2",
        chosen.len(),
        chosen.iter().filter(|a| a.size >= 2).count()
    );
    match average_avalanche_flow(&chosen, 2, u64::MAX) {
        Ok(a) => {
            let _ = writeln!(
                out,
                "  flow (A), inverse slope of ⟨τ⟩(s) over s ≥ 2: {:.0} ± {:.0} /s",
                a.flow_per_s, a.flow_std_error_per_s
            );
        }
        Err(e) => {
            let _ = writeln!(out, "  flow (A): none ({e})");
        }
    }
    for (name, count, words) in [
        ("B", FlowCount::Gaps, "Σ(s − 1)/Στ"),
        ("C", FlowCount::Grains, "Σs/Στ"),
    ] {
        let _ = writeln!(
            out,
            "  flow ({name}), {words} over s ≥ 2: {}",
            ratio_words(avalanche_flow_ratio(&chosen, count))
        );
    }
    if opts.parts > 1 && to > from {
        let _ = writeln!(
            out,
            "  flow (B) in {} parts of equal step width:",
            opts.parts
        );
        for p in 0..opts.parts {
            // In u128: (to − from)·p may not fit in 64 bits for a --to near u64::MAX.
            let split =
                |q: u64| from + ((to - from) as u128 * q as u128 / opts.parts as u128) as u64;
            let (lo, hi) = (split(p), split(p + 1));
            let part = starting_in(&chosen, lo, hi);
            let _ = writeln!(
                out,
                "    [{lo}, {hi}): {}",
                ratio_words(avalanche_flow_ratio(&part, FlowCount::Gaps))
            );
        }
    }
    out.push_str(&corner_text(&run, opts.corner_width_d));
    Ok(out)
}

/// The avalanches that start at or after step `from` and before step `to`.
fn starting_in(avalanches: &[Avalanche], from: u64, to: u64) -> Vec<Avalanche> {
    avalanches
        .iter()
        .copied()
        .filter(|a| a.start_step >= from && a.start_step < to)
        .collect()
}

/// "Φ ± err /s (n avalanches)", or why there is none.
fn ratio_words(r: Result<FlowRatio, impl std::fmt::Display>) -> String {
    match r {
        Ok(q) => format!(
            "{:.0} ± {:.0} /s ({} avalanches)",
            q.flow_per_s, q.flow_std_error_per_s, q.avalanches_used
        ),
        Err(e) => format!("none ({e})"),
    }
}

/// The outflow events of `dir/outflow.csv`, in file order. A run still going may be writing
/// the last line: a last line without its newline is left out when the run is not finished,
/// and is an error when it is.
fn read_outflow(dir: &Path, finished: bool) -> Result<Vec<OutflowEvent>, String> {
    let path = dir.join("outflow.csv");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines: Vec<&str> = text.split('\n').collect();
    // After the last newline: empty for a complete file, a partial line for one being written.
    let tail = lines.pop().unwrap_or_default();
    if !tail.trim().is_empty() && finished {
        lines.push(tail);
    }
    let mut rows = lines.into_iter().enumerate();
    if rows.next().map(|(_, l)| l.trim()) != Some("particle_id,step") {
        return Err(format!(
            "{}: the first line is not the header `particle_id,step`",
            path.display()
        ));
    }
    let mut events = Vec::new();
    for (k, line) in rows {
        if line.trim().is_empty() {
            continue;
        }
        let parsed = line
            .split_once(',')
            .and_then(|(id, step)| Some((id.trim().parse().ok()?, step.trim().parse().ok()?)));
        let (particle_id, step) =
            parsed.ok_or_else(|| format!("{}:{}: not PARTICLE_ID,STEP", path.display(), k + 1))?;
        events.push(OutflowEvent { particle_id, step });
    }
    Ok(events)
}

/// A grain's (x, y, diameter), in metres or in mean diameters.
type Grain = (f64, f64, f64);

/// The frozen grains of the run's last state within `width_d` mean diameters of the bottom's
/// end, by x: where each sits, (x − L)/D̄ and y/D̄, with its diameter in D̄. The last state is
/// `final.txt`, or for a run not finished its `checkpoint.bin` (the step it was written at is
/// named).
fn corner_text(run: &Run, width_d: f64) -> String {
    let config = match run.config() {
        Ok(c) => c,
        Err(e) => return format!("  outlet corner: unknown ({e})\n"),
    };
    // (x, y, diameter) of the frozen grains, and where they were read.
    let grains: Result<(Vec<Grain>, String), String> = match run.final_state() {
        Ok(snap) => match &snap.frozen {
            Some(frozen) => Ok((
                snap.disks
                    .iter()
                    .zip(frozen)
                    .filter(|(_, &f)| f)
                    .map(|(g, _)| (g.x, g.y, 2.0 * g.radius))
                    .collect(),
                "final.txt".into(),
            )),
            None => Err("final.txt has no frozen column".into()),
        },
        Err(e) if !run.dir.join("checkpoint.bin").exists() => Err(e.clone()),
        Err(_) => crate::read_checkpoint_world(&run.dir.join("checkpoint.bin")).map(|w| {
            (
                w.particles()
                    .iter()
                    .filter(|p| p.frozen)
                    .map(|p| (p.x, p.y, p.diameter))
                    .collect(),
                format!("checkpoint.bin (step {})", w.step_count()),
            )
        }),
    };
    let (grains, source) = match grains {
        Ok(g) => g,
        Err(e) => return format!("  outlet corner: unknown ({e})\n"),
    };
    let (bottom, d) = (config.bottom_length(), config.mean_diameter());
    let mut corner: Vec<Grain> = grains
        .into_iter()
        .filter(|g| g.0 > bottom - width_d * d)
        .map(|(x, y, dia)| ((x - bottom) / d, y / d, dia / d))
        .collect();
    corner.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = format!(
        "  outlet corner, frozen grains of {source} within {width_d} D̄ of the bottom's end \
         ((x − L)/D̄, y/D̄, diameter/D̄; D̄ = {:.4} mm, L = {:.4} mm): {}\n",
        d * 1e3,
        bottom * 1e3,
        corner.len()
    );
    for (x, y, dia) in corner {
        let _ = writeln!(out, "    {x:+.3} {y:+.3} {dia:.3}");
    }
    out
}
