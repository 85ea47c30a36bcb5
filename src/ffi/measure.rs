//! The measurement layer through the C ABI: surface particles, angle of repose and roughness
//! of a simulation (current state and running averages), its avalanches, and the statistics
//! (distributions, stretched-exponential fits, flow, scaling collapses), which also work on
//! arrays from any other code.

use super::sim::{
    magpile_outflow_event, magpile_sim, with_ref_and_observer, with_world_and_observer,
};
use super::status::*;
use crate::measure::alpha_shape::{AlphaMode, AlphaShape};
use crate::measure::avalanches::{detect_avalanches, Avalanche, AvalancheOptions, OutflowEvent};
use crate::measure::statistics::{
    avalanche_flow_ratio, average_avalanche_flow, duration_distribution,
    fit_stretched_exponential_histogram, mean_duration_per_size, rescale_distribution,
    size_distribution, FlowCount, Histogram, HistogramBin, StretchedExponentialFit,
};
use crate::measure::surface::{measure_surface, PileGeometry, SurfaceInput, SurfaceOptions};
use crate::measure::Disk;
use crate::observe::{ObserverOptions, PileObserver, Snapshot};

/// Alpha-shape mode GENERAL (CGAL's default, the paper's choice).
pub const MAGPILE_ALPHA_GENERAL: i32 = 0;
/// Alpha-shape mode REGULARIZED (only edges bounding interior faces).
pub const MAGPILE_ALPHA_REGULARIZED: i32 = 1;
/// `use_paper_alpha` = 0: the given `alpha` is used.
pub const MAGPILE_ALPHA_GIVEN: i32 = 0;
/// `use_paper_alpha` = 1: alpha = (mean diameter)², the paper's choice.
pub const MAGPILE_ALPHA_PAPER: i32 = 1;
/// `durations` of `magpile_avalanches_fit_stretched_exponential`: fit the size distribution.
pub const MAGPILE_DISTRIBUTION_SIZE: i32 = 0;
/// `durations` of `magpile_avalanches_fit_stretched_exponential`: fit the duration
/// distribution.
pub const MAGPILE_DISTRIBUTION_DURATION: i32 = 1;
/// Flow reading Σ(s − 1)/Στ: the gaps between an avalanche's events per unit duration.
pub const MAGPILE_FLOW_GAPS: i32 = 0;
/// Flow reading Σs/Στ: the grains per unit duration.
pub const MAGPILE_FLOW_GRAINS: i32 = 1;

/// How a simulation measures itself once `magpile_sim_enable_analysis` is called.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct magpile_analysis_options {
    /// `sizeof(magpile_analysis_options)` (bytes), set by `magpile_analysis_options_default`.
    pub struct_size: u64,
    /// Steps between surface samples and particle counts (steps); the paper: 500.
    pub sample_interval: u64,
    /// Largest gap between consecutive outflow events of one avalanche, exclusive (steps);
    /// the paper: 3000.
    pub gap_threshold_steps: u64,
    /// Alpha of the weighted alpha shape (m²); used only if `use_paper_alpha` is 0.
    pub alpha: f64,
    /// `MAGPILE_ALPHA_PAPER` (1): alpha = (mean diameter)², the paper's choice;
    /// `MAGPILE_ALPHA_GIVEN` (0): `alpha` is used.
    pub use_paper_alpha: i32,
    /// `MAGPILE_ALPHA_GENERAL` or `MAGPILE_ALPHA_REGULARIZED`.
    pub mode: i32,
}

