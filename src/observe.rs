//! The bridge from the engine to the measurement layer: snapshots of a [`World`] as disks,
//! and a [`PileObserver`] that drives a run the way the paper measures it — outflow events
//! into the avalanche detector, the particle count, and the surface (weighted alpha shape,
//! angle of repose, roughness) every `sample_interval` steps (500 in the paper).
//!
//! The measurement layer itself ([`crate::measure`]) never sees the engine; this module is the
//! only place where the two meet.

use crate::measure::alpha_shape::AlphaMode;
use crate::measure::analysis::Analysis;
use crate::measure::avalanches::{AvalancheOptions, OutflowEvent as MeasuredOutflow};
use crate::measure::steady_state::SurfaceSample;
use crate::measure::surface::{
    measure_surface_alpha, PileGeometry, SurfaceInput, SurfaceMeasurement, SurfaceOptions,
};
use crate::measure::Disk;
use crate::world::World;
use crate::{Error, ParticleId, Result};

/// Speed (m/s) above which a grain touching nothing counts as in flight: a tenth of the
/// paper's 0.5 m/s impact speed.
pub const IN_FLIGHT_SPEED: f64 = 0.05;

/// One snapshot of a world in the measurement layer's terms, in the world's internal order.
#[derive(Clone, Debug)]
pub struct Snapshot {
    /// Stable ids of the grains.
    pub ids: Vec<ParticleId>,
    /// Centres and radii (m).
    pub disks: Vec<Disk>,
    /// Frozen on the sticky bottom.
    pub frozen: Vec<bool>,
    /// In flight: mobile, touching nothing in the last force evaluation, and faster than
    /// [`IN_FLIGHT_SPEED`]. Both conditions: grains of a pile that is being hit rattle and
    /// lose their contacts for a few steps at a time at mm/s speeds, while a grain in flight
    /// moves at a good fraction of the 0.5 m/s impact speed.
    pub in_flight: Vec<bool>,
    /// Box geometry (m).
    pub geometry: PileGeometry,
}

impl Snapshot {
    /// Takes a snapshot of `world`.
    pub fn of(world: &World) -> Snapshot {
        let n = world.particle_count();
        let (x, y, r) = (world.x(), world.y(), world.radii());
        let (vx, vy) = world.velocities();
        let ids = world.ids().to_vec();
        let mut touching = std::collections::HashSet::with_capacity(2 * n);
        for c in world.contacts() {
            touching.insert(c.a);
            touching.insert(c.b);
        }
        let frozen: Vec<bool> = (0..n).map(|i| world.is_frozen(i)).collect();
        Snapshot {
            disks: (0..n)
                .map(|i| Disk {
                    x: x[i],
                    y: y[i],
                    radius: r[i],
                })
                .collect(),
            in_flight: (0..n)
                .map(|i| {
                    !frozen[i]
                        && !touching.contains(&ids[i])
                        && vx[i].hypot(vy[i]) > IN_FLIGHT_SPEED
                })
                .collect(),
            frozen,
            ids,
            geometry: PileGeometry {
                left_wall_x: 0.0,
                bottom_y: 0.0,
                bottom_length: world.bottom_length(),
            },
        }
    }

    /// The surface measurement of this snapshot (alpha = `None`: the paper's D̄²).
    pub fn measure_surface(
        &self,
        alpha: Option<f64>,
        mode: AlphaMode,
        options: &SurfaceOptions,
    ) -> std::result::Result<SurfaceMeasurement, crate::measure::surface::SurfaceError> {
        let input = SurfaceInput {
            disks: &self.disks,
            frozen: Some(&self.frozen),
            in_flight: Some(&self.in_flight),
            geometry: self.geometry,
        };
        measure_surface_alpha(&input, alpha, mode, options)
    }
}

