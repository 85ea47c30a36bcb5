//! Insertion of new grains: fired or gentle, never overlapping anything.
//!
//! A new grain of diameter d (drawn as the mean of `diameter_draws` uniforms) falls along the
//! vertical line x = d/2 + g, with the wall gap g uniform in [0, gap_max·d] (the paper: "small
//! (maximum one particle diameter) random distance from the left wall"). Along that line the
//! *support height* y* is the lowest centre height at which the new grain touches nothing
//! below it: the maximum over grains j with |x − x_j| < R + R_j of y_j + √((R + R_j)² − (x − x_j)²),
//! and R (resting on y = 0) if nothing is there. Because y* lies above every grain in the
//! column, a grain placed at or above y* overlaps no grain at rest or in flight.
//!
//! * **Fired**: placed `clearance` above y* (gap between surfaces) with the downward speed
//!   √(v_impact² − 2·g·clearance), so that it hits the pile at v_impact (0.5 m/s in the paper,
//!   the speed of a 16 D free fall).
//! * **Gentle**: placed at y*, at rest, touching the grain below.
//!
//! The grain that defines y* is *at rest* when it is frozen on the bottom, or touches something
//! and is slower than `insertion_rest_speed`. When it is not (still in flight or bouncing):
//! * fired: the new grain is still placed `clearance` above it, so it is *shifted* up (counted
//!   in `shifted_insertions`), and keeps the fixed schedule;
//! * gentle: the insertion is postponed to the next step (counted in `postponed_insertions`
//!   and `postponed_steps`), since a grain laid on a moving one is not laid at rest.
//!
//! Either way a new grain never overlaps a grain at rest or in flight.
//!
//! Insertions are due every `insertion_interval` steps on a fixed schedule; a postponed one is
//! made as soon as possible and does not shift the schedule.

use crate::config::{Config, InsertionMode};
use crate::particles::Particles;
use crate::rng::Rng;

/// Counters of the insertion process.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InsertionStats {
    /// Grains inserted so far.
    pub inserted: u64,
    /// Insertions that had to wait at least one step.
    pub postponed_insertions: u64,
    /// Steps of waiting, summed over all insertions.
    pub postponed_steps: u64,
    /// Fired grains placed higher than the resting pile because a grain in flight (or still
    /// bouncing) was in their column; they are fired from above it.
    pub shifted_insertions: u64,
}

/// A drawn grain waiting to be placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PendingGrain {
    pub x: f64,
    pub diameter: f64,
    /// Whether this grain has already waited at least one step.
    pub waited: bool,
}

/// Draws the diameter (m) of a new grain: the mean of `draws` uniform draws in [min, max].
pub(crate) fn draw_diameter(cfg: &Config, rng: &mut Rng) -> f64 {
    let mut sum = 0.0;
    for _ in 0..cfg.diameter_draws {
        sum += rng.uniform_in(cfg.diameter_min, cfg.diameter_max);
    }
    sum / cfg.diameter_draws as f64
}

/// Draws the next grain: diameter, then its distance from the wall.
pub(crate) fn draw_grain(cfg: &Config, rng: &mut Rng) -> PendingGrain {
    let diameter = draw_diameter(cfg, rng);
    let gap = rng.uniform() * cfg.insertion_wall_gap_diameters * diameter;
    PendingGrain {
        x: 0.5 * diameter + gap,
        diameter,
        waited: false,
    }
}

/// Where and how fast a new grain enters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Placement {
    /// Centre height (m).
    pub y: f64,
    /// Vertical velocity (m/s).
    pub vy: f64,
    /// Whether it was raised above a grain in flight (fired mode).
    pub shifted: bool,
}

/// Where and how fast the pending grain enters, or `None` if it must wait (gentle mode).
pub(crate) fn placement(cfg: &Config, p: &Particles, g: &PendingGrain) -> Option<Placement> {
    let r = 0.5 * g.diameter;
    let mut support = r;
    let mut supporter = None;
    for j in 0..p.len() {
        let reach = r + p.radius[j];
        let dx = g.x - p.x[j];
        if dx.abs() < reach {
            let top = p.y[j] + (reach * reach - dx * dx).sqrt();
            if top > support {
                support = top;
                supporter = Some(j);
            }
        }
    }
    // A gap of 1e-9 R keeps rounding from creating an overlap with the supporting grain.
    let support = support + 1e-9 * r;
    // Is the grain that defines y* at rest on something: frozen, or touching something (a
    // grain at the apex of a free flight is slow but not at rest) and slower than the rest
    // speed?
    let supporter_resting = supporter.is_none_or(|j| {
        let v2 = p.vx_est[j] * p.vx_est[j] + p.vy_est[j] * p.vy_est[j];
        p.is_frozen(j)
            || (p.normal_sum[j] > 0.0 && v2 <= cfg.insertion_rest_speed * cfg.insertion_rest_speed)
    });
    match cfg.insertion_mode {
        // Laid at rest on a moving grain it would not be at rest: wait.
        InsertionMode::Gentle if !supporter_resting => None,
        InsertionMode::Gentle => Some(Placement {
            y: support,
            vy: 0.0,
            shifted: false,
        }),
        InsertionMode::Fired => {
            let clearance = cfg.fired_clearance_diameters * cfg.mean_diameter();
            let v2 = cfg.impact_speed * cfg.impact_speed - 2.0 * cfg.gravity * clearance;
            Some(Placement {
                y: support + clearance,
                vy: -v2.max(0.0).sqrt(),
                shifted: !supporter_resting,
            })
        }
    }
}