/// Measurements of a simulation so far. Values that cannot be measured yet are NaN.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct magpile_analysis_summary {
    /// Particle-count samples taken (samples).
    pub samples: u64,
    /// Surface samples taken (samples); fewer than `samples` while no surface exists.
    pub surface_samples: u64,
    /// First step of the steady state (steps), 0 if not detected.
    pub steady_state_start_step: u64,
    /// Mean number of particles in the steady state (particles).
    pub particles_mean: f64,
    /// Drift of the count in the steady part in standard errors; |z| <= 3: steady.
    pub steady_state_drift_z: f64,
    /// Time-averaged angle of repose over the steady state (degrees).
    pub angle_of_repose_deg: f64,
    /// Its block-averaged standard error (degrees).
    pub angle_of_repose_err_deg: f64,
    /// Time-averaged surface roughness (mean diameters).
    pub roughness_d: f64,
    /// Its block-averaged standard error (mean diameters).
    pub roughness_err_d: f64,
    /// Angle of repose of the last surface sample (degrees).
    pub last_angle_of_repose_deg: f64,
    /// Roughness of the last surface sample (mean diameters).
    pub last_roughness_d: f64,
    /// Average avalanche flow over the steady state's avalanches (particles/s).
    pub avalanche_flow_per_s: f64,
    /// Its standard error (particles/s).
    pub avalanche_flow_err_per_s: f64,
    /// Completed avalanches that started in the steady state (avalanches).
    pub steady_avalanche_count: u64,
    /// Completed avalanches since the analysis was enabled (avalanches).
    pub avalanche_count: u64,
    /// 1 if the count has stopped drifting (|drift z| <= 3), else 0.
    pub steady_state_reached: i32,
    /// Reserved, 0.
    pub reserved: i32,
}

/// One avalanche: a run of outflow events with consecutive gaps below the threshold.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct magpile_avalanche {
    /// Step of the first event (steps).
    pub start_step: u64,
    /// Step of the last event (steps).
    pub end_step: u64,
    /// Particles that left (particles).
    pub size: u64,
    /// `end_step − start_step` (steps).
    pub duration_steps: u64,
    /// Duration (s).
    pub duration_s: f64,
}

/// One bin of a normalized, logarithmically binned distribution.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct magpile_histogram_bin {
    /// Lower edge (unit of the variable: particles or s).
    pub lower: f64,
    /// Upper edge.
    pub upper: f64,
    /// Representative abscissa (geometric centre).
    pub centre: f64,
    /// Probability density (1/unit).
    pub density: f64,
    /// Poisson error of the density (1/unit).
    pub density_error: f64,
    /// Samples in the bin.
    pub count: u64,
}

/// Fit of P(x) = P0·exp(−(x/x0)^γ) with standard errors.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct magpile_stretched_exponential {
    /// P0 (1/unit of x).
    pub p0: f64,
    /// Standard error of P0.
    pub p0_error: f64,
    /// x0 (unit of x).
    pub x0: f64,
    /// Standard error of x0.
    pub x0_error: f64,
    /// Stretched exponent γ (dimensionless); the paper: 0.43 at f = 0.
    pub gamma: f64,
    /// Standard error of γ.
    pub gamma_error: f64,
    /// Poisson deviance at the maximum (dimensionless).
    pub chi2: f64,
    /// Degrees of freedom (bins − 3).
    pub dof: u64,
}

/// Mean avalanche duration at one size.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct magpile_size_duration {
    /// Avalanche size (particles).
    pub size: u64,
    /// Avalanches of that size.
    pub avalanches: u64,
    /// Mean duration (s).
    pub mean_duration_s: f64,
    /// Standard error of the mean (s); 0 when `avalanches` is 1 (no spread to measure).
    pub std_error_s: f64,
}

fn alpha_mode(mode: i32) -> Result<AlphaMode, FfiError> {
    match mode {
        MAGPILE_ALPHA_GENERAL => Ok(AlphaMode::General),
        MAGPILE_ALPHA_REGULARIZED => Ok(AlphaMode::Regularized),
        v => Err(FfiError::Invalid(format!(
            "mode must be MAGPILE_ALPHA_GENERAL or MAGPILE_ALPHA_REGULARIZED, got {v}"
        ))),
    }
}

fn no_data(what: impl std::fmt::Display) -> FfiError {
    FfiError::NoData(what.to_string())
}

/// A statistics error: an invalid argument is `MAGPILE_INVALID_ARGUMENT`, too few or
/// degenerate data `MAGPILE_NO_DATA`.
fn stats_error(e: crate::measure::statistics::StatsError) -> FfiError {
    match e {
        crate::measure::statistics::StatsError::InvalidArgument(why) => {
            FfiError::Invalid(why.to_string())
        }
        other => no_data(other),
    }
}

fn to_c_avalanche(a: &Avalanche) -> magpile_avalanche {
    magpile_avalanche {
        start_step: a.start_step,
        end_step: a.end_step,
        size: a.size,
        duration_steps: a.duration_steps,
        duration_s: a.duration_s,
    }
}

