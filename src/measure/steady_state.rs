//! Steady state of a run and time averages over it.
//!
//! The paper: "In the first part of the process the number of particles in the system
//! increased monotonically. After a pile was built, avalanches started, which in a pulsating
//! manner moved particles out of the system. In this way the number of particles began to
//! oscillate around some well defined value. In this latter part we identified the surface
//! particles every 500 integration steps … The average of these quantities over the
//! simulated time gave the measured angle of repose and surface roughness."
//!
//! # Steady-state rule
//!
//! Given the particle count N sampled at increasing steps, the *steady level* N̄ is the mean
//! count over the last half of the samples, and the steady state starts at the **first sample
//! whose count reaches N̄** (N ≥ N̄). While the pile builds up, N grows (nearly) monotonically
//! towards the level it later oscillates around, so the first crossing of that level marks the
//! end of the build-up; it is always found, since some sample of the last half is ≥ its mean.
//! The rule assumes the run is at least twice as long as the build-up; [`SteadyState::drift_z`]
//! checks that: it compares the means of the first and second halves of the steady part, in
//! units of their block-averaged combined standard error. |drift_z| ≲ 3 is consistent with a
//! stationary count; a larger value says the run is too short or the pile still grows.

use super::statistics::{block_average, block_average_owned, BlockAverage, StatsError};

/// Result of the steady-state detection.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyState {
    /// Index of the first steady sample in the series.
    pub start_index: usize,
    /// Step of that sample (steps).
    pub start_step: u64,
    /// Steady level N̄: mean count over the last half of the samples (particles).
    pub level: f64,
    /// (mean of 2nd half − mean of 1st half of the steady part) / combined block-averaged
    /// standard error (dimensionless); NaN if the steady part is too short (< 4 samples) or
    /// has zero error.
    pub drift_z: f64,
}

/// Detects the steady state in a particle-count series of `(step, count)` samples (steps,
/// particles), by the rule of the module documentation.
///
/// # Errors
/// [`StatsError::TooFewPoints`] for fewer than 2 samples; [`StatsError::InvalidArgument`] if
/// the steps do not increase strictly.
pub fn detect_steady_state(counts: &[(u64, u64)]) -> Result<SteadyState, StatsError> {
    let n = counts.len();
    if n < 2 {
        return Err(StatsError::TooFewPoints { needed: 2, got: n });
    }
    if counts.windows(2).any(|w| w[1].0 <= w[0].0) {
        return Err(StatsError::InvalidArgument(
            "sample steps must increase strictly",
        ));
    }
    let half = &counts[n / 2..];
    let level = half.iter().map(|c| c.1 as f64).sum::<f64>() / half.len() as f64;
    let start_index = counts
        .iter()
        .position(|c| c.1 as f64 >= level)
        .unwrap_or(n / 2); // unreachable: a sample of the last half is ≥ its mean
    let steady: Vec<f64> = counts[start_index..].iter().map(|c| c.1 as f64).collect();
    let drift_z = if steady.len() >= 4 {
        let (a, b) = steady.split_at(steady.len() / 2);
        match (block_average(a), block_average(b)) {
            (Ok(a), Ok(b)) => {
                let se = (a.std_error.powi(2) + b.std_error.powi(2)).sqrt();
                if se > 0.0 {
                    (b.mean - a.mean) / se
                } else {
                    f64::NAN
                }
            }
            _ => f64::NAN,
        }
    } else {
        f64::NAN
    };
    Ok(SteadyState {
        start_index,
        start_step: counts[start_index].0,
        level,
        drift_z,
    })
}

/// The surface measured on one snapshot (every 500 steps in the paper).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceSample {
    /// Step of the snapshot (steps).
    pub step: u64,
    /// Angle of repose (degrees).
    pub angle_deg: f64,
    /// Surface roughness (mean diameters).
    pub roughness_d: f64,
}

/// Time averages of the surface over the steady state, with block-averaged errors.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceAverages {
    /// Samples averaged (samples).
    pub samples: usize,
    /// Angle of repose: mean and block-averaged standard error (degrees).
    pub angle_deg: BlockAverage,
    /// Surface roughness: mean and block-averaged standard error (mean diameters).
    pub roughness_d: BlockAverage,
}

/// Averages the surface samples taken at or after `start_step` (steps) — typically
/// [`SteadyState::start_step`] — in the order given (time order). The samples are strongly
/// correlated from one snapshot to the next (500 steps are shorter than an avalanche), which
/// is why the errors come from [`block_average`].
///
/// # Errors
/// [`StatsError::TooFewPoints`] for fewer than 2 samples in range;
/// [`StatsError::InvalidArgument`] for a non-finite value.
pub fn average_surface(
    samples: &[SurfaceSample],
    start_step: u64,
) -> Result<SurfaceAverages, StatsError> {
    let used = || samples.iter().filter(|s| s.step >= start_step);
    average_surface_series(
        used().map(|s| s.angle_deg).collect(),
        used().map(|s| s.roughness_d).collect(),
    )
}

