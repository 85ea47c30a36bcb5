//! Avalanches from the stream of outflow events.
//!
//! The paper (Sec. "Simulation method") defines an avalanche as a run of outflow events — an
//! *event* is an integration step in which at least one particle leaves the system — such that
//! "the time between two consecutive events is smaller than" the time of 3000 integration steps.
//!
//! # Gap rule
//!
//! Two consecutive events at steps `a ≤ b` belong to the same avalanche if and only if
//! `b − a < gap_threshold_steps` (strictly smaller, as in the paper). A gap exactly equal to the
//! threshold **splits**. Several particles leaving in the same step (gap 0) always belong to the
//! same avalanche.
//!
//! For each avalanche we record its *size* (number of particles that left), its first and last
//! event step, and its *duration* `end_step − start_step` in steps and in seconds. A
//! single-event avalanche therefore has duration 0 (one or more particles leaving in one step).
//!
//! [`detect_avalanches`] works on a recorded stream; [`AvalancheDetector`] does the same
//! incrementally while a simulation runs, and yields exactly the same avalanches.

use std::fmt;

/// The gap threshold used in the paper: 3000 integration steps (steps).
pub const PAPER_GAP_THRESHOLD_STEPS: u64 = 3000;

/// The integration time step used in the paper: 5 µs (seconds).
pub const PAPER_TIME_STEP_S: f64 = 5e-6;

/// One particle leaving the system.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct OutflowEvent {
    /// Stable identifier of the particle that left (dimensionless).
    pub particle_id: u64,
    /// Integration step in which it left (steps).
    pub step: u64,
}

impl From<(u64, u64)> for OutflowEvent {
    /// `(particle id, step)`.
    fn from((particle_id, step): (u64, u64)) -> Self {
        OutflowEvent { particle_id, step }
    }
}

/// Parameters of the avalanche definition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AvalancheOptions {
    /// Gap threshold (steps): consecutive events closer than this join one avalanche; a gap
    /// equal to or larger than it splits. Must be ≥ 1. Default 3000, the paper's value.
    pub gap_threshold_steps: u64,
    /// Integration time step (seconds), used to express durations in seconds. Must be finite
    /// and > 0. Default 5 µs, the paper's value.
    pub dt_s: f64,
}

impl Default for AvalancheOptions {
    fn default() -> Self {
        AvalancheOptions {
            gap_threshold_steps: PAPER_GAP_THRESHOLD_STEPS,
            dt_s: PAPER_TIME_STEP_S,
        }
    }
}

impl AvalancheOptions {
    fn validate(&self) -> Result<(), AvalancheError> {
        if self.gap_threshold_steps == 0 {
            return Err(AvalancheError::InvalidOptions(
                "gap_threshold_steps must be at least 1",
            ));
        }
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return Err(AvalancheError::InvalidOptions(
                "dt_s must be finite and positive",
            ));
        }
        Ok(())
    }
}

/// One avalanche: a maximal run of outflow events whose consecutive gaps are below the
/// threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Avalanche {
    /// Avalanche size: number of particles that left (particles), ≥ 1.
    pub size: u64,
    /// Step of the first outflow event (steps).
    pub start_step: u64,
    /// Step of the last outflow event (steps).
    pub end_step: u64,
    /// Avalanche duration `end_step − start_step` (steps); 0 for a single-event avalanche.
    pub duration_steps: u64,
    /// Avalanche duration `duration_steps × dt` (seconds).
    pub duration_s: f64,
}

/// Errors of the avalanche detection.
#[derive(Clone, Debug, PartialEq)]
pub enum AvalancheError {
    /// An event (or a clock update) is earlier than what came before it. `index` is the
    /// 0-based position of the offending event in the stream (for a clock update through
    /// [`AvalancheDetector::advance_to`], the number of events pushed so far).
    Unsorted {
        /// Position of the offending event in the stream.
        index: u64,
        /// The latest step seen before it (steps).
        previous_step: u64,
        /// The offending step (steps).
        step: u64,
    },
    /// A parameter is out of range.
    InvalidOptions(&'static str),
}

impl fmt::Display for AvalancheError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AvalancheError::Unsorted {
                index,
                previous_step,
                step,
            } => write!(
                f,
                "outflow events not in step order: event {index} at step {step} after step {previous_step}"
            ),
            AvalancheError::InvalidOptions(why) => write!(f, "invalid avalanche options: {why}"),
        }
    }
}

impl std::error::Error for AvalancheError {}