/// Reads a caller's avalanche array.
///
/// # Safety
/// `p` NULL (with n = 0) or valid for `n` reads.
unsafe fn read_avalanches(
    p: *const magpile_avalanche,
    n: usize,
) -> Result<Vec<Avalanche>, FfiError> {
    if n == 0 {
        return Ok(Vec::new());
    }
    if p.is_null() {
        return Err(FfiError::Null("avalanches"));
    }
    // SAFETY: valid for n reads per the contract.
    let s = unsafe { std::slice::from_raw_parts(p, n) };
    s.iter()
        .enumerate()
        .map(|(i, a)| {
            if a.end_step < a.start_step
                || a.duration_steps != a.end_step - a.start_step
                || a.size == 0
                || !(a.duration_s.is_finite() && a.duration_s >= 0.0)
            {
                return Err(FfiError::Invalid(format!(
                    "avalanche {i} is inconsistent (size {}, steps {}..{}, duration {} steps / {} s)",
                    a.size, a.start_step, a.end_step, a.duration_steps, a.duration_s
                )));
            }
            Ok(Avalanche {
                size: a.size,
                start_step: a.start_step,
                end_step: a.end_step,
                duration_steps: a.duration_steps,
                duration_s: a.duration_s,
            })
        })
        .collect()
}

/// # Safety
/// As `write_buffer`.
unsafe fn write_histogram(
    h: &Histogram,
    buffer: *mut magpile_histogram_bin,
    capacity: usize,
    needed: *mut usize,
) -> FfiResult {
    // SAFETY: forwarded contract.
    unsafe {
        write_buffer(buffer, capacity, needed, h.bins.len(), |out| {
            for (o, b) in out.iter_mut().zip(&h.bins) {
                *o = magpile_histogram_bin {
                    lower: b.lower,
                    upper: b.upper,
                    centre: b.centre,
                    density: b.density,
                    density_error: b.density_error,
                    count: b.count,
                };
            }
        })
    }
}

fn to_c_fit(f: &StretchedExponentialFit) -> magpile_stretched_exponential {
    magpile_stretched_exponential {
        p0: f.p0,
        p0_error: f.p0_error,
        x0: f.x0,
        x0_error: f.x0_error,
        gamma: f.gamma,
        gamma_error: f.gamma_error,
        chi2: f.chi2,
        dof: f.dof as u64,
    }
}

/// Fills `*options` with the paper's measurement: every 500 steps, gap 3000 steps,
/// alpha = D̄², GENERAL mode. `size` is `sizeof(magpile_analysis_options)` of the caller's
/// header: exactly that many bytes are written and `struct_size` is set to it (the ABI rule
/// at `magpile_config`).
///
/// # Safety
/// `options` NULL or valid for `size` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_analysis_options_default(
    options: *mut magpile_analysis_options,
    size: usize,
) -> magpile_status {
    guard(
        // SAFETY: forwarded contract.
        || unsafe {
            write_sized(
                options,
                size,
                "magpile_analysis_options",
                default_options(),
                true,
            )
        },
        || {},
    )
}

fn default_options() -> magpile_analysis_options {
    let d = ObserverOptions::default();
    magpile_analysis_options {
        struct_size: std::mem::size_of::<magpile_analysis_options>() as u64,
        sample_interval: d.sample_interval,
        gap_threshold_steps: d.gap_threshold_steps,
        alpha: 0.0,
        use_paper_alpha: 1,
        mode: MAGPILE_ALPHA_GENERAL,
    }
}

