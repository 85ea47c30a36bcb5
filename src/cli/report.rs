//! `magpile report SWEEP_DIR --out DIR`: the paper's figures (SVG) and a markdown report that
//! puts each of the paper's numbers beside ours, from the run folders a sweep wrote.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use magpile::interactions::walls;
use magpile::measure::avalanches::{
    Avalanche, OutflowEvent, PAPER_GAP_THRESHOLD_STEPS, PAPER_TIME_STEP_S,
};
use magpile::measure::snapshot;
use magpile::measure::statistics::{
    avalanche_flow_ratio, collapse_durations, collapse_sizes, duration_distribution,
    duration_size_exponent, fit_stretched_exponential_histogram, mean_duration_per_size,
    size_distribution, DurationSizeExponent, FlowCount, FlowRatio, ScaledPoint, StatsError,
    StretchedExponentialFit,
};
use magpile::{Config, PaperSet};

use super::plot::{Plot, Series, COLORS};

/// One run of the sweep, with its configuration and final state read once.
pub struct Run {
    pub name: String,
    pub dir: PathBuf,
    pub values: BTreeMap<String, String>,
    /// The run's configuration from its `config.txt`, or why it could not be read.
    config: Result<Config, String>,
    /// The run's final state from its `final.txt`, or why it could not be read.
    final_state: Result<snapshot::Snapshot, String>,
}

impl Run {
    /// The run in `dir` with the values of its `summary.json`; reads its `config.txt` and
    /// `final.txt` (what cannot be read is kept as the reason, see [`Run::problems`]).
    pub fn new(name: String, dir: PathBuf, values: BTreeMap<String, String>) -> Run {
        let config_path = dir.join("config.txt");
        let config = std::fs::read_to_string(&config_path)
            .map_err(|e| format!("cannot read config.txt: {e}"))
            .and_then(|text| {
                Config::from_parameter_text(&text)
                    .map_err(|e| format!("config.txt: {}", e.message()))
            });
        let final_state = snapshot::read_snapshot(&dir.join("final.txt"))
            .map_err(|e| format!("final.txt: {}", e.message()));
        Run {
            name,
            dir,
            values,
            config,
            final_state,
        }
    }

    pub fn num(&self, k: &str) -> f64 {
        self.values
            .get(k)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    }
    pub fn text(&self, k: &str) -> String {
        self.values
            .get(k)
            .map(|v| v.trim_matches('"').to_string())
            .unwrap_or_default()
    }

    /// What of the run could not be read (its `config.txt`, its `final.txt`), with the reason:
    /// the report lists these in a warning, and shows the values that need them as unknown.
    pub fn problems(&self) -> Vec<String> {
        [
            &self.config.as_ref().err(),
            &self.final_state.as_ref().err(),
        ]
        .into_iter()
        .flatten()
        .map(|e| e.to_string())
        .collect()
    }

    /// The run's configuration from its `config.txt`, or why it could not be read.
    pub fn config(&self) -> Result<&Config, &String> {
        self.config.as_ref()
    }

    /// The run's final state from its `final.txt`, or why it could not be read.
    pub fn final_state(&self) -> Result<&snapshot::Snapshot, &String> {
        self.final_state.as_ref()
    }

    /// The bottom's length L (m), from `config.txt` (NaN when it cannot be read).
    fn bottom_length_m(&self) -> f64 {
        self.config.as_ref().map_or(f64::NAN, |c| c.bottom_length())
    }

    /// The parameters in which the run's configuration differs from the paper's model for its
    /// set and f, other than the seed, the insertions and k (the runs table shows those), as
    /// `name = value` joined by ", "; empty when there are none, "?" when `config.txt` cannot
    /// be read.
    pub fn other_parameters(&self) -> String {
        let Ok(c) = &self.config else {
            return "?".into();
        };
        let set = match self.text("set").as_str() {
            "b" => PaperSet::B,
            "c" => PaperSet::C,
            _ => PaperSet::A,
        };
        let paper = Config {
            seed: c.seed,
            insertion_count: c.insertion_count,
            magnetic_refresh_interval: c.magnetic_refresh_interval,
            ..Config::paper(set, c.force_ratio)
        };
        c.parameters()
            .into_iter()
            .zip(paper.parameters())
            .filter(|((_, v), (_, p))| v != p)
            .map(|((k, v), _)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The frozen grains of the final state that lie more than their radius from the bottom's
    /// segment. A grain freezes where it first touches the segment and never moves again, so
    /// there are none, unless the run was made before the sticky-bottom fix of 2026-12-17,
    /// which froze any grain with y < R over 0 ≤ x ≤ L, also far under the segment (magnetic
    /// chains hanging from the bottom's right corner). 0 when `final.txt` cannot be read or
    /// has no `frozen` column, or `config.txt` cannot be read.
    pub fn frozen_off_the_bottom(&self) -> usize {
        let (Ok(snap), Ok(config)) = (&self.final_state, &self.config) else {
            return 0;
        };
        let Some(frozen) = &snap.frozen else {
            return 0;
        };
        let bottom = config.bottom_length();
        // The engine's own test, with a relative slack of 1e-9 on the radius for the decimal
        // round trip of the snapshot.
        snap.disks
            .iter()
            .zip(frozen)
            .filter(|(d, &f)| {
                f && !walls::touches_bottom(d.x, d.y, d.radius * (1.0 + 1e-9), bottom)
            })
            .count()
    }

    /// The final state's shape: (height of the highest grain's top over the bottom's length,
    /// the grains' area over the triangle ½·L·H under the line from the top at the wall to the
    /// bottom's end). NaN when `final.txt` or `config.txt` cannot be read.
    pub fn shape(&self) -> (f64, f64) {
        let bottom = self.bottom_length_m();
        let Ok(snap) = &self.final_state else {
            return (f64::NAN, f64::NAN);
        };
        let top = snap
            .disks
            .iter()
            .fold(f64::NAN, |top, d| top.max(d.y + d.radius));
        let area: f64 = snap
            .disks
            .iter()
            .map(|d| std::f64::consts::PI * d.radius * d.radius)
            .sum();
        (top / bottom, area / (0.5 * bottom * top))
    }

    /// Whether the final state is a heap: its grains fill at least half of the triangle under
    /// the line from its top at the wall to the bottom's end. Heaps, steep or not, fill it
    /// (0.86–1.04 in our runs: the packing fraction, plus the grains above the line); a tower
    /// standing at the wall (set (c) at f = 12: 0.12, see `runs/README.md`) does not, and its
    /// surface fit is not an angle of repose. Runs without a readable final state count as
    /// heaps (the report warns about them).
    pub fn is_heap(&self) -> bool {
        let fill = self.shape().1;
        fill.is_nan() || fill >= 0.5
    }

    /// The steps of the outflow events of the steady state (`outflow.csv`), in order.
    ///
    /// # Errors
    /// If `outflow.csv` cannot be read, lacks its header, or has a malformed line (named by
    /// its number): a report must not silently drop events.
    pub fn steady_outflow_steps(&self) -> Result<Vec<u64>, String> {
        let start = self.num("steady_state_start_step");
        Ok(self
            .outflow_events(false)?
            .into_iter()
            .map(|e| e.step)
            .filter(|&step| start.is_finite() && step as f64 >= start)
            .collect())
    }

    /// Every outflow event of `outflow.csv`, in file order. `still_written`: the run may be
    /// writing the file now, so a last line without its newline is left out (it is an error
    /// otherwise, like any malformed line).
    ///
    /// # Errors
    /// When the file cannot be read, lacks its header, or a line is not `PARTICLE_ID,STEP`
    /// (named by its number).
    pub fn outflow_events(&self, still_written: bool) -> Result<Vec<OutflowEvent>, String> {
        let rows = self.csv_rows_of("outflow.csv", "particle_id,step", still_written)?;
        let mut events = Vec::with_capacity(rows.len());
        for (line, cells) in rows {
            let event = match cells.as_slice() {
                [id, step] => id.parse().ok().zip(step.parse().ok()),
                _ => None,
            }
            .map(|(particle_id, step)| OutflowEvent { particle_id, step })
            .ok_or_else(|| self.bad_line("outflow.csv", line, "not PARTICLE_ID,STEP"))?;
            events.push(event);
        }
        Ok(events)
    }

    /// The rows of the run's CSV file `name` after its header, which must be `header`, as
    /// (line number, cells).
    fn csv_rows(&self, name: &str, header: &str) -> Result<Vec<(usize, Vec<String>)>, String> {
        self.csv_rows_of(name, header, false)
    }

    /// As [`Run::csv_rows`]; with `drop_partial_tail`, a last line without its newline (being
    /// written) is left out.
    fn csv_rows_of(
        &self,
        name: &str,
        header: &str,
        drop_partial_tail: bool,
    ) -> Result<Vec<(usize, Vec<String>)>, String> {
        let path = self.dir.join(name);
        let mut text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        if drop_partial_tail && !text.ends_with('\n') {
            text.truncate(text.rfind('\n').map_or(0, |i| i + 1));
        }
        let mut lines = text.lines();
        if lines.next().map(str::trim) != Some(header) {
            return Err(format!(
                "{}: the first line is not the header `{header}`",
                path.display()
            ));
        }
        Ok(lines
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(k, l)| (k + 2, l.split(',').map(|c| c.trim().to_string()).collect()))
            .collect())
    }

    fn bad_line(&self, name: &str, line: usize, why: &str) -> String {
        format!("{}:{line}: {why}", self.dir.join(name).display())
    }

    /// The run's time step (s), from `config.txt` (the paper's 5 µs when it cannot be read).
    pub fn time_step_s(&self) -> f64 {
        self.config
            .as_ref()
            .map_or(PAPER_TIME_STEP_S, |c| c.time_step)
    }

    /// The avalanches that started in the steady state (`avalanches.csv`).
    ///
    /// # Errors
    /// As [`Run::steady_outflow_steps`], for `avalanches.csv`.
    pub fn steady_avalanches(&self) -> Result<Vec<Avalanche>, String> {
        let start = self.num("steady_state_start_step");
        let rows = self.csv_rows(
            "avalanches.csv",
            "start_step,end_step,size,duration_steps,duration_s",
        )?;
        let mut out = Vec::with_capacity(rows.len());
        for (line, c) in rows {
            let parsed = match c.as_slice() {
                [start_step, end_step, size, duration_steps, duration_s] => (|| {
                    Some(Avalanche {
                        start_step: start_step.parse().ok()?,
                        end_step: end_step.parse().ok()?,
                        size: size.parse().ok()?,
                        duration_steps: duration_steps.parse().ok()?,
                        duration_s: duration_s.parse().ok()?,
                    })
                })(),
                _ => None,
            };
            let a = parsed.ok_or_else(|| {
                self.bad_line(
                    "avalanches.csv",
                    line,
                    "not START_STEP,END_STEP,SIZE,DURATION_STEPS,DURATION_S",
                )
            })?;
            if start.is_finite() && a.start_step as f64 >= start {
                out.push(a);
            }
        }
        Ok(out)
    }
}

/// A flat JSON object of scalars (what `run` writes), as raw value strings.
pub fn parse_flat_json(text: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let line = line.trim().trim_end_matches(',');
        if let Some((k, v)) = line.split_once(':') {
            let k = k.trim().trim_matches('"');
            if !k.is_empty() && k != "{" {
                out.insert(k.to_string(), v.trim().to_string());
            }
        }
    }
    out
}

/// The runs (subfolders with a `summary.json`) of one sweep folder, by folder name.
fn load_runs(dir: &Path) -> Vec<Run> {
    let mut runs = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return runs;
    };
    for e in entries.flatten() {
        let p = e.path();
        if let Ok(text) = std::fs::read_to_string(p.join("summary.json")) {
            runs.push(Run::new(
                e.file_name().to_string_lossy().into_owned(),
                p,
                parse_flat_json(&text),
            ));
        }
    }
    // By name, so that which of two names of one run is kept does not depend on the order
    // the file system lists them in.
    runs.sort_by(|a, b| a.name.cmp(&b.name));
    runs
}

/// Slope of ⟨τ⟩(s) halfway from s ∝ τ (slope 1) to s ∝ τ² (slope ½).
const HALFWAY_SLOPE: f64 = 0.75;

/// Where a piecewise-linear curve through (f, value) points (ascending f) first falls through
/// `level`: the interpolated f and the two bracketing f.
fn first_crossing(points: &[(f64, f64)], level: f64) -> Option<(f64, (f64, f64))> {
    points.windows(2).find_map(|w| {
        let ((f1, s1), (f2, s2)) = (w[0], w[1]);
        (s1 >= level && s2 < level).then(|| (f1 + (f2 - f1) * (s1 - level) / (s1 - s2), (f1, f2)))
    })
}

/// A window of avalanche sizes over which the slope of ⟨τ⟩(s) is fitted: lo ≤ s < hi, in
/// particles, or in units of the f's characteristic size x0 (the size fit's) when `scaled`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct DurationWindow {
    /// Lower bound, included (particles, or x0 when `scaled`).
    lo: f64,
    /// Upper bound, excluded (particles, or x0 when `scaled`).
    hi: f64,
    scaled: bool,
    /// Whether the comparison table reads f_c from this window's slopes.
    reads_f_c: bool,
    label: &'static str,
    /// Why the window is looked at, for the report.
    reason: &'static str,
}

/// The windows of the report's table of ⟨τ⟩(s) slopes; the first is the whole range (the
/// slope the main readings use).
const DURATION_WINDOWS: [DurationWindow; 5] = [
    DurationWindow {
        lo: 2.0,
        hi: f64::INFINITY,
        scaled: false,
        reads_f_c: true,
        label: "s ≥ 2",
        reason: "every avalanche with a duration",
    },
    DurationWindow {
        lo: 2.0,
        hi: 10.0,
        scaled: false,
        reads_f_c: false,
        label: "2 ≤ s < 10",
        reason: "the smallest avalanches, whose durations are a few waiting times below the gap \
                 threshold each rather than a flow",
    },
    DurationWindow {
        lo: 10.0,
        hi: f64::INFINITY,
        scaled: false,
        reads_f_c: true,
        label: "s ≥ 10",
        reason: "without them",
    },
    DurationWindow {
        lo: 0.1,
        hi: 1.0,
        scaled: true,
        reads_f_c: true,
        label: "0.1·x0 ≤ s < x0",
        reason: "the bulk of the size distribution, below its characteristic size",
    },
    DurationWindow {
        lo: 1.0,
        hi: f64::INFINITY,
        scaled: true,
        reads_f_c: false,
        label: "s ≥ x0",
        reason: "the sizes above it, few at every f",
    },
];

impl DurationWindow {
    /// The window's sizes [lo, hi) (particles), given the characteristic size `x0`
    /// (particles). A scaled window is empty (NaN bounds) when x0 is unknown or the window
    /// would start below one particle: then x0 is no size of that f's avalanches (at f = 0 it
    /// is 0.08) and the window would hold the smallest avalanches only.
    fn bounds(self, x0: f64) -> (f64, f64) {
        if self.scaled {
            if x0.is_finite() && self.lo * x0 >= 1.0 {
                (self.lo * x0, self.hi * x0)
            } else {
                (f64::NAN, f64::NAN)
            }
        } else {
            (self.lo, self.hi)
        }
    }

    /// The slope of ⟨τ⟩(s) over the avalanches in the window (`duration_size_exponent`), with
    /// how many of them have size ≥ 2.
    fn slope(
        self,
        avalanches: &[Avalanche],
        x0: f64,
    ) -> Result<(DurationSizeExponent, usize), StatsError> {
        let (lo, hi) = self.bounds(x0);
        let inside: Vec<Avalanche> = avalanches
            .iter()
            .copied()
            .filter(|a| a.size as f64 >= lo && (a.size as f64) < hi)
            .collect();
        let exponent = duration_size_exponent(&inside)?;
        Ok((exponent, inside.iter().filter(|a| a.size >= 2).count()))
    }
}

