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
    detect_avalanches, Avalanche, AvalancheOptions, PAPER_GAP_THRESHOLD_STEPS,
};
use magpile::measure::statistics::{
    avalanche_flow_ratio, average_avalanche_flow, FlowCount, FlowRatio,
};

use super::report::{parse_flat_json, Run};
use crate::{json_string, Json};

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

/// One run's flows and outlet corner, as `magpile flow` reads them.
struct FlowReading {
    /// The run folder, as given.
    dir: String,
    /// f, set, seed and k (the magnetic refresh interval), as text: "?" when unknown.
    f: String,
    set: String,
    seed: String,
    k: String,
    /// Whether the run has its `summary.json`, and its step count ("?" when not said).
    finished: bool,
    steps: String,
    /// Why `config.txt` could not be read, when it could not.
    config_error: Option<String>,
    /// The step range [from, to) of the avalanches' starts (steps), and where `from` came
    /// from.
    from: u64,
    to: u64,
    from_words: &'static str,
    /// Avalanches starting in the range, all and of size ≥ 2.
    avalanches: usize,
    avalanches_from_size_2: usize,
    /// Flow (A) and its error (1/s), or why there is none.
    flow_a: Result<(f64, f64), String>,
    /// Flows (B) and (C), or why there is none.
    flow_b: Result<FlowRatio, String>,
    flow_c: Result<FlowRatio, String>,
    /// Flow (B) by part: [lo, hi) (steps) and its value (empty for one part).
    parts: Vec<(u64, u64, Result<FlowRatio, String>)>,
    /// The corner's reach (mean diameters D̄) and the corner, or why it is unknown.
    corner_width_d: f64,
    corner: Result<Corner, String>,
}

/// The frozen grains near the bottom's end.
struct Corner {
    /// Where they were read: "final.txt" or "checkpoint.bin (step N)".
    source: String,
    /// The checkpoint's step, for a corner read from one (steps).
    checkpoint_step: Option<u64>,
    /// Mean diameter D̄ and bottom length L (m).
    mean_diameter_m: f64,
    bottom_length_m: f64,
    /// ((x − L)/D̄, y/D̄, diameter/D̄) of each grain, by x.
    grains: Vec<Grain>,
}

/// The flow report of the run in `dir`, as text.
///
/// # Errors
/// When `outflow.csv` cannot be read, lacks its header or has a malformed complete line (named
/// by its number), or the events are not in step order: no event may be dropped silently.
pub fn flow_text(dir: &Path, opts: &FlowOptions) -> Result<String, String> {
    Ok(flow_reading(dir, opts)?.text())
}

/// The flow report of the run in `dir`, as one JSON object (the numbers of [`flow_text`], with
/// `null` where a value is unknown and the reason in a `…_error` field).
///
/// # Errors
/// As [`flow_text`].
pub fn flow_json(dir: &Path, opts: &FlowOptions) -> Result<String, String> {
    Ok(flow_reading(dir, opts)?.json())
}

fn flow_reading(dir: &Path, opts: &FlowOptions) -> Result<FlowReading, String> {
    let summary = std::fs::read_to_string(dir.join("summary.json")).ok();
    let finished = summary.is_some();
    let run = Run::new(
        dir.display().to_string(),
        dir.to_path_buf(),
        summary.as_deref().map(parse_flat_json).unwrap_or_default(),
    );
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
    let (f, seed, k) = match &config {
        Ok(c) => (
            c.force_ratio.to_string(),
            c.seed.to_string(),
            c.magnetic_refresh_interval.to_string(),
        ),
        Err(_) => (label("f"), label("seed"), "?".into()),
    };
    let events = run.outflow_events(!finished)?;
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
    let mut parts = Vec::new();
    if opts.parts > 1 && to > from {
        for p in 0..opts.parts {
            // In u128: (to − from)·p may not fit in 64 bits for a --to near u64::MAX.
            let split =
                |q: u64| from + ((to - from) as u128 * q as u128 / opts.parts as u128) as u64;
            let (lo, hi) = (split(p), split(p + 1));
            let part = starting_in(&chosen, lo, hi);
            parts.push((
                lo,
                hi,
                avalanche_flow_ratio(&part, FlowCount::Gaps).map_err(|e| e.to_string()),
            ));
        }
    }
    Ok(FlowReading {
        dir: dir.display().to_string(),
        f,
        set,
        seed,
        k,
        finished,
        steps: label("steps"),
        config_error: config.as_ref().err().map(|e| e.to_string()),
        from,
        to,
        from_words,
        avalanches: chosen.len(),
        avalanches_from_size_2: chosen.iter().filter(|a| a.size >= 2).count(),
        flow_a: average_avalanche_flow(&chosen, 2, u64::MAX)
            .map(|a| (a.flow_per_s, a.flow_std_error_per_s))
            .map_err(|e| e.to_string()),
        flow_b: avalanche_flow_ratio(&chosen, FlowCount::Gaps).map_err(|e| e.to_string()),
        flow_c: avalanche_flow_ratio(&chosen, FlowCount::Grains).map_err(|e| e.to_string()),
        parts,
        corner_width_d: opts.corner_width_d,
        corner: corner(&run, opts.corner_width_d),
    })
}