/// Starts measuring the simulation as the paper does: from now on `magpile_sim_step` samples
/// the particle count and the surface every `sample_interval` steps and feeds every outflow
/// event to the avalanche detector (the events stay queued for `magpile_sim_take_outflow`
/// too). Calling it again restarts the analysis.
///
/// Exactly `options->struct_size` bytes are read (the ABI rule at `magpile_config`).
///
/// # Safety
/// `sim` a live handle or NULL; `options` NULL or valid for its `struct_size` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_enable_analysis(
    sim: *mut magpile_sim,
    options: *const magpile_analysis_options,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_world_and_observer(sim, |world, observer| {
            if options.is_null() {
                return Err(FfiError::Null("options"));
            }
            // Exactly `struct_size` bytes are read; an older header's missing fields get the
            // defaults.
            let o = read_sized(options, "magpile_analysis_options", default_options())?;
            let alpha = match o.use_paper_alpha {
                1 => None,
                0 if o.alpha.is_finite() && o.alpha >= 0.0 => Some(o.alpha),
                0 => {
                    return Err(FfiError::Invalid(format!(
                        "alpha must be finite and >= 0 (m²), got {}",
                        o.alpha
                    )))
                }
                v => {
                    return Err(FfiError::Invalid(format!(
                        "use_paper_alpha must be 0 or 1, got {v}"
                    )))
                }
            };
            if o.gap_threshold_steps == 0 {
                return Err(FfiError::Invalid("gap_threshold_steps must be >= 1".into()));
            }
            let opts = ObserverOptions {
                sample_interval: o.sample_interval,
                gap_threshold_steps: o.gap_threshold_steps,
                alpha,
                mode: alpha_mode(o.mode)?,
                ..ObserverOptions::default()
            };
            let mut obs = PileObserver::new(opts, world.config().time_step, false)?;
            obs.skip_outflow_before(world);
            *observer = Some(obs);
            Ok(())
        })
    }
}

/// Surface particles of the current state (ids, in the order of the surface line fit), the
/// angle of repose (degrees) and the roughness (mean diameters) — the paper's measurement
/// (weighted alpha shape with α = D̄², GENERAL mode, top-surface rule of
/// `magpile::measure::surface`). Any of `angle_deg`, `roughness_d` may be NULL; the id buffer
/// follows the buffer convention. `MAGPILE_NO_DATA` if the pile has no surface yet.
///
/// # Safety
/// `sim` a live handle or NULL; `ids` NULL or valid for `capacity`; others NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_surface(
    sim: *const magpile_sim,
    ids: *mut u64,
    capacity: usize,
    needed: *mut usize,
    angle_deg: *mut f64,
    roughness_d: *mut f64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_ref_and_observer(sim, |world, observer| {
            let (alpha, mode, surface) = match observer {
                Some(o) => (o.options().alpha, o.options().mode, o.options().surface),
                None => (None, AlphaMode::General, SurfaceOptions::default()),
            };
            let snap = Snapshot::of(world);
            let m = snap
                .measure_surface(alpha, mode, &surface)
                .map_err(no_data)?;
            write_buffer(ids, capacity, needed, m.surface.len(), |out| {
                for (o, &i) in out.iter_mut().zip(&m.surface) {
                    *o = snap.ids[i];
                }
            })?;
            if !angle_deg.is_null() {
                angle_deg.write(m.angle_deg);
            }
            if !roughness_d.is_null() {
                roughness_d.write(m.roughness_d);
            }
            Ok(())
        })
    }
}

/// The running measurements since `magpile_sim_enable_analysis` (`MAGPILE_NO_DATA` if it was
/// not called). Unavailable values are NaN.
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_analysis(
    sim: *const magpile_sim,
    out: *mut magpile_analysis_summary,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_ref_and_observer(sim, |_, observer| {
            let obs = observer
                .as_ref()
                .ok_or_else(|| no_data("analysis not enabled: call magpile_sim_enable_analysis"))?;
            let a = obs.analysis();
            let steady = a.steady_state().ok();
            let averages = a.surface_averages().ok();
            let steady_avalanches = a.steady_avalanches().unwrap_or_default();
            let flow = average_avalanche_flow(&steady_avalanches, 2, u64::MAX).ok();
            let nan = f64::NAN;
            let drift = steady.as_ref().map_or(nan, |s| s.drift_z);
            let last = obs.last_surface();
            write_out(
                out,
                "out",
                magpile_analysis_summary {
                    samples: a.counts().len() as u64,
                    surface_samples: a.counts().len() as u64 - obs.surface_failures(),
                    steady_state_start_step: steady.as_ref().map_or(0, |s| s.start_step),
                    particles_mean: steady.as_ref().map_or(nan, |s| s.level),
                    steady_state_drift_z: drift,
                    angle_of_repose_deg: averages.as_ref().map_or(nan, |v| v.angle_deg.mean),
                    angle_of_repose_err_deg: averages
                        .as_ref()
                        .map_or(nan, |v| v.angle_deg.std_error),
                    roughness_d: averages.as_ref().map_or(nan, |v| v.roughness_d.mean),
                    roughness_err_d: averages.as_ref().map_or(nan, |v| v.roughness_d.std_error),
                    last_angle_of_repose_deg: last.map_or(nan, |m| m.angle_deg),
                    last_roughness_d: last.map_or(nan, |m| m.roughness_d),
                    avalanche_flow_per_s: flow.map_or(nan, |f| f.flow_per_s),
                    avalanche_flow_err_per_s: flow.map_or(nan, |f| f.flow_std_error_per_s),
                    steady_avalanche_count: steady_avalanches.len() as u64,
                    avalanche_count: a.avalanches().len() as u64,
                    steady_state_reached: (drift.is_finite() && drift.abs() <= 3.0) as i32,
                    reserved: 0,
                },
            )
        })
    }
}