/// The scales of one f's avalanches: means over the avalanches, and the fits' x0; each (value,
/// standard error), NaN when unknown.
#[derive(Clone, Copy, Debug)]
struct Scales {
    /// The interparticle force ratio (dimensionless).
    f: f64,
    /// Mean size over all avalanches (particles).
    mean_size: (f64, f64),
    /// Mean duration over the avalanches with τ > 0 (s).
    mean_duration_s: (f64, f64),
    /// x0 of the size fit (particles) and of the duration fit over τ > 0 (s).
    size_x0: (f64, f64),
    duration_x0_s: (f64, f64),
}

impl Scales {
    fn of(
        f: f64,
        avalanches: &[Avalanche],
        size_fit: Option<&StretchedExponentialFit>,
        duration_fit: Option<&StretchedExponentialFit>,
    ) -> Scales {
        let sizes: Vec<f64> = avalanches.iter().map(|a| a.size as f64).collect();
        let durations: Vec<f64> = avalanches
            .iter()
            .map(|a| a.duration_s)
            .filter(|&t| t > 0.0)
            .collect();
        let x0 = |fit: Option<&StretchedExponentialFit>| {
            fit.filter(|x| gamma_is_determined(x))
                .map_or((f64::NAN, f64::NAN), |x| (x.x0, x.x0_error))
        };
        Scales {
            f,
            mean_size: mean_with_error(&sizes),
            mean_duration_s: mean_with_error(&durations),
            size_x0: x0(size_fit),
            duration_x0_s: x0(duration_fit),
        }
    }
}

/// The exponent a of a scale ∝ f^a over the f in (lo, hi]: a weighted line through (ln f,
/// ln scale) with errors (scale error)/scale, scaled by √(χ²/dof) (`weighted_line`), and the
/// f used; `None` below two f.
fn scale_exponent(
    scales: &[Scales],
    (lo, hi): (f64, f64),
    pick: impl Fn(&Scales) -> (f64, f64),
) -> Option<(f64, f64, Vec<f64>)> {
    let pts: Vec<(f64, (f64, f64))> = scales
        .iter()
        .filter(|s| s.f > lo && s.f <= hi)
        .map(|s| (s.f, pick(s)))
        .filter(|(_, (v, e))| v.is_finite() && *v > 0.0 && e.is_finite() && *e > 0.0)
        .collect();
    let logs: Vec<(f64, f64, f64)> = pts
        .iter()
        .map(|&(f, (v, e))| (f.ln(), v.ln(), e / v))
        .collect();
    let (_, slope, error, _) = weighted_line(&logs)?;
    Some((slope, error, pts.iter().map(|p| p.0).collect()))
}

/// The comparison rows for how the avalanches' scales grow with f: the paper's sizes collapse
/// as P(s, f) = f⁻¹Q(s/f) for 1 < f < 7 (a characteristic size linear in f, so with a flow
/// linear in f a duration "in leading order independent of f"), and its durations as P(τ, f)
/// = f^−½ Q(τ/f^½) for 7 < f < 25 (with sizes again ∝ f). The exponent is read from the mean
/// (the collapse makes every moment scale alike) and, beside it, from the fits' x0.
fn scale_exponent_rows(scales: &[Scales]) -> String {
    let mut md = String::new();
    // The granular range as the figures take it (1 < f < 7) and the correlated one up to
    // f = 25, which Fig. 7's collapse here includes.
    let granular = (1.0, 7.0 - 1e-9);
    let correlated = (7.0, 25.0 + 1e-9);
    // The paper's range read strictly, without f = 25.
    let correlated_strict = (7.0, 25.0 - 1e-9);
    /// One row: what is scaled, over which f, the paper's exponent (words, value), and the
    /// scale read from the mean and from the fit.
    struct Row {
        quantity: &'static str,
        range: (f64, f64),
        paper: &'static str,
        target: f64,
        mean: fn(&Scales) -> (f64, f64),
        x0: fn(&Scales) -> (f64, f64),
    }
    let rows = [
        Row {
            quantity: "size scale ∝ f^a, 1 < f < 7",
            range: granular,
            paper: "a = 1 (P(s, f) = f⁻¹Q(s/f): a characteristic size linear in f)",
            target: 1.0,
            mean: |s| s.mean_size,
            x0: |s| s.size_x0,
        },
        Row {
            quantity: "duration scale ∝ f^a, 1 < f < 7",
            range: granular,
            paper: "a = 0 (\"in leading order independent of f\")",
            target: 0.0,
            mean: |s| s.mean_duration_s,
            x0: |s| s.duration_x0_s,
        },
        Row {
            quantity: "duration scale ∝ f^a, 7 < f ≤ 25",
            range: correlated,
            paper: "a = ½ (P(τ, f) = f^−½ Q(τ/f^½))",
            target: 0.5,
            mean: |s| s.mean_duration_s,
            x0: |s| s.duration_x0_s,
        },
        Row {
            quantity: "duration scale ∝ f^a, 7 < f < 25",
            range: correlated_strict,
            paper: "a = ½ (P(τ, f) = f^−½ Q(τ/f^½))",
            target: 0.5,
            mean: |s| s.mean_duration_s,
            x0: |s| s.duration_x0_s,
        },
        Row {
            quantity: "size scale ∝ f^a, 7 < f ≤ 25",
            range: correlated,
            paper: "a = 1 (\"a mean characteristic avalanche size … proportional to f\")",
            target: 1.0,
            mean: |s| s.mean_size,
            x0: |s| s.size_x0,
        },
        Row {
            quantity: "size scale ∝ f^a, 7 < f < 25",
            range: correlated_strict,
            paper: "a = 1 (\"a mean characteristic avalanche size … proportional to f\")",
            target: 1.0,
            mean: |s| s.mean_size,
            x0: |s| s.size_x0,
        },
    ];
    for Row {
        quantity,
        range,
        paper,
        target,
        mean,
        x0,
    } in rows
    {
        let Some((a, e, fs)) = scale_exponent(scales, range, mean) else {
            let _ = writeln!(
                md,
                "| {quantity} | {paper} | n/a (fewer than two f) | n/a |"
            );
            continue;
        };
        let list = |fs: &[f64]| {
            fs.iter()
                .map(|f| format!("{f}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (fit_words, fit_verdict) = match scale_exponent(scales, range, x0) {
            Some((b, be, bfs)) => (
                format!("{} from the fits' x0 over f = {}", pm(b, be, 2), list(&bfs)),
                verdict(b, be, target, bfs.len()),
            ),
            None => ("the fits' x0: n/a".to_string(), "n/a".to_string()),
        };
        let _ = writeln!(
            md,
            "| {quantity} | {paper} | {} from the mean over f = {}; {fit_words} | mean: {}; x0: {fit_verdict} |",
            pm(a, e, 2),
            list(&fs),
            verdict(a, e, target, fs.len())
        );
    }
    md
}

/// The smallest avalanche whose shape in time the report reads (particles): below it a share
/// of a few inner grains is too coarse to say much.
const SHAPE_MIN_SIZE: u64 = 10;

/// The outflow events (steps) of avalanche `a` among a run's events `steps` (in step order):
/// those from its first step to its last.
///
/// # Errors
/// When their number is not the avalanche's size: `avalanches.csv` and `outflow.csv` do not
/// belong together.
fn avalanche_events<'a>(steps: &'a [u64], a: &Avalanche) -> Result<&'a [u64], String> {
    let lo = steps.partition_point(|&t| t < a.start_step);
    let hi = steps.partition_point(|&t| t <= a.end_step);
    if (hi - lo) as u64 != a.size {
        return Err(format!(
            "the avalanche starting at step {} has {} grains in avalanches.csv but {} outflow \
             events in outflow.csv",
            a.start_step,
            a.size,
            hi - lo
        ));
    }
    Ok(&steps[lo..hi])
}

/// The share of an avalanche's inner outflow events (all but the first and the last) that come
/// before the middle of its duration, an event at the middle counting half: 0.5 for a steady
/// outflow (any profile symmetric in time), below 0.5 for one that speeds up. `steps` are the
/// avalanche's events (steps), in order; `None` for fewer than three events or no duration.
fn first_half_share(steps: &[u64]) -> Option<f64> {
    let (&first, &last) = (steps.first()?, steps.last()?);
    if steps.len() < 3 || last == first {
        return None;
    }
    let inner = &steps[1..steps.len() - 1];
    // In doubled steps (u128: no overflow), so the middle is an integer.
    let middle = first as u128 + last as u128;
    let count: f64 = inner
        .iter()
        .map(|&t| match (2 * t as u128).cmp(&middle) {
            std::cmp::Ordering::Less => 1.0,
            std::cmp::Ordering::Equal => 0.5,
            std::cmp::Ordering::Greater => 0.0,
        })
        .sum();
    Some(count / inner.len() as f64)
}

/// Band edges of s/x0 for the table of flow (B) by avalanche size (dimensionless).
const FLOW_BANDS_X0: [f64; 6] = [0.1, 0.2, 0.5, 1.0, 2.0, 5.0];

/// Flow (B), Σ(s − 1)/Στ, of the avalanches of size ≥ 2 with lo ≤ s/x0 < hi (`x0` in
/// particles, `lo` and `hi` dimensionless).
fn flow_in_band(
    avalanches: &[Avalanche],
    x0: f64,
    lo: f64,
    hi: f64,
) -> Result<FlowRatio, StatsError> {
    let inside: Vec<Avalanche> = avalanches
        .iter()
        .copied()
        .filter(|a| {
            let r = a.size as f64 / x0;
            a.size >= 2 && r >= lo && r < hi
        })
        .collect();
    avalanche_flow_ratio(&inside, FlowCount::Gaps)
}

/// The f at which the log-log slope of ⟨τ⟩(s) (per f, ascending: (f, slope, its error)) first
/// falls through 0.75, halfway from s ∝ τ (slope 1) to s ∝ τ² (slope ½), linearly interpolated
/// between the two bracketing f, with the range where the slope's ±1σ band crosses it (the
/// lower band crosses first), which it also returns; or why there is none.
fn transition_by_slope(slopes: &[(f64, f64, f64)]) -> (String, Option<(f64, f64)>) {
    let band = |sign: f64| -> Vec<(f64, f64)> {
        slopes
            .iter()
            .map(|&(f, v, e)| (f, v + sign * if e.is_finite() { e } else { 0.0 }))
            .collect()
    };
    if let Some((fc, (f1, f2))) = first_crossing(&band(0.0), HALFWAY_SLOPE) {
        let s_at = |f: f64| slopes.iter().find(|p| p.0 == f).map_or(f64::NAN, |p| p.1);
        // The ±1σ range (the lower band crosses first); a band that does not cross within the
        // runs extends it beyond their ends.
        let lo = first_crossing(&band(-1.0), HALFWAY_SLOPE).map(|c| c.0);
        let hi = first_crossing(&band(1.0), HALFWAY_SLOPE).map(|c| c.0);
        let words = |v: Option<f64>, beyond: &str| v.map_or(beyond.into(), |v| format!("{v:.1}"));
        return (
            format!(
                "≈ {fc:.1} (±1σ of the slopes: {}–{}): the slope falls through 0.75 (halfway \
                 from s ∝ τ to s ∝ τ²) between f = {f1} ({:.2}) and f = {f2} ({:.2}), linear \
                 interpolation",
                words(lo, "below the smallest f run"),
                words(hi, "above the largest f run"),
                s_at(f1),
                s_at(f2)
            ),
            Some((lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY))),
        );
    }
    let text = match (slopes.first(), slopes.last()) {
        (Some(&(_, first, _)), Some(&(f_last, last, _))) if last >= HALFWAY_SLOPE => format!(
            "above the largest f run: the slope never falls through 0.75 (halfway from s ∝ τ to \
             s ∝ τ²); it goes from {first:.2} to {last:.2} at f = {f_last}"
        ),
        (Some(&(f0, first, _)), _) if first < HALFWAY_SLOPE => {
            format!("below the smallest f run: the slope is already {first:.2} at f = {f0}")
        }
        _ => "n/a (no slope)".into(),
    };
    (text, None)
}

/// Where s ∝ τ ends: the first f whose ⟨τ⟩(s) slope lies more than 3 combined σ below the
/// slope at the smallest f run (the granular regime's s ∝ τ), bracketed by the f before it; or
/// why there is none. (The paper's f_c separates s ∝ τ below from s ∝ τ² above; this reads it
/// as the end of the first, the halfway crossing as the middle of the change.)
fn transition_onset_by_slope(slopes: &[(f64, f64, f64)]) -> (String, Option<(f64, f64)>) {
    let Some(&(f0, s0, e0)) = slopes.first() else {
        return ("n/a (no slope)".into(), None);
    };
    let e0 = if e0.is_finite() { e0 } else { 0.0 };
    for w in slopes.windows(2) {
        let ((f1, s1, _), (f2, s2, e2)) = (w[0], w[1]);
        let e2 = if e2.is_finite() { e2 } else { 0.0 };
        let sigma = (e0 * e0 + e2 * e2).sqrt();
        if s2 < s0 - 3.0 * sigma {
            return (
                format!(
                    "between f = {f1} and {f2}: the slope {s2:.2} ± {e2:.2} at f = {f2} is the \
                     first more than 3σ below its {s0:.2} ± {e0:.2} at f = {f0} (at f = {f1}: \
                     {s1:.2})"
                ),
                Some((f1, f2)),
            );
        }
    }
    (
        format!(
            "above the largest f run: no slope lies 3σ below its {s0:.2} ± {e0:.2} at f = {f0}"
        ),
        None,
    )
}

/// The verdict on f_c ≈ 7 from the range (f1, f2) a reading puts it in (`within` says what the
/// range is, for the "yes"), or from the span of the runs when it gives none.
fn fc_verdict(range: Option<(f64, f64)>, f_span: (f64, f64), within: &str) -> String {
    match range {
        Some((f1, f2)) if f1 <= 7.0 && 7.0 <= f2 => format!("yes (f = 7 lies {within})"),
        Some(_) => "no".into(),
        None if f_span.0 <= 7.0 && 7.0 <= f_span.1 => "no".into(),
        None => "n/a (the runs do not span f = 7)".into(),
    }
}

/// Where the size distribution changes form: the largest drop of the stretched-exponential
/// γ between consecutive f (per f, ascending: (f, γ, error of γ)), if that drop exceeds twice
/// the two fits' combined error; n/a with fewer than two fits.
fn transition_by_size_gamma(gammas: &[(f64, f64, f64)]) -> (String, Option<(f64, f64)>) {
    let drop = gammas
        .windows(2)
        .map(|w| (w[0], w[1], w[0].1 - w[1].1))
        .max_by(|a, b| a.2.total_cmp(&b.2));
    match drop {
        Some(((f1, g1, e1), (f2, g2, e2), d)) if d > 2.0 * e1.hypot(e2) => (
            format!(
                "between f = {f1} and f = {f2}: the largest drop of the size fit's γ ({g1:.2} → \
                 {g2:.2}); a small γ means no characteristic size"
            ),
            Some((f1, f2)),
        ),
        Some(((f1, g1, e1), (f2, g2, e2), d)) if d > 0.0 => (
            format!(
                "n/a: the size fit's γ never drops by more than twice its error (largest drop \
                 {g1:.2} ± {e1:.2} → {g2:.2} ± {e2:.2}, between f = {f1} and f = {f2})"
            ),
            None,
        ),
        Some(_) => ("n/a: the size fit's γ never drops".into(), None),
        None => ("n/a (fewer than two size fits)".into(), None),
    }
}