impl FlowReading {
    fn text(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{}: f = {}, set {}, seed {}, k = {}, {}",
            self.dir,
            self.f,
            self.set,
            self.seed,
            self.k,
            if self.finished {
                format!("finished ({} steps)", self.steps)
            } else {
                "not finished (its last avalanche is left out: it may still grow)".into()
            }
        );
        if let Some(e) = &self.config_error {
            let _ = writeln!(
                out,
                "  {e}: durations use the paper's time step of 5 µs, the corner is unknown"
            );
        }
        let _ = writeln!(
            out,
            "  avalanches starting in steps [{}, {}) ({}): {}, {} of size ≥ 2",
            self.from, self.to, self.from_words, self.avalanches, self.avalanches_from_size_2
        );
        match &self.flow_a {
            Ok((a, e)) => {
                let _ = writeln!(
                    out,
                    "  flow (A), inverse slope of ⟨τ⟩(s) over s ≥ 2: {a:.0} ± {e:.0} /s"
                );
            }
            Err(e) => {
                let _ = writeln!(out, "  flow (A): none ({e})");
            }
        }
        for (name, ratio, words) in [
            ("B", &self.flow_b, "Σ(s − 1)/Στ"),
            ("C", &self.flow_c, "Σs/Στ"),
        ] {
            let _ = writeln!(
                out,
                "  flow ({name}), {words} over s ≥ 2: {}",
                ratio_words(ratio)
            );
        }
        if !self.parts.is_empty() {
            let _ = writeln!(
                out,
                "  flow (B) in {} parts of equal step width:",
                self.parts.len()
            );
            for (lo, hi, ratio) in &self.parts {
                let _ = writeln!(out, "    [{lo}, {hi}): {}", ratio_words(ratio));
            }
        }
        match &self.corner {
            Ok(c) => {
                let _ = writeln!(
                    out,
                    "  outlet corner, frozen grains of {} within {} D̄ of the bottom's end \
                     ((x − L)/D̄, y/D̄, diameter/D̄; D̄ = {:.4} mm, L = {:.4} mm): {}",
                    c.source,
                    self.corner_width_d,
                    c.mean_diameter_m * 1e3,
                    c.bottom_length_m * 1e3,
                    c.grains.len()
                );
                for (x, y, dia) in &c.grains {
                    let _ = writeln!(out, "    {x:+.3} {y:+.3} {dia:.3}");
                }
            }
            Err(e) => {
                let _ = writeln!(out, "  outlet corner: unknown ({e})");
            }
        }
        out
    }

    fn json(&self) -> String {
        // A label read from the run ("?" when unknown) as a JSON number, or null.
        let number = |v: &str| match v.parse::<f64>() {
            Ok(x) => Json::Num(x),
            Err(_) => Json::Null,
        };
        // An integer label (seed, k, steps) as an exact JSON integer: a u64 seed need not fit
        // a float.
        let integer = |v: &str| v.parse::<u64>().map_or(Json::Null, Json::Int);
        let text = |v: &str| match v {
            "?" => Json::Null,
            v => Json::Str(v.to_string()),
        };
        let mut fields: Vec<(&str, String)> = vec![
            ("run", Json::Str(self.dir.clone()).render()),
            ("f", number(&self.f).render()),
            ("set", text(&self.set).render()),
            ("seed", integer(&self.seed).render()),
            ("magnetic_refresh_interval", integer(&self.k).render()),
            ("finished", Json::Bool(self.finished).render()),
            ("steps", integer(&self.steps).render()),
            (
                "config_error",
                self.config_error
                    .as_ref()
                    .map_or(Json::Null, |e| Json::Str(e.clone()))
                    .render(),
            ),
            ("from_step", Json::Int(self.from).render()),
            ("to_step", Json::Int(self.to).render()),
            ("from_reason", Json::Str(self.from_words.into()).render()),
            ("avalanches", Json::Int(self.avalanches as u64).render()),
            (
                "avalanches_from_size_2",
                Json::Int(self.avalanches_from_size_2 as u64).render(),
            ),
        ];
        let flow = |r: Result<(f64, f64), &String>| -> [String; 3] {
            match r {
                Ok((v, e)) => [
                    Json::Num(v).render(),
                    Json::Num(e).render(),
                    Json::Null.render(),
                ],
                Err(e) => [
                    Json::Null.render(),
                    Json::Null.render(),
                    Json::Str(e.clone()).render(),
                ],
            }
        };
        let ratio = |r: &Result<FlowRatio, String>| {
            flow(r.as_ref().map(|q| (q.flow_per_s, q.flow_std_error_per_s)))
        };
        for (names, values) in [
            (
                ["flow_a_per_s", "flow_a_err_per_s", "flow_a_error"],
                flow(self.flow_a.as_ref().copied()),
            ),
            (
                ["flow_b_per_s", "flow_b_err_per_s", "flow_b_error"],
                ratio(&self.flow_b),
            ),
            (
                ["flow_c_per_s", "flow_c_err_per_s", "flow_c_error"],
                ratio(&self.flow_c),
            ),
        ] {
            fields.extend(names.into_iter().zip(values));
        }
        for (name, r) in [
            ("flow_b_avalanches", &self.flow_b),
            ("flow_c_avalanches", &self.flow_c),
        ] {
            let used = r.as_ref().map_or(0, |q| q.avalanches_used) as u64;
            fields.push((name, Json::Int(used).render()));
        }
        let parts: Vec<String> = self
            .parts
            .iter()
            .map(|(lo, hi, r)| {
                let [v, e, why] = ratio(r);
                let used = r.as_ref().map_or(0, |q| q.avalanches_used) as u64;
                format!(
                    "{{\"from_step\": {lo}, \"to_step\": {hi}, \"flow_b_per_s\": {v}, \
                     \"flow_b_err_per_s\": {e}, \"avalanches\": {used}, \"flow_b_error\": {why}}}"
                )
            })
            .collect();
        fields.push(("parts", format!("[{}]", parts.join(", "))));
        fields.push(("corner_width_d", Json::Num(self.corner_width_d).render()));
        match &self.corner {
            Ok(c) => {
                let grains: Vec<String> = c
                    .grains
                    .iter()
                    .map(|(x, y, d)| {
                        format!(
                            "[{}, {}, {}]",
                            Json::Num(*x).render(),
                            Json::Num(*y).render(),
                            Json::Num(*d).render()
                        )
                    })
                    .collect();
                fields.push(("corner_source", Json::Str(c.source.clone()).render()));
                fields.push((
                    "corner_checkpoint_step",
                    c.checkpoint_step.map_or(Json::Null, Json::Int).render(),
                ));
                fields.push(("mean_diameter_m", Json::Num(c.mean_diameter_m).render()));
                fields.push(("bottom_length_m", Json::Num(c.bottom_length_m).render()));
                fields.push(("corner_grains_d", format!("[{}]", grains.join(", "))));
                fields.push(("corner_error", Json::Null.render()));
            }
            Err(e) => {
                fields.push(("corner_grains_d", Json::Null.render()));
                fields.push(("corner_error", Json::Str(e.clone()).render()));
            }
        }
        let body: Vec<String> = fields
            .iter()
            .map(|(k, v)| format!("  {}: {v}", json_string(k)))
            .collect();
        format!("{{\n{}\n}}", body.join(",\n"))
    }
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
fn ratio_words(r: &Result<FlowRatio, String>) -> String {
    match r {
        Ok(q) => format!(
            "{:.0} ± {:.0} /s ({} avalanches)",
            q.flow_per_s, q.flow_std_error_per_s, q.avalanches_used
        ),
        Err(e) => format!("none ({e})"),
    }
}