/// The completed avalanches since the analysis was enabled, in time order (the one still
/// open is not included). Buffer convention. `MAGPILE_NO_DATA` without analysis.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity`; `needed` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_avalanches(
    sim: *const magpile_sim,
    buffer: *mut magpile_avalanche,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_ref_and_observer(sim, |_, observer| {
            let obs = observer
                .as_ref()
                .ok_or_else(|| no_data("analysis not enabled: call magpile_sim_enable_analysis"))?;
            let av = obs.analysis().avalanches();
            write_buffer(buffer, capacity, needed, av.len(), |out| {
                for (o, a) in out.iter_mut().zip(av) {
                    *o = to_c_avalanche(a);
                }
            })
        })
    }
}

/// Avalanches from a stream of outflow events (from magpile or any other code), events in
/// step order: consecutive events closer than `gap_threshold_steps` belong to one avalanche;
/// `time_step` (s) converts durations to seconds. Buffer convention.
///
/// # Safety
/// `events` NULL (n = 0) or valid for `n`; `buffer` NULL or valid for `capacity`; `needed`
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_avalanches_from_events(
    events: *const magpile_outflow_event,
    n: usize,
    gap_threshold_steps: u64,
    time_step: f64,
    buffer: *mut magpile_avalanche,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    guard(
        || {
            if n > 0 && events.is_null() {
                return Err(FfiError::Null("events"));
            }
            let ev: Vec<OutflowEvent> = if n == 0 {
                Vec::new()
            } else {
                // SAFETY: valid for n reads.
                unsafe { std::slice::from_raw_parts(events, n) }
                    .iter()
                    .map(|e| OutflowEvent {
                        particle_id: e.id,
                        step: e.step,
                    })
                    .collect()
            };
            let opts = AvalancheOptions {
                gap_threshold_steps,
                dt_s: time_step,
            };
            let av = detect_avalanches(&ev, &opts).map_err(|e| FfiError::Invalid(e.to_string()))?;
            if let Some(a) = av.iter().find(|a| !a.duration_s.is_finite()) {
                return Err(FfiError::Invalid(format!(
                    "an avalanche of {} steps lasts {} s at time_step {time_step} s: not finite",
                    a.duration_steps, a.duration_s
                )));
            }
            // SAFETY: forwarded contract.
            unsafe {
                write_buffer(buffer, capacity, needed, av.len(), |out| {
                    for (o, a) in out.iter_mut().zip(&av) {
                        *o = to_c_avalanche(a);
                    }
                })
            }
        },
        || {},
    )
}

/// Log-binned size distribution P(s) of `n` avalanches (integer bins, `bins_per_decade` per
/// factor 10; density per particle). Buffer convention, in bins.
///
/// # Safety
/// `avalanches` valid for `n`; `buffer` NULL or valid for `capacity`; `needed` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_avalanches_size_distribution(
    avalanches: *const magpile_avalanche,
    n: usize,
    bins_per_decade: f64,
    buffer: *mut magpile_histogram_bin,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    guard(
        || {
            // SAFETY: forwarded contract.
            let av = unsafe { read_avalanches(avalanches, n)? };
            let h = size_distribution(&av, bins_per_decade).map_err(stats_error)?;
            // SAFETY: forwarded contract.
            unsafe { write_histogram(&h, buffer, capacity, needed) }
        },
        || {},
    )
}