fn make_avalanche(size: u64, start_step: u64, end_step: u64, dt_s: f64) -> Avalanche {
    let duration_steps = end_step - start_step;
    Avalanche {
        size,
        start_step,
        end_step,
        duration_steps,
        duration_s: duration_steps as f64 * dt_s,
    }
}

/// Groups a recorded stream of outflow events (in non-decreasing step order; equal steps
/// allowed) into avalanches, by the gap rule of the module documentation.
///
/// Returns the avalanches in time order; every event belongs to exactly one of them, so the
/// sizes add up to `events.len()`. An empty stream gives no avalanche.
///
/// # Errors
/// [`AvalancheError::Unsorted`] if a step is smaller than the previous one;
/// [`AvalancheError::InvalidOptions`] for a zero threshold or a non-positive time step.
pub fn detect_avalanches(
    events: &[OutflowEvent],
    options: &AvalancheOptions,
) -> Result<Vec<Avalanche>, AvalancheError> {
    options.validate()?;
    let mut out = Vec::new();
    let Some(first) = events.first() else {
        return Ok(out);
    };
    let (mut start, mut last, mut size) = (first.step, first.step, 1u64);
    for (index, event) in events.iter().enumerate().skip(1) {
        if event.step < last {
            return Err(AvalancheError::Unsorted {
                index: index as u64,
                previous_step: last,
                step: event.step,
            });
        }
        if event.step - last >= options.gap_threshold_steps {
            out.push(make_avalanche(size, start, last, options.dt_s));
            start = event.step;
            size = 0;
        }
        last = event.step;
        size += 1;
    }
    out.push(make_avalanche(size, start, last, options.dt_s));
    Ok(out)
}

/// Incremental avalanche detection, for use while a simulation runs.
///
/// Feed it the outflow events in step order with [`push`](Self::push) and, optionally, tell it
/// the current step with [`advance_to`](Self::advance_to). An avalanche is *complete* once the
/// current step is ≥ its last event step + threshold (no later event can join it any more); it
/// is then returned by the call that made it complete. At the end of the run call
/// [`finish`](Self::finish) to flush the avalanche still open. Fed the same events, the detector
/// returns exactly what [`detect_avalanches`] returns, however the `advance_to` calls are
/// interleaved; no event is ever lost.
///
/// A rejected (out-of-order) event or clock update leaves the detector unchanged.
#[derive(Clone, Debug)]
pub struct AvalancheDetector {
    options: AvalancheOptions,
    /// Open avalanche: (size, start step, last event step).
    open: Option<(u64, u64, u64)>,
    /// Latest step seen, from an event or a clock update (steps).
    clock: Option<u64>,
    /// Number of events accepted so far.
    events_seen: u64,
}

impl AvalancheDetector {
    /// A detector with the given definition.
    ///
    /// # Errors
    /// [`AvalancheError::InvalidOptions`] for a zero threshold or a non-positive time step.
    pub fn new(options: AvalancheOptions) -> Result<Self, AvalancheError> {
        options.validate()?;
        Ok(AvalancheDetector {
            options,
            open: None,
            clock: None,
            events_seen: 0,
        })
    }

    /// The definition in use.
    pub fn options(&self) -> &AvalancheOptions {
        &self.options
    }

    /// Number of events accepted so far (events).
    pub fn events_seen(&self) -> u64 {
        self.events_seen
    }

    /// Size of the avalanche still open, 0 if none (particles).
    pub fn open_size(&self) -> u64 {
        self.open.map_or(0, |(size, _, _)| size)
    }

    fn check_clock(&self, step: u64) -> Result<(), AvalancheError> {
        match self.clock {
            Some(previous_step) if step < previous_step => Err(AvalancheError::Unsorted {
                index: self.events_seen,
                previous_step,
                step,
            }),
            _ => Ok(()),
        }
    }

    /// Closes the open avalanche if `step` is at least its last event + threshold.
    fn close_if_complete(&mut self, step: u64) -> Option<Avalanche> {
        match self.open {
            Some((size, start, last)) if step - last >= self.options.gap_threshold_steps => {
                self.open = None;
                Some(make_avalanche(size, start, last, self.options.dt_s))
            }
            _ => None,
        }
    }

