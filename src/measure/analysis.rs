//! A run-long accumulator of the paper's measurements, for the engine loop or the C API:
//! feed it outflow events, particle counts and surface samples as the run goes, and ask for
//! the steady state, the surface averages and the avalanches at the end (or at any time).

use super::avalanches::{
    Avalanche, AvalancheDetector, AvalancheError, AvalancheOptions, OutflowEvent,
};
use super::statistics::StatsError;
use super::steady_state::{
    average_surface, detect_steady_state, SteadyState, SurfaceAverages, SurfaceSample,
};

/// Accumulates one run. Memory: one entry per count sample, surface sample and avalanche,
/// unless the series are moved out as the run goes ([`Analysis::take_series`]).
#[derive(Clone, Debug)]
pub struct Analysis {
    detector: AvalancheDetector,
    avalanches: Vec<Avalanche>,
    counts: Vec<(u64, u64)>,
    surface: Vec<SurfaceSample>,
    /// Count samples moved out by `take_series` (samples).
    counts_taken: u64,
    /// Step of the latest count sample, taken or not (steps).
    last_count_step: Option<u64>,
}

impl Analysis {
    /// An empty analysis with the given avalanche definition.
    ///
    /// # Errors
    /// [`AvalancheError::InvalidOptions`] for invalid options.
    pub fn new(options: AvalancheOptions) -> Result<Self, AvalancheError> {
        Ok(Analysis {
            detector: AvalancheDetector::new(options)?,
            avalanches: Vec::new(),
            counts: Vec::new(),
            surface: Vec::new(),
            counts_taken: 0,
            last_count_step: None,
        })
    }

    /// Records one outflow event (particle id, step in steps), in step order.
    ///
    /// # Errors
    /// [`AvalancheError::Unsorted`] for an event earlier than what came before.
    pub fn record_outflow(&mut self, event: OutflowEvent) -> Result<(), AvalancheError> {
        self.avalanches.extend(self.detector.push(event)?);
        Ok(())
    }

    /// Records the number of particles in the system (particles) at `step` (steps) and
    /// tells the avalanche detector that the run has reached `step`.
    ///
    /// # Errors
    /// [`AvalancheError::Unsorted`] if `step` is not after the previous count sample or is
    /// before the latest outflow event.
    pub fn record_count(&mut self, step: u64, count: u64) -> Result<(), AvalancheError> {
        if let Some(previous_step) = self.last_count_step {
            if step <= previous_step {
                return Err(AvalancheError::Unsorted {
                    index: self.counts_taken + self.counts.len() as u64,
                    previous_step,
                    step,
                });
            }
        }
        self.avalanches.extend(self.detector.advance_to(step)?);
        self.counts.push((step, count));
        self.last_count_step = Some(step);
        Ok(())
    }

    /// Records one surface measurement (step in steps, angle in degrees, roughness in mean
    /// diameters).
    pub fn record_surface(&mut self, sample: SurfaceSample) {
        self.surface.push(sample);
    }

    /// Completed avalanches so far, in time order (the open one is not included).
    pub fn avalanches(&self) -> &[Avalanche] {
        &self.avalanches
    }

    /// Closes the open avalanche (end of the run) and returns all avalanches.
    pub fn finish(&mut self) -> &[Avalanche] {
        self.avalanches.extend(self.detector.finish());
        &self.avalanches
    }

    /// The surface samples recorded (since the last [`Analysis::take_series`]), in order.
    pub fn surface_samples(&self) -> &[SurfaceSample] {
        &self.surface
    }

    /// The particle-count samples `(step, count)` recorded (since the last
    /// [`Analysis::take_series`]) (steps, particles).
    pub fn counts(&self) -> &[(u64, u64)] {
        &self.counts
    }

    /// Moves the count and surface samples recorded so far out of the analysis, for a caller
    /// that writes them to disk as the run goes so that memory stays flat however long the
    /// run is (a paper run records 72 000 of each, a long f = 0 run 864 000). The avalanche
    /// detection is not affected. Once a series has been taken, the methods that need the
    /// whole series ([`Analysis::steady_state`], [`Analysis::surface_averages`],
    /// [`Analysis::steady_avalanches`]) refuse with an error instead of answering from a
    /// part of it; the caller computes them from its copy with [`detect_steady_state`] and
    /// [`average_surface`].
    pub fn take_series(&mut self) -> (Vec<(u64, u64)>, Vec<SurfaceSample>) {
        self.counts_taken += self.counts.len() as u64;
        (
            std::mem::take(&mut self.counts),
            std::mem::take(&mut self.surface),
        )
    }

    /// Whether part of the series has been moved out with [`Analysis::take_series`].
    pub fn series_taken(&self) -> bool {
        self.counts_taken > 0
    }

    fn whole_series(&self) -> Result<(), StatsError> {
        if self.series_taken() {
            return Err(StatsError::InvalidArgument(
                "the count and surface series were taken out of the analysis (take_series); \
                 compute the steady state from the caller's copy",
            ));
        }
        Ok(())
    }

    /// The steady state of the count series (see [`detect_steady_state`]).
    ///
    /// # Errors
    /// As [`detect_steady_state`]; [`StatsError::InvalidArgument`] once the series has been
    /// taken.
    pub fn steady_state(&self) -> Result<SteadyState, StatsError> {
        self.whole_series()?;
        detect_steady_state(&self.counts)
    }

