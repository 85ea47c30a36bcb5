//! Statistics for the paper's measurements: log-binned distributions of avalanche sizes and
//! durations, the mean duration per size and the *average avalanche flow*, the stretched
//! exponential fit `P(x) = P0·exp[−(x/x0)^γ]`, the scaling collapses `P(s,f) = f⁻¹Q(s/f)` and
//! `P(τ,f) = f^{−1/2}Q(τ/f^{1/2})`, straight-line least squares, and block averaging of
//! correlated time series (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)).
//!
//! Everything is plain `f64` arithmetic on slices; nothing here knows about the engine.

use std::collections::BTreeMap;
use std::fmt;

use super::avalanches::Avalanche;

/// Errors of the statistics routines.
#[derive(Clone, Debug, PartialEq)]
pub enum StatsError {
    /// Too few usable data points for the requested estimate.
    TooFewPoints {
        /// Points needed.
        needed: usize,
        /// Points available.
        got: usize,
    },
    /// An argument is NaN, infinite, out of range or inconsistent.
    InvalidArgument(&'static str),
    /// The data determine no solution (e.g. all abscissae equal, or a fit did not converge).
    Degenerate(&'static str),
}

impl fmt::Display for StatsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StatsError::TooFewPoints { needed, got } => {
                write!(f, "too few data points: need {needed}, got {got}")
            }
            StatsError::InvalidArgument(why) => write!(f, "invalid argument: {why}"),
            StatsError::Degenerate(why) => write!(f, "degenerate data: {why}"),
        }
    }
}

impl std::error::Error for StatsError {}

// ---------------------------------------------------------------------------------------------
// Straight-line least squares
// ---------------------------------------------------------------------------------------------

/// Result of an ordinary least-squares straight-line fit `y = intercept + slope·x`
/// (vertical residuals). Units: `slope` in units of y per unit of x, `intercept` and the
/// residual measures in units of y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    /// Number of points used (points).
    pub n: usize,
    /// Slope (y-unit per x-unit).
    pub slope: f64,
    /// Intercept at x = 0 (y-unit).
    pub intercept: f64,
    /// Standard error of the slope from the residual scatter, `residual_std / √Sxx`
    /// (y-unit per x-unit); NaN for n = 2.
    pub slope_std_error: f64,
    /// Standard error of the intercept (y-unit); NaN for n = 2.
    pub intercept_std_error: f64,
    /// Residual standard deviation with n − 2 degrees of freedom, `√(Σr²/(n−2))` (y-unit);
    /// the unbiased estimate of the noise on y. NaN for n = 2.
    pub residual_std: f64,
    /// Root-mean-square residual `√(Σr²/n)` (y-unit): the standard deviation of the points
    /// about the line (the residuals of a least-squares line have zero mean).
    pub rms_residual: f64,
}

impl LineFit {
    /// The fitted value at `x` (y-unit).
    pub fn at(&self, x: f64) -> f64 {
        self.intercept + self.slope * x
    }
}

/// Ordinary least-squares straight line through the points `(x[i], y[i])`.
///
/// # Errors
/// [`StatsError::InvalidArgument`] for different lengths or non-finite values;
/// [`StatsError::TooFewPoints`] for fewer than 2 points; [`StatsError::Degenerate`] if all
/// `x` are equal.
pub fn fit_line(x: &[f64], y: &[f64]) -> Result<LineFit, StatsError> {
    if x.len() != y.len() {
        return Err(StatsError::InvalidArgument("x and y differ in length"));
    }
    let n = x.len();
    if n < 2 {
        return Err(StatsError::TooFewPoints { needed: 2, got: n });
    }
    if x.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(StatsError::InvalidArgument("x and y must be finite"));
    }
    let nf = n as f64;
    let mx = x.iter().sum::<f64>() / nf;
    let my = y.iter().sum::<f64>() / nf;
    let mut sxx = 0.0;
    let mut sxy = 0.0;
    for i in 0..n {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
    }
    if sxx <= 0.0 || !sxx.is_finite() {
        return Err(StatsError::Degenerate("all x values are equal"));
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ssr: f64 = (0..n)
        .map(|i| (y[i] - intercept - slope * x[i]).powi(2))
        .sum();
    let (residual_std, slope_se, intercept_se) = if n > 2 {
        let s = (ssr / (nf - 2.0)).sqrt();
        (s, s / sxx.sqrt(), s * (1.0 / nf + mx * mx / sxx).sqrt())
    } else {
        (f64::NAN, f64::NAN, f64::NAN)
    };
    Ok(LineFit {
        n,
        slope,
        intercept,
        slope_std_error: slope_se,
        intercept_std_error: intercept_se,
        residual_std,
        rms_residual: (ssr / nf).sqrt(),
    })
}

/// Weighted least-squares line (weights `w[i] ≥ 0`, typically `1/σᵢ²`). Returns
/// `(intercept, slope, chi2)` where chi2 = Σ wᵢ rᵢ². Internal helper for fit start values.
fn weighted_line(x: &[f64], y: &[f64], w: &[f64]) -> Option<(f64, f64, f64)> {
    let sw: f64 = w.iter().sum();
    if sw <= 0.0 {
        return None;
    }
    let mx = x.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / sw;
    let my = y.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / sw;
    let mut sxx = 0.0;
    let mut sxy = 0.0;
    for i in 0..x.len() {
        sxx += w[i] * (x[i] - mx) * (x[i] - mx);
        sxy += w[i] * (x[i] - mx) * (y[i] - my);
    }
    if !(sxx > 0.0 && sxx.is_finite()) {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let chi2 = (0..x.len())
        .map(|i| w[i] * (y[i] - intercept - slope * x[i]).powi(2))
        .sum();
    Some((intercept, slope, chi2))
}

// ---------------------------------------------------------------------------------------------
// Log-binned histograms
// ---------------------------------------------------------------------------------------------

/// How to bin samples logarithmically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogBinning {
    /// Number of bins per factor 10 of the variable (bins per decade), > 0. Default 10.
    pub bins_per_decade: f64,
    /// Lower edge of the first bin (unit of the samples), > 0; `None`: the smallest positive
    /// sample.
    pub min: Option<f64>,
    /// Upper end of the binned range (unit of the samples); `None`: the largest sample.
    pub max: Option<f64>,
    /// Integer-valued samples (e.g. avalanche sizes in particles): bin edges are moved to
    /// half-integers so every bin holds whole integers, bins holding no integer are dropped,
    /// and the bin width is the number of integers in the bin, so `density` is the
    /// probability per integer value.
    pub integer: bool,
}

impl Default for LogBinning {
    fn default() -> Self {
        LogBinning {
            bins_per_decade: 10.0,
            min: None,
            max: None,
            integer: false,
        }
    }
}

/// One bin of a [`Histogram`]. `u` is the unit of the samples (e.g. particles or seconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HistogramBin {
    /// Lower edge (u).
    pub lower: f64,
    /// Upper edge (u).
    pub upper: f64,
    /// Representative abscissa: the geometric centre √(lower·upper) for continuous data, the
    /// geometric mean of the first and last integer in the bin for integer data (u).
    pub centre: f64,
    /// Number of samples in the bin (samples).
    pub count: u64,
    /// Probability density `count / (N·width)` (1/u), with N = [`Histogram::normalization`].
    pub density: f64,
    /// Poisson error of the density, `√count / (N·width)` (1/u); 0 for an empty bin.
    pub density_error: f64,
}

impl HistogramBin {
    /// Bin width `upper − lower` (u).
    pub fn width(&self) -> f64 {
        self.upper - self.lower
    }
}

/// A normalized, logarithmically binned histogram.
///
/// Normalization: N is the number of finite, strictly positive samples (also those outside an
/// explicitly given range), so `Σ density·width` is the fraction of them inside the binned
/// range (1 with the default range). Zero and negative samples — e.g. the zero duration of
/// every single-event avalanche — cannot be placed on a logarithmic axis: they are counted in
/// [`excluded_nonpositive`](Self::excluded_nonpositive) and are **not** part of N, so the
/// densities are conditional on the sample being positive.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    /// The bins, in increasing order.
    pub bins: Vec<HistogramBin>,
    /// N: number of finite positive samples, the normalization (samples).
    pub normalization: u64,
    /// Positive samples outside the binned range (samples).
    pub outside: u64,
    /// Samples ≤ 0 (samples), excluded from bins and from N.
    pub excluded_nonpositive: u64,
    /// Whether the bins were built for integer-valued samples (see [`LogBinning::integer`]).
    pub integer: bool,
}

/// Smallest `bins_per_decade` accepted (one bin per 100 decades).
pub const MIN_BINS_PER_DECADE: f64 = 0.01;
/// Largest `bins_per_decade` accepted.
pub const MAX_BINS_PER_DECADE: f64 = 1000.0;
/// Largest number of bins of one histogram.
pub const MAX_BINS: usize = 1_000_000;

