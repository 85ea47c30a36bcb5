//! Normal contact: Hertz's law with viscoelastic (Kuwabara–Kono) damping.
//!
//! For an overlap δ = R₁ + R₂ − |x₂ − x₁| > 0 and overlap rate δ̇ the repulsive normal force is
//!
//! ```text
//!     F_n = max(0, k · (δ^{3/2} + (3/2)·A·δ^{1/2}·δ̇)),      k = (4/3)·E*·√R*
//! ```
//!
//! (Kuwabara & Kono 1987; Brilliantov et al. 1996). A contact never pulls: the force is clipped
//! at zero, so during restitution the grains separate when the damping term cancels the elastic
//! one, before δ reaches zero.
//!
//! Conventions (the same for every pair, documented once here):
//! * effective modulus `1/E* = (1 − ν₁²)/E₁ + (1 − ν₂²)/E₂` — two grains of one material give
//!   `E* = E / (2(1 − ν²))`; a grain on a wall uses the wall's own E and ν (default: the grains'
//!   material, see `Config`);
//! * effective radius `R* = R₁R₂/(R₁ + R₂)`; a flat wall has infinite radius, so `R* = R`;
//! * effective mass `m* = m₁m₂/(m₁ + m₂)`; against a wall `m* = m`. The force law itself does not
//!   contain m*; it enters only the analytic collision time and the calibration of A below.
//! * the damping constant A (seconds) is a material constant, the same for every pair and wall.

use crate::error::{require_non_negative, require_positive, require_range, Error, Result};

/// Effective Young modulus E* (Pa) of two bodies with moduli `e1`, `e2` (Pa) and Poisson ratios
/// `nu1`, `nu2`.
pub fn effective_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)
}

/// Effective radius R* (m) of two spheres of radii `r1`, `r2` (m).
pub fn effective_radius(r1: f64, r2: f64) -> f64 {
    r1 * r2 / (r1 + r2)
}

/// Hertz stiffness k = (4/3)·E*·√R* in N/m^{3/2}.
pub fn stiffness(effective_modulus: f64, effective_radius: f64) -> f64 {
    4.0 / 3.0 * effective_modulus * effective_radius.sqrt()
}

/// Normal force (N, ≥ 0) for overlap `overlap` (m) growing at `overlap_rate` (m/s), with
/// stiffness `k` (N/m^{3/2}) and damping constant `damping` = A (s).
#[inline(always)]
pub fn normal_force(k: f64, damping: f64, overlap: f64, overlap_rate: f64) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    let sqrt_overlap = overlap.sqrt();
    let force = k * sqrt_overlap * (overlap + 1.5 * damping * overlap_rate);
    // Clipped at zero with a plain comparison: one instruction (`f64::max` adds NaN
    // handling), and a NaN force stays NaN instead of becoming a silent 0.
    if force < 0.0 {
        0.0
    } else {
        force
    }
}

/// Elastic energy (J) stored in a Hertz contact: (2/5)·k·δ^{5/2}.
pub fn elastic_energy(k: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        0.0
    } else {
        0.4 * k * overlap * overlap * overlap.sqrt()
    }
}

/// Duration (s) of an undamped Hertz collision at impact speed `speed` (m/s):
/// `T = 2.9432·δ_max/v` with `δ_max = (5 m* v² / (4 k))^{2/5}` (Landau & Lifshitz §9).
/// The constant is 2∫₀¹ dx/√(1 − x^{5/2}) = 2.94328...
pub fn contact_time(k: f64, effective_mass: f64, speed: f64) -> f64 {
    HERTZ_TIME_FACTOR * max_overlap(k, effective_mass, speed) / speed
}

/// 2∫₀¹ dx/√(1 − x^{5/2}), the Hertz collision time in units of δ_max/v.
pub const HERTZ_TIME_FACTOR: f64 = 2.943_275_4;

/// Largest overlap (m) of an undamped Hertz collision at `speed` (m/s): (5 m* v²/(4k))^{2/5}.
pub fn max_overlap(k: f64, effective_mass: f64, speed: f64) -> f64 {
    (1.25 * effective_mass * speed * speed / k).powf(0.4)
}