/// [`average_surface`] of the steady samples' angles (degrees) and roughnesses (mean
/// diameters), given as two series of one length, which it consumes (no copy is made).
///
/// # Errors
/// As [`average_surface`]; [`StatsError::InvalidArgument`] if the lengths differ.
pub fn average_surface_series(
    angle_deg: Vec<f64>,
    roughness_d: Vec<f64>,
) -> Result<SurfaceAverages, StatsError> {
    if angle_deg.len() != roughness_d.len() {
        return Err(StatsError::InvalidArgument(
            "angle and roughness series differ in length",
        ));
    }
    Ok(SurfaceAverages {
        samples: angle_deg.len(),
        angle_deg: block_average_owned(angle_deg)?,
        roughness_d: block_average_owned(roughness_d)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Build-up ramp 0 → 1000 particles over 100 samples (10 per sample), then a count
    /// oscillating around 1000 with ±20 uniform noise for 400 samples; samples every 500 steps.
    fn ramp_then_noise(seed: u64) -> Vec<(u64, u64)> {
        let mut rng = Rng::new(seed);
        (0..500u64)
            .map(|k| {
                let n = if k < 100 {
                    10 * k
                } else {
                    (1000.0 + rng.uniform_in(-20.0, 20.0)).round() as u64
                };
                (500 * k, n)
            })
            .collect()
    }

    #[test]
    fn steady_state_starts_where_the_ramp_reaches_the_level() {
        for seed in 0..5 {
            let s = detect_steady_state(&ramp_then_noise(seed)).unwrap();
            // Level: mean of 250 uniform ±20 values, standard error 11.5/√250 = 0.73; 3 is
            // 4 standard errors.
            assert!((s.level - 1000.0).abs() < 3.0, "{s:?}");
            // The ramp rises 10 particles per sample and the plateau's first samples exceed
            // the level with probability ≈ 1/2 each: the first crossing is at sample 100
            // (ramp ends at 990) plus a geometric wait, ≤ 10 samples with probability
            // 1 − 2⁻¹⁰ per seed.
            assert!((100..=110).contains(&s.start_index), "{s:?}");
            assert_eq!(s.start_step, 500 * s.start_index as u64);
            // Stationary after the start: drift within 4 combined standard errors.
            assert!(s.drift_z.abs() < 4.0, "{s:?}");
        }
    }

    #[test]
    fn still_growing_pile_shows_a_drift() {
        // A count that never stops growing: the rule still returns a start, but the drift
        // statistic flags it (the two halves differ by ~100 particles against an error of
        // about 1 particle).
        let mut rng = Rng::new(1);
        let counts: Vec<(u64, u64)> = (0..400u64)
            .map(|k| (k, (k as f64 + rng.uniform_in(-5.0, 5.0)).max(0.0) as u64))
            .collect();
        let s = detect_steady_state(&counts).unwrap();
        assert!(s.drift_z > 10.0, "{s:?}");
    }

    #[test]
    fn steady_state_input_checks() {
        assert!(detect_steady_state(&[(0, 1)]).is_err());
        assert!(detect_steady_state(&[(5, 1), (5, 2)]).is_err());
        let flat = detect_steady_state(&[(0, 7), (1, 7), (2, 7)]).unwrap();
        assert_eq!((flat.start_index, flat.level), (0, 7.0));
    }

    #[test]
    fn surface_average_ignores_build_up_and_has_honest_errors() {
        // Before step 50 000 the "pile" is building up (angle 0); afterwards the angle is an
        // AR(1) process around 25° (φ = 0.8, innovations ±1° uniform) and the roughness a
        // constant 0.7 D plus white noise.
        let mut rng = Rng::new(11);
        let mut a = 0.0;
        let samples: Vec<SurfaceSample> = (0..20_000u64)
            .map(|k| {
                let step = 500 * k;
                if step < 50_000 {
                    SurfaceSample {
                        step,
                        angle_deg: 0.0,
                        roughness_d: 5.0,
                    }
                } else {
                    a = 0.8 * a + rng.uniform_in(-1.0, 1.0);
                    SurfaceSample {
                        step,
                        angle_deg: 25.0 + a,
                        roughness_d: 0.7 + rng.uniform_in(-0.1, 0.1),
                    }
                }
            })
            .collect();
        let avg = average_surface(&samples, 50_000).unwrap();
        assert_eq!(avg.samples, 20_000 - 100);
        // True errors: angle Var = (1/3)/(1−0.64), times (1+φ)/(1−φ) = 9 for the mean;
        // roughness white, 0.0577/√n. Means within 4 true standard errors; estimated
        // errors within 25 % of the truth (blocking scatter ≈ 7 %, see statistics tests).
        let n = avg.samples as f64;
        let se_angle = ((1.0 / 3.0) / 0.36 * 9.0 / n).sqrt();
        let se_rough = (0.01f64 / 3.0 / n).sqrt();
        assert!((avg.angle_deg.mean - 25.0).abs() < 4.0 * se_angle);
        assert!((avg.roughness_d.mean - 0.7).abs() < 4.0 * se_rough);
        assert!((avg.angle_deg.std_error / se_angle - 1.0).abs() < 0.25);
        assert!((avg.roughness_d.std_error / se_rough - 1.0).abs() < 0.25);
        assert!(average_surface(&samples, u64::MAX).is_err());
    }
}