/// Histogram of `samples` in logarithmic bins, normalized to a probability density with
/// Poisson errors (see [`Histogram`] for the normalization).
///
/// # Errors
/// [`StatsError::InvalidArgument`] for a NaN or infinite sample, `bins_per_decade` outside
/// [[`MIN_BINS_PER_DECADE`], [`MAX_BINS_PER_DECADE`]], more than [`MAX_BINS`] bins, a
/// non-finite bin edge, a
/// non-positive `min` or `max < min`; [`StatsError::TooFewPoints`] if no sample is positive.
pub fn log_histogram(samples: &[f64], binning: &LogBinning) -> Result<Histogram, StatsError> {
    if samples.iter().any(|v| !v.is_finite()) {
        return Err(StatsError::InvalidArgument("samples must be finite"));
    }
    if !(MIN_BINS_PER_DECADE..=MAX_BINS_PER_DECADE).contains(&binning.bins_per_decade) {
        return Err(StatsError::InvalidArgument(
            "bins_per_decade must lie in [0.01, 1000]",
        ));
    }
    let positive: Vec<f64> = samples.iter().copied().filter(|&v| v > 0.0).collect();
    let excluded_nonpositive = (samples.len() - positive.len()) as u64;
    if positive.is_empty() {
        return Err(StatsError::TooFewPoints { needed: 1, got: 0 });
    }
    let data_min = positive.iter().copied().fold(f64::INFINITY, f64::min);
    let data_max = positive.iter().copied().fold(0.0, f64::max);
    let min = binning.min.unwrap_or(data_min);
    let max = binning.max.unwrap_or(data_max);
    if !(min.is_finite() && min > 0.0 && max.is_finite() && max >= min) {
        return Err(StatsError::InvalidArgument(
            "need 0 < min ≤ max, both finite",
        ));
    }
    let bpd = binning.bins_per_decade;
    // Geometric edges min·10^(k/bpd), k = 0..=n_bins, the last one ≥ max. The count is
    // bounded before anything is allocated (a caller's bins_per_decade must not be able to
    // ask for terabytes), and every edge must be finite.
    let n_bins = (bpd * (max / min).log10()).ceil().max(1.0);
    if n_bins.is_nan() || n_bins > MAX_BINS as f64 {
        return Err(StatsError::InvalidArgument(
            "more than 1e6 bins: lower bins_per_decade",
        ));
    }
    let n_bins = n_bins as usize;
    let mut edges: Vec<f64> = (0..=n_bins)
        .map(|k| min * 10f64.powf(k as f64 / bpd))
        .collect();
    if edges.iter().any(|e| !e.is_finite()) {
        return Err(StatsError::InvalidArgument(
            "a bin edge is not finite: raise bins_per_decade",
        ));
    }
    if binning.integer {
        // Integers in bin k: ceil(e_k) .. ceil(e_{k+1}) − 1; edges at half-integers.
        let mut int_edges: Vec<f64> = edges.iter().map(|e| e.ceil()).collect();
        // The last bin must contain max.
        if let Some(last) = int_edges.last_mut() {
            if *last <= max.floor() {
                *last = max.floor() + 1.0;
            }
        }
        int_edges.dedup();
        edges = int_edges.iter().map(|e| e - 0.5).collect();
    } else if let Some(last) = edges.last_mut() {
        *last = last.max(max);
    }
    let nb = edges.len() - 1;
    if nb == 0 {
        return Err(StatsError::InvalidArgument("the range holds no integer"));
    }
    let mut counts = vec![0u64; nb];
    let mut outside = 0u64;
    for &v in &positive {
        if v < edges[0] || v > edges[nb] {
            outside += 1;
            continue;
        }
        // Binary search on the edges: the bin k with edges[k] ≤ v < edges[k+1] (the last bin
        // also takes v = its upper edge).
        let k = edges
            .partition_point(|&e| e <= v)
            .saturating_sub(1)
            .min(nb - 1);
        counts[k] += 1;
    }
    let norm = positive.len() as f64;
    let bins = (0..nb)
        .map(|k| {
            let (lower, upper) = (edges[k], edges[k + 1]);
            let centre = if binning.integer {
                ((lower + 0.5) * (upper - 0.5)).sqrt()
            } else {
                (lower * upper).sqrt()
            };
            let w = upper - lower;
            let c = counts[k] as f64;
            HistogramBin {
                lower,
                upper,
                centre,
                count: counts[k],
                density: c / (norm * w),
                density_error: c.sqrt() / (norm * w),
            }
        })
        .collect();
    Ok(Histogram {
        bins,
        normalization: positive.len() as u64,
        outside,
        excluded_nonpositive,
        integer: binning.integer,
    })
}

/// Log-binned distribution of avalanche sizes (size in particles, density in 1/particle),
/// integer binning with `bins_per_decade` bins per decade.
///
/// # Errors
/// As [`log_histogram`]; no avalanche gives [`StatsError::TooFewPoints`].
pub fn size_distribution(
    avalanches: &[Avalanche],
    bins_per_decade: f64,
) -> Result<Histogram, StatsError> {
    let s: Vec<f64> = avalanches.iter().map(|a| a.size as f64).collect();
    log_histogram(
        &s,
        &LogBinning {
            bins_per_decade,
            integer: true,
            ..LogBinning::default()
        },
    )
}

/// Log-binned distribution of avalanche durations (duration in seconds, density in 1/s).
/// Zero-duration avalanches (all particles left in one step) are counted in
/// [`Histogram::excluded_nonpositive`] and the density is conditional on τ > 0.
///
/// # Errors
/// As [`log_histogram`]; no avalanche of positive duration gives
/// [`StatsError::TooFewPoints`].
pub fn duration_distribution(
    avalanches: &[Avalanche],
    bins_per_decade: f64,
) -> Result<Histogram, StatsError> {
    let t: Vec<f64> = avalanches.iter().map(|a| a.duration_s).collect();
    log_histogram(
        &t,
        &LogBinning {
            bins_per_decade,
            ..LogBinning::default()
        },
    )
}

// ---------------------------------------------------------------------------------------------
// Scaling collapses
// ---------------------------------------------------------------------------------------------

/// One point of a rescaled distribution `Q(u) = f^β·P(u·f^β, f)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaledPoint {
    /// Scaled abscissa `u = x / f^β` (unit of x divided by f^β; f is dimensionless).
    pub x: f64,
    /// Scaled density `f^β·P` (1 / unit of u).
    pub density: f64,
    /// Scaled Poisson error `f^β·σ_P` (1 / unit of u).
    pub density_error: f64,
    /// Samples in the original bin (samples).
    pub count: u64,
}

/// Rescales a histogram by the ansatz `P(x,f) = f^{−β} Q(x/f^β)`: returns the points
/// `(x/f^β, f^β·P, f^β·σ_P)` for every bin (empty bins included, with density 0), so that
/// histograms at different interparticle force ratios `f` collapse onto `Q`, which keeps
/// integral 1. `f` is the (dimensionless) interparticle force ratio, `beta` the exponent.
///
/// # Errors
/// [`StatsError::InvalidArgument`] unless `f > 0` and `beta` are finite, `f^β` is finite and
/// non-zero and every rescaled value is finite.
pub fn rescale_distribution(
    histogram: &Histogram,
    f: f64,
    beta: f64,
) -> Result<Vec<ScaledPoint>, StatsError> {
    if !(f.is_finite() && f > 0.0 && beta.is_finite()) {
        return Err(StatsError::InvalidArgument(
            "need a finite f > 0 and a finite exponent",
        ));
    }
    let scale = f.powf(beta);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(StatsError::InvalidArgument(
            "f^beta overflows or underflows: need a finite, non-zero f^beta",
        ));
    }
    let points: Vec<ScaledPoint> = histogram
        .bins
        .iter()
        .map(|b| ScaledPoint {
            x: b.centre / scale,
            density: b.density * scale,
            density_error: b.density_error * scale,
            count: b.count,
        })
        .collect();
    if points
        .iter()
        .any(|p| !(p.x.is_finite() && p.density.is_finite() && p.density_error.is_finite()))
    {
        return Err(StatsError::InvalidArgument(
            "a rescaled value is not finite: f^beta too large or too small for these bins",
        ));
    }
    Ok(points)
}

/// The granular-regime size collapse `P(s,f) = f⁻¹ Q(s/f)` (β = 1): `s` in particles.
///
/// # Errors
/// As [`rescale_distribution`].
pub fn collapse_sizes(histogram: &Histogram, f: f64) -> Result<Vec<ScaledPoint>, StatsError> {
    rescale_distribution(histogram, f, 1.0)
}

/// The correlated-regime duration collapse `P(τ,f) = f^{−1/2} Q(τ/f^{1/2})` (β = 1/2): `τ`
/// in seconds.
///
/// # Errors
/// As [`rescale_distribution`].
pub fn collapse_durations(histogram: &Histogram, f: f64) -> Result<Vec<ScaledPoint>, StatsError> {
    rescale_distribution(histogram, f, 0.5)
}

// ---------------------------------------------------------------------------------------------
// Durations per size and the average avalanche flow
// ---------------------------------------------------------------------------------------------

/// Mean avalanche duration of all avalanches of one size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeDuration {
    /// Avalanche size (particles).
    pub size: u64,
    /// Number of avalanches of this size (avalanches).
    pub avalanches: u64,
    /// Mean duration ⟨τ⟩(s) (seconds).
    pub mean_duration_s: f64,
    /// Standard error of the mean duration, `std/√n` (seconds); NaN for a single avalanche.
    pub std_error_s: f64,
}