/// Options of a [`PileObserver`].
#[derive(Clone, Copy, Debug)]
pub struct ObserverOptions {
    /// Steps between surface samples and particle counts (steps); the paper: 500.
    pub sample_interval: u64,
    /// Alpha of the weighted alpha shape (m²); `None` = the paper's D̄².
    pub alpha: Option<f64>,
    /// Alpha-shape mode; the paper (CGAL's default): general.
    pub mode: AlphaMode,
    /// Top-surface rule margins.
    pub surface: SurfaceOptions,
    /// Avalanche gap threshold (steps); the paper: 3000.
    pub gap_threshold_steps: u64,
}

impl Default for ObserverOptions {
    fn default() -> Self {
        ObserverOptions {
            sample_interval: 500,
            alpha: None,
            mode: AlphaMode::General,
            surface: SurfaceOptions::default(),
            gap_threshold_steps: 3000,
        }
    }
}

/// Runs a world in chunks of `sample_interval` steps and records the paper's measurements.
#[derive(Clone, Debug)]
pub struct PileObserver {
    options: ObserverOptions,
    analysis: Analysis,
    last_surface: Option<SurfaceMeasurement>,
    surface_failures: u64,
    outflow_events: Vec<MeasuredOutflow>,
    keep_events: bool,
    /// `world.outflow_total()` already recorded.
    outflow_seen: u64,
}

impl PileObserver {
    /// A new observer for a world with time step `dt` (s). `keep_events`: also keep every
    /// outflow event (for writing them out).
    pub fn new(options: ObserverOptions, dt: f64, keep_events: bool) -> Result<PileObserver> {
        if options.sample_interval == 0 {
            return Err(Error::InvalidArgument(
                "sample_interval must be >= 1".into(),
            ));
        }
        let analysis = Analysis::new(AvalancheOptions {
            gap_threshold_steps: options.gap_threshold_steps,
            dt_s: dt,
        })
        .map_err(|e| Error::InvalidArgument(e.to_string()))?;
        Ok(PileObserver {
            options,
            analysis,
            last_surface: None,
            surface_failures: 0,
            outflow_events: Vec::new(),
            keep_events,
            outflow_seen: 0,
        })
    }