/// Log-binned duration distribution P(τ) (density per second, conditional on τ > 0: the
/// zero durations of single-step avalanches cannot sit on a log axis). Buffer convention.
///
/// # Safety
/// As `magpile_avalanches_size_distribution`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_avalanches_duration_distribution(
    avalanches: *const magpile_avalanche,
    n: usize,
    bins_per_decade: f64,
    buffer: *mut magpile_histogram_bin,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    guard(
        || {
            // SAFETY: forwarded contract.
            let av = unsafe { read_avalanches(avalanches, n)? };
            let h = duration_distribution(&av, bins_per_decade).map_err(stats_error)?;
            // SAFETY: forwarded contract.
            unsafe { write_histogram(&h, buffer, capacity, needed) }
        },
        || {},
    )
}

/// Fits P(x) = P0·exp(−(x/x0)^γ) to the size (`durations` = `MAGPILE_DISTRIBUTION_SIZE`) or
/// duration (`MAGPILE_DISTRIBUTION_DURATION`)
/// distribution of the avalanches, by Poisson maximum likelihood on the log-binned
/// histogram, with standard errors from the Fisher matrix.
///
/// # Safety
/// `avalanches` valid for `n`; `out` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_avalanches_fit_stretched_exponential(
    avalanches: *const magpile_avalanche,
    n: usize,
    durations: i32,
    bins_per_decade: f64,
    out: *mut magpile_stretched_exponential,
) -> magpile_status {
    guard(
        || {
            // SAFETY: forwarded contract.
            let av = unsafe { read_avalanches(avalanches, n)? };
            let h = match durations {
                0 => size_distribution(&av, bins_per_decade),
                1 => duration_distribution(&av, bins_per_decade),
                v => {
                    return Err(FfiError::Invalid(format!(
                        "durations must be 0 or 1, got {v}"
                    )))
                }
            }
            .map_err(stats_error)?;
            let fit = fit_stretched_exponential_histogram(&h).map_err(stats_error)?;
            // SAFETY: forwarded contract.
            unsafe { write_out(out, "out", to_c_fit(&fit)) }
        },
        || {},
    )
}

/// Writes a flow (required) and its standard error (`flow_error` may be NULL), both
/// particles/s, for the two flow functions below.
///
/// # Safety
/// `flow` NULL or writable; `flow_error` NULL or writable.
unsafe fn write_flow(flow: *mut f64, flow_error: *mut f64, value: f64, error: f64) -> FfiResult {
    // SAFETY: forwarded contract.
    unsafe {
        write_out(flow, "flow", value)?;
        if !flow_error.is_null() {
            flow_error.write(error);
        }
    }
    Ok(())
}

/// Average avalanche flow (particles/s) and its standard error: the inverse slope of the mean
/// duration versus size over avalanches of at least `min_size` particles (2 recommended:
/// single-event avalanches have zero duration whatever the flow).
///
/// # Safety
/// `avalanches` valid for `n`; `flow`, `flow_error` writable (the latter may be NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_avalanches_average_flow(
    avalanches: *const magpile_avalanche,
    n: usize,
    min_size: u64,
    flow: *mut f64,
    flow_error: *mut f64,
) -> magpile_status {
    guard(
        || {
            // SAFETY: forwarded contract.
            let av = unsafe { read_avalanches(avalanches, n)? };
            let f = average_avalanche_flow(&av, min_size, u64::MAX).map_err(stats_error)?;
            // SAFETY: forwarded contract.
            unsafe { write_flow(flow, flow_error, f.flow_per_s, f.flow_std_error_per_s) }
        },
        || {},
    )
}

/// The average avalanche flow read as a ratio of sums over the avalanches of size ≥ 2
/// (particles/s): Σ(s − 1)/Στ for `count` = `MAGPILE_FLOW_GAPS`, Σs/Στ for
/// `MAGPILE_FLOW_GRAINS`, with the ratio estimator's standard error (avalanches taken as
/// independent). The paper's "size / mean duration" can be read either way or as
/// `magpile_avalanches_average_flow`'s inverse slope. Errors: `MAGPILE_INVALID_ARGUMENT` for
/// another `count` or inconsistent avalanches, `MAGPILE_NULL_POINTER` for a NULL `flow`,
/// `MAGPILE_NO_DATA` for fewer than 2 avalanches of size ≥ 2 or durations summing to zero;
/// nothing is written then.
///
/// # Safety
/// `avalanches` valid for `n`; `flow` writable; `flow_error` writable or NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_avalanches_flow_ratio(
    avalanches: *const magpile_avalanche,
    n: usize,
    count: i32,
    flow: *mut f64,
    flow_error: *mut f64,
) -> magpile_status {
    guard(
        || {
            let count = match count {
                MAGPILE_FLOW_GAPS => FlowCount::Gaps,
                MAGPILE_FLOW_GRAINS => FlowCount::Grains,
                v => {
                    return Err(FfiError::Invalid(format!(
                        "count must be MAGPILE_FLOW_GAPS or MAGPILE_FLOW_GRAINS (0/1), got {v}"
                    )))
                }
            };
            // SAFETY: forwarded contract.
            let av = unsafe { read_avalanches(avalanches, n)? };
            let q = avalanche_flow_ratio(&av, count).map_err(stats_error)?;
            // SAFETY: forwarded contract.
            unsafe { write_flow(flow, flow_error, q.flow_per_s, q.flow_std_error_per_s) }
        },
        || {},
    )
}