/// For each avalanche size present, the mean duration (the paper's "for each avalanche size
/// we collected the measured avalanche durations and calculated the corresponding average
/// avalanche durations"). Sorted by size.
pub fn mean_duration_per_size(avalanches: &[Avalanche]) -> Vec<SizeDuration> {
    let mut acc: BTreeMap<u64, (u64, f64, f64)> = BTreeMap::new();
    for a in avalanches {
        let e = acc.entry(a.size).or_insert((0, 0.0, 0.0));
        e.0 += 1;
        e.1 += a.duration_s;
        e.2 += a.duration_s * a.duration_s;
    }
    acc.into_iter()
        .map(|(size, (n, sum, sumsq))| {
            let nf = n as f64;
            let mean = sum / nf;
            let se = if n > 1 {
                ((sumsq - nf * mean * mean).max(0.0) / (nf - 1.0) / nf).sqrt()
            } else {
                f64::NAN
            };
            SizeDuration {
                size,
                avalanches: n,
                mean_duration_s: mean,
                std_error_s: se,
            }
        })
        .collect()
}

/// The average avalanche flow Φ (particles per second) and how it was obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AvalancheFlow {
    /// Average avalanche flow Φ = 1/b (particles/s), b the fitted slope of ⟨τ⟩(s).
    pub flow_per_s: f64,
    /// Standard error of Φ, `σ_b/b²` (particles/s).
    pub flow_std_error_per_s: f64,
    /// Fitted intercept a of ⟨τ⟩(s) = a + s/Φ (seconds). For events evenly spaced by 1/Φ it
    /// is −1/Φ, because a duration runs from the first to the last event.
    pub intercept_s: f64,
    /// Standard error of the intercept (seconds).
    pub intercept_std_error_s: f64,
    /// Avalanches used in the fit (avalanches).
    pub avalanches_used: usize,
}

/// The paper's *average avalanche flow*: the proportionality factor between avalanche sizes
/// and their average durations.
///
/// Definition used here: fit the straight line `τ = a + s/Φ` by ordinary least squares to the
/// pairs (size, duration) of all avalanches with `min_size ≤ s ≤ max_size` (equivalently, to
/// the per-size means ⟨τ⟩(s) weighted by the number of avalanches of each size), and return
/// Φ = 1/slope in particles per second.
///
/// Why an intercept: a duration is `last − first` event, so a flow of Φ particles/s in evenly
/// spaced events gives τ = (s − 1)/Φ, not s/Φ; forcing the line through the origin would
/// bias Φ low for small avalanches.
///
/// Size-1 avalanches: their duration is 0 by construction (one event), whatever the flow, so
/// they carry no information on Φ; with the recommended `min_size = 2` they are left out.
/// Larger avalanches of duration 0 (several particles in one step) are kept — they are data.
///
/// # Errors
/// [`StatsError::TooFewPoints`] for fewer than 3 avalanches in range;
/// [`StatsError::Degenerate`] if all have the same size, the slope is not positive, or the
/// flow or its error is not finite.
pub fn average_avalanche_flow(
    avalanches: &[Avalanche],
    min_size: u64,
    max_size: u64,
) -> Result<AvalancheFlow, StatsError> {
    let (s, t): (Vec<f64>, Vec<f64>) = avalanches
        .iter()
        .filter(|a| a.size >= min_size && a.size <= max_size)
        .map(|a| (a.size as f64, a.duration_s))
        .unzip();
    if s.len() < 3 {
        return Err(StatsError::TooFewPoints {
            needed: 3,
            got: s.len(),
        });
    }
    let fit = fit_line(&s, &t)?;
    if fit.slope.is_nan() || fit.slope <= 0.0 {
        return Err(StatsError::Degenerate(
            "mean duration does not grow with size",
        ));
    }
    let flow_std_error_per_s = fit.slope_std_error / (fit.slope * fit.slope);
    if !(1.0 / fit.slope).is_finite() || !flow_std_error_per_s.is_finite() {
        return Err(StatsError::Degenerate(
            "the fitted flow or its error is not finite (sizes or durations out of range)",
        ));
    }
    Ok(AvalancheFlow {
        flow_per_s: 1.0 / fit.slope,
        flow_std_error_per_s,
        intercept_s: fit.intercept,
        intercept_std_error_s: fit.intercept_std_error,
        avalanches_used: s.len(),
    })
}

/// What the ratio readings of the average avalanche flow count per avalanche.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlowCount {
    /// s − 1, the gaps between an avalanche's events: Σ(s − 1)/Στ, the rate at which grains
    /// follow one another inside avalanches (events evenly spaced by 1/Φ give exactly Φ).
    Gaps,
    /// s, the grains: Σs/Στ, total outflow over total duration.
    Grains,
}

/// The average avalanche flow read as a ratio of sums, Σcount/Στ over the avalanches of size
/// ≥ 2 (size-1 avalanches have no duration), with [`FlowCount`] saying what is counted. The
/// paper's "size / mean duration" does not say which reading it means; this and
/// [`average_avalanche_flow`] (the inverse slope of ⟨τ⟩(s)) are the candidates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowRatio {
    /// Σcount/Στ (particles/s).
    pub flow_per_s: f64,
    /// Standard error of the ratio estimator, treating the avalanches as independent draws:
    /// √(Σ(cᵢ − R·τᵢ)² / (n(n − 1))) / τ̄ (particles/s).
    pub flow_std_error_per_s: f64,
    /// Avalanches used (size ≥ 2).
    pub avalanches_used: usize,
}

/// [`FlowRatio`] of `avalanches`.
///
/// # Errors
/// [`StatsError::TooFewPoints`] for fewer than 2 avalanches of size ≥ 2;
/// [`StatsError::Degenerate`] if their durations sum to zero.
pub fn avalanche_flow_ratio(
    avalanches: &[Avalanche],
    count: FlowCount,
) -> Result<FlowRatio, StatsError> {
    let pairs: Vec<(f64, f64)> = avalanches
        .iter()
        .filter(|a| a.size >= 2)
        .map(|a| {
            let c = match count {
                FlowCount::Gaps => a.size - 1,
                FlowCount::Grains => a.size,
            };
            (c as f64, a.duration_s)
        })
        .collect();
    let n = pairs.len();
    if n < 2 {
        return Err(StatsError::TooFewPoints { needed: 2, got: n });
    }
    let (sum_c, sum_t) = pairs
        .iter()
        .fold((0.0, 0.0), |(c, t), p| (c + p.0, t + p.1));
    if sum_t.is_nan() || sum_t <= 0.0 {
        return Err(StatsError::Degenerate(
            "the avalanches' durations sum to zero",
        ));
    }
    let ratio = sum_c / sum_t;
    let residual2: f64 = pairs.iter().map(|p| (p.0 - ratio * p.1).powi(2)).sum();
    let mean_t = sum_t / n as f64;
    Ok(FlowRatio {
        flow_per_s: ratio,
        flow_std_error_per_s: (residual2 / (n as f64 * (n as f64 - 1.0))).sqrt() / mean_t,
        avalanches_used: n,
    })
}

/// The exponent b of ⟨τ⟩(s) ∝ s^b: b = 1 for s ∝ τ (granular regime), ½ for s ∝ τ² (the
/// paper's regime above f_c).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DurationSizeExponent {
    /// The exponent b (dimensionless).
    pub exponent: f64,
    /// Standard error of b, scaled by √(χ²/dof) when the points scatter about the line by more
    /// than their errors (dimensionless).
    pub exponent_std_error: f64,
    /// χ² per degree of freedom of the weighted fit (dimensionless): well above 1 when ⟨τ⟩(s)
    /// is not one power law over the sizes used.
    pub chi2_per_dof: f64,
    /// Sizes used (points).
    pub sizes_used: usize,
}

/// Degrees of freedom a pooled relative variance needs before it is used as a size's (the
/// pool widens over neighbouring log bins until it has them).
const EXPONENT_POOL_DOF: u64 = 10;