    /// Accepts one outflow event. Returns the previous avalanche if this event is the first
    /// one after a gap ≥ threshold (the previous avalanche is then complete).
    ///
    /// # Errors
    /// [`AvalancheError::Unsorted`] if the event's step is before the latest event or clock
    /// update; the event is then not recorded.
    pub fn push(&mut self, event: OutflowEvent) -> Result<Option<Avalanche>, AvalancheError> {
        self.check_clock(event.step)?;
        let completed = self.close_if_complete(event.step);
        self.open = Some(match self.open {
            Some((size, start, _)) => (size + 1, start, event.step),
            None => (1, event.step, event.step),
        });
        self.clock = Some(event.step);
        self.events_seen += 1;
        Ok(completed)
    }

    /// Tells the detector that the simulation has reached `step`: every event before `step`
    /// has been pushed (events *at* `step` may still follow). Returns the open avalanche if it
    /// is now complete.
    ///
    /// # Errors
    /// [`AvalancheError::Unsorted`] if `step` is before the latest event or clock update.
    pub fn advance_to(&mut self, step: u64) -> Result<Option<Avalanche>, AvalancheError> {
        self.check_clock(step)?;
        self.clock = Some(step);
        Ok(self.close_if_complete(step))
    }

    /// Ends the stream: returns the open avalanche, if any, even though a later event could
    /// in principle still have joined it. The detector stays usable; its clock is kept.
    pub fn finish(&mut self) -> Option<Avalanche> {
        self.open
            .take()
            .map(|(size, start, last)| make_avalanche(size, start, last, self.options.dt_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(steps: &[u64]) -> Vec<OutflowEvent> {
        steps
            .iter()
            .enumerate()
            .map(|(i, &step)| OutflowEvent {
                particle_id: i as u64,
                step,
            })
            .collect()
    }

    fn opts(threshold: u64) -> AvalancheOptions {
        AvalancheOptions {
            gap_threshold_steps: threshold,
            dt_s: 5e-6,
        }
    }

    fn summary(av: &[Avalanche]) -> Vec<(u64, u64, u64)> {
        av.iter()
            .map(|a| (a.size, a.start_step, a.end_step))
            .collect()
    }

    #[test]
    fn no_events_no_avalanche() {
        assert!(detect_avalanches(&[], &opts(3000)).unwrap().is_empty());
        let mut d = AvalancheDetector::new(opts(3000)).unwrap();
        assert_eq!(d.advance_to(1_000_000).unwrap(), None);
        assert_eq!(d.finish(), None);
    }

    #[test]
    fn single_event_is_one_avalanche_of_zero_duration() {
        let av = detect_avalanches(&ev(&[42]), &opts(3000)).unwrap();
        assert_eq!(
            av,
            vec![Avalanche {
                size: 1,
                start_step: 42,
                end_step: 42,
                duration_steps: 0,
                duration_s: 0.0
            }]
        );
    }

    #[test]
    fn gap_just_below_threshold_joins() {
        let av = detect_avalanches(&ev(&[100, 3099]), &opts(3000)).unwrap();
        assert_eq!(summary(&av), vec![(2, 100, 3099)]);
        assert_eq!(av[0].duration_steps, 2999);
        // 2999 steps × 5 µs; the product is exact to rounding.
        assert!((av[0].duration_s - 2999.0 * 5e-6).abs() < 1e-15);
    }

    #[test]
    fn gap_equal_to_threshold_splits() {
        let av = detect_avalanches(&ev(&[100, 3100]), &opts(3000)).unwrap();
        assert_eq!(summary(&av), vec![(1, 100, 100), (1, 3100, 3100)]);
    }

    #[test]
    fn gap_above_threshold_splits() {
        let av = detect_avalanches(&ev(&[100, 3101, 3105]), &opts(3000)).unwrap();
        assert_eq!(summary(&av), vec![(1, 100, 100), (2, 3101, 3105)]);
        assert_eq!(av[1].duration_steps, 4);
    }

    #[test]
    fn same_step_events_count_each_particle() {
        let av = detect_avalanches(&ev(&[7, 7, 7, 9000, 9000]), &opts(3000)).unwrap();
        assert_eq!(summary(&av), vec![(3, 7, 7), (2, 9000, 9000)]);
        assert_eq!(av[0].duration_steps, 0);
    }

    #[test]
    fn long_chain_of_short_gaps_is_one_avalanche() {
        // Gaps of 2999 chained 10 times: each gap joins, so one avalanche spans 29990 steps.
        let steps: Vec<u64> = (0..11).map(|k| 5 + 2999 * k).collect();
        let av = detect_avalanches(&ev(&steps), &opts(3000)).unwrap();
        assert_eq!(summary(&av), vec![(11, 5, 5 + 29990)]);
    }

    #[test]
    fn unsorted_input_is_rejected() {
        let err = detect_avalanches(&ev(&[10, 20, 15]), &opts(3000)).unwrap_err();
        assert_eq!(
            err,
            AvalancheError::Unsorted {
                index: 2,
                previous_step: 20,
                step: 15
            }
        );
        let mut d = AvalancheDetector::new(opts(3000)).unwrap();
        d.push((0, 20).into()).unwrap();
        assert!(d.push((1, 19).into()).is_err());
        // The rejected event left the detector unchanged.
        assert_eq!(d.events_seen(), 1);
        d.advance_to(100).unwrap();
        assert!(d.push((2, 99).into()).is_err());
        assert!(d.advance_to(99).is_err());
        assert_eq!(summary(&[d.finish().unwrap()]), vec![(1, 20, 20)]);
    }

    #[test]
    fn invalid_options_are_rejected() {
        assert!(detect_avalanches(&[], &opts(0)).is_err());
        let bad_dt = AvalancheOptions {
            gap_threshold_steps: 10,
            dt_s: f64::NAN,
        };
        assert!(AvalancheDetector::new(bad_dt).is_err());
    }

    #[test]
    fn detector_completes_when_clock_reaches_last_plus_threshold() {
        let mut d = AvalancheDetector::new(opts(3000)).unwrap();
        assert_eq!(d.push((0, 1000).into()).unwrap(), None);
        assert_eq!(d.push((1, 1500).into()).unwrap(), None);
        assert_eq!(d.advance_to(4499).unwrap(), None); // 4499 − 1500 < 3000: still open
        assert_eq!(d.open_size(), 2);
        let done = d.advance_to(4500).unwrap().unwrap(); // 4500 − 1500 = 3000: complete
        assert_eq!((done.size, done.start_step, done.end_step), (2, 1000, 1500));
        assert_eq!(d.open_size(), 0);
        assert_eq!(d.finish(), None);
    }

    #[test]
    fn detector_returns_previous_avalanche_on_the_event_after_a_gap() {
        let mut d = AvalancheDetector::new(opts(3000)).unwrap();
        assert_eq!(d.push((0, 10).into()).unwrap(), None);
        assert_eq!(d.push((1, 10).into()).unwrap(), None); // same step: joins
        assert_eq!(d.push((2, 3009).into()).unwrap(), None); // gap 2999: joins
        let done = d.push((3, 6009).into()).unwrap().unwrap(); // gap 3000: splits
        assert_eq!((done.size, done.start_step, done.end_step), (3, 10, 3009));
        assert_eq!(done.duration_steps, 2999);
        assert_eq!(d.open_size(), 1);
        assert_eq!(d.events_seen(), 4);
        let last = d.finish().unwrap();
        assert_eq!((last.size, last.start_step, last.end_step), (1, 6009, 6009));
    }

    #[test]
    fn detector_equals_batch_on_random_streams() {
        // A small deterministic generator (SplitMix64) makes bursty streams with gaps around the
        // threshold, and clock updates interleaved at random.
        let mut state = 0x1234_5678_9abc_def0_u64;
        let mut next = move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        for threshold in [1u64, 2, 50, 3000] {
            for _ in 0..20 {
                let n = (next() % 400) as usize;
                let mut step = next() % 10_000;
                let mut events = Vec::with_capacity(n);
                for id in 0..n as u64 {
                    let gap = match next() % 4 {
                        0 => 0,
                        1 => threshold.saturating_sub(1 + next() % 2),
                        2 => threshold + next() % 2,
                        _ => next() % (3 * threshold),
                    };
                    step += gap;
                    events.push(OutflowEvent {
                        particle_id: id,
                        step,
                    });
                }
                let o = opts(threshold);
                let batch = detect_avalanches(&events, &o).unwrap();
                assert_eq!(batch.iter().map(|a| a.size).sum::<u64>(), n as u64);

                let mut det = AvalancheDetector::new(o).unwrap();
                let mut inc = Vec::new();
                let mut clock = 0u64;
                for &e in &events {
                    // Sometimes advance the clock to a random step not past this event.
                    if next() % 3 == 0 && e.step > clock {
                        clock += next() % (e.step - clock + 1);
                        inc.extend(det.advance_to(clock).unwrap());
                    }
                    inc.extend(det.push(e).unwrap());
                    clock = e.step;
                }
                inc.extend(det.advance_to(clock + threshold).unwrap());
                inc.extend(det.finish());
                assert_eq!(inc, batch);
            }
        }
    }
}