/// Mean duration per avalanche size. Buffer convention, one entry per size present.
///
/// # Safety
/// `avalanches` valid for `n`; `buffer` NULL or valid for `capacity`; `needed` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_avalanches_mean_duration_per_size(
    avalanches: *const magpile_avalanche,
    n: usize,
    buffer: *mut magpile_size_duration,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    guard(
        || {
            // SAFETY: forwarded contract.
            let av = unsafe { read_avalanches(avalanches, n)? };
            let m = mean_duration_per_size(&av);
            // SAFETY: forwarded contract.
            unsafe {
                write_buffer(buffer, capacity, needed, m.len(), |out| {
                    for (o, s) in out.iter_mut().zip(&m) {
                        *o = magpile_size_duration {
                            size: s.size,
                            avalanches: s.avalanches,
                            mean_duration_s: s.mean_duration_s,
                            // One avalanche of a size has no spread to measure: 0, not NaN
                            // (documented at the field).
                            std_error_s: if s.avalanches < 2 { 0.0 } else { s.std_error_s },
                        };
                    }
                })
            }
        },
        || {},
    )
}

/// Scaling collapse: rescales `n` histogram bins by P(x, f) = f^{−β} Q(x/f^β) into `out`
/// (`n` bins: centre and edges divided by f^β, density and error multiplied by f^β). The
/// paper: β = 1 for sizes (1 < f < 7), β = 1/2 for durations (7 < f < 25).
///
/// # Safety
/// `bins` valid for `n`; `out` valid for `n` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_histogram_rescale(
    bins: *const magpile_histogram_bin,
    n: usize,
    force_ratio: f64,
    beta: f64,
    out: *mut magpile_histogram_bin,
) -> magpile_status {
    guard(
        || {
            if n > 0 && (bins.is_null() || out.is_null()) {
                return Err(FfiError::Null("bins / out"));
            }
            let input = if n == 0 {
                &[][..]
            } else {
                // SAFETY: valid for n reads.
                unsafe { std::slice::from_raw_parts(bins, n) }
            };
            let h = Histogram {
                bins: input
                    .iter()
                    .map(|b| HistogramBin {
                        lower: b.lower,
                        upper: b.upper,
                        centre: b.centre,
                        count: b.count,
                        density: b.density,
                        density_error: b.density_error,
                    })
                    .collect(),
                normalization: 0,
                outside: 0,
                excluded_nonpositive: 0,
                integer: false,
            };
            let scaled = rescale_distribution(&h, force_ratio, beta)
                .map_err(|e| FfiError::Invalid(e.to_string()))?;
            let scale = force_ratio.powf(beta);
            let bins: Vec<magpile_histogram_bin> = input
                .iter()
                .zip(&scaled)
                .map(|(b, s)| magpile_histogram_bin {
                    lower: b.lower / scale,
                    upper: b.upper / scale,
                    centre: s.x,
                    density: s.density,
                    density_error: s.density_error,
                    count: s.count,
                })
                .collect();
            if let Some(i) = bins
                .iter()
                .position(|b| !(b.lower.is_finite() && b.upper.is_finite()))
            {
                return Err(FfiError::Invalid(format!(
                    "rescaled edges of bin {i} are not finite: f^beta = {scale} is too large or \
                     too small for these bins"
                )));
            }
            for (i, b) in bins.into_iter().enumerate() {
                // SAFETY: out valid for n writes.
                unsafe { out.add(i).write(b) };
            }
            Ok(())
        },
        || {},
    )
}