/// The exponent of ⟨τ⟩(s) ∝ s^b from the avalanches of size ≥ 2 (those of size 1 last 0 s):
/// a weighted least-squares line through (ln s, ln⟨τ⟩(s)) over the sizes with ⟨τ⟩(s) > 0.
///
/// Weights: ln⟨τ⟩(s) has the variance σ²_rel/n_s, n_s the avalanches of size s and σ²_rel the
/// relative variance of one duration about its size's mean. σ²_rel is pooled over the sizes of
/// a log bin (five per decade), widened over neighbouring bins until it has 10 degrees of
/// freedom, because a size's own sample variance from two or three avalanches is too noisy to
/// weight by: two avalanches of one size whose durations happen to differ by a step would get
/// a near-zero error and carry the whole fit (as the report's per-size errors did before).
/// Without any size seen twice, every size gets σ²_rel = 1 and the χ² scaling sets the error.
///
/// # Errors
/// [`StatsError::TooFewPoints`] for fewer than 3 sizes; [`StatsError::Degenerate`] if they
/// all have one size.
pub fn duration_size_exponent(
    avalanches: &[Avalanche],
) -> Result<DurationSizeExponent, StatsError> {
    let mut by_size: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    for a in avalanches.iter().filter(|a| a.size >= 2) {
        by_size.entry(a.size).or_default().push(a.duration_s);
    }
    let sizes: Vec<(u64, f64, &Vec<f64>)> = by_size
        .iter()
        .map(|(&s, v)| (s, v.iter().sum::<f64>() / v.len() as f64, v))
        .filter(|(_, mean, _)| *mean > 0.0 && mean.is_finite())
        .collect();
    if sizes.len() < 3 {
        return Err(StatsError::TooFewPoints {
            needed: 3,
            got: sizes.len(),
        });
    }
    let bin = |s: u64| (5.0 * (s as f64).log10()).floor() as i64;
    // Per log bin: Σ(τ/⟨τ⟩(s) − 1)² and its degrees of freedom Σ(n_s − 1).
    let mut pool: BTreeMap<i64, (f64, u64)> = BTreeMap::new();
    for (s, mean, v) in &sizes {
        let e = pool.entry(bin(*s)).or_insert((0.0, 0));
        e.0 += v.iter().map(|t| (t / mean - 1.0).powi(2)).sum::<f64>();
        e.1 += v.len() as u64 - 1;
    }
    let (first, last) = (*pool.keys().next().unwrap(), *pool.keys().last().unwrap());
    let total_dof: u64 = pool.values().map(|p| p.1).sum();
    let relative_variance = |b: i64| -> f64 {
        if total_dof == 0 {
            return 1.0;
        }
        let mut k = 0;
        loop {
            let (ss, dof) = pool
                .range(b - k..=b + k)
                .fold((0.0, 0), |acc, (_, p)| (acc.0 + p.0, acc.1 + p.1));
            if dof >= EXPONENT_POOL_DOF || (b - k <= first && b + k >= last) {
                return if ss > 0.0 { ss / dof as f64 } else { f64::NAN };
            }
            k += 1;
        }
    };
    let pts: Vec<(f64, f64, f64)> = sizes
        .iter()
        .map(|(s, mean, v)| {
            let var = relative_variance(bin(*s));
            // A pool of identical durations has no scatter: fall back to equal weights per
            // avalanche rather than an infinite weight.
            let w = if var.is_finite() && var > 0.0 {
                v.len() as f64 / var
            } else {
                v.len() as f64
            };
            ((*s as f64).ln(), mean.ln(), w)
        })
        .collect();
    let sw: f64 = pts.iter().map(|p| p.2).sum();
    let xm = pts.iter().map(|p| p.2 * p.0).sum::<f64>() / sw;
    let ym = pts.iter().map(|p| p.2 * p.1).sum::<f64>() / sw;
    let sxx: f64 = pts.iter().map(|p| p.2 * (p.0 - xm).powi(2)).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return Err(StatsError::Degenerate("all avalanches have one size"));
    }
    let slope = pts
        .iter()
        .map(|p| p.2 * (p.0 - xm) * (p.1 - ym))
        .sum::<f64>()
        / sxx;
    let chi2: f64 = pts
        .iter()
        .map(|p| p.2 * (p.1 - ym - slope * (p.0 - xm)).powi(2))
        .sum();
    let chi2_per_dof = chi2 / (pts.len() - 2) as f64;
    Ok(DurationSizeExponent {
        exponent: slope,
        exponent_std_error: (1.0 / sxx).sqrt() * chi2_per_dof.max(1.0).sqrt(),
        chi2_per_dof,
        sizes_used: pts.len(),
    })
}

// ---------------------------------------------------------------------------------------------
// Stretched exponential fit
// ---------------------------------------------------------------------------------------------

/// A fitted stretched exponential `P(x) = P0·exp[−(x/x0)^γ]`. `u` is the unit of x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StretchedExponentialFit {
    /// Amplitude P0 (1/u, the unit of the fitted density).
    pub p0: f64,
    /// Standard error of P0 (1/u).
    pub p0_error: f64,
    /// Characteristic value x0 (u).
    pub x0: f64,
    /// Standard error of x0 (u).
    pub x0_error: f64,
    /// Stretching exponent γ (dimensionless).
    pub gamma: f64,
    /// Standard error of γ (dimensionless).
    pub gamma_error: f64,
    /// χ² of the fit on ln P with weights 1/σ²_{ln P} (dimensionless).
    pub chi2: f64,
    /// Degrees of freedom, points − 3 (dimensionless).
    pub dof: usize,
    /// Covariance of (ln P0, ln x0, γ) (dimensionless), `(JᵀWJ)⁻¹`, unscaled: the errors
    /// above assume the given σ are the true errors. Multiply by `chi2/dof` for the usual
    /// rescaled estimate if the model is only approximate.
    pub covariance: [[f64; 3]; 3],
    /// Levenberg–Marquardt iterations used.
    pub iterations: usize,
}

impl StretchedExponentialFit {
    /// The fitted density at `x` (1/u).
    pub fn at(&self, x: f64) -> f64 {
        self.p0 * (-(x / self.x0).powf(self.gamma)).exp()
    }
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    // Gaussian elimination with partial pivoting on the augmented 3×4 matrix.
    let mut m = [[0.0; 4]; 3];
    for i in 0..3 {
        m[i][..3].copy_from_slice(&a[i]);
        m[i][3] = b[i];
    }
    for c in 0..3 {
        let p = (c..3).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if m[p][c].abs() < 1e-300 || !m[p][c].is_finite() {
            return None;
        }
        m.swap(c, p);
        for r in 0..3 {
            if r != c {
                let factor = m[r][c] / m[c][c];
                let pivot_row = m[c];
                for (dst, src) in m[r].iter_mut().zip(pivot_row).skip(c) {
                    *dst -= factor * src;
                }
            }
        }
    }
    Some([m[0][3] / m[0][0], m[1][3] / m[1][1], m[2][3] / m[2][2]])
}