/// The multiple-time-step setting compared with the exact mode by pile statistics
/// (`docs/multiple_time_step.md`): k = 10, at f = 2, 4 and 6 (paper length) and at f = 6 over
/// 2000 insertions; f = 6 is the largest compared f, whose held-force error is the budget.
const MTS_COMPARED_K: f64 = 10.0;
const MTS_COMPARED_F: f64 = 6.0;

/// The note on runs that hold their magnetic forces (k > 1 at f > 0).
///
/// At the compared setting (k = 10, f = 6) the 2000-insertion test (four seeds per mode) found the
/// angle, roughness and flow within two combined errors. At paper length (`runs/exact-v3/`: two
/// exact seeds at f = 6, one at f = 2 and at f = 4, beside two or three k = 10 seeds each) the
/// angle and roughness differ by no more than the seeds do; the flows differ either way (the
/// exact runs 12 % above the k = 10 runs at f = 6, below or at them at f = 2 and 4), and one pile
/// run in both modes gives the same flow in both (`runs/mode_vs_pile/`), so that is the piles'
/// difference, not the mode's. The note says so for every held run, because the runs' own flow
/// errors leave that spread out.
///
/// Above f = 6: a held force's error in units of the grain's weight is proportional to f and to
/// the RMS age of the held force, √((k − 1)(2k − 1)/6) steps (`runs/mts_force_error/`: 4.1 times
/// larger at f = 25 than at f = 6 for the same k; k = 2, 3, 4, 5, 10 in that ratio). Below k = 10
/// that age grows more slowly than k, so k·f ≤ 60 is enough for an error no larger than the
/// compared setting's; above it, the error is larger by about k·f/60. Neither kind of run was
/// itself compared with the exact mode.
fn mts_note(runs: &[Run]) -> Option<String> {
    let budget = MTS_COMPARED_K * MTS_COMPARED_F;
    let (mut held, mut within, mut beyond) = (0, Vec::new(), Vec::new());
    for r in runs {
        let (f, k) = (r.num("f"), r.num("magnetic_refresh_interval"));
        if !(f > 0.0 && k > 1.0) {
            continue;
        }
        held += 1;
        if f <= MTS_COMPARED_F {
            continue;
        }
        if k * f <= budget {
            within.push(format!("{} (k = {k})", r.name));
        } else {
            beyond.push(format!("{} (k = {k}, {:.1}×)", r.name, k * f / budget));
        }
    }
    if held == 0 {
        return None;
    }
    let mut note = format!(
        "**Note:** {held} of {} runs use the multiple-time-step mode (magnetic forces held for k \
         steps). It was compared with the exact mode with k = {MTS_COMPARED_K} only, at f ≤ \
         {MTS_COMPARED_F} (`docs/multiple_time_step.md`). Over 2000 insertions at f = 6 (four \
         seeds per mode) the angle, roughness and flow agreed within 2σ. At paper length \
         (`runs/exact-v3/`: exact runs at f = 2, 4 and 6 beside k = 10 seeds of the same f) the \
         angle and roughness differ by no more than the seeds do; the avalanche flows differ \
         either way (at f = 6 the k = 10 runs' was 12 % below the exact runs', 9 combined σ; at \
         f = 2 and 4 the exact runs' lay below or at the k = 10 seeds'), and one pile run in both \
         modes gives the same flow in both (`runs/mode_vs_pile/`): the difference is the piles', which keep \
         their flow for a whole run, so **a run's flow varies from pile to pile by more than its \
         error bar says**. A held force's \
         error, in units of the grain's weight, is proportional to f and grows with k, more \
         slowly than k below k = 10 (`runs/mts_force_error/`).",
        runs.len()
    );
    if !within.is_empty() {
        let _ = write!(
            note,
            " {} of {} runs hold them at f > {MTS_COMPARED_F} with k·f ≤ {budget}, an error no \
             larger than the compared setting's, but were not compared with the exact mode \
             themselves: {}.",
            within.len(),
            runs.len(),
            within.join(", ")
        );
    }
    if !beyond.is_empty() {
        let _ = write!(
            note,
            " {} of {} runs hold them with k·f > {budget}, an error larger than the compared \
             setting's by about the factor given (at f = 25, k = 10, one paper-length run per mode \
             differed by 2.0, 2.1 and 4.4 combined σ in angle, roughness and flow): {}.",
            beyond.len(),
            runs.len(),
            beyond.join(", ")
        );
    }
    Some(note)
}

/// Poisson deviance per degree of freedom above which a fitted form is said not to fit: for a
/// true model the deviance of ~10 well-filled bins is distributed like χ² with 10 degrees of
/// freedom, which exceeds 2 × 10 with probability 0.03.
const FORM_REJECTED_ABOVE: f64 = 2.0;

/// The verdict of one of our values `v ± e` against the paper's `target`: within 2σ or not.
/// `points` is how many f the value rests on: a line through two points has no scatter, so its
/// errors come from the runs' own error bars alone, which `weighted_line` cannot scale up by χ²
/// as it does for three or more.
fn verdict(v: f64, e: f64, target: f64, points: usize) -> String {
    let word = if !v.is_finite() {
        "n/a"
    } else if (v - target).abs() <= 2.0 * e.max(1e-12) {
        "yes (within 2σ)"
    } else {
        "no"
    };
    if points == 2 {
        format!("{word}; two f only, so the error is not checked against any scatter")
    } else {
        word.to_string()
    }
}

/// A fitted line's intercept and slope, each beside the paper's value: (label, paper value,
/// digits) per row.
fn line_rows(
    md: &mut String,
    points: &[(f64, f64, f64)],
    at_zero: (&str, f64, usize),
    slope_row: (&str, f64, usize),
) {
    if let Some((v0, slope, se, e0)) = weighted_line(points) {
        for ((label, paper, digits), (v, e)) in [(at_zero, (v0, e0)), (slope_row, (slope, se))] {
            let _ = writeln!(
                md,
                "| {label} | ≈ {paper} | {} | {} |",
                pm(v, e, digits),
                verdict(v, e, paper, points.len())
            );
        }
    }
}

/// The report's rows for the roughness of one set against the paper's "at zero magnetization
/// the average surface roughness is about 0.7 particle diameters, and in all cases increases by
/// approximately 0.12 particle diameters per unit change of" f. `rough` is (f, mean, error) per
/// f, as [`by_f`] gives it; `seeds_at_zero` how many runs make its f = 0 point.
fn roughness_rows(set: &str, rough: &[(f64, f64, f64)], seeds_at_zero: usize) -> String {
    let mut md = String::new();
    // The paper gives the roughness at f = 0 as a measured value ("at zero magnetization
    // the average surface roughness is about 0.7"), so the f = 0 point itself (the mean of
    // its seeds) is compared with it; the line's intercept follows, as a diagnostic of how
    // straight the roughness rises.
    if let Some(&(f, v, e)) = rough.first() {
        if f == 0.0 {
            let _ = writeln!(
                md,
                "| roughness at f = 0, set ({set}), measured (D) | ≈ 0.7 | {} | {} |",
                pm(v, e, 3),
                verdict(v, e, 0.7, 1) // one point, not a line
                    + if seeds_at_zero == 1 {
                        "; one seed, so the error is its within-run one, smaller than the \
                         seeds' scatter"
                    } else {
                        ""
                    }
            );
        }
    }
    line_rows(
        &mut md,
        rough,
        (
            &format!("roughness at f = 0 from the fit, set ({set}) (D; a diagnostic)"),
            0.7,
            3,
        ),
        (
            &format!("roughness slope, set ({set}) (D per unit f)"),
            0.12,
            4,
        ),
    );
    // Whether the line is straight down to f = 0: the slope of the magnetic points alone.
    let magnetic: Vec<(f64, f64, f64)> = rough.iter().copied().filter(|p| p.0 > 0.0).collect();
    if magnetic.len() >= 3 && magnetic.len() < rough.len() {
        if let Some((r0, slope, se, r0e)) = weighted_line(&magnetic) {
            let _ = writeln!(
                md,
                "| roughness slope over f > 0 only, set ({set}) (D per unit f; a diagnostic; its line meets f = 0 at {}) | ≈ 0.12 (over all f) | {} | {} |",
                pm(r0, r0e, 3),
                pm(slope, se, 4),
                verdict(slope, se, 0.12, magnetic.len())
            );
        }
    }
    // Whether the weights decide the slope: every f alike, errors from the residuals.
    if rough.len() >= 4 {
        if let Some((_, slope, se, _)) = unweighted_line(rough) {
            let _ = writeln!(
                md,
                "| roughness slope, set ({set}), every f weighted alike (D per unit f; a diagnostic, its error from the residuals) | ≈ 0.12 | {} | {} |",
                pm(slope, se, 4),
                verdict(slope, se, 0.12, rough.len())
            );
        }
    }
    md
}

/// The sums of a least-squares line through (x, y, σ) points, each weighted 1/σ² (every σ
/// finite and positive): the line and what its errors are made of.
struct LineSums {
    intercept: f64,
    slope: f64,
    /// Σw, Σw·x² and the determinant Σw·Σw·x² − (Σw·x)²: the slope's variance is Σw/det and
    /// the intercept's Σw·x²/det for errors σ that are right.
    sum_w: f64,
    sum_wxx: f64,
    det: f64,
    /// Σ((y − line)/σ)².
    chi2: f64,
}

fn line_sums(pts: &[(f64, f64, f64)]) -> Option<LineSums> {
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, e) in pts {
        let w = 1.0 / (e * e);
        s += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
    }
    let det = s * sxx - sx * sx;
    if det <= 0.0 {
        return None;
    }
    let slope = (s * sxy - sx * sy) / det;
    let intercept = (sxx * sy - sx * sxy) / det;
    let chi2 = pts
        .iter()
        .map(|&(x, y, e)| ((y - intercept - slope * x) / e).powi(2))
        .sum();
    Some(LineSums {
        intercept,
        slope,
        sum_w: s,
        sum_wxx: sxx,
        det,
        chi2,
    })
}