    /// Surface averages over the steady state.
    ///
    /// # Errors
    /// As [`detect_steady_state`] and [`average_surface`]; [`StatsError::InvalidArgument`]
    /// once the series has been taken.
    pub fn surface_averages(&self) -> Result<SurfaceAverages, StatsError> {
        let start = self.steady_state()?.start_step;
        average_surface(&self.surface, start)
    }

    /// Completed avalanches that started in the steady state (at or after its start step).
    ///
    /// # Errors
    /// As [`detect_steady_state`]; [`StatsError::InvalidArgument`] once the series has been
    /// taken.
    pub fn steady_avalanches(&self) -> Result<Vec<Avalanche>, StatsError> {
        let start = self.steady_state()?.start_step;
        Ok(self
            .avalanches
            .iter()
            .copied()
            .filter(|a| a.start_step >= start)
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::avalanches::detect_avalanches;

    #[test]
    fn analysis_matches_batch_detection_and_steady_state() {
        // Counts rise 1 per 3000 steps for 100 samples, then stay at 100 while outflow events
        // come in bursts of 5 every 30 000 steps.
        let mut a = Analysis::new(AvalancheOptions::default()).unwrap();
        let mut events = Vec::new();
        let mut id = 0;
        for k in 0..400u64 {
            let step = 3000 * k;
            if k >= 100 && k % 10 == 0 {
                for j in 0..5 {
                    let e = OutflowEvent {
                        particle_id: id,
                        step: step + 100 * j,
                    };
                    id += 1;
                    events.push(e);
                }
            }
            // Events of this interval are recorded before the count at its end.
            for e in events
                .iter()
                .filter(|e| e.step >= step.saturating_sub(3000) && e.step < step)
            {
                a.record_outflow(*e).unwrap();
            }
            a.record_count(step, k.min(100)).unwrap();
            a.record_surface(SurfaceSample {
                step,
                angle_deg: 20.0 + (k % 3) as f64,
                roughness_d: 0.7,
            });
        }
        let last_step = 3000 * 399;
        for e in events.iter().filter(|e| e.step >= last_step) {
            a.record_outflow(*e).unwrap();
        }
        let all = a.finish().to_vec();
        assert_eq!(
            all,
            detect_avalanches(&events, &AvalancheOptions::default()).unwrap()
        );
        assert!(all.iter().all(|v| v.size == 5 && v.duration_steps == 400));
        let s = a.steady_state().unwrap();
        assert_eq!((s.start_index, s.level), (100, 100.0));
        assert_eq!(a.steady_avalanches().unwrap().len(), all.len());
        let avg = a.surface_averages().unwrap();
        assert_eq!(avg.samples, 300);
        // Angles 20, 21, 22 in equal shares over 300 samples: mean 21 exactly (to rounding).
        assert!((avg.angle_deg.mean - 21.0).abs() < 1e-12);
        assert!(a.record_count(0, 1).is_err());
    }

    #[test]
    fn taking_the_series_keeps_the_avalanches_and_refuses_partial_answers() {
        // The same record fed to two analyses; one has its series taken every 7 samples.
        // Avalanches must be identical (the detector does not use the series), the taken
        // pieces must concatenate to the whole series, the order check must still see the
        // last taken step, and the whole-series answers must refuse, not answer from a part.
        let mut whole = Analysis::new(AvalancheOptions::default()).unwrap();
        let mut streamed = Analysis::new(AvalancheOptions::default()).unwrap();
        let (mut counts, mut surface) = (Vec::new(), Vec::new());
        for k in 0..200u64 {
            let step = 500 * (k + 1);
            for a in [&mut whole, &mut streamed] {
                if k % 9 == 0 {
                    for j in 0..3 {
                        a.record_outflow(OutflowEvent {
                            particle_id: 3 * k + j,
                            step: step - 400 + 10 * j,
                        })
                        .unwrap();
                    }
                }
                // A ramp to 50, then 50–52 (not constant, so the drift test is finite).
                a.record_count(step, k.min(50) + if k >= 50 { k % 3 } else { 0 })
                    .unwrap();
                a.record_surface(SurfaceSample {
                    step,
                    angle_deg: 20.0 + (k % 5) as f64,
                    roughness_d: 1.0,
                });
            }
            if k % 7 == 6 {
                let (c, s) = streamed.take_series();
                counts.extend(c);
                surface.extend(s);
            }
        }
        let (c, s) = streamed.take_series();
        counts.extend(c);
        surface.extend(s);
        assert_eq!(counts, whole.counts());
        assert_eq!(surface, whole.surface_samples());
        assert!(streamed.series_taken() && !whole.series_taken());
        assert!(streamed.steady_state().is_err());
        assert!(streamed.surface_averages().is_err());
        assert!(streamed.steady_avalanches().is_err());
        assert_eq!(
            detect_steady_state(&counts).unwrap(),
            whole.steady_state().unwrap()
        );
        assert!(matches!(
            streamed.record_count(500 * 200, 1),
            Err(AvalancheError::Unsorted { index: 200, .. })
        ));
        assert_eq!(streamed.finish(), whole.finish());
    }
}