/// The surface analysis on a snapshot from any code: `n` disks as `xyr` = x0, y0, r0, x1, …
/// (m), optional `frozen` flags (0/1, may be NULL), the box (left wall at x = 0, bottom at
/// y = 0 of length `bottom_length` m), alpha (m², `use_paper_alpha` = 1 for D̄²) and mode.
/// Writes the indices (0-based, into the input) of the boundary vertices of the alpha shape
/// (`boundary`, buffer convention, may be NULL with capacity 0), of the top-surface particles
/// (`surface`, same), the angle of repose (degrees) and roughness (mean diameters).
/// `MAGPILE_NO_DATA` if there is no surface (the boundary is still written).
///
/// # Safety
/// `xyr` valid for 3n reads; `frozen` NULL or valid for n; buffers per the convention;
/// `angle_deg`, `roughness_d` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_surface_analyze(
    xyr: *const f64,
    n: usize,
    frozen: *const i32,
    bottom_length: f64,
    alpha: f64,
    use_paper_alpha: i32,
    mode: i32,
    boundary: *mut u64,
    boundary_capacity: usize,
    boundary_needed: *mut usize,
    surface: *mut u64,
    surface_capacity: usize,
    surface_needed: *mut usize,
    angle_deg: *mut f64,
    roughness_d: *mut f64,
) -> magpile_status {
    guard(
        || {
            if n > 0 && xyr.is_null() {
                return Err(FfiError::Null("xyr"));
            }
            // SAFETY: valid for 3n reads.
            let raw = if n == 0 {
                &[][..]
            } else {
                unsafe { std::slice::from_raw_parts(xyr, 3 * n) }
            };
            let disks: Vec<Disk> = raw
                .chunks_exact(3)
                .map(|c| Disk {
                    x: c[0],
                    y: c[1],
                    radius: c[2],
                })
                .collect();
            let flags: Option<Vec<bool>> = if frozen.is_null() {
                None
            } else {
                // SAFETY: valid for n reads.
                let f = unsafe { std::slice::from_raw_parts(frozen, n) };
                Some(
                    f.iter()
                        .enumerate()
                        .map(|(i, &v)| match v {
                            0 => Ok(false),
                            1 => Ok(true),
                            _ => Err(FfiError::Invalid(format!(
                                "frozen[{i}] must be 0 or 1, got {v}"
                            ))),
                        })
                        .collect::<Result<_, _>>()?,
                )
            };
            if !(bottom_length.is_finite() && bottom_length > 0.0) {
                return Err(FfiError::Invalid(format!(
                    "bottom_length must be > 0 (m), got {bottom_length}"
                )));
            }
            let alpha = match use_paper_alpha {
                1 => crate::measure::alpha_shape::default_alpha(&disks),
                0 => alpha,
                v => {
                    return Err(FfiError::Invalid(format!(
                        "use_paper_alpha must be 0 or 1, got {v}"
                    )))
                }
            };
            let shape = AlphaShape::new(&disks, alpha, alpha_mode(mode)?)
                .map_err(|e| FfiError::Invalid(e.to_string()))?;
            let b = shape.boundary_vertices();
            // SAFETY: forwarded contract.
            unsafe {
                write_buffer(
                    boundary,
                    boundary_capacity,
                    boundary_needed,
                    b.len(),
                    |out| {
                        for (o, &i) in out.iter_mut().zip(&b) {
                            *o = i as u64;
                        }
                    },
                )?;
            }
            let input = SurfaceInput {
                disks: &disks,
                frozen: flags.as_deref(),
                in_flight: None,
                geometry: PileGeometry {
                    left_wall_x: 0.0,
                    bottom_y: 0.0,
                    bottom_length,
                },
            };
            let m = measure_surface(&input, &b, &SurfaceOptions::default()).map_err(no_data)?;
            // SAFETY: forwarded contract.
            unsafe {
                write_buffer(
                    surface,
                    surface_capacity,
                    surface_needed,
                    m.surface.len(),
                    |out| {
                        for (o, &i) in out.iter_mut().zip(&m.surface) {
                            *o = i as u64;
                        }
                    },
                )?;
                if !angle_deg.is_null() {
                    angle_deg.write(m.angle_deg);
                }
                if !roughness_d.is_null() {
                    roughness_d.write(m.roughness_d);
                }
            }
            Ok(())
        },
        || {},
    )
}