    /// Advances `world` by `steps` steps, sampling every `sample_interval` steps of the
    /// world's own clock (so the sampling grid does not depend on how calls are chunked).
    /// Outflow events stay in the world's queue (take them with [`World::take_outflow`]).
    pub fn advance(&mut self, world: &mut World, steps: u64) -> Result<()> {
        // A failed world refuses every step request, also 0 steps.
        if let Some(e) = world.failure() {
            return Err(e.clone());
        }
        let end = world.step_count().checked_add(steps).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "steps = {steps} would carry the step counter ({}) past u64::MAX",
                world.step_count()
            ))
        })?;
        while world.step_count() < end {
            let interval = self.options.sample_interval;
            let next = (world.step_count() / interval + 1) * interval;
            world.step(next.min(end) - world.step_count())?;
            self.drain_outflow(world)?;
            if world.step_count().is_multiple_of(interval) {
                self.sample(world)?;
            }
        }
        Ok(())
    }

    /// Records the outflow events that happened since the last call. It reads the world's
    /// queue without taking from it (the user may take the events too); the new events are
    /// the last `outflow_total − seen` of the queue, since the queue is only taken from the
    /// front and between steps.
    fn drain_outflow(&mut self, world: &World) -> Result<()> {
        let new = (world.outflow_total() - self.outflow_seen) as usize;
        self.outflow_seen = world.outflow_total();
        let pending = world.pending_outflow();
        if new > pending.len() {
            return Err(Error::InvalidArgument(format!(
                "{} outflow events were taken before the observer saw them",
                new - pending.len()
            )));
        }
        for e in &pending[pending.len() - new..] {
            let event = MeasuredOutflow {
                particle_id: e.id,
                step: e.step,
            };
            self.analysis
                .record_outflow(event)
                .map_err(|e| Error::InvalidArgument(e.to_string()))?;
            if self.keep_events {
                self.outflow_events.push(event);
            }
        }
        Ok(())
    }

    fn sample(&mut self, world: &World) -> Result<()> {
        let step = world.step_count();
        self.analysis
            .record_count(step, world.particle_count() as u64)
            .map_err(|e| Error::InvalidArgument(e.to_string()))?;
        let snap = Snapshot::of(world);
        match snap.measure_surface(self.options.alpha, self.options.mode, &self.options.surface) {
            Ok(m) => {
                self.analysis.record_surface(SurfaceSample {
                    step,
                    angle_deg: m.angle_deg,
                    roughness_d: m.roughness_d,
                });
                self.last_surface = Some(m);
            }
            // An early pile (a few grains) has no surface yet: counted, not an error.
            Err(_) => self.surface_failures += 1,
        }
        Ok(())
    }

    /// Ignores the outflow events that already happened in `world` (for an observer attached
    /// to a running world).
    pub fn skip_outflow_before(&mut self, world: &World) {
        self.outflow_seen = world.outflow_total();
    }

    /// Rebuilds an observer from its records (count samples, surface samples, outflow events,
    /// as returned by [`PileObserver::analysis`] and [`PileObserver::outflow_events`]) by
    /// replaying them in the order they were recorded: at equal steps, outflow events before
    /// the count and the surface sample. The result measures exactly what the original did
    /// (used to resume a checkpointed run). `outflow_seen` is the world's `outflow_total()` at
    /// the time of the records.
    ///
    /// `keep_records`: keep the records in the observer, as the original had them; `false`
    /// leaves it as after [`Analysis::take_series`] and [`PileObserver::take_outflow_events`]
    /// (its avalanche detection is the same), for a caller that keeps the records on disk, so
    /// that resuming a long run does not hold them twice.
    pub fn replay(
        options: ObserverOptions,
        dt: f64,
        counts: &[(u64, u64)],
        samples: &[SurfaceSample],
        events: &[MeasuredOutflow],
        outflow_seen: u64,
        keep_records: bool,
    ) -> Result<PileObserver> {
        let mut obs = PileObserver::new(options, dt, true)?;
        let bad =
            |e: crate::measure::avalanches::AvalancheError| Error::InvalidArgument(e.to_string());
        let (mut e, mut s) = (0, 0);
        for &(step, count) in counts {
            while e < events.len() && events[e].step <= step {
                obs.analysis.record_outflow(events[e]).map_err(bad)?;
                e += 1;
            }
            obs.analysis.record_count(step, count).map_err(bad)?;
            while s < samples.len() && samples[s].step <= step {
                obs.analysis.record_surface(samples[s]);
                s += 1;
            }
            if !keep_records && obs.analysis.counts().len() >= 4096 {
                let _ = obs.analysis.take_series();
            }
        }
        for ev in &events[e..] {
            obs.analysis.record_outflow(*ev).map_err(bad)?;
        }
        if keep_records {
            obs.outflow_events = events.to_vec();
        } else {
            let _ = obs.analysis.take_series();
        }
        obs.surface_failures = (counts.len() - samples.len().min(counts.len())) as u64;
        obs.outflow_seen = outflow_seen;
        Ok(obs)
    }

    /// The accumulated analysis (steady state, surface averages, avalanches).
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// Mutable access, e.g. to close the open avalanche with [`Analysis::finish`].
    pub fn analysis_mut(&mut self) -> &mut Analysis {
        &mut self.analysis
    }

    /// The latest successful surface measurement.
    pub fn last_surface(&self) -> Option<&SurfaceMeasurement> {
        self.last_surface.as_ref()
    }

    /// Samples at which no surface could be measured (too few surface grains).
    pub fn surface_failures(&self) -> u64 {
        self.surface_failures
    }

    /// Every outflow event so far (since the last [`PileObserver::take_outflow_events`]),
    /// if kept.
    pub fn outflow_events(&self) -> &[MeasuredOutflow] {
        &self.outflow_events
    }

    /// Moves the kept outflow events out of the observer (to write them to disk as a run
    /// goes); the avalanche detection is not affected.
    pub fn take_outflow_events(&mut self) -> Vec<MeasuredOutflow> {
        std::mem::take(&mut self.outflow_events)
    }

    /// The options in use.
    pub fn options(&self) -> &ObserverOptions {
        &self.options
    }
}