fn invert3(a: [[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let mut inv = [[0.0; 3]; 3];
    for c in 0..3 {
        let mut e = [0.0; 3];
        e[c] = 1.0;
        let col = solve3(a, e)?;
        for r in 0..3 {
            inv[r][c] = col[r];
        }
    }
    Some(inv)
}

/// The objective (χ² or deviance), its curvature matrix and its descent vector at θ.
type Equations = (f64, [[f64; 3]; 3], [f64; 3]);

/// Levenberg–Marquardt minimization of a stretched-exponential fit's objective in θ = (ln P0,
/// ln x0, γ) from `th` (whose equations are `start`): damped steps (λ times the diagonal, λ from
/// 1e-3, ÷10 on success, ×10 on failure), γ kept positive, at most 500 iterations; it stops when
/// `small_gain(old, new)` holds and every step component is below `step_tolerance`, or when no
/// downhill step is left (λ > 1e15, the minimum to working precision). Returns θ, the objective,
/// the curvature matrix at θ and the iterations made.
fn levenberg_marquardt(
    mut th: [f64; 3],
    start: Equations,
    equations: impl Fn([f64; 3]) -> Equations,
    small_gain: impl Fn(f64, f64) -> bool,
    step_tolerance: f64,
) -> ([f64; 3], f64, [[f64; 3]; 3], usize) {
    let (mut value, mut a, mut g) = start;
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for it in 1..=500 {
        iterations = it;
        let mut damped = a;
        for p in 0..3 {
            damped[p][p] += lambda * a[p][p].max(1e-12);
        }
        let Some(delta) = solve3(damped, g) else {
            lambda *= 10.0;
            continue;
        };
        let trial = [th[0] + delta[0], th[1] + delta[1], th[2] + delta[2]];
        let (v2, a2, g2) = if trial[2] > 0.0 {
            equations(trial)
        } else {
            (f64::INFINITY, a, g)
        };
        if v2.is_finite() && v2 <= value {
            let converged = small_gain(value, v2) && delta.iter().all(|d| d.abs() < step_tolerance);
            th = trial;
            value = v2;
            a = a2;
            g = g2;
            lambda = (lambda / 10.0).max(1e-15);
            if converged {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e15 {
                break; // no downhill step any more: at the minimum to working precision
            }
        }
    }
    (th, value, a, iterations)
}

/// The fit at θ = (ln P0, ln x0, γ) with its errors from the inverse of the curvature matrix
/// `a`; `singular` is the error's message when `a` cannot be inverted.
fn stretched_fit(
    th: [f64; 3],
    a: [[f64; 3]; 3],
    chi2: f64,
    dof: usize,
    iterations: usize,
    singular: &'static str,
) -> Result<StretchedExponentialFit, StatsError> {
    let cov = invert3(a).ok_or(StatsError::Degenerate(singular))?;
    if !(0..3).all(|p| cov[p][p].is_finite() && cov[p][p] >= 0.0) {
        return Err(StatsError::Degenerate("covariance not positive"));
    }
    let p0 = th[0].exp();
    let x0 = th[1].exp();
    Ok(StretchedExponentialFit {
        p0,
        p0_error: p0 * cov[0][0].sqrt(),
        x0,
        x0_error: x0 * cov[1][1].sqrt(),
        gamma: th[2],
        gamma_error: cov[2][2].sqrt(),
        chi2,
        dof,
        covariance: cov,
        iterations,
    })
}

/// χ², JᵀJ and Jᵀr for parameters θ = (ln P0, ln x0, γ) on points (ln x, ln P, σ_lnP).
fn se_normal_equations(
    lx: &[f64],
    ly: &[f64],
    s: &[f64],
    th: [f64; 3],
) -> (f64, [[f64; 3]; 3], [f64; 3]) {
    let mut chi2 = 0.0;
    let mut a = [[0.0; 3]; 3];
    let mut g = [0.0; 3];
    for i in 0..lx.len() {
        let l = lx[i] - th[1];
        let u = (th[2] * l).exp(); // (x/x0)^γ
        let model = th[0] - u;
        let r = (ly[i] - model) / s[i];
        let j = [1.0 / s[i], th[2] * u / s[i], -u * l / s[i]];
        chi2 += r * r;
        for p in 0..3 {
            g[p] += j[p] * r;
            for q in 0..3 {
                a[p][q] += j[p] * j[q];
            }
        }
    }
    (chi2, a, g)
}

/// Weighted nonlinear least-squares fit of `P(x) = P0·exp[−(x/x0)^γ]` to points
/// `(x, P, σ_P)` (x > 0 in unit u, P > 0 in 1/u, σ_P > 0 in 1/u).
///
/// Method: the residuals are taken on ln P, `rᵢ = (ln Pᵢ − ln P0 + (xᵢ/x0)^γ)/σ_{ln P,i}` with
/// `σ_{ln P} = σ_P/P` (first-order error propagation; for Poisson counts n it is 1/√n), and χ²
/// = Σrᵢ² is minimized by Levenberg–Marquardt in θ = (ln P0, ln x0, γ), which keeps P0 and x0
/// positive. The start values come from a scan over γ ∈ [0.05, 3] on which the model is
/// linear in (ln P0, x0^{−γ}). The covariance is `(JᵀJ)⁻¹` of the weighted Jacobian at the
/// minimum; errors on P0 and x0 follow by `σ_P0 = P0·σ_{ln P0}`, `σ_x0 = x0·σ_{ln x0}`.
///
/// # Errors
/// [`StatsError::InvalidArgument`] for a non-positive or non-finite value;
/// [`StatsError::TooFewPoints`] for fewer than 4 points; [`StatsError::Degenerate`] if no
/// decreasing stretched exponential fits or the iteration fails.
pub fn fit_stretched_exponential(
    points: &[(f64, f64, f64)],
) -> Result<StretchedExponentialFit, StatsError> {
    if points.len() < 4 {
        return Err(StatsError::TooFewPoints {
            needed: 4,
            got: points.len(),
        });
    }
    if points.iter().any(|&(x, p, e)| {
        !(x.is_finite() && x > 0.0 && p.is_finite() && p > 0.0 && e.is_finite() && e > 0.0)
    }) {
        return Err(StatsError::InvalidArgument(
            "every point needs finite x > 0, P > 0, σ > 0",
        ));
    }
    let lx: Vec<f64> = points.iter().map(|p| p.0.ln()).collect();
    let ly: Vec<f64> = points.iter().map(|p| p.1.ln()).collect();
    let s: Vec<f64> = points.iter().map(|p| p.2 / p.1).collect();
    let w: Vec<f64> = s.iter().map(|v| 1.0 / (v * v)).collect();

    // Start: for fixed γ, ln P = ln P0 − c·x^γ is a straight line in t = x^γ.
    let mut best: Option<(f64, [f64; 3])> = None;
    for k in 1..=60 {
        let gamma = 0.05 * k as f64;
        let t: Vec<f64> = lx.iter().map(|l| (gamma * l).exp()).collect();
        if let Some((a, slope, chi2)) = weighted_line(&t, &ly, &w) {
            if slope < 0.0 && chi2.is_finite() && best.is_none_or(|(c, _)| chi2 < c) {
                let ln_x0 = -(-slope).ln() / gamma;
                best = Some((chi2, [a, ln_x0, gamma]));
            }
        }
    }
    let Some((_, th)) = best else {
        return Err(StatsError::Degenerate(
            "the data do not decrease like a stretched exponential",
        ));
    };

    let start = se_normal_equations(&lx, &ly, &s, th);
    let (th, chi2, a, iterations) = levenberg_marquardt(
        th,
        start,
        |t| se_normal_equations(&lx, &ly, &s, t),
        |old, new| old - new <= 1e-12 * old.max(1e-300),
        1e-10,
    );
    stretched_fit(
        th,
        a,
        chi2,
        points.len() - 3,
        iterations,
        "singular normal matrix: parameters not determined",
    )
}

/// Gauss–Legendre nodes and weights on [−1, 1], 5 points (exact for polynomials of degree 9).
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

/// Largest number of integers in a bin that is summed exactly; wider integer bins use
/// Gauss–Legendre over the bin (the midpoint-rule error is then below 1e-4 relative).
const MAX_EXACT_INTEGERS: f64 = 64.0;

/// Quadrature nodes (ln x, weight) of one bin such that Σ weight·g(x) ≈ ∫ g over the bin
/// (continuous) or Σ over the integers of the bin (integer).
fn bin_nodes(b: &HistogramBin, integer: bool) -> Vec<(f64, f64)> {
    if integer && b.width() <= MAX_EXACT_INTEGERS {
        let first = (b.lower + 0.5).round();
        (0..b.width().round() as usize)
            .map(|k| ((first + k as f64).ln(), 1.0))
            .collect()
    } else {
        let (m, h) = (0.5 * (b.lower + b.upper), 0.5 * b.width());
        GL5.iter()
            .map(|&(t, w)| ((m + h * t).ln(), h * w))
            .collect()
    }
}

/// Poisson deviance, Fisher matrix and score of the binned model μᵢ = N·Σ_q ω_q·P(x_q).
fn se_poisson_equations(
    nodes: &[Vec<(f64, f64)>],
    counts: &[f64],
    norm: f64,
    th: [f64; 3],
) -> (f64, [[f64; 3]; 3], [f64; 3]) {
    let mut dev = 0.0;
    let mut a = [[0.0; 3]; 3];
    let mut g = [0.0; 3];
    for (bin, &n) in nodes.iter().zip(counts) {
        let (mut s0, mut sb, mut sg) = (0.0, 0.0, 0.0);
        for &(lx, w) in bin {
            let l = lx - th[1];
            let u = (th[2] * l).exp();
            let e = w * (-u).exp();
            s0 += e;
            sb += e * th[2] * u;
            sg -= e * u * l;
        }
        let mu = norm * th[0].exp() * s0;
        if !(mu > 0.0 && mu.is_finite()) {
            return (f64::INFINITY, a, g);
        }
        dev += 2.0 * (mu - n + if n > 0.0 { n * (n / mu).ln() } else { 0.0 });
        let dl = [1.0, sb / s0, sg / s0]; // ∂ln μ/∂θ
        for p in 0..3 {
            g[p] += (n - mu) * dl[p];
            for q in 0..3 {
                a[p][q] += mu * dl[p] * dl[q];
            }
        }
    }
    (dev, a, g)
}

/// Maximum-likelihood fit of `P(x) = P0·exp[−(x/x0)^γ]` to a [`Histogram`] (x in the unit u
/// of the samples, P0 in 1/u).
///
/// Method: the count in each bin is Poisson distributed with mean `μᵢ = N·∫_bin P(x) dx`
/// (for integer histograms `N·Σ_{k∈bin} P(k)`), N = [`Histogram::normalization`]. P0 is a
/// free parameter (it is not tied to the normalization). The Poisson log-likelihood is
/// maximized by Levenberg-damped Fisher scoring in θ = (ln P0, ln x0, γ); all bins take part,
/// empty ones too. Comparing the bin *integral* of the model with the count, rather than
/// the density at the bin centre, avoids the bias of evaluating a curved density at one
/// point, and the Poisson likelihood avoids the bias of least squares on ln(count) with
/// weights from the observed counts; both biases are a sizeable fraction of the statistical
/// error for 10⁴–10⁵ avalanches. Start values come from [`fit_stretched_exponential`] on the
/// bins with ≥ 10 counts. Errors come from the inverse Fisher matrix at the maximum;
/// `chi2` holds the Poisson deviance, which for well-filled bins is distributed like χ² with
/// `dof` = bins − 3 degrees of freedom.
///
/// # Errors
/// [`StatsError::TooFewPoints`] for fewer than 4 bins with ≥ 10 counts;
/// [`StatsError::Degenerate`] if the fit fails.
pub fn fit_stretched_exponential_histogram(
    histogram: &Histogram,
) -> Result<StretchedExponentialFit, StatsError> {
    let start_points: Vec<(f64, f64, f64)> = histogram
        .bins
        .iter()
        .filter(|b| b.count >= 10)
        .map(|b| (b.centre, b.density, b.density_error))
        .collect();
    let start = fit_stretched_exponential(&start_points)?;
    let nodes: Vec<Vec<(f64, f64)>> = histogram
        .bins
        .iter()
        .map(|b| bin_nodes(b, histogram.integer))
        .collect();
    let counts: Vec<f64> = histogram.bins.iter().map(|b| b.count as f64).collect();
    let norm = histogram.normalization as f64;
    let th = [start.p0.ln(), start.x0.ln(), start.gamma];
    let (dev, a, g) = se_poisson_equations(&nodes, &counts, norm, th);
    if !dev.is_finite() {
        return Err(StatsError::Degenerate(
            "start values give no finite likelihood",
        ));
    }
    let (th, dev, a, iterations) = levenberg_marquardt(
        th,
        (dev, a, g),
        |t| se_poisson_equations(&nodes, &counts, norm, t),
        |old, new| old - new <= 1e-12 * old.max(1.0),
        1e-9,
    );
    stretched_fit(
        th,
        a,
        dev,
        histogram.bins.len().saturating_sub(3),
        iterations,
        "singular Fisher matrix: parameters not determined",
    )
}

// ---------------------------------------------------------------------------------------------
// Block averaging
// ---------------------------------------------------------------------------------------------

/// Minimum number of blocks for a blocking level to be used: the relative error of its
/// standard-error estimate, 1/√(2(n−1)), is then at most 18 %.
pub const MIN_BLOCKS: usize = 16;

/// Significance (in combined error bars) of a rise of the standard-error estimate at a deeper
/// blocking level that rejects a candidate plateau level.
pub const PLATEAU_SIGMAS: f64 = 1.0;

/// One level of the blocking transformation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockLevel {
    /// Samples per block (samples).
    pub block_size: usize,
    /// Number of blocks (blocks).
    pub blocks: usize,
    /// Standard error of the mean from the block means, `√(var/(n_b))` with the sample
    /// variance (divisor n_b − 1) of the block means (unit of the series).
    pub std_error: f64,
    /// Error of that estimate, `std_error/√(2(n_b − 1))` (unit of the series).
    pub std_error_error: f64,
}

/// Mean of a correlated time series with its standard error from a blocking analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockAverage {
    /// Number of samples (samples).
    pub n: usize,
    /// Mean of all samples (unit of the series).
    pub mean: f64,
    /// Standard error of the mean at the chosen level (unit of the series).
    pub std_error: f64,
    /// Index into `levels` of the chosen level.
    pub level: usize,
    /// Whether at least one deeper level confirms the plateau (if `false`, the series is
    /// too short for its correlation time and `std_error` is probably an underestimate).
    pub plateau: bool,
    /// All levels with at least [`MIN_BLOCKS`] blocks (level 0 = the raw samples, always
    /// present).
    pub levels: Vec<BlockLevel>,
}

/// Block averaging after Flyvbjerg & Petersen (1989): the series is repeatedly halved by
/// averaging neighbouring pairs (an odd last sample is dropped at each level); at each level
/// the standard error of the mean is estimated as if the block means were independent. The
/// estimate grows with the block size until the blocks are longer than the correlation time,
/// then stays constant within its error bars.
///
/// Plateau rule: the chosen level is the smallest level k (among those with ≥ [`MIN_BLOCKS`]
/// blocks) such that no deeper level j is significantly larger:
/// `se_j − se_k ≤ PLATEAU_SIGMAS·√(err_j² + err_k²)` for all j > k (one combined error bar;
/// with two, the rule stopped at too short blocks and underestimated the error of an AR(1)
/// series with τ_int ≈ 10 samples by ~6 %, with one it is unbiased to ~1 %). `plateau` is true if the chosen level
/// is not the deepest one. The mean itself is the plain mean of all samples.
///
/// # Errors
/// [`StatsError::TooFewPoints`] for fewer than 2 samples; [`StatsError::InvalidArgument`] for
/// a non-finite sample.
pub fn block_average(series: &[f64]) -> Result<BlockAverage, StatsError> {
    block_average_owned(series.to_vec())
}

/// [`block_average`] of a series it may overwrite: the levels are halved in place, so a long
/// series (a paper run's 72 000 surface samples) is not copied. Same result to the bit.
///
/// # Errors
/// As [`block_average`].
pub fn block_average_owned(mut series: Vec<f64>) -> Result<BlockAverage, StatsError> {
    let n = series.len();
    if n < 2 {
        return Err(StatsError::TooFewPoints { needed: 2, got: n });
    }
    if series.iter().any(|v| !v.is_finite()) {
        return Err(StatsError::InvalidArgument("series must be finite"));
    }
    let mean = series.iter().sum::<f64>() / n as f64;
    let mut levels = Vec::new();
    let mut block_size = 1usize;
    while series.len() >= 2 && (levels.is_empty() || series.len() >= MIN_BLOCKS) {
        let current = &series[..];
        let nb = current.len();
        let m = current.iter().sum::<f64>() / nb as f64;
        let var = current.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (nb as f64 - 1.0);
        let se = (var / nb as f64).sqrt();
        levels.push(BlockLevel {
            block_size,
            blocks: nb,
            std_error: se,
            std_error_error: se / (2.0 * (nb as f64 - 1.0)).sqrt(),
        });
        // Pair means written over the front: entry i reads 2i and 2i + 1, never below i.
        let half = nb / 2;
        for i in 0..half {
            series[i] = 0.5 * (series[2 * i] + series[2 * i + 1]);
        }
        series.truncate(half);
        block_size *= 2;
    }
    let significant_rise = |k: usize, j: usize| {
        let (a, b) = (&levels[k], &levels[j]);
        b.std_error - a.std_error
            > PLATEAU_SIGMAS * (a.std_error_error.powi(2) + b.std_error_error.powi(2)).sqrt()
    };
    let level = (0..levels.len())
        .find(|&k| (k + 1..levels.len()).all(|j| !significant_rise(k, j)))
        .unwrap_or(levels.len() - 1);
    Ok(BlockAverage {
        n,
        mean,
        std_error: levels[level].std_error,
        level,
        plateau: level + 1 < levels.len(),
        levels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::avalanches::{detect_avalanches, AvalancheOptions, OutflowEvent};
    use crate::rng::Rng;

    fn normal(rng: &mut Rng) -> f64 {
        // Box–Muller; 1 − u ∈ (0, 1] keeps the logarithm finite.
        let u = 1.0 - rng.uniform();
        let v = rng.uniform();
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }

    /// Gamma(k, 1) for k ≥ 1 (Marsaglia & Tsang 2000).
    fn gamma_sample(rng: &mut Rng, k: f64) -> f64 {
        let d = k - 1.0 / 3.0;
        let c = 1.0 / (9.0 * d).sqrt();
        loop {
            let z = normal(rng);
            let v = (1.0 + c * z).powi(3);
            if v <= 0.0 {
                continue;
            }
            let u = 1.0 - rng.uniform();
            if u.ln() < 0.5 * z * z + d - d * v + d * v.ln() {
                return d * v;
            }
        }
    }

    /// ln Γ(z) for z > 0 (Lanczos, g = 7, 9 terms; relative error ~1e-15).
    fn ln_gamma(z: f64) -> f64 {
        const C: [f64; 9] = [
            0.999_999_999_999_809_9,
            676.520_368_121_885_1,
            -1_259.139_216_722_402_8,
            771.323_428_777_653_1,
            -176.615_029_162_140_6,
            12.507_343_278_686_905,
            -0.138_571_095_265_720_12,
            9.984_369_578_019_572e-6,
            1.505_632_735_149_311_6e-7,
        ];
        let z = z - 1.0;
        let mut a = C[0];
        let t = z + 7.5;
        for (i, c) in C.iter().enumerate().skip(1) {
            a += c / (z + i as f64);
        }
        0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + a.ln()
    }

    /// Samples of the density P(x) = P0·exp[−(x/x0)^γ] on x > 0, P0 = γ/(x0·Γ(1/γ)):
    /// (x/x0)^γ is Gamma(1/γ, 1) distributed.
    fn stretched_samples(rng: &mut Rng, n: usize, x0: f64, gamma: f64) -> Vec<f64> {
        (0..n)
            .map(|_| x0 * gamma_sample(rng, 1.0 / gamma).powf(1.0 / gamma))
            .collect()
    }

    #[test]
    fn line_fit_matches_hand_computation() {
        // x̄ = 1.5, ȳ = 2.75, Sxx = 5, Sxy = 5.5 → slope 1.1, intercept 1.1; residuals
        // −0.1, 0.8, −1.3, 0.6 → Σr² = 2.7.
        let fit = fit_line(&[0.0, 1.0, 2.0, 3.0], &[1.0, 3.0, 2.0, 5.0]).unwrap();
        // Tolerances: a few ulps of the O(1) quantities involved.
        assert!((fit.slope - 1.1).abs() < 1e-12);
        assert!((fit.intercept - 1.1).abs() < 1e-12);
        assert!((fit.residual_std - (2.7f64 / 2.0).sqrt()).abs() < 1e-12);
        assert!((fit.rms_residual - (2.7f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!((fit.slope_std_error - (1.35f64 / 5.0).sqrt()).abs() < 1e-12);
        assert!((fit.intercept_std_error - (1.35f64 * (0.25 + 2.25 / 5.0)).sqrt()).abs() < 1e-12);
        assert!((fit.at(2.0) - 3.3).abs() < 1e-12);
        assert!(matches!(
            fit_line(&[1.0, 1.0, 1.0], &[0.0, 1.0, 2.0]),
            Err(StatsError::Degenerate(_))
        ));
        assert!(fit_line(&[1.0], &[1.0]).is_err());
        assert!(fit_line(&[1.0, 2.0], &[1.0]).is_err());
        let two = fit_line(&[0.0, 2.0], &[1.0, 5.0]).unwrap();
        assert!((two.slope - 2.0).abs() < 1e-12 && two.residual_std.is_nan());
    }

    #[test]
    fn continuous_log_histogram_counts_and_normalizes() {
        let h = log_histogram(
            &[1.0, 2.0, 5.0, 10.0, 20.0, 0.0, -1.0],
            &LogBinning {
                bins_per_decade: 1.0,
                ..LogBinning::default()
            },
        )
        .unwrap();
        // Edges 1, 10, 100: bin 0 holds 1, 2, 5; bin 1 holds 10, 20.
        assert_eq!(h.bins.len(), 2);
        assert_eq!((h.bins[0].count, h.bins[1].count), (3, 2));
        assert_eq!(
            (h.normalization, h.excluded_nonpositive, h.outside),
            (5, 2, 0)
        );
        // Rounding tolerance on O(1) sums.
        assert!((h.bins[0].density - 3.0 / (5.0 * 9.0)).abs() < 1e-12);
        assert!((h.bins[1].density_error - 2f64.sqrt() / (5.0 * 90.0)).abs() < 1e-12);
        assert!((h.bins[0].centre - 10f64.sqrt()).abs() < 1e-12);
        let total: f64 = h.bins.iter().map(|b| b.density * b.width()).sum();
        assert!((total - 1.0).abs() < 1e-12);
        // An explicit range: samples outside stay in N, so Σ density·width = inside fraction.
        let h = log_histogram(
            &[1.0, 2.0, 5.0, 10.0, 20.0],
            &LogBinning {
                bins_per_decade: 1.0,
                min: Some(1.5),
                max: Some(15.0),
                integer: false,
            },
        )
        .unwrap();
        assert_eq!((h.outside, h.normalization), (2, 5));
        let total: f64 = h.bins.iter().map(|b| b.density * b.width()).sum();
        assert!((total - 0.6).abs() < 1e-12);
        assert!(log_histogram(&[0.0], &LogBinning::default()).is_err());
        assert!(log_histogram(&[f64::NAN], &LogBinning::default()).is_err());
    }

    #[test]
    fn integer_log_histogram_is_flat_for_uniform_integers() {
        // Each integer 1..=1000 once: the probability per integer is exactly 1/1000 in every
        // bin, which holds only if each bin's width is its number of integers.
        let samples: Vec<f64> = (1..=1000).map(|k| k as f64).collect();
        let h = log_histogram(
            &samples,
            &LogBinning {
                integer: true,
                ..LogBinning::default()
            },
        )
        .unwrap();
        assert_eq!(h.bins.iter().map(|b| b.count).sum::<u64>(), 1000);
        for b in &h.bins {
            assert_eq!(b.width().fract(), 0.0);
            assert_eq!(b.count as f64, b.width());
            assert!((b.density - 1e-3).abs() < 1e-15);
        }
        // Ten bins per decade over three decades, minus the bins that hold no integer at the
        // start (edges 1, 1.26, 1.58, 2.0, … hold the integers 1 | 2 | 3 | …).
        assert!(h.bins.len() > 20 && h.bins.len() <= 30);
        assert_eq!((h.bins[0].lower, h.bins[0].upper), (0.5, 1.5));
    }

    #[test]
    fn point_fit_recovers_exact_stretched_exponential() {
        let (p0, x0, g) = (0.02, 7.0, 0.43);
        let pts: Vec<(f64, f64, f64)> = (0..30)
            .map(|k| {
                let x = 0.5 * 1.3f64.powi(k);
                let p = p0 * (-(x / x0).powf(g)).exp();
                (x, p, 0.05 * p)
            })
            .collect();
        let fit = fit_stretched_exponential(&pts).unwrap();
        // Noise-free data: the minimum is exact; 1e-6 relative allows for the stopping rule.
        assert!((fit.p0 / p0 - 1.0).abs() < 1e-6);
        assert!((fit.x0 / x0 - 1.0).abs() < 1e-6);
        assert!((fit.gamma - g).abs() < 1e-6);
        assert!(fit.chi2 < 1e-12);
        assert!((fit.at(3.0) / (p0 * (-(3.0f64 / x0).powf(g)).exp()) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn histogram_fit_recovers_sampled_stretched_exponential_with_honest_errors() {
        // Samples from the density P0·exp[−(x/x0)^γ] with the paper's γ = 0.43.
        let (x0, g) = (10.0, 0.43);
        let p0 = g / (x0 * ln_gamma(1.0 / g).exp());
        let replicas = 20;
        let mut pulls = [[0.0; 3]; 20];
        for (seed, pull) in pulls.iter_mut().enumerate() {
            let mut rng = Rng::new(seed as u64 + 1);
            let xs = stretched_samples(&mut rng, 20_000, x0, g);
            let h = log_histogram(&xs, &LogBinning::default()).unwrap();
            let fit = fit_stretched_exponential_histogram(&h).unwrap();
            *pull = [
                (fit.p0 - p0) / fit.p0_error,
                (fit.x0 - x0) / fit.x0_error,
                (fit.gamma - g) / fit.gamma_error,
            ];
            // Each replica within 4 reported σ: for Gaussian pulls, 60 tries exceed that with
            // probability 0.4 %. The errors must also be informative (σ_γ ≈ 0.005 here).
            assert!(pull.iter().all(|p| p.abs() < 4.0), "seed {seed}: {pull:?}");
            assert!(fit.gamma_error < 0.02);
        }
        // The reported errors are honest: the pulls over 20 replicas have mean ≈ 0 (standard
        // error 1/√20 = 0.22, so |mean| < 0.7 is a 3σ bound) and rms ≈ 1 (the rms of 20 unit
        // normals lies in [0.6, 1.45] with probability > 99.5 %). Least squares on ln(count)
        // at bin centres failed the mean bound (pull mean ≈ −1.4 on γ with 5 bins/decade).
        for p in 0..3 {
            let mean = pulls.iter().map(|v| v[p]).sum::<f64>() / replicas as f64;
            let rms = (pulls.iter().map(|v| v[p] * v[p]).sum::<f64>() / replicas as f64).sqrt();
            assert!(mean.abs() < 0.7, "parameter {p}: pull mean {mean}");
            assert!((0.6..1.45).contains(&rms), "parameter {p}: pull rms {rms}");
        }
    }

    #[test]
    fn integer_histogram_fit_recovers_discretized_distribution() {
        // Integer sizes: ceil of continuous stretched-exponential samples. The discrete law
        // is not exactly a stretched exponential at small s, so check only γ, with x0 = 30
        // making the discreteness a small effect, within 4 reported σ.
        let mut rng = Rng::new(77);
        let xs: Vec<f64> = stretched_samples(&mut rng, 30_000, 30.0, 0.5)
            .into_iter()
            .map(f64::ceil)
            .collect();
        let h = log_histogram(
            &xs,
            &LogBinning {
                integer: true,
                ..LogBinning::default()
            },
        )
        .unwrap();
        let fit = fit_stretched_exponential_histogram(&h).unwrap();
        assert!((fit.gamma - 0.5).abs() < 4.0 * fit.gamma_error, "{fit:?}");
    }

    #[test]
    fn collapse_maps_scaled_samples_onto_each_other() {
        // If sizes at force ratio f are f·y with y from one law Q, the rescaled histograms
        // coincide when the bin ranges scale too.
        let mut rng = Rng::new(5);
        let y: Vec<f64> = (0..2000).map(|_| 1.0 + 50.0 * rng.uniform()).collect();
        let hist_at = |f: f64| {
            let xs: Vec<f64> = y.iter().map(|v| v * f).collect();
            log_histogram(
                &xs,
                &LogBinning {
                    bins_per_decade: 8.0,
                    min: Some(f),
                    max: Some(60.0 * f),
                    integer: false,
                },
            )
            .unwrap()
        };
        let a = collapse_sizes(&hist_at(2.0), 2.0).unwrap();
        let b = collapse_sizes(&hist_at(8.0), 8.0).unwrap();
        assert_eq!(a.len(), b.len());
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(p.count, q.count);
            // Relative rounding of powf/log10 on the edges.
            assert!((p.x / q.x - 1.0).abs() < 1e-12);
            assert!((p.density - q.density).abs() <= 1e-12 * p.density.max(1e-300));
        }
        // Durations: x → x/√f, P → √f·P.
        let h = hist_at(1.0);
        let c = collapse_durations(&h, 4.0).unwrap();
        assert!((c[0].x - h.bins[0].centre / 2.0).abs() < 1e-12);
        assert!((c[0].density - h.bins[0].density * 2.0).abs() < 1e-12);
        assert!(rescale_distribution(&h, 0.0, 1.0).is_err());
    }

    fn avalanche(size: u64, duration_steps: u64) -> Avalanche {
        Avalanche {
            size,
            start_step: 0,
            end_step: duration_steps,
            duration_steps,
            duration_s: duration_steps as f64 * 5e-6,
        }
    }

    #[test]
    fn mean_duration_per_size_by_hand() {
        let av = [
            avalanche(3, 100),
            avalanche(1, 0),
            avalanche(3, 300),
            avalanche(1, 0),
            avalanche(7, 50),
        ];
        let t = mean_duration_per_size(&av);
        assert_eq!(
            t.iter().map(|r| (r.size, r.avalanches)).collect::<Vec<_>>(),
            vec![(1, 2), (3, 2), (7, 1)]
        );
        // Mean of 100 and 300 steps = 200 steps = 1 ms; std = 141.4 steps, se = 100 steps.
        assert!((t[1].mean_duration_s - 1e-3).abs() < 1e-15);
        assert!((t[1].std_error_s - 100.0 * 5e-6).abs() < 1e-12);
        assert_eq!(t[0].mean_duration_s, 0.0);
        assert!(t[2].std_error_s.is_nan());
    }

    #[test]
    fn average_flow_recovers_event_rate() {
        // Avalanches of size 2..=60 whose events are spaced by 1099 ± 500 steps (uniform):
        // a mean flow of 1/(1099·5 µs) = 181.98 particles/s, the paper's value at f = 0.
        // Avalanches are separated by 20 000 steps and cut by the detector itself.
        let mut rng = Rng::new(9);
        let mut events = Vec::new();
        let mut step = 0u64;
        let mut id = 0u64;
        for rep in 0..5 {
            for size in 1..=60u64 {
                for k in 0..size {
                    if k > 0 {
                        step += 599 + (rng.next_u64() % 1001);
                    }
                    events.push(OutflowEvent {
                        particle_id: id,
                        step,
                    });
                    id += 1;
                }
                step += 20_000 + rep;
            }
        }
        let av = detect_avalanches(&events, &AvalancheOptions::default()).unwrap();
        assert_eq!(av.len(), 300);
        let flow = average_avalanche_flow(&av, 2, u64::MAX).unwrap();
        let truth = 1.0 / (1099.0 * 5e-6);
        assert_eq!(flow.avalanches_used, 295); // the five size-1 avalanches are left out
                                               // Within 3 reported standard errors, and the error is informative (< 2 %).
        assert!(
            (flow.flow_per_s - truth).abs() < 3.0 * flow.flow_std_error_per_s,
            "{flow:?}"
        );
        assert!(flow.flow_std_error_per_s < 0.02 * truth);
        // Intercept −1/Φ = −5.495 ms, within 3 reported standard errors; and significantly
        // below 0, which a proportional (through-origin) definition would ignore.
        assert!(
            (flow.intercept_s + 1.0 / truth).abs() < 3.0 * flow.intercept_std_error_s,
            "{flow:?}"
        );
        assert!(flow.intercept_s < -3.0 * flow.intercept_std_error_s);
        assert!(average_avalanche_flow(&av[..2], 2, u64::MAX).is_err());
        // The ratio readings on the same avalanches: Σ(s − 1)/Στ is the event rate itself,
        // within 3 of its standard errors; Σs/Στ is larger by Σs/Σ(s − 1) = 9145/8850 for five
        // repetitions of the sizes 2..=60.
        let gaps = avalanche_flow_ratio(&av, FlowCount::Gaps).unwrap();
        assert_eq!(gaps.avalanches_used, 295);
        assert!(
            (gaps.flow_per_s - truth).abs() < 3.0 * gaps.flow_std_error_per_s,
            "{gaps:?}"
        );
        assert!(gaps.flow_std_error_per_s < 0.02 * truth);
        let grains = avalanche_flow_ratio(&av, FlowCount::Grains).unwrap();
        assert!(
            (grains.flow_per_s - truth * 9145.0 / 8850.0).abs() < 3.0 * grains.flow_std_error_per_s,
            "{grains:?}"
        );
    }

    #[test]
    fn duration_size_exponent_is_not_carried_by_one_lucky_size() {
        // Avalanches of sizes 2..=60 with τ = 1 ms·s^0.6 times a scatter of ±20 % (a fixed
        // pattern whose mean is 1, so every ⟨τ⟩(s) lies on the line): b = 0.6 to rounding.
        let av = |size: u64, duration_s: f64| Avalanche {
            size,
            start_step: 0,
            end_step: 0,
            duration_steps: 0,
            duration_s,
        };
        let line = |s: u64| 1e-3 * (s as f64).powf(0.6);
        let mut list = Vec::new();
        for s in 2..=60u64 {
            for k in [0.8, 1.2, 0.9, 1.1] {
                list.push(av(s, line(s) * k));
            }
        }
        let fit = duration_size_exponent(&list).unwrap();
        assert!((fit.exponent - 0.6).abs() < 1e-12, "{fit:?}");
        assert_eq!(fit.sizes_used, 59);
        // Add sizes 70 and 90 seen twice each, 40 % above and below the line, with durations
        // one 5 µs step apart: their own sample errors are tiny, so weighting each size by its
        // own variance would pull the line through them; the pooled variance does not.
        let lucky = [(70u64, 1.4), (90, 0.6)];
        for (s, k) in lucky {
            list.push(av(s, line(s) * k));
            list.push(av(s, line(s) * k + 5e-6));
        }
        let fit = duration_size_exponent(&list).unwrap();
        // The two sizes carry 4 of the 240 avalanches' weight and pull b by 0.004 (computed
        // by hand with the same pooling); 0.02 leaves room for rounding, while the naive
        // weights (below) move b by more than 0.25.
        assert!((fit.exponent - 0.6).abs() < 0.02, "{fit:?}");
        let per_size = mean_duration_per_size(&list);
        let pts: Vec<(f64, f64, f64)> = per_size
            .iter()
            .map(|m| {
                let e = m.std_error_s / m.mean_duration_s;
                ((m.size as f64).ln(), m.mean_duration_s.ln(), 1.0 / (e * e))
            })
            .collect();
        let sw: f64 = pts.iter().map(|p| p.2).sum();
        let xm = pts.iter().map(|p| p.2 * p.0).sum::<f64>() / sw;
        let ym = pts.iter().map(|p| p.2 * p.1).sum::<f64>() / sw;
        let naive = pts
            .iter()
            .map(|p| p.2 * (p.0 - xm) * (p.1 - ym))
            .sum::<f64>()
            / pts.iter().map(|p| p.2 * (p.0 - xm).powi(2)).sum::<f64>();
        assert!((naive - 0.6).abs() > 0.25, "naive weights gave {naive}");
        // Fewer than three sizes: an error, not a number.
        assert!(duration_size_exponent(&list[..8]).is_err());
    }

    #[test]
    fn flow_ratios_by_hand() {
        // Sizes 3 and 2 over 100 and 300 steps (0.5 and 1.5 ms), and a size-1 avalanche that
        // is left out: Στ = 2 ms, so Σ(s − 1)/Στ = 3/2 ms = 1500 /s and Σs/Στ = 5/2 ms =
        // 2500 /s. Standard error of the first: residuals 2 − 1500·0.5e-3 = 1.25 and
        // 1 − 1500·1.5e-3 = −1.25, √(3.125/2)/1 ms = 1250 /s.
        let av = [avalanche(3, 100), avalanche(1, 0), avalanche(2, 300)];
        let gaps = avalanche_flow_ratio(&av, FlowCount::Gaps).unwrap();
        assert!((gaps.flow_per_s - 1500.0).abs() < 1e-9, "{gaps:?}");
        assert!(
            (gaps.flow_std_error_per_s - 1250.0).abs() < 1e-9,
            "{gaps:?}"
        );
        assert_eq!(gaps.avalanches_used, 2);
        let grains = avalanche_flow_ratio(&av, FlowCount::Grains).unwrap();
        assert!((grains.flow_per_s - 2500.0).abs() < 1e-9, "{grains:?}");
        assert!(matches!(
            avalanche_flow_ratio(&av[..2], FlowCount::Gaps),
            Err(StatsError::TooFewPoints { needed: 2, got: 1 })
        ));
        assert!(matches!(
            avalanche_flow_ratio(&[avalanche(2, 0), avalanche(3, 0)], FlowCount::Gaps),
            Err(StatsError::Degenerate(_))
        ));
    }

    #[test]
    fn in_place_halving_gives_the_levels_of_the_copying_one() {
        // The straightforward form (a new vector of pair means per level, the odd last sample
        // dropped) against the in-place one, to the bit, on an odd length that drops a sample
        // at several levels.
        let mut rng = Rng::new(5);
        let s: Vec<f64> = (0..4133).map(|_| normal(&mut rng)).collect();
        let b = block_average(&s).unwrap();
        let mut current = s.clone();
        for level in &b.levels {
            let nb = current.len();
            assert_eq!(level.blocks, nb);
            let m = current.iter().sum::<f64>() / nb as f64;
            let var = current.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (nb as f64 - 1.0);
            assert_eq!(
                level.std_error.to_bits(),
                (var / nb as f64).sqrt().to_bits()
            );
            current = current
                .chunks_exact(2)
                .map(|p| 0.5 * (p[0] + p[1]))
                .collect();
        }
        assert!(b.levels.len() >= 5);
    }

    #[test]
    fn block_average_of_independent_samples() {
        let mut rng = Rng::new(3);
        let s: Vec<f64> = (0..1 << 14).map(|_| 2.0 + normal(&mut rng)).collect();
        let b = block_average(&s).unwrap();
        let truth = 1.0 / (s.len() as f64).sqrt();
        // Uncorrelated data: level 0 is already the plateau; its estimate has a relative
        // error 1/√(2n) < 1 %, and later levels cannot be significantly larger; 10 % covers
        // an unlucky deeper choice (error ≤ 1/√(2·16) = 18 % only if the deepest is chosen,
        // which the mean check below would not catch, so also require a shallow level).
        assert!((b.std_error / truth - 1.0).abs() < 0.1, "{b:?}");
        assert!(b.level <= 3 && b.plateau);
        assert!((b.mean - 2.0).abs() < 4.0 * truth);
        assert!(block_average(&[1.0]).is_err());
        let flat = block_average(&[3.0; 100]).unwrap();
        assert_eq!((flat.mean, flat.std_error), (3.0, 0.0));
    }

    #[test]
    fn block_average_of_ar1_series_finds_the_correlated_error() {
        // AR(1) x_t = φ x_{t−1} + ξ_t, φ = 0.9, unit innovations: Var x = 1/(1−φ²) and the
        // variance of the mean of n samples ≈ Var x·(1+φ)/((1−φ)·n), i.e. 4.36× the naive
        // standard error. Over 30 seeds the ratio estimate/truth had mean 1.00 and standard
        // deviation 0.067; [0.8, 1.2] is a 3σ band. The naive error (level 0) is far outside.
        let phi: f64 = 0.9;
        let n = 1 << 17;
        let mut rng = Rng::new(101);
        let mut x = 0.0;
        let s: Vec<f64> = (0..n)
            .map(|_| {
                x = phi * x + normal(&mut rng);
                x
            })
            .collect();
        let truth = (1.0 / (1.0 - phi * phi) / n as f64 * (1.0 + phi) / (1.0 - phi)).sqrt();
        let b = block_average(&s).unwrap();
        assert!(
            (0.8..1.2).contains(&(b.std_error / truth)),
            "{}",
            b.std_error / truth
        );
        assert!(b.plateau);
        assert!(b.levels[0].std_error < 0.3 * truth);
    }
}