/// Weighted (1/σ²) least-squares line: (intercept, slope, slope error, intercept error).
/// Points without a finite positive error get the mean error.
fn weighted_line(points: &[(f64, f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    let pts: Vec<_> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let good: Vec<f64> = pts
        .iter()
        .map(|p| p.2)
        .filter(|e| e.is_finite() && *e > 0.0)
        .collect();
    let fallback = if good.is_empty() {
        1.0
    } else {
        good.iter().sum::<f64>() / good.len() as f64
    };
    let pts: Vec<_> = pts
        .iter()
        .map(|&(x, y, e)| {
            (
                x,
                y,
                if e.is_finite() && e > 0.0 {
                    e
                } else {
                    fallback
                },
            )
        })
        .collect();
    let fit = line_sums(&pts)?;
    // Scale the errors by the reduced chi² when the scatter exceeds the error bars.
    let dof = pts.len().saturating_sub(2).max(1) as f64;
    let scale = (fit.chi2 / dof).max(1.0).sqrt();
    Some((
        fit.intercept,
        fit.slope,
        (fit.sum_w / fit.det).sqrt() * scale,
        (fit.sum_wxx / fit.det).sqrt() * scale,
    ))
}

/// Ordinary least-squares line, every point weighted alike and the error bars ignored:
/// (intercept, slope, slope error, intercept error), the errors from the residuals' variance
/// RSS/(n − 2). A diagnostic beside [`weighted_line`]: when a single seed's within-run error
/// is smaller than the seeds' scatter, the weights trust the wrong points, and the residuals
/// about an unweighted line say how far the points really lie from straight. Needs at least
/// three points (one degree of freedom).
fn unweighted_line(points: &[(f64, f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    let pts: Vec<(f64, f64, f64)> = points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|p| (p.0, p.1, 1.0))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let fit = line_sums(&pts)?;
    // With σ = 1 for every point, χ² is the residual sum of squares.
    let residual_variance = fit.chi2 / (pts.len() as f64 - 2.0);
    Some((
        fit.intercept,
        fit.slope,
        (residual_variance * fit.sum_w / fit.det).sqrt(),
        (residual_variance * fit.sum_wxx / fit.det).sqrt(),
    ))
}

fn pm(v: f64, e: f64, digits: usize) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    if e.is_finite() {
        format!("{v:.digits$} ± {e:.digits$}")
    } else {
        format!("{v:.digits$}")
    }
}

/// `pm` with `digits` decimals for a value of ordinary size, and in scientific notation with
/// three significant digits when |v| < 0.01 (a stretched-exponential scale x0 can be 1e-6
/// when γ is small; fixed decimals would print it as "0.000 ± 0.000").
fn pm_scale(v: f64, e: f64, digits: usize) -> String {
    if v.is_finite() && v != 0.0 && v.abs() < 0.01 {
        if e.is_finite() {
            format!("{v:.2e} ± {e:.2e}")
        } else {
            format!("{v:.2e}")
        }
    } else {
        pm(v, e, digits)
    }
}

/// Whether a stretched-exponential fit determines its γ: an error that is finite and no larger
/// than γ itself. A histogram of few avalanches that drops like a step drives γ up without
/// bound (f = 25 of set (a), 155 avalanches: γ = 136 with an error of 9·10⁹), and printing such
/// a γ with its error would look like a result.
fn gamma_is_determined(x: &StretchedExponentialFit) -> bool {
    x.gamma_error.is_finite() && x.gamma_error <= x.gamma.abs()
}

/// A fit's γ with its error, or "undetermined" and both values (see [`gamma_is_determined`]).
fn gamma_cell(x: &StretchedExponentialFit) -> String {
    if gamma_is_determined(x) {
        pm(x.gamma, x.gamma_error, 3)
    } else {
        format!(
            "undetermined (γ = {:.3}, error {:.1e})",
            x.gamma, x.gamma_error
        )
    }
}

/// A fit's scale x0 with its error, or "undetermined" when its γ is.
fn x0_cell(x: &StretchedExponentialFit, digits: usize) -> String {
    if gamma_is_determined(x) {
        pm_scale(x.x0, x.x0_error, digits)
    } else {
        "undetermined".into()
    }
}

fn write(path: PathBuf, text: &str) -> Result<(), String> {
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The key that groups runs of one f: f in thousandths, so that 6 and 6.000 000 1 meet.
fn f_key(f: f64) -> i64 {
    (f * 1000.0).round() as i64
}

/// The sample variance (n − 1) of `values` about their `mean`.
fn sample_variance(values: impl Iterator<Item = f64>, mean: f64, n: f64) -> f64 {
    values.map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
}

/// The mean of `values` and its standard error sd/√n (NaN for fewer than two values).
fn mean_with_error(values: &[f64]) -> (f64, f64) {
    if values.len() < 2 {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let m = values.iter().sum::<f64>() / n;
    (
        m,
        (sample_variance(values.iter().copied(), m, n) / n).sqrt(),
    )
}

/// Runs of one set, averaged over seeds per f: (f, mean, error of the mean) for `key`/`err`;
/// the error is the larger of the combined within-run errors and the seeds' sd/√n.
fn by_f(runs: &[&Run], key: &str, err: &str) -> Vec<(f64, f64, f64)> {
    by_f_with(runs, |r| (r.num(key), r.num(err)))
}

/// [`by_f`] for a per-run (value, error) that `value` computes.
fn by_f_with(runs: &[&Run], value: impl Fn(&Run) -> (f64, f64)) -> Vec<(f64, f64, f64)> {
    let mut groups: BTreeMap<i64, Vec<&Run>> = BTreeMap::new();
    for r in runs {
        groups.entry(f_key(r.num("f"))).or_default().push(r);
    }
    groups
        .into_iter()
        .filter_map(|(f, rs)| {
            let vals: Vec<(f64, f64)> = rs
                .iter()
                .map(|r| value(r))
                .filter(|v| v.0.is_finite())
                .collect();
            if vals.is_empty() {
                return None;
            }
            let n = vals.len() as f64;
            let values: Vec<f64> = vals.iter().map(|v| v.0).collect();
            let (mean, scatter) = match values[..] {
                [one] => (one, 0.0),
                _ => mean_with_error(&values),
            };
            // Independent seeds: the within-run errors combined, or the seeds' own scatter
            // (sd/√n) if that is larger. It usually is: a seed's pile keeps what it built early
            // (the grains frozen on the sticky bottom, and the static core under the flowing
            // layer) for the whole run, a quenched disorder that the within-run (block-averaged)
            // error cannot see. Two f = 0 seeds of set (a): 17.79 ± 0.11° and 20.10 ± 0.11°,
            // each steady over the whole run (seed 2's sixths: 19.84–20.59°).
            let within = (vals
                .iter()
                .map(|v| if v.1.is_finite() { v.1 * v.1 } else { 0.0 })
                .sum::<f64>())
            .sqrt()
                / n;
            Some((f as f64 / 1000.0, mean, within.max(scatter)))
        })
        .collect()
}

/// Where one f has several seeds: how far their values scatter against the errors each run
/// gives itself.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SeedScatter {
    /// The interparticle force ratio f (dimensionless).
    f: f64,
    /// Seeds at this f with a finite value.
    seeds: usize,
    /// The seeds' sample standard deviation (n − 1), in the value's unit.
    sd: f64,
    /// The mean of the seeds' within-run (block-averaged) errors, in the value's unit.
    mean_within_run_error: f64,
}

impl SeedScatter {
    /// sd over the mean within-run error: ≈ 1 when a run's own error bar covers the spread
    /// between seeds, much more than 1 when each seed keeps a structure of its own.
    fn ratio(&self) -> f64 {
        self.sd / self.mean_within_run_error
    }
}

/// The seeds' scatter per f, from (f, value, within-run error) of each run; only the f with at
/// least two finite values.
fn seed_scatter(values: &[(f64, f64, f64)]) -> Vec<SeedScatter> {
    let mut groups: BTreeMap<i64, Vec<(f64, f64)>> = BTreeMap::new();
    for &(f, v, e) in values {
        if v.is_finite() {
            groups.entry(f_key(f)).or_default().push((v, e));
        }
    }
    groups
        .into_iter()
        .filter(|(_, vs)| vs.len() >= 2)
        .map(|(f, vs)| {
            let n = vs.len() as f64;
            let mean = vs.iter().map(|v| v.0).sum::<f64>() / n;
            let var = sample_variance(vs.iter().map(|v| v.0), mean, n);
            let errors: Vec<f64> = vs.iter().map(|v| v.1).filter(|e| e.is_finite()).collect();
            SeedScatter {
                f: f as f64 / 1000.0,
                seeds: vs.len(),
                sd: var.sqrt(),
                mean_within_run_error: if errors.is_empty() {
                    f64::NAN
                } else {
                    errors.iter().sum::<f64>() / errors.len() as f64
                },
            }
        })
        .collect()
}

/// The runs of several sweep folders, by set, f, seed and name. The same run reached twice
/// (a folder given twice, or a symbolic link to a run of another given folder) counts once; two
/// different runs with one name are an error, since the report would show both under it.
pub fn load_runs_of(sweep_dirs: &[PathBuf]) -> Result<Vec<Run>, String> {
    let mut runs: Vec<Run> = Vec::new();
    let mut seen: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut real: Vec<PathBuf> = Vec::new();
    for dir in sweep_dirs {
        let found = load_runs(dir);
        if found.is_empty() {
            return Err(format!(
                "no run with a summary.json under {}",
                dir.display()
            ));
        }
        for run in found {
            let canonical = std::fs::canonicalize(&run.dir)
                .map_err(|e| format!("cannot resolve {}: {e}", run.dir.display()))?;
            if real.contains(&canonical) {
                continue;
            }
            if let Some(other) = seen.get(&run.name) {
                return Err(format!(
                    "two different runs are named {}: {} and {}; a report takes each run \
                     once (rename or leave out one of them)",
                    run.name,
                    other.display(),
                    run.dir.display()
                ));
            }
            seen.insert(run.name.clone(), run.dir.clone());
            real.push(canonical);
            runs.push(run);
        }
    }
    runs.sort_by(|a, b| {
        (a.text("set"), a.num("f"), a.num("seed"))
            .partial_cmp(&(b.text("set"), b.num("f"), b.num("seed")))
            .unwrap_or(std::cmp::Ordering::Equal)
            .then_with(|| a.name.cmp(&b.name))
    });
    Ok(runs)
}

pub fn report(sweep_dirs: &[PathBuf], out: &Path, command: &str) -> Result<(), String> {
    let runs = load_runs_of(sweep_dirs)?;
    let listed: Vec<String> = sweep_dirs
        .iter()
        .map(|d| format!("`{}`", d.display()))
        .collect();
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let sets: Vec<String> = {
        let mut s: Vec<String> = runs.iter().map(|r| r.text("set")).collect();
        s.dedup();
        s.sort();
        s.dedup();
        s
    };
    // The fits and figures use heaps only; towers are listed in the runs table and a warning.
    let of_set = |set: &str| {
        runs.iter()
            .filter(|r| r.text("set") == set && r.is_heap())
            .collect::<Vec<_>>()
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Reproducing Fazekas, Kertész & Wolf (2005): our numbers beside the paper's\n"
    );
    let _ = writeln!(
        md,
        "Generated by `{command}` from {} runs in {}.\n",
        runs.len(),
        listed.join(", ")
    );

    // Runs table.
    let _ = writeln!(md, "## The runs\n");
    let _ = writeln!(md, "k is the multiple-time-step interval (magnetic forces every k steps; 1 = the paper's model, and every run at f = 0, where there are no magnetic forces).\n");
    let _ = writeln!(md, "H/L is the final pile's top over the bottom's length; fill is its grains' area over the triangle ½·L·H. A heap fills that triangle (fill ≈ 1); a pile with fill below 0.5 is a tower standing at the wall, not a heap, and is left out of the fits and figures.\n");
    // Parameters off the paper's model (other than seed, insertions, k) get a column when any
    // run has one, so runs of other models are never pooled unnoticed.
    let others: Vec<String> = runs.iter().map(|r| r.other_parameters()).collect();
    let any_other = others.iter().any(|o| !o.is_empty());
    if any_other {
        let _ = writeln!(md, "\"Other parameters\" lists where a run's configuration differs from the paper's model for its set and f (besides seed, insertions and k).\n");
    }
    let _ = writeln!(
        md,
        "| run | f | set | seed | k | insertions | steady | particles | H/L, fill | angle (deg) | roughness (D) | avalanches | flow (1/s) | wall (s) | ns/particle-step |{}",
        if any_other { " other parameters |" } else { "" }
    );
    let _ = writeln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|{}",
        if any_other { "---|" } else { "" }
    );
    for (r, other) in runs.iter().zip(&others) {
        // Runs older than the multiple-time-step mode computed the dipoles every step.
        let k = r
            .values
            .get("magnetic_refresh_interval")
            .map_or("1", |v| v.as_str());
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.0} | {:.2}, {:.2}{} | {} | {} | {} | {} | {:.0} | {:.0} |{}",
            r.name,
            r.num("f"),
            r.text("set"),
            r.num("seed"),
            k,
            r.num("insertions"),
            r.text("steady_state_reached"),
            r.num("particles_mean"),
            r.shape().0,
            r.shape().1,
            if r.is_heap() { "" } else { " **tower**" },
            pm(
                r.num("angle_of_repose_deg"),
                r.num("angle_of_repose_err_deg"),
                2
            ),
            pm(r.num("roughness_d"), r.num("roughness_err_d"), 3),
            r.num("avalanche_count"),
            pm(
                r.num("avalanche_flow_per_s"),
                r.num("avalanche_flow_err_per_s"),
                0
            ),
            r.num("wall_seconds"),
            r.num("ns_per_particle_step"),
            if any_other {
                format!(" {} |", if other.is_empty() { "—" } else { other })
            } else {
                String::new()
            },
        );
    }
    // Runs of one f and set are pooled below; say so when their models differ.
    let mut mixed: Vec<String> = Vec::new();
    for (i, a) in runs.iter().enumerate() {
        for (j, b) in runs.iter().enumerate().skip(i + 1) {
            if a.num("f") == b.num("f") && a.text("set") == b.text("set") && others[i] != others[j]
            {
                mixed.push(format!("{} and {}", a.name, b.name));
            }
        }
    }
    if !mixed.is_empty() {
        let _ = writeln!(
            md,
            "\n**Warning:** runs of the same f and set with different parameters are pooled \
             below (make one report per model): {}.",
            mixed.join("; ")
        );
    }

    // The multiple-time-step mode: what the comparison found, and runs beyond the compared force ratio.
    if let Some(note) = mts_note(&runs) {
        let _ = writeln!(md, "\n{note}");
    }

    let unsteady: Vec<&str> = runs
        .iter()
        .filter(|r| r.text("steady_state_reached") != "true")
        .map(|r| r.name.as_str())
        .collect();
    if !unsteady.is_empty() {
        let _ = writeln!(
            md,
            "\n**Warning:** {} of {} runs did not reach a steady state (the particle count still \
             drifts): their averages are biased towards the growing pile and their error bars are \
             underestimated: {}.",
            unsteady.len(),
            runs.len(),
            unsteady.join(", ")
        );
    }

    let towers: Vec<&str> = runs
        .iter()
        .filter(|r| !r.is_heap())
        .map(|r| r.name.as_str())
        .collect();
    if !towers.is_empty() {
        let _ = writeln!(
            md,
            "\n**Warning:** {} of {} runs ended as a tower (fill below 0.5), not a \
             heap; their \"angles\" measure the tower, so they are left out of every fit and \
             figure below: {}. Why set (c) does this at high f: `runs/README.md`.",
            towers.len(),
            runs.len(),
            towers.join(", ")
        );
    }

    let old_bottom: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            let n = r.frozen_off_the_bottom();
            (n > 0).then(|| format!("{} ({n})", r.name))
        })
        .collect();
    if !old_bottom.is_empty() {
        let _ = writeln!(
            md,
            "\n**Warning:** {} of {} runs were made with the sticky bottom of before 2026-12-17: \
             their final state has frozen grains more than a radius away from the bottom (in \
             brackets), a column hanging under the outlet to which outflowing grains clung. \
             Their outlet is not the model's (their outflow and avalanches are affected); see \
             `runs/README.md`: {}.",
            old_bottom.len(),
            runs.len(),
            old_bottom.join(", ")
        );
    }

    let unreadable: Vec<String> = runs
        .iter()
        .flat_map(|r| {
            r.problems()
                .into_iter()
                .map(move |p| format!("{}: {p}", r.name))
        })
        .collect();
    if !unreadable.is_empty() {
        let _ = writeln!(
            md,
            "\n**Warning:** files of some runs could not be read; what needs them (the shape, \
             the other parameters, the old-bottom check, the time step) is unknown or the \
             default for those runs: {}.",
            unreadable.join("; ")
        );
    }

    // Fig. 2.
    let mut angle_plot = Plot {
        title: "Angle of repose (paper Fig. 2, upper)".into(),
        x_label: "interparticle force ratio f".into(),
        y_label: "angle of repose (degrees)".into(),
        log_x: false,
        log_y: false,
        series: Vec::new(),
    };
    let mut rough_plot = Plot {
        title: "Surface roughness (paper Fig. 2, lower)".into(),
        x_label: "interparticle force ratio f".into(),
        y_label: "roughness (mean diameters)".into(),
        log_x: false,
        log_y: false,
        series: Vec::new(),
    };
    let mut flow_plot = Plot {
        title: "Average avalanche flow (paper Fig. 5)".into(),
        x_label: "interparticle force ratio f".into(),
        y_label: "particles per second, reading (A): 1/slope of ⟨τ⟩(s)".into(),
        log_x: false,
        log_y: false,
        series: Vec::new(),
    };
    let _ = writeln!(
        md,
        "\n## Angle of repose, roughness and avalanche flow versus f\n"
    );
    let _ = writeln!(
        md,
        "![angle](fig2_angle.svg) ![roughness](fig2_roughness.svg) ![flow](fig5_flow.svg)\n"
    );
    let _ = writeln!(md, "Each point is the mean over the seeds of one f, with the larger of two errors: the seeds' within-run errors combined, and their own scatter sd/√n. A single seed has only its within-run error, which can underestimate the spread between seeds: a seed's pile keeps its early structure (the base frozen on the sticky bottom, the static core) for the whole run (the table after this one compares the two where an f has several seeds). The lines are weighted least-squares fits whose errors are scaled by √(χ²/dof) when the points scatter more than their error bars. Because a single seed's error bar can be too small, where a set has at least four f its angle and roughness slopes are also fitted with every f weighted alike, its error taken from the residuals about that line alone (a diagnostic that trusts no error bar; the two slopes differing by more than their errors would mean the weights decide the result). \"Agrees\" means within 2σ of the paper's value. The paper states the roughness at f = 0 as a measured value, so ours is the f = 0 point (the mean of its seeds); the line's intercept is shown beside it as a diagnostic of how straight the roughness rises.\n");
    let _ = writeln!(md, "| quantity | paper | ours | agrees? |");
    let _ = writeln!(md, "|---|---|---|---|");
    // Every heap's steady avalanches, read once: for the flow readings of each set and for the
    // avalanche statistics of the main set.
    let mut avalanches: BTreeMap<&str, Vec<Avalanche>> = BTreeMap::new();
    for set in &sets {
        for r in of_set(set) {
            avalanches.insert(r.name.as_str(), r.steady_avalanches()?);
        }
    }
    let mut angle_at_0: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    for (k, set) in sets.iter().enumerate() {
        let rs = of_set(set);
        let angle = by_f(&rs, "angle_of_repose_deg", "angle_of_repose_err_deg");
        let rough = by_f(&rs, "roughness_d", "roughness_err_d");
        let flow = by_f(&rs, "avalanche_flow_per_s", "avalanche_flow_err_per_s");
        for (plot, data) in [
            (&mut angle_plot, &angle),
            (&mut rough_plot, &rough),
            (&mut flow_plot, &flow),
        ] {
            plot.series.push(Series {
                label: format!("set ({set})"),
                points: data.clone(),
                color: COLORS[k % COLORS.len()],
                line: true,
                markers: true,
            });
        }
        if let Some(&(f, a, e)) = angle.first() {
            if f == 0.0 {
                angle_at_0.insert(set.clone(), (a, e));
            }
        }
        if let Some((a0, slope, se, ae)) = weighted_line(&angle) {
            if set != "c" {
                let _ = writeln!(
                    md,
                    "| angle slope, set ({set}) (deg per unit f) | ≈ 0.5 | {} | {} |",
                    pm(slope, se, 3),
                    verdict(slope, se, 0.5, angle.len())
                );
            } else {
                let _ = writeln!(md, "| angle slope, set ({set}) (deg per unit f) | steeper than (a), (b) | {} | — |", pm(slope, se, 3));
            }
            let _ = writeln!(md, "| angle at f = 0 from the fit, set ({set}) (deg) | (a), (b) ≈ 10° below experiment | {} | — |", pm(a0, ae, 2));
            // Where a slope differs, whether f = 0 makes the difference: the fit without it
            // (a diagnostic, not the paper's number; at f = 0 seeds scatter most, and the
            // cohesion switches on).
            let magnetic: Vec<(f64, f64, f64)> =
                angle.iter().copied().filter(|p| p.0 > 0.0).collect();
            if set != "c" && magnetic.len() >= 3 && magnetic.len() < angle.len() {
                if let Some((_, slope, se, _)) = weighted_line(&magnetic) {
                    let _ = writeln!(
                        md,
                        "| angle slope over f > 0 only, set ({set}) (deg per unit f; a diagnostic) | ≈ 0.5 (over all f) | {} | {} |",
                        pm(slope, se, 3),
                        verdict(slope, se, 0.5, magnetic.len())
                    );
                }
            }
            if set != "c" && angle.len() >= 4 {
                if let Some((_, slope, se, _)) = unweighted_line(&angle) {
                    let _ = writeln!(
                        md,
                        "| angle slope, set ({set}), every f weighted alike (deg per unit f; a diagnostic, its error from the residuals) | ≈ 0.5 | {} | {} |",
                        pm(slope, se, 3),
                        verdict(slope, se, 0.5, angle.len())
                    );
                }
            }
        }
        let seeds_at_zero = rs
            .iter()
            .filter(|r| r.num("f") == 0.0 && r.num("roughness_d").is_finite())
            .count();
        md.push_str(&roughness_rows(set, &rough, seeds_at_zero));
        // The three readings of the flow (see the avalanche section): (A) from the summaries,
        // (B) and (C) from each run's steady avalanches.
        let mut ratio_flows = Vec::new();
        for (label, count) in [("B", FlowCount::Gaps), ("C", FlowCount::Grains)] {
            let flow_of = |r: &Run| {
                avalanche_flow_ratio(&avalanches[r.name.as_str()], count)
                    .map_or((f64::NAN, f64::NAN), |q| {
                        (q.flow_per_s, q.flow_std_error_per_s)
                    })
            };
            ratio_flows.push((label, by_f_with(&rs, flow_of)));
        }
        for (reading, points) in std::iter::once(("A", flow.clone())).chain(ratio_flows) {
            let granular: Vec<(f64, f64, f64)> =
                points.iter().copied().filter(|p| p.0 < 7.0).collect();
            line_rows(
                &mut md,
                &granular,
                (
                    &format!("avalanche flow at f = 0, set ({set}), reading ({reading}) (1/s)"),
                    182.0,
                    0,
                ),
                (
                    &format!(
                        "avalanche flow slope for f < 7, set ({set}), reading ({reading}) (1/s per unit f)"
                    ),
                    74.0,
                    1,
                ),
            );
        }
    }
    if let (Some(a), Some(c)) = (angle_at_0.get("a"), angle_at_0.get("c")) {
        let d = c.0 - a.0;
        let e = (a.1 * a.1 + c.1 * c.1).sqrt();
        let _ = writeln!(
            md,
            "| angle (c) − (a) at f = 0 (deg) | ≈ 8 | {} | {} |",
            pm(d, e, 2),
            if (d - 8.0).abs() <= 2.0 * e {
                "yes (within 2σ)"
            } else {
                "no"
            }
        );
    }
    let mut scatter_rows = String::new();
    for set in &sets {
        let rs = of_set(set);
        let column = |key: &str, err: &str| {
            seed_scatter(
                &rs.iter()
                    .map(|r| (r.num("f"), r.num(key), r.num(err)))
                    .collect::<Vec<_>>(),
            )
        };
        let angle = column("angle_of_repose_deg", "angle_of_repose_err_deg");
        let rough = column("roughness_d", "roughness_err_d");
        for a in &angle {
            // The roughness of the same f, if it too has several finite values.
            let r = rough.iter().find(|r| r.f == a.f);
            let _ = writeln!(
                scatter_rows,
                "| ({set}) | {} | {} | {:.2} | {:.2} | {:.1} | {} |",
                a.f,
                a.seeds,
                a.sd,
                a.mean_within_run_error,
                a.ratio(),
                r.map_or("n/a | n/a | n/a".to_string(), |r| format!(
                    "{:.3} | {:.3} | {:.1}",
                    r.sd,
                    r.mean_within_run_error,
                    r.ratio()
                ))
            );
        }
    }
    if !scatter_rows.is_empty() {
        let _ = writeln!(
            md,
            "\n### The seeds' scatter against their within-run errors\n\n\
             Where an f has several seeds (heaps only): the seeds' sample standard deviation \
             (sd) beside the mean of their within-run errors (err). A ratio near 1 means one \
             run's error bar covers the spread between seeds; a ratio well above 1 means each \
             seed keeps a pile of its own, and the error of a single-seed point above is too \
             small by about that factor. From two seeds the sd itself is uncertain by about \
             70 %, from five by about 35 %.\n\n\
             | set | f | seeds | angle sd (deg) | angle err (deg) | sd / err | roughness sd \
             (D) | roughness err (D) | sd / err |\n|---|---|---|---|---|---|---|---|---|\n\
             {}",
            scatter_rows.trim_end()
        );
    }
    write(out.join("fig2_angle.svg"), &angle_plot.svg())?;
    write(out.join("fig2_roughness.svg"), &rough_plot.svg())?;
    write(out.join("fig5_flow.svg"), &flow_plot.svg())?;

    // Avalanche statistics, set (a) (or the first set).
    let main_set = if sets.iter().any(|s| s == "a") {
        "a".to_string()
    } else {
        sets[0].clone()
    };
    let rs = of_set(&main_set);
    let mut by_force: BTreeMap<i64, Vec<Avalanche>> = BTreeMap::new();
    // Per f: the gaps (s) between consecutive outflow events of one avalanche, pooled over
    // the runs (never across two runs).
    let mut inner_gaps: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
    // Per f: (size, first-half share) of every avalanche of at least SHAPE_MIN_SIZE grains.
    let mut shapes: BTreeMap<i64, Vec<(u64, f64)>> = BTreeMap::new();
    for r in &rs {
        let key = f_key(r.num("f"));
        by_force
            .entry(key)
            .or_default()
            .extend(avalanches[r.name.as_str()].iter().cloned());
        let (steps, dt) = (r.steady_outflow_steps()?, r.time_step_s());
        for a in avalanches[r.name.as_str()]
            .iter()
            .filter(|a| a.size >= SHAPE_MIN_SIZE)
        {
            let events = avalanche_events(&steps, a).map_err(|e| format!("{}: {e}", r.name))?;
            if let Some(share) = first_half_share(events) {
                shapes.entry(key).or_default().push((a.size, share));
            }
        }
        inner_gaps.entry(key).or_default().extend(
            steps
                .windows(2)
                .map(|w| w[1] - w[0])
                .filter(|&g| g < PAPER_GAP_THRESHOLD_STEPS)
                .map(|g| g as f64 * dt),
        );
    }
    let _ = writeln!(md, "\n## Avalanche statistics, set ({main_set})\n");
    let _ = writeln!(
        md,
        "![sizes](fig3_sizes.svg) ![durations](fig3_durations.svg)\n"
    );
    let _ = writeln!(md, "![scaled sizes](fig6_scaled_sizes.svg) ![scaled durations](fig7_scaled_durations.svg) ![duration vs size](duration_vs_size.svg)\n");
    let _ = writeln!(md, "The log-log slope of ⟨τ⟩(s) is a weighted line through (ln s, ln⟨τ⟩(s)) over the sizes s ≥ 2, each size weighted by its avalanches over the relative variance of one duration pooled within its log bin (five per decade, widened to 10 degrees of freedom; `statistics::duration_size_exponent`), its error scaled by √(χ²/dof). (Until the twenty-first session each size was weighted by its own sample variance, which let a size seen twice with near-equal durations carry the fit: 0.87 ± 0.00 at f = 25 with two seeds.)\n");
    let _ = writeln!(md, "Fits of P(x) = P0·exp[−(x/x0)^γ] by maximum likelihood on 5 log bins per decade; dev/dof is the Poisson deviance per degree of freedom (≈ 1 when the form fits). The duration density is flat, with a hump at 2–15 ms, up to about one gap threshold (3000 steps, 15 ms at 5 µs: an avalanche of two grains lasts less than one gap by definition), a shape the stretched exponential cannot follow, so durations are also fitted over τ ≥ 3000 steps only. `examples/avalanche_gamma.rs` shows how γ at f = 0 moves with these choices (`runs/gamma/`).\n");
    let _ = writeln!(md, "| f | avalanches | size fit γ | size x0 | dev/dof | duration fit γ, τ > 0 | duration x0 (s) | dev/dof | duration fit γ, τ ≥ 3000 steps | dev/dof | log-log slope of ⟨τ⟩(s) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    let mut sizes_plot = Plot {
        title: "Avalanche sizes (paper Fig. 3)".into(),
        x_label: "size s (particles)".into(),
        y_label: "P(s)".into(),
        log_x: true,
        log_y: true,
        series: Vec::new(),
    };
    let mut dur_plot = Plot {
        title: "Avalanche durations (paper Fig. 3)".into(),
        x_label: "duration τ (s)".into(),
        y_label: "P(τ)".into(),
        log_x: true,
        log_y: true,
        series: Vec::new(),
    };
    let mut scaled_s = Plot {
        title: "Scaled sizes, 1 < f < 7 (paper Fig. 6)".into(),
        x_label: "s / f".into(),
        y_label: "f · P(s)".into(),
        log_x: true,
        log_y: true,
        series: Vec::new(),
    };
    let mut scaled_t = Plot {
        title: "Scaled durations, 7 < f < 25 (paper Fig. 7)".into(),
        x_label: "τ / f^1/2 (s)".into(),
        y_label: "f^1/2 · P(τ)".into(),
        log_x: true,
        log_y: true,
        series: Vec::new(),
    };
    let mut dvs = Plot {
        title: "Mean duration versus size".into(),
        x_label: "size s (particles)".into(),
        y_label: "⟨τ⟩ (s)".into(),
        log_x: true,
        log_y: true,
        series: Vec::new(),
    };
    let mut gamma0 = None;
    let mut duration_gamma0 = None;
    let mut duration_tail_gamma0 = None;
    // Per f (ascending): the log-log slope of ⟨τ⟩(s) and the size fit's γ, for f_c below.
    let mut slopes: Vec<(f64, f64, f64)> = Vec::new();
    let mut size_gammas: Vec<(f64, f64, f64)> = Vec::new();
    // The same slope over size windows (`DurationWindow`): per window, per f, as `slopes`; and
    // the rows of their table.
    let mut window_slopes: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); DURATION_WINDOWS.len()];
    let mut window_rows = String::new();
    let mut flow_band_rows = String::new();
    let mut shape_rows = String::new();
    // Per f: the scales of the size and duration distributions, for their f-dependence.
    let mut scales: Vec<Scales> = Vec::new();
    // The f whose slope over all sizes has the largest χ²/dof, and that χ²/dof.
    let mut worst_chi2 = (f64::NAN, 0.0);
    for (k, (fk, av)) in by_force.iter().enumerate() {
        let f = *fk as f64 / 1000.0;
        let color = COLORS[k % COLORS.len()];
        let sh = size_distribution(av, 5.0).ok();
        let th = duration_distribution(av, 5.0).ok();
        let sfit = sh
            .as_ref()
            .and_then(|h| fit_stretched_exponential_histogram(h).ok());
        let tfit = th
            .as_ref()
            .and_then(|h| fit_stretched_exponential_histogram(h).ok());
        // Durations of at least one gap threshold: the decreasing tail.
        let tail: Vec<Avalanche> = av
            .iter()
            .copied()
            .filter(|a| a.duration_steps >= PAPER_GAP_THRESHOLD_STEPS)
            .collect();
        let tail_h = duration_distribution(&tail, 5.0).ok();
        let tail_fit = tail_h
            .as_ref()
            .and_then(|h| fit_stretched_exponential_histogram(h).ok());
        let dev = |x: &Option<magpile::measure::statistics::StretchedExponentialFit>| {
            x.as_ref().map_or("n/a".into(), |x| {
                format!("{:.2}", x.chi2 / x.dof.max(1) as f64)
            })
        };
        let md_size = mean_duration_per_size(av);
        let loglog: Vec<(f64, f64, f64)> = md_size
            .iter()
            .filter(|m| m.size >= 2 && m.mean_duration_s > 0.0)
            .map(|m| (m.size as f64, m.mean_duration_s, m.std_error_s))
            .collect();
        // τ ∝ s^slope: slope 1 means s ∝ τ, 1/2 means s ∝ τ² (weights from pooled variances,
        // see `duration_size_exponent`).
        let exponent = duration_size_exponent(av)
            .ok()
            .map(|e| (e.exponent, e.exponent_std_error));
        if f == 0.0 {
            gamma0 = sfit
                .as_ref()
                .map(|x| (x.gamma, x.gamma_error, x.chi2 / x.dof.max(1) as f64));
            duration_gamma0 = tfit
                .as_ref()
                .map(|x| (x.gamma, x.gamma_error, x.chi2 / x.dof.max(1) as f64));
            duration_tail_gamma0 = tail_fit
                .as_ref()
                .map(|x| (x.gamma, x.gamma_error, x.chi2 / x.dof.max(1) as f64));
        }
        if let Some((slope, error)) = exponent {
            slopes.push((f, slope, error));
        }
        if let Some(x) = sfit.as_ref().filter(|x| gamma_is_determined(x)) {
            size_gammas.push((f, x.gamma, x.gamma_error));
        }
        let x0 = sfit.as_ref().map_or(f64::NAN, |x| x.x0);
        scales.push(Scales::of(f, av, sfit.as_ref(), tfit.as_ref()));
        let _ = write!(
            window_rows,
            "| {f} | {} |",
            sfit.as_ref().map_or("n/a".into(), |x| x0_cell(x, 3))
        );
        for (w, window) in DURATION_WINDOWS.iter().enumerate() {
            let cell = match window.slope(av, x0) {
                Ok((e, n)) => {
                    window_slopes[w].push((f, e.exponent, e.exponent_std_error));
                    if w == 0 && e.chi2_per_dof > worst_chi2.1 {
                        worst_chi2 = (f, e.chi2_per_dof);
                    }
                    format!(
                        "{} ({:.1}; {n})",
                        pm(e.exponent, e.exponent_std_error, 2),
                        e.chi2_per_dof,
                    )
                }
                Err(_) => "n/a".into(),
            };
            let _ = write!(window_rows, " {cell} |");
        }
        window_rows.push('\n');
        // The avalanches' shape in time: all, and below and above x0/2.
        {
            let list = shapes.get(fk).map_or(&[][..], |v| v.as_slice());
            // Split at x0/2 only where that leaves avalanches of the shape's size below it.
            let half = 0.5 * x0;
            let split = half.is_finite() && half > SHAPE_MIN_SIZE as f64;
            let cell = |keep: &dyn Fn(u64) -> bool| {
                let v: Vec<f64> = list.iter().filter(|p| keep(p.0)).map(|p| p.1).collect();
                if v.len() < 5 {
                    return format!("— ({})", v.len());
                }
                let (m, se) = mean_with_error(&v);
                format!("{m:.3} ± {se:.3} ({})", v.len())
            };
            let _ = writeln!(
                shape_rows,
                "| {f} | {} | {} | {} |",
                cell(&|_| true),
                if split {
                    cell(&|s| (s as f64) < half)
                } else {
                    "n/a".into()
                },
                if split {
                    cell(&|s| (s as f64) >= half)
                } else {
                    "n/a".into()
                },
            );
        }
        // Flow (B) inside the avalanches of each band of s/x0 (where x0 is a size of them).
        if x0.is_finite() && FLOW_BANDS_X0[0] * x0 >= 1.0 {
            let _ = write!(flow_band_rows, "| {f} |");
            for band in FLOW_BANDS_X0.windows(2) {
                let cell = match flow_in_band(av, x0, band[0], band[1]) {
                    Ok(q) if q.avalanches_used >= 5 => format!(
                        "{:.0} ± {:.0} ({})",
                        q.flow_per_s, q.flow_std_error_per_s, q.avalanches_used
                    ),
                    Ok(q) => format!("— ({})", q.avalanches_used),
                    Err(_) => "— (0)".into(),
                };
                let _ = write!(flow_band_rows, " {cell} |");
            }
            flow_band_rows.push('\n');
        }
        let _ = writeln!(
            md,
            "| {f} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            av.len(),
            sfit.as_ref().map_or("n/a".into(), gamma_cell),
            sfit.as_ref().map_or("n/a".into(), |x| x0_cell(x, 3)),
            dev(&sfit),
            tfit.as_ref().map_or("n/a".into(), gamma_cell),
            tfit.as_ref().map_or("n/a".into(), |x| x0_cell(x, 4)),
            dev(&tfit),
            tail_fit.as_ref().map_or("n/a".into(), gamma_cell),
            dev(&tail_fit),
            exponent.map_or("n/a".into(), |(s, e)| pm(s, e, 2)),
        );
        let pts = |h: &magpile::measure::statistics::Histogram| -> Vec<(f64, f64, f64)> {
            h.bins
                .iter()
                .filter(|b| b.count > 0)
                .map(|b| (b.centre, b.density, b.density_error))
                .collect()
        };
        // Markers of one f: a distribution, or its collapse (the filled bins of each).
        let markers = |points: Vec<(f64, f64, f64)>| Series {
            label: format!("f = {f}"),
            points,
            color,
            line: false,
            markers: true,
        };
        let collapsed = |c: Vec<ScaledPoint>| -> Vec<(f64, f64, f64)> {
            c.iter()
                .filter(|p| p.count > 0)
                .map(|p| (p.x, p.density, p.density_error))
                .collect()
        };
        if let Some(h) = &sh {
            sizes_plot.series.push(markers(pts(h)));
            if f > 1.0 && f < 7.0 {
                if let Ok(c) = collapse_sizes(h, f) {
                    scaled_s.series.push(markers(collapsed(c)));
                }
            }
        }
        if let Some(h) = &th {
            dur_plot.series.push(markers(pts(h)));
            if f > 7.0 && f < 25.0 + 1e-9 {
                if let Ok(c) = collapse_durations(h, f) {
                    scaled_t.series.push(markers(collapsed(c)));
                }
            }
        }
        if f == 0.0 {
            for (plot, fit, h) in [(&mut sizes_plot, &sfit, &sh), (&mut dur_plot, &tfit, &th)] {
                if let (Some(fit), Some(h)) = (fit, h) {
                    let curve = h
                        .bins
                        .iter()
                        .map(|b| {
                            (
                                b.centre,
                                fit.p0 * (-(b.centre / fit.x0).powf(fit.gamma)).exp(),
                                0.0,
                            )
                        })
                        .collect();
                    plot.series.push(Series {
                        label: format!("fit γ = {:.2}", fit.gamma),
                        points: curve,
                        color: "black",
                        line: true,
                        markers: false,
                    });
                }
            }
            // The tail fit is of the density conditional on τ ≥ 3000 steps: scaled by the tail's
            // share of the positive durations to lie on the whole distribution.
            if let (Some(fit), Some(h), Some(all)) = (&tail_fit, &tail_h, &th) {
                let share = h.normalization as f64 / all.normalization.max(1) as f64;
                dur_plot.series.push(Series {
                    label: format!("fit τ ≥ 3000 steps: γ = {:.2}", fit.gamma),
                    points: h
                        .bins
                        .iter()
                        .map(|b| (b.centre, share * fit.at(b.centre), 0.0))
                        .collect(),
                    color: "gray",
                    line: true,
                    markers: false,
                });
            }
        }
        dvs.series.push(Series {
            label: format!("f = {f}"),
            points: loglog,
            color,
            line: false,
            markers: true,
        });
    }
    // Only when some f has a slope (the table would be empty otherwise).
    if !window_slopes[0].is_empty() {
        let _ = writeln!(md, "\n### The slope of ⟨τ⟩(s) over windows of size\n");
        let _ = writeln!(md, "⟨τ⟩(s) need not be one power law over all s ≥ 2: here the fit over them has χ²/dof up to {:.1} (at f = {}). The same fit over windows of size shows where it bends. Each cell is the slope ± its error (χ²/dof; avalanches of size ≥ 2 in the window), from the pooled avalanches of the f's runs; x0 is the size fit's characteristic size (a window in units of x0 is left out where it would start below one particle). The windows: {}. The comparison table reads f_c from the first window (the table above's slope) and, to show how much f_c depends on the sizes used, also from s ≥ 10 and from the bulk below x0.\n", worst_chi2.1, worst_chi2.0, DURATION_WINDOWS.iter().map(|w| format!("{} ({})", w.label, w.reason)).collect::<Vec<_>>().join("; "));
        let _ = writeln!(
            md,
            "| f | size x0 | {} |",
            DURATION_WINDOWS
                .iter()
                .map(|w| w.label)
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let _ = writeln!(md, "|---|---|{}", "---|".repeat(DURATION_WINDOWS.len()));
        md.push_str(&window_rows);
    }
    if !shape_rows.is_empty() {
        let _ = writeln!(md, "\nThe shape of an avalanche in time: the share of its inner grains (all but the first and the last) that leave before half its duration, ties counting half, over the avalanches of at least {SHAPE_MIN_SIZE} grains (mean ± its standard error, and how many), split at half the size fit's x0 where that is above {SHAPE_MIN_SIZE}. A steady outflow gives 0.5, one that speeds up less (uniform acceleration from rest, N ∝ t², the paper's free fall of a cluster: 0.25 for large s), one that slows down more.\n");
        let _ = writeln!(md, "| f | all | s < x0/2 | s ≥ x0/2 |");
        let _ = writeln!(md, "|---|---|---|---|");
        md.push_str(&shape_rows);
    }
    if !flow_band_rows.is_empty() {
        let _ = writeln!(md, "\nFlow (B), Σ(s − 1)/Στ, inside the avalanches of each band of s/x0 (1/s, ± the error of a ratio of sums over the f's avalanches, which leaves out that its piles differ; in brackets the avalanches; — for fewer than 5). Where it rises with s, bigger avalanches flow faster (⟨τ⟩(s) grows slower than s); where it is flat, τ ∝ s.\n");
        let bands: Vec<String> = FLOW_BANDS_X0
            .windows(2)
            .map(|b| format!("{}–{}·x0", b[0], b[1]))
            .collect();
        let _ = writeln!(md, "| f | {} |", bands.join(" | "));
        let _ = writeln!(md, "|---|{}", "---|".repeat(bands.len()));
        md.push_str(&flow_band_rows);
    }
    // The average flow depends on how "size / mean duration" is read; three readings.
    let _ = writeln!(
        md,
        "\n### Average avalanche flow: three readings of \"size / mean duration\"\n"
    );
    let _ = writeln!(md, "Durations run from the first to the last outflow event, so an avalanche of s grains spans s − 1 gaps. (A) the inverse slope of ⟨τ⟩(s) = a + s/Φ (least squares over s ≥ 2, the `summary.json` value); (B) Σ(s − 1)/Στ over s ≥ 2 (grains per gap-time); (C) Σs/Στ over s ≥ 2; the errors of (B) and (C) are those of a ratio of sums over independent avalanches, pooled over the runs of each f. They leave out that a pile keeps its own flow for a whole run: two piles of one f can differ by more than these errors (`runs/mode_vs_pile/`: a pile keeps its flow in either mode, the grains the sticky bottom froze on its last three diameters set it, and single runs of one f differ by up to 27 %), so where an f has several seeds their scatter is the better measure, and the slopes' errors are scaled by the scatter about the line. The paper gives ≈ 182 particles/s at f = 0 without saying which; the comparison table above fits all three.\n");
    let _ = writeln!(
        md,
        "| f | (A) fit (1/s) | (B) Σ(s−1)/Στ (1/s) | (C) Σs/Στ (1/s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|");
    for (fk, av) in &by_force {
        let fit = magpile::measure::statistics::average_avalanche_flow(av, 2, u64::MAX)
            .ok()
            .map(|f| (f.flow_per_s, f.flow_std_error_per_s));
        let ratio = |count| {
            avalanche_flow_ratio(av, count)
                .ok()
                .map(|q| (q.flow_per_s, q.flow_std_error_per_s))
        };
        let cell = |v: Option<(f64, f64)>| v.map_or("n/a".into(), |(v, e)| pm(v, e, 1));
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            *fk as f64 / 1000.0,
            cell(fit),
            cell(ratio(FlowCount::Gaps)),
            cell(ratio(FlowCount::Grains))
        );
    }
    let _ = writeln!(
        md,
        "\n### Why the flow levels off: the outflow inside avalanches\n"
    );
    let _ = writeln!(md, "The gaps between consecutive grains of one avalanche (consecutive outflow events less than one gap threshold apart), pooled over the runs of each f. A flow that grows with f needs grains to leave closer together: in a single file, faster; or several at once, as chains. The last column is the share of gaps below 1 ms (at 0.5 m/s a grain moves 0.6 D̄ in 1 ms): grains leaving together.\n");
    let _ = writeln!(md, "| f | gaps | median gap (ms) | 1 / mean gap (1/s) | gaps < 1 ms | mean of the gaps ≥ 1 ms (ms) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for (fk, gaps) in &inner_gaps {
        if gaps.is_empty() {
            continue;
        }
        let mut sorted = gaps.clone();
        sorted.sort_unstable_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        let mean = sorted.iter().sum::<f64>() / sorted.len() as f64;
        let n_close = sorted.iter().filter(|&&g| g < 1e-3).count();
        let far = &sorted[n_close..];
        let far_mean = far.iter().sum::<f64>() / far.len().max(1) as f64;
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {:.0} | {:.2} | {:.2} |",
            *fk as f64 / 1000.0,
            sorted.len(),
            median * 1e3,
            1.0 / mean,
            n_close as f64 / sorted.len() as f64,
            far_mean * 1e3
        );
    }
    let _ = writeln!(md);
    let within = |v: f64, e: f64| {
        if (v - 0.43).abs() <= 2.0 * e {
            "yes (within 2σ)"
        } else {
            "no"
        }
    };
    let _ = writeln!(md, "| quantity | paper | ours | agrees |");
    let _ = writeln!(md, "|---|---|---|---|");
    // One row per fit (γ, its error, deviance/dof): a fit whose form is rejected is not
    // compared with the paper.
    let mut gamma_row = |quantity: &str, fit: Option<(f64, f64, f64)>, why: &str| {
        let (ours, agrees) = match fit {
            None => ("n/a".to_string(), "n/a".to_string()),
            Some((g, e, d)) => (
                format!("{} (deviance/dof {d:.1})", pm(g, e, 3)),
                if d > FORM_REJECTED_ABOVE {
                    format!("no: the form does not fit {why}")
                } else {
                    within(g, e).to_string()
                },
            ),
        };
        let _ = writeln!(md, "| {quantity} | ≈ 0.43 | {ours} | {agrees} |");
    };
    gamma_row(
        "stretched exponent γ of P(s) at f = 0",
        gamma0,
        "these sizes",
    );
    gamma_row(
        "stretched exponent γ of P(τ) at f = 0, all τ > 0",
        duration_gamma0,
        "(the density has a hump below 3000 steps)",
    );
    gamma_row(
        "stretched exponent γ of P(τ) at f = 0, τ ≥ 3000 steps",
        duration_tail_gamma0,
        "these durations",
    );
    md.push_str(&scale_exponent_rows(&scales));
    let span = |v: &[(f64, f64)]| {
        (
            v.first().map_or(f64::NAN, |p| p.0),
            v.last().map_or(f64::NAN, |p| p.0),
        )
    };
    let slope_fs: Vec<(f64, f64)> = slopes.iter().map(|p| (p.0, p.1)).collect();
    let (text, range) = transition_by_slope(&slopes);
    let _ = writeln!(
        md,
        "| regime transition f_c, from ⟨τ⟩(s), halfway | ≈ 7 (s ∝ τ below, s ∝ τ² above) | {text} | {} |",
        fc_verdict(range, span(&slope_fs), "within the ±1σ range")
    );
    let (text, bracket) = transition_onset_by_slope(&slopes);
    let _ = writeln!(
        md,
        "| regime transition f_c, from ⟨τ⟩(s), where s ∝ τ ends | ≈ 7 | {text} | {} |",
        fc_verdict(bracket, span(&slope_fs), "between the two f")
    );
    // The halfway reading over the other windows: how much f_c depends on the sizes used.
    for (window, ws) in DURATION_WINDOWS
        .iter()
        .zip(&window_slopes)
        .skip(1)
        .filter(|(w, _)| w.reads_f_c)
    {
        let (text, range) = transition_by_slope(ws);
        let fs: Vec<(f64, f64)> = ws.iter().map(|p| (p.0, p.1)).collect();
        let _ = writeln!(
            md,
            "| regime transition f_c, from ⟨τ⟩(s) over {}, halfway | ≈ 7 | {text} | {} |",
            window.label,
            fc_verdict(range, span(&fs), "within the ±1σ range")
        );
    }
    let (text, bracket) = transition_by_size_gamma(&size_gammas);
    let _ = writeln!(
        md,
        "| regime transition f_c, from the form of P(s) | (a characteristic size below f_c) | {text} | {} |",
        fc_verdict(
            bracket,
            span(&size_gammas.iter().map(|g| (g.0, g.1)).collect::<Vec<_>>()),
            "between the two f"
        )
    );
    // Guides on the duration-size plot: s ∝ τ (slope 1) and s ∝ τ² (slope ½), both through the
    // lowest ⟨τ⟩ at s = 2, from s = 2 to the largest size plotted.
    let plotted = dvs.series.iter().flat_map(|p| p.points.iter());
    let start = plotted
        .clone()
        .filter(|p| p.0 == 2.0 && p.1 > 0.0)
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    let largest = plotted.map(|p| p.0).fold(0.0, f64::max);
    if start.is_finite() && largest > 2.0 {
        for (exponent, label, color) in [
            (1.0, "slope 1: s ∝ τ", "gray"),
            (0.5, "slope ½: s ∝ τ²", "black"),
        ] {
            dvs.series.push(Series {
                label: label.into(),
                points: [2.0, largest]
                    .iter()
                    .map(|&s| (s, start * (s / 2.0).powf(exponent), 0.0))
                    .collect(),
                color,
                line: true,
                markers: false,
            });
        }
    }
    for (name, plot) in [
        ("fig3_sizes.svg", &sizes_plot),
        ("fig3_durations.svg", &dur_plot),
        ("fig6_scaled_sizes.svg", &scaled_s),
        ("fig7_scaled_durations.svg", &scaled_t),
        ("duration_vs_size.svg", &dvs),
    ] {
        write(out.join(name), &plot.svg())?;
    }
    write(out.join("report.md"), &md)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fit_whose_gamma_error_exceeds_gamma_is_printed_as_undetermined() {
        let fit = |gamma: f64, gamma_error: f64| StretchedExponentialFit {
            p0: 1.0,
            p0_error: 0.1,
            x0: 0.0636,
            x0_error: 0.001,
            gamma,
            gamma_error,
            chi2: 1.0,
            dof: 1,
            covariance: [[0.0; 3]; 3],
            iterations: 1,
        };
        // An error at γ itself still bounds γ away from 0; one above it does not.
        assert_eq!(gamma_cell(&fit(0.372, 0.010)), "0.372 ± 0.010");
        assert_eq!(gamma_cell(&fit(4.0, 4.0)), "4.000 ± 4.000");
        assert_eq!(x0_cell(&fit(4.0, 4.0), 4), "0.0636 ± 0.0010");
        assert_eq!(
            gamma_cell(&fit(136.143, 8.7e9)),
            "undetermined (γ = 136.143, error 8.7e9)"
        );
        assert_eq!(x0_cell(&fit(136.143, 8.7e9), 4), "undetermined");
        assert!(!gamma_is_determined(&fit(1.0, f64::NAN)));
        assert!(!gamma_is_determined(&fit(1.0, f64::INFINITY)));
    }

    #[test]
    fn the_seeds_scatter_is_their_sample_sd_beside_their_mean_error() {
        // f = 0: values 1, 2, 3 (mean 2, sample variance (1 + 0 + 1)/2 = 1, sd 1) with errors
        // 0.1, 0.2, 0.3 (mean 0.2): ratio 5. f = 6: 10 and 14 (sd √8 = 2.828…) with errors 1
        // and NaN (the NaN is left out of the mean). f = 2 has one seed and f = 4 one finite
        // value: neither has a scatter.
        let rows = seed_scatter(&[
            (0.0, 1.0, 0.1),
            (6.0, 10.0, 1.0),
            (0.0, 3.0, 0.3),
            (2.0, 5.0, 0.1),
            (0.0, 2.0, 0.2),
            (4.0, 7.0, 0.1),
            (4.0, f64::NAN, 0.1),
            (6.0, 14.0, f64::NAN),
        ]);
        assert_eq!(rows.len(), 2, "{rows:?}");
        let (zero, six) = (rows[0], rows[1]);
        assert_eq!((zero.f, zero.seeds, six.f, six.seeds), (0.0, 3, 6.0, 2));
        assert!((zero.sd - 1.0).abs() < 1e-12, "{zero:?}");
        assert!((zero.mean_within_run_error - 0.2).abs() < 1e-12, "{zero:?}");
        assert!((zero.ratio() - 5.0).abs() < 1e-9, "{zero:?}");
        assert!((six.sd - 8f64.sqrt()).abs() < 1e-12, "{six:?}");
        assert_eq!(six.mean_within_run_error, 1.0);
    }

    #[test]
    fn a_size_window_finds_the_slope_of_its_own_part_of_a_bent_duration_law() {
        // ⟨τ⟩(s) = s·1 ms below s = 20 and 20 ms·(s/20)^½ from s = 20 on (continuous there):
        // slope 1 then ½. Five avalanches per size, their durations spread ±10 % about the
        // law in a fixed pattern that has the law as its mean (so each size's mean is exact,
        // and the fits' slopes are exact up to rounding).
        let law = |s: f64| if s < 20.0 { s } else { 20.0 * (s / 20.0).sqrt() } * 1e-3;
        let avalanches: Vec<Avalanche> = (1..=400u64)
            .flat_map(|s| {
                [-0.1, -0.05, 0.0, 0.05, 0.1].map(|spread| {
                    let duration_s = if s == 1 {
                        0.0
                    } else {
                        law(s as f64) * (1.0 + spread)
                    };
                    Avalanche {
                        size: s,
                        start_step: 0,
                        end_step: 0,
                        duration_steps: 0,
                        duration_s,
                    }
                })
            })
            .collect();
        let window = |lo, hi, scaled| DurationWindow {
            lo,
            hi,
            scaled,
            reads_f_c: false,
            label: "",
            reason: "",
        };
        // 2 ≤ s < 10: the first law alone; 9 sizes of 5 avalanches.
        let (small, n) = window(2.0, 10.0, false).slope(&avalanches, 200.0).unwrap();
        assert!((small.exponent - 1.0).abs() < 1e-9, "{small:?}");
        assert_eq!(n, 40);
        // 0.1·x0 ≤ s < x0 with x0 = 200: sizes 20–199, the second law alone.
        let (bulk, n) = window(0.1, 1.0, true).slope(&avalanches, 200.0).unwrap();
        assert!((bulk.exponent - 0.5).abs() < 1e-9, "{bulk:?}");
        assert_eq!(n, 5 * 180);
        // Each window's means lie on its line exactly (χ² ≈ 0). Over all s ≥ 2 the line lies
        // between the two slopes, and its χ²/dof says the law bends: the points miss it by more
        // than their errors (±3.5 % on each mean: a relative variance of 0.00625 per duration
        // over 5 avalanches); it comes out near 6.
        assert!(small.chi2_per_dof < 1e-12 && bulk.chi2_per_dof < 1e-12);
        let (all, _) = window(2.0, f64::INFINITY, false)
            .slope(&avalanches, 200.0)
            .unwrap();
        assert!(all.exponent > 0.5 && all.exponent < 1.0, "{all:?}");
        assert!(all.chi2_per_dof > 3.0, "{all:?}");
        // A scaled window that would start below one particle, or an unknown x0: no slope.
        assert!(window(0.1, 1.0, true).slope(&avalanches, 5.0).is_err());
        assert!(window(0.1, 1.0, true).slope(&avalanches, f64::NAN).is_err());
    }

    #[test]
    fn a_scale_exponent_is_the_log_log_slope_over_its_range_of_f() {
        // Mean sizes 3·f (5 % errors) and mean durations 0.01 s·√f (2 % errors) at f = 2..=24
        // in steps of 2, with an outlier at f = 0 that the ranges leave out (f > lo), and one
        // f without a duration (NaN) that is skipped.
        let scales: Vec<Scales> = (0..=12)
            .map(|k| {
                let f = 2.0 * k as f64;
                let size = if k == 0 { 1.0 } else { 3.0 * f };
                let duration = if k == 5 { f64::NAN } else { 0.01 * f.sqrt() };
                Scales {
                    f,
                    mean_size: (size, 0.05 * size),
                    mean_duration_s: (duration, 0.02 * duration),
                    size_x0: (f64::NAN, f64::NAN),
                    duration_x0_s: (f64::NAN, f64::NAN),
                }
            })
            .collect();
        let (a, e, fs) = scale_exponent(&scales, (0.0, 7.0), |s| s.mean_size).unwrap();
        assert!((a - 1.0).abs() < 1e-12, "{a}");
        assert_eq!(fs, vec![2.0, 4.0, 6.0]);
        // A power law exactly: no scatter, so the error is that of the error bars alone,
        // 0.05/√Sxx with Sxx = Σ(ln f − mean)² = 0.6173 over ln 2, ln 4, ln 6: 0.0636.
        assert!((e - 0.0636).abs() < 5e-4, "{e}");
        let (b, _, fs) = scale_exponent(&scales, (7.0, 25.0), |s| s.mean_duration_s).unwrap();
        assert!((b - 0.5).abs() < 1e-12, "{b}");
        assert_eq!(fs, vec![8.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0]);
        // No x0 at any f: no exponent.
        assert!(scale_exponent(&scales, (0.0, 25.0), |s| s.size_x0).is_none());
        let rows = scale_exponent_rows(&scales);
        assert!(rows.contains("| size scale ∝ f^a, 1 < f < 7 |"), "{rows}");
        assert!(rows.contains("1.00 ± 0.0"), "{rows}");
        assert!(
            rows.contains("the fits' x0: n/a | mean: yes (within 2σ); x0: n/a |"),
            "{rows}"
        );
    }

    #[test]
    fn an_avalanche_that_speeds_up_has_fewer_grains_in_its_first_half() {
        // Steady: events every 100 steps; the middle event (k = 5 of 0..=10) counts half.
        let steady: Vec<u64> = (0..=10).map(|k| 1000 + 100 * k).collect();
        assert_eq!(first_half_share(&steady), Some(0.5));
        // Any profile symmetric in time gives 0.5: gaps 1, 5, 9, 5, 1.
        assert_eq!(first_half_share(&[0, 1, 6, 15, 20, 21]), Some(0.5));
        // Uniform acceleration from rest, N(t) ∝ t²: event k at t_k = √(k/n)·T. For n = 1000
        // the inner events before T/2 are k = 1..=249, and k = 250 falls on T/2 exactly (half):
        // 249.5 of 999.
        let n = 1000u64;
        let accelerating: Vec<u64> = (0..=n)
            .map(|k| (1e9 * (k as f64 / n as f64).sqrt()).round() as u64)
            .collect();
        let share = first_half_share(&accelerating).unwrap();
        assert!((share - 249.5 / 999.0).abs() < 1e-12, "{share}");
        // An avalanche's events are found among a run's, and must be as many as its size.
        let avalanche = |size, start_step, end_step| Avalanche {
            size,
            start_step,
            end_step,
            duration_steps: end_step - start_step,
            duration_s: 0.0,
        };
        let run_steps = [10, 500, 600, 700, 900, 5000];
        assert_eq!(
            avalanche_events(&run_steps, &avalanche(4, 500, 900)),
            Ok(&run_steps[1..5])
        );
        let e = avalanche_events(&run_steps, &avalanche(5, 500, 900)).unwrap_err();
        assert!(
            e.contains("has 5 grains in avalanches.csv but 4 outflow events"),
            "{e}"
        );
        // Too few events, or no duration: no share.
        assert_eq!(first_half_share(&[5, 9]), None);
        assert_eq!(first_half_share(&[7, 7, 7]), None);
    }

    #[test]
    fn the_flow_of_a_size_band_is_that_of_its_own_avalanches() {
        // x0 = 100. Avalanches of s = 2..=300 grains, one each: below s = 35 they last
        // (s − 1)·2 ms (500 /s), from 35 on (s − 1)·1 ms (1000 /s).
        let avalanches: Vec<Avalanche> = (2..=300u64)
            .map(|s| Avalanche {
                size: s,
                start_step: 0,
                end_step: 0,
                duration_steps: 0,
                duration_s: (s - 1) as f64 * if s < 35 { 2e-3 } else { 1e-3 },
            })
            .collect();
        let band = |lo, hi| flow_in_band(&avalanches, 100.0, lo, hi).unwrap();
        let slow = band(0.1, 0.2);
        assert!((slow.flow_per_s - 500.0).abs() < 1e-9, "{slow:?}");
        assert_eq!(slow.avalanches_used, 10);
        let fast = band(0.5, 1.0);
        assert!((fast.flow_per_s - 1000.0).abs() < 1e-9, "{fast:?}");
        assert_eq!(fast.avalanches_used, 50);
        // 0.2–0.5·x0 holds both: 20–34 at 500 /s, 35–49 at 1000 /s; Σ(s − 1)/Στ lies between.
        let mixed = band(0.2, 0.5);
        assert_eq!(mixed.avalanches_used, 30);
        assert!(
            mixed.flow_per_s > 500.0 && mixed.flow_per_s < 1000.0,
            "{mixed:?}"
        );
        assert_eq!(band(2.0, 3.0).avalanches_used, 100);
        assert!(flow_in_band(&avalanches, 100.0, 3.5, 5.0).is_err());
    }

    #[test]
    fn the_slope_transition_is_interpolated_where_it_crosses_halfway() {
        // 1.0 at f = 6, 0.5 at f = 10: halfway (0.75) at f = 8 exactly.
        // 1.0 ± 0.05 at f = 6, 0.5 ± 0.05 at f = 10: halfway (0.75) at f = 8 exactly; the
        // lower band (0.95 → 0.45) crosses at 6 + 4·0.2/0.5 = 7.6, the upper (1.05 → 0.55) at
        // 6 + 4·0.3/0.5 = 8.4.
        let (text, bracket) =
            transition_by_slope(&[(2.0, 1.1, 0.05), (6.0, 1.0, 0.05), (10.0, 0.5, 0.05)]);
        assert!(
            text.starts_with("≈ 8.0 (±1σ of the slopes: 7.6–8.4):"),
            "{text}"
        );
        assert!(
            text.contains("between f = 6 (1.00) and f = 10 (0.50)"),
            "{text}"
        );
        let (lo, hi) = bracket.unwrap();
        assert!(
            (lo - 7.6).abs() < 1e-12 && (hi - 8.4).abs() < 1e-12,
            "{lo} {hi}"
        );
        // f = 7 is outside 7.6–8.4, although between the bracketing f = 6 and 10.
        assert_eq!(fc_verdict(bracket, (2.0, 10.0), "within"), "no");
        // With errors of 0.2 the lower band (0.8 → 0.3) crosses at 6 + 4·0.05/0.5 = 6.4, the
        // upper (1.2 → 0.7) at 6 + 4·0.45/0.5 = 9.6: the range holds f = 7.
        let (text, range) =
            transition_by_slope(&[(2.0, 1.1, 0.2), (6.0, 1.0, 0.2), (10.0, 0.5, 0.2)]);
        assert!(
            text.starts_with("≈ 8.0 (±1σ of the slopes: 6.4–9.6):"),
            "{text}"
        );
        assert_eq!(
            fc_verdict(range, (2.0, 10.0), "within"),
            "yes (f = 7 lies within)"
        );
        // An upper band that never crosses (1.3 → 0.8): the range is open above.
        let (text, range) = transition_by_slope(&[(6.0, 1.0, 0.3), (10.0, 0.5, 0.3)]);
        assert!(text.contains("–above the largest f run)"), "{text}");
        assert_eq!(range.unwrap().1, f64::INFINITY);
        let (text, bracket) = transition_by_slope(&[(0.0, 1.0, 0.0), (25.0, 0.8, 0.0)]);
        assert!(text.starts_with("above the largest f run"), "{text}");
        assert_eq!(fc_verdict(bracket, (0.0, 25.0), "within"), "no");
        assert!(fc_verdict(bracket, (0.0, 6.0), "within").starts_with("n/a"));
        let (text, _) = transition_by_slope(&[(0.0, 0.6, 0.0), (25.0, 0.5, 0.0)]);
        assert!(text.starts_with("below the smallest f run"), "{text}");
        assert_eq!(transition_by_slope(&[]).0, "n/a (no slope)");
    }

    #[test]
    fn the_end_of_s_proportional_to_tau_is_the_first_slope_3_sigma_below_f_0s() {
        // The study's slopes: 1.02 ± 0.02 at f = 0; 1.21 at f = 2 lies above (not a
        // departure downwards); 1.03 at f = 6 within; 0.81 ± 0.03 at f = 8 lies
        // (1.02 − 0.81)/√(0.02² + 0.03²) = 5.8σ below: the end lies between f = 6 and 8.
        let slopes = [
            (0.0, 1.02, 0.02),
            (2.0, 1.21, 0.04),
            (6.0, 1.03, 0.02),
            (8.0, 0.81, 0.03),
            (18.0, 0.55, 0.02),
        ];
        let (text, bracket) = transition_onset_by_slope(&slopes);
        assert_eq!(bracket, Some((6.0, 8.0)), "{text}");
        assert!(
            text.starts_with("between f = 6 and 8: the slope 0.81 ± 0.03 at f = 8"),
            "{text}"
        );
        assert_eq!(
            fc_verdict(bracket, (0.0, 18.0), "between the two f"),
            "yes (f = 7 lies between the two f)"
        );
        // 0.95 ± 0.02 is 2.5σ below 1.02 ± 0.02 (σ = 0.028): not yet a departure.
        let (text, bracket) = transition_onset_by_slope(&[(0.0, 1.02, 0.02), (25.0, 0.95, 0.02)]);
        assert_eq!(bracket, None);
        assert!(text.starts_with("above the largest f run"), "{text}");
        assert_eq!(transition_onset_by_slope(&[]).0, "n/a (no slope)");
    }

    #[test]
    fn held_forces_are_named_with_the_mode_comparison_and_beyond_the_compared_setting() {
        let run = |f: &str, k: &str| {
            Run::new(
                format!("f{f}_k{k}"),
                PathBuf::from("/nonexistent"),
                [("f", f), ("magnetic_refresh_interval", k)]
                    .iter()
                    .map(|(a, b)| (a.to_string(), b.to_string()))
                    .collect(),
            )
        };
        // Exact runs, and f = 0 runs whatever their k (no magnetic forces), need no note.
        assert_eq!(
            mts_note(&[run("6", "1"), run("0", "10"), run("25", "1")]),
            None
        );
        // k = 10 at f <= 6: the compared setting or below it; named for what the paper-length
        // comparison found, but not listed as beyond the compared error.
        let note = mts_note(&[run("6", "10"), run("4", "10"), run("25", "1")]).unwrap();
        assert!(
            note.starts_with("**Note:** 2 of 3 runs use the multiple-time-step mode")
                && note.contains("the difference is the piles'")
                && !note.contains("k·f"),
            "{note}"
        );
        // k·f = 60 at f = 10, k = 6 (within); 25 × 2 = 50 (within); 25 × 10 = 250: 250/60 = 4.2.
        let note = mts_note(&[run("10", "6"), run("25", "2"), run("25", "10")]).unwrap();
        assert!(
            note.contains("2 of 3 runs hold them at f > 6 with k·f ≤ 60")
                && note.contains("f10_k6 (k = 6), f25_k2 (k = 2).")
                && note.contains("1 of 3 runs hold them with k·f > 60")
                && note.contains("f25_k10 (k = 10, 4.2×)"),
            "{note}"
        );
    }

    #[test]
    fn the_roughness_at_f_0_is_compared_as_measured_and_the_fit_intercept_is_a_diagnostic() {
        // The shape of set (a)'s roughness: the f = 0 seeds' mean 0.68 ± 0.02, and points at
        // f = 2..10 exactly on 0.53 + 0.14·f (errors 0.01). The paper's "about 0.7 at zero
        // magnetization" is the measured f = 0 point: 0.68 is within 2σ = 0.04 of it. The
        // weighted line through all six points is pulled to the five magnetic ones, whose
        // errors are half f = 0's: its intercept ≈ 0.56 is "no", as the line's must be when
        // the roughness bends below f = 2. The magnetic points alone meet f = 0 at 0.530
        // with slope 0.1400 exactly (they lie on their line, so χ² = 0 and no scaling).
        let mut rough = vec![(0.0, 0.68, 0.02)];
        rough.extend((1..=5).map(|k| {
            let f = 2.0 * k as f64;
            (f, 0.53 + 0.14 * f, 0.01)
        }));
        let rows = roughness_rows("a", &rough, 5);
        let row = |start: &str| {
            rows.lines()
                .find(|l| l.starts_with(start))
                .unwrap_or_else(|| panic!("no row {start}:\n{rows}"))
                .to_string()
        };
        assert_eq!(
            row("| roughness at f = 0, set (a), measured"),
            "| roughness at f = 0, set (a), measured (D) | ≈ 0.7 | 0.680 ± 0.020 | yes (within 2σ) |"
        );
        let fit = row("| roughness at f = 0 from the fit, set (a)");
        assert!(fit.ends_with("| no |"), "{fit}");
        let magnetic = row("| roughness slope over f > 0 only, set (a)");
        assert!(magnetic.contains("meets f = 0 at 0.530 ± "), "{magnetic}");
        assert!(magnetic.contains("| 0.1400 ± "), "{magnetic}");
        // Every f alike: the f = 0 point no longer counts four times the others (its error
        // is twice theirs), so the slope comes nearer the magnetic points' 0.14. By hand:
        // x = 0, 2, ..., 10 (Σx = 30, Σx² = 220, n = 6, det = 420); y = 0.68 and 0.53 + 0.14x
        // (Σy = 0.68 + 5·0.53 + 0.14·30 = 7.53, Σxy = 0.53·30 + 0.14·220 = 46.7); slope
        // (6·46.7 − 30·7.53)/420 = 54.3/420 = 0.129 29.
        let alike = row("| roughness slope, set (a), every f weighted alike");
        assert!(alike.contains("| 0.1293 ± "), "{alike}");
        // Without an f = 0 point there is no measured row and no f > 0 diagnostic (it would
        // repeat the line).
        // One seed at f = 0: said beside the verdict.
        let rows = roughness_rows("c", &rough, 1);
        assert!(rows.contains("| yes (within 2σ); one seed, so the error is its within-run one"));
        let rows = roughness_rows("b", &rough[1..], 0);
        assert!(!rows.contains("measured"), "{rows}");
        assert!(!rows.contains("over f > 0 only"), "{rows}");
        assert!(rows.contains("| roughness slope, set (b) (D per unit f) | ≈ 0.12 | 0.1400 ± "));
    }

    #[test]
    fn the_unweighted_line_ignores_the_error_bars_and_takes_its_errors_from_the_residuals() {
        // By hand, for (0, 1), (1, 3), (2, 2), (3, 5): n = 4, Σx = 6, Σy = 11, Σx² = 14,
        // Σxy = 22, det = 4·14 − 6² = 20; slope (4·22 − 6·11)/20 = 1.1, intercept
        // (14·11 − 6·22)/20 = 1.1; residuals −0.1, 0.8, −1.3, 0.6, RSS = 2.70, variance
        // 2.70/2 = 1.35; slope error √(1.35·4/20) = √0.27, intercept error √(1.35·14/20) =
        // √0.945. The error bars (one tiny, one huge) must change nothing, and a point with a
        // NaN value is left out.
        let points = [
            (0.0, 1.0, 1e-6),
            (1.0, 3.0, 1.0),
            (2.0, 2.0, 1e6),
            (3.0, 5.0, f64::NAN),
            (4.0, f64::NAN, 1.0),
        ];
        let (a, b, be, ae) = unweighted_line(&points).unwrap();
        assert!((b - 1.1).abs() < 1e-12, "{b}");
        assert!((a - 1.1).abs() < 1e-12, "{a}");
        assert!((be - 0.27f64.sqrt()).abs() < 1e-12, "{be}");
        assert!((ae - 0.945f64.sqrt()).abs() < 1e-12, "{ae}");
        // Points on a line: no residual, no error.
        let on_line: Vec<_> = (0..4)
            .map(|k| (k as f64, 2.0 + 0.5 * k as f64, 0.1))
            .collect();
        let (a, b, be, _) = unweighted_line(&on_line).unwrap();
        assert!((a - 2.0).abs() < 1e-12 && (b - 0.5).abs() < 1e-12 && be < 1e-12);
        // Two points leave no residual degree of freedom; one f twice has no slope.
        assert!(unweighted_line(&points[..2]).is_none());
        assert!(unweighted_line(&[(1.0, 1.0, 0.1), (1.0, 2.0, 0.1), (1.0, 3.0, 0.1)]).is_none());
    }

    #[test]
    fn seeds_of_one_f_carry_the_larger_of_their_errors_and_their_scatter() {
        let run = |seed: &str, angle: &str| {
            Run::new(
                format!("f0_seta_seed{seed}"),
                PathBuf::from("/nonexistent"),
                [
                    ("f", "0"),
                    ("seed", seed),
                    ("angle", angle),
                    ("err", "0.11"),
                ]
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            )
        };
        // The two f = 0 seeds of set (a): sd/√2 = |20.10 − 17.79|/2 = 1.155, far above the
        // combined within-run error 0.11/√2 = 0.078.
        let (a, b) = (run("1", "17.79"), run("2", "20.10"));
        let points = by_f(&[&a, &b], "angle", "err");
        assert_eq!(points.len(), 1);
        let (f, mean, e) = points[0];
        assert_eq!(f, 0.0);
        assert!((mean - 18.945).abs() < 1e-12, "{mean}");
        assert!((e - 1.155).abs() < 1e-12, "{e}");
        // Agreeing seeds keep the within-run error: 0.11/√2.
        let c = run("3", "17.80");
        let (_, _, e) = by_f(&[&a, &c], "angle", "err")[0];
        assert!((e - 0.11 / 2f64.sqrt()).abs() < 1e-12, "{e}");
        // One seed: its own error.
        assert_eq!(by_f(&[&a], "angle", "err")[0].2, 0.11);
    }

    #[test]
    fn frozen_grains_away_from_the_bottom_mark_a_run_of_the_old_sticky_rule() {
        let dir = std::env::temp_dir().join(format!("magpile-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // L = 10 · 1 mm = 10 mm.
        std::fs::write(
            dir.join("config.txt"),
            "diameter_min = 1e-3\ndiameter_max = 1e-3\nbottom_length_diameters = 10\n",
        )
        .unwrap();
        let run = || Run::new("f6_seta_seed1".into(), dir.clone(), BTreeMap::new());
        // Frozen on the bottom, frozen touching the corner from below, free under the corner:
        // all possible with the rule of today.
        let fine = "# x y r frozen id\n\
                    5e-3 5e-4 5e-4 1 0\n\
                    1.0003e-2 -4e-4 5e-4 1 1\n\
                    1e-2 -3e-3 5e-4 0 2\n";
        std::fs::write(dir.join("final.txt"), fine).unwrap();
        assert!(run().problems().is_empty(), "{:?}", run().problems());
        assert_eq!(run().frozen_off_the_bottom(), 0);
        // Frozen 1.5 mm and 2.5 mm under the segment: only the old rule froze them.
        let old = format!("{fine}9.99e-3 -1.5e-3 5e-4 1 3\n9.99e-3 -2.5e-3 5e-4 1 4\n");
        std::fs::write(dir.join("final.txt"), old).unwrap();
        assert_eq!(run().frozen_off_the_bottom(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unreadable_files_of_a_run_are_named_not_skipped() {
        let dir = std::env::temp_dir().join(format!("magpile-report-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let values: BTreeMap<String, String> = [("steady_state_start_step", "100")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let run = || Run::new("r".into(), dir.clone(), values.clone());
        // Neither config.txt nor final.txt: both named, the values that need them unknown.
        let problems = run().problems();
        assert_eq!(problems.len(), 2, "{problems:?}");
        assert!(
            problems[0].starts_with("cannot read config.txt"),
            "{problems:?}"
        );
        assert!(problems[1].starts_with("final.txt"), "{problems:?}");
        assert_eq!(run().other_parameters(), "?");
        assert!(run().shape().0.is_nan());
        // A config.txt that does not parse: the line and the reason.
        std::fs::write(
            dir.join("config.txt"),
            "time_step = 5e-6\nforce_ratio = six\n",
        )
        .unwrap();
        let problems = run().problems();
        assert!(problems[0].contains("line 2"), "{problems:?}");
        assert_eq!(run().time_step_s(), PAPER_TIME_STEP_S);
        std::fs::write(dir.join("config.txt"), "time_step = 2.5e-6\n").unwrap();
        assert_eq!(run().problems().len(), 1);
        assert_eq!(run().time_step_s(), 2.5e-6);
        // The event files: the steady ones kept, a malformed line an error naming it.
        std::fs::write(
            dir.join("outflow.csv"),
            "particle_id,step\n3,50\n4,150\n5,250\n",
        )
        .unwrap();
        assert_eq!(run().steady_outflow_steps(), Ok(vec![150, 250]));
        std::fs::write(dir.join("outflow.csv"), "particle_id,step\n3,50\n4,1x0\n").unwrap();
        let e = run().steady_outflow_steps().unwrap_err();
        assert!(e.ends_with("outflow.csv:3: not PARTICLE_ID,STEP"), "{e}");
        std::fs::write(dir.join("outflow.csv"), "3,50\n").unwrap();
        assert!(run().steady_outflow_steps().unwrap_err().contains("header"));
        let header = "start_step,end_step,size,duration_steps,duration_s\n";
        std::fs::write(
            dir.join("avalanches.csv"),
            format!("{header}50,60,2,10,0.00005\n120,180,3,60,0.0003\n"),
        )
        .unwrap();
        let a = run().steady_avalanches().unwrap();
        assert_eq!(a.len(), 1);
        assert_eq!((a[0].start_step, a[0].size), (120, 3));
        std::fs::write(
            dir.join("avalanches.csv"),
            format!("{header}120,180,3,60\n"),
        )
        .unwrap();
        let e = run().steady_avalanches().unwrap_err();
        assert!(e.contains("avalanches.csv:2:"), "{e}");
        std::fs::remove_file(dir.join("avalanches.csv")).unwrap();
        assert!(run()
            .steady_avalanches()
            .unwrap_err()
            .starts_with("cannot read"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_size_form_transition_is_the_largest_drop_of_gamma() {
        let e = 0.05;
        let (text, bracket) = transition_by_size_gamma(&[
            (4.0, 1.5, e),
            (6.0, 1.2, e),
            (8.0, 0.85, e),
            (10.0, 0.15, e),
        ]);
        assert!(text.starts_with("between f = 8 and f = 10"), "{text}");
        // f = 7 is not between 8 and 10.
        assert_eq!(fc_verdict(bracket, (4.0, 10.0), "between the two f"), "no");
        assert!(transition_by_size_gamma(&[(0.0, 0.3, e), (2.0, 1.0, e)])
            .0
            .contains("never drops"));
        assert!(transition_by_size_gamma(&[(0.0, 0.3, e)])
            .0
            .starts_with("n/a"));
        // A drop within the errors is no transition: 2.46 ± 0.30 → 2.45 ± 0.42.
        let (text, bracket) = transition_by_size_gamma(&[(6.0, 2.46, 0.30), (10.0, 2.45, 0.42)]);
        assert!(
            text.contains("never drops by more than twice its error"),
            "{text}"
        );
        assert_eq!(bracket, None);
        // 1.29 ± 0.08 → 0.56 ± 0.04 is one (0.73 > 2 × 0.089).
        let (_, bracket) = transition_by_size_gamma(&[(6.0, 1.29, 0.08), (8.0, 0.56, 0.04)]);
        assert_eq!(bracket, Some((6.0, 8.0)));
    }
    #[test]
    fn a_run_off_the_papers_model_names_its_other_parameters() {
        let dir = std::env::temp_dir().join(format!("magpile-report-other-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let run = |set: &str, c: &Config| {
            let text: String = c
                .parameters()
                .iter()
                .map(|(k, v)| format!("{k} = {v}\n"))
                .collect();
            std::fs::write(dir.join("config.txt"), text).unwrap();
            Run::new(
                "r".into(),
                dir.clone(),
                [("set".to_string(), format!("\"{set}\""))]
                    .into_iter()
                    .collect(),
            )
            .other_parameters()
        };
        // Seed, insertions and k are in the runs table, not "other".
        let mut c = Config::paper(PaperSet::B, 6.0);
        c.seed = 3;
        c.insertion_count = 500;
        c.magnetic_refresh_interval = 10;
        assert_eq!(run("b", &c), "");
        c.removal = magpile::Removal::BeyondCutoff;
        assert_eq!(run("b", &c), "removal = beyond_cutoff");
        let mut c = Config::paper(PaperSet::C, 12.0);
        c.side_wall_fraction = 0.02;
        c.time_step = 2.5e-6;
        assert_eq!(
            run("c", &c),
            "time_step = 0.0000025, side_wall_fraction = 0.02"
        );
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(run_without_config(), "?");
    }

    fn run_without_config() -> String {
        Run::new("r".into(), PathBuf::from("/nonexistent"), BTreeMap::new()).other_parameters()
    }
}