/// Coefficient of normal restitution of a head-on collision with the damped Hertz law,
/// obtained by integrating `m* δ̈ = −F_n(δ, δ̇)` from `δ = 0, δ̇ = speed` with fourth-order
/// Runge–Kutta (20 000 steps per undamped contact time; relative error below 1e-6) until the
/// force vanishes, after which the grains fly apart at constant speed.
pub fn restitution(k: f64, effective_mass: f64, damping: f64, speed: f64) -> f64 {
    let t_hertz = contact_time(k, effective_mass, speed);
    let h = t_hertz / 20_000.0;
    let accel = |d: f64, v: f64| -normal_force(k, damping, d, v) / effective_mass;
    let (mut d, mut v) = (0.0f64, speed);
    // The damped collision ends before 4 undamped contact times for any damping.
    for step in 0..200_000 {
        let (k1d, k1v) = (v, accel(d, v));
        let (k2d, k2v) = (
            v + 0.5 * h * k1v,
            accel(d + 0.5 * h * k1d, v + 0.5 * h * k1v),
        );
        let (k3d, k3v) = (
            v + 0.5 * h * k2v,
            accel(d + 0.5 * h * k2d, v + 0.5 * h * k2v),
        );
        let (k4d, k4v) = (v + h * k3v, accel(d + h * k3d, v + h * k3v));
        let d_new = d + h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
        let v_new = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if step > 10
            && (d_new <= 0.0 || (v_new < 0.0 && normal_force(k, damping, d_new, v_new) == 0.0))
        {
            return -v_new / speed;
        }
        d = d_new;
        v = v_new;
    }
    -v / speed
}

/// The damping constant A (s) that gives restitution `target` for a head-on collision at
/// `speed` (m/s) of bodies with stiffness `k` (N/m^{3/2}) and effective mass `effective_mass`
/// (kg). Solved by bisection on [`restitution`], which decreases monotonically with A.
///
/// Restitution of this law depends on the impact speed (it falls as v^{1/5} grows), so A is
/// calibrated at one speed: the paper's default is 0.86 at 0.5 m/s for two mean grains.
pub fn damping_for_restitution(
    target: f64,
    speed: f64,
    k: f64,
    effective_mass: f64,
) -> Result<f64> {
    require_range("target restitution", target, 0.0, 1.0)?;
    require_positive("impact speed", speed)?;
    require_positive("stiffness", k)?;
    require_positive("effective mass", effective_mass)?;
    if target <= 0.0 {
        return Err(Error::InvalidArgument(
            "target restitution must be > 0: a clipped Kuwabara-Kono contact always rebounds"
                .into(),
        ));
    }
    if target >= 1.0 {
        return Ok(0.0);
    }
    let t_hertz = contact_time(k, effective_mass, speed);
    let (mut lo, mut hi) = (0.0, t_hertz * 1e-3);
    let mut doublings = 0;
    while restitution(k, effective_mass, hi, speed) > target {
        lo = hi;
        hi *= 2.0;
        doublings += 1;
        if doublings > 200 {
            return Err(Error::InvalidArgument(format!(
                "restitution {target} cannot be reached"
            )));
        }
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if restitution(k, effective_mass, mid, speed) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let a = 0.5 * (lo + hi);
    require_non_negative("damping constant", a)?;
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Two mean grains of the paper: D = 0.8 mm, rho = 7500 kg/m^3, E = 1.5e7 Pa, nu = 0.3.
    fn mean_pair() -> (f64, f64) {
        let m = 7500.0 * std::f64::consts::PI * 0.8e-3f64.powi(3) / 6.0;
        let e = effective_modulus(1.5e7, 0.3, 1.5e7, 0.3);
        (stiffness(e, effective_radius(0.4e-3, 0.4e-3)), 0.5 * m)
    }

    #[test]
    fn force_never_pulls_and_vanishes_without_overlap() {
        assert_eq!(normal_force(1.0, 1e-5, -1e-6, 1.0), 0.0);
        assert_eq!(normal_force(1.0, 1e-5, 1e-6, -10.0), 0.0);
        assert!(normal_force(1.0, 1e-5, 1e-6, 0.0) > 0.0);
    }

    #[test]
    fn undamped_restitution_is_one() {
        let (k, m) = mean_pair();
        // RK4 with 20000 steps per contact: energy error far below 1e-6.
        assert!((restitution(k, m, 0.0, 0.5) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn calibration_hits_target_and_restitution_falls_with_speed() {
        let (k, m) = mean_pair();
        let a = damping_for_restitution(0.86, 0.5, k, m).unwrap();
        // Bisection to 60 halvings: the residual is the RK4 error, < 1e-6.
        assert!((restitution(k, m, a, 0.5) - 0.86).abs() < 1e-6);
        let e_slow = restitution(k, m, a, 0.05);
        let e_fast = restitution(k, m, a, 2.0);
        assert!(e_slow > 0.86 && e_fast < 0.86, "{e_slow} {e_fast}");
        // Kuwabara-Kono: 1 - e scales as v^{1/5} to leading order; from 0.5 to 0.05 m/s the
        // loss shrinks by 10^{-1/5} = 0.63 (higher orders change this by a few per cent).
        let ratio = (1.0 - e_slow) / 0.14;
        assert!((ratio - 0.631).abs() < 0.05, "{ratio}");
    }
}