/// A grain's (x, y, diameter), in metres or in mean diameters.
type Grain = (f64, f64, f64);

/// The frozen grains of the run's last state within `width_d` mean diameters of the bottom's
/// end, by x, in mean diameters (see [`Corner`]). The last state is `final.txt`, or for a run
/// not finished its `checkpoint.bin` (the step it was written at is named).
fn corner(run: &Run, width_d: f64) -> Result<Corner, String> {
    let config = run.config()?;
    // (x, y, diameter) of the frozen grains, where they were read, and the checkpoint's step.
    let (grains, source, checkpoint_step): (Vec<Grain>, String, Option<u64>) =
        match run.final_state() {
            Ok(snap) => match &snap.frozen {
                Some(frozen) => (
                    snap.disks
                        .iter()
                        .zip(frozen)
                        .filter(|(_, &f)| f)
                        .map(|(g, _)| (g.x, g.y, 2.0 * g.radius))
                        .collect(),
                    "final.txt".into(),
                    None,
                ),
                None => return Err("final.txt has no frozen column".into()),
            },
            Err(e) if !run.dir.join("checkpoint.bin").exists() => return Err(e.clone()),
            Err(_) => {
                let w = crate::read_checkpoint_world(&run.dir.join("checkpoint.bin"))?;
                (
                    w.particles()
                        .iter()
                        .filter(|p| p.frozen)
                        .map(|p| (p.x, p.y, p.diameter))
                        .collect(),
                    format!("checkpoint.bin (step {})", w.step_count()),
                    Some(w.step_count()),
                )
            }
        };
    let (bottom, d) = (config.bottom_length(), config.mean_diameter());
    let mut grains: Vec<Grain> = grains
        .into_iter()
        .filter(|g| g.0 > bottom - width_d * d)
        .map(|(x, y, dia)| ((x - bottom) / d, y / d, dia / d))
        .collect();
    grains.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(Corner {
        source,
        checkpoint_step,
        mean_diameter_m: d,
        bottom_length_m: bottom,
        grains,
    })
}
