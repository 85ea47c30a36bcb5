//! Side-wall (Hele-Shaw) friction model of the paper's set (c).
//!
//! The front and back plates of a Hele-Shaw cell are represented by a load: a fraction η of the
//! sum of the magnitudes of the normal contact forces acting on a grain (its "internal
//! pressure", grain–grain and grain–wall contacts) presses it on the two plates together,
//!
//! ```text
//!   N_side = η·Σ_c |F_n,c|,      F_side = −min(γ_t·|v|, μ_w·N_side)·v/|v|
//! ```
//!
//! and the regularized friction law of [`crate::interactions::friction`] with the grain–wall
//! coefficient μ_w opposes the grain's in-plane velocity v (the plates touch the grain at ±R·ẑ,
//! where rotation about z adds no slip, so there is no torque). The paper uses η = 4 %; η = 0
//! switches the model off. Both plates share one regularization: the viscous branch uses γ_t
//! once, not per plate.

use super::friction::tangential_force;

/// Side-wall friction force (N, as (F_x, F_y)) on a grain moving with velocity `(vx, vy)` (m/s)
/// under contact-force sum `normal_sum` (N), with load fraction `fraction` (η, 0..1), viscous
/// coefficient `gamma` (kg/s) and friction coefficient `mu`.
#[inline(always)]
pub fn side_wall_force(
    vx: f64,
    vy: f64,
    normal_sum: f64,
    fraction: f64,
    gamma: f64,
    mu: f64,
) -> (f64, f64) {
    let speed = vx.hypot(vy);
    if speed == 0.0 {
        return (0.0, 0.0);
    }
    let magnitude = tangential_force(speed, gamma, mu, fraction * normal_sum);
    (magnitude * vx / speed, magnitude * vy / speed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opposes_motion_and_saturates_at_coulomb() {
        let (fx, fy) = side_wall_force(3.0, 4.0, 1e-3, 0.04, 0.01, 0.7);
        // Coulomb branch: 0.7 * 0.04 * 1e-3 = 2.8e-5 N, along -(0.6, 0.8).
        assert!((fx + 0.6 * 2.8e-5).abs() < 1e-18 && (fy + 0.8 * 2.8e-5).abs() < 1e-18);
        let (fx, fy) = side_wall_force(1e-4, 0.0, 1e-3, 0.04, 0.01, 0.7);
        // Viscous branch: 0.01 * 1e-4 = 1e-6 N < 2.8e-5 N.
        assert!((fx + 1e-6).abs() < 1e-18 && fy == 0.0);
        assert_eq!(side_wall_force(0.0, 0.0, 1.0, 0.04, 0.01, 0.7), (0.0, 0.0));
        assert_eq!(side_wall_force(1.0, 0.0, 1.0, 0.0, 0.01, 0.7), (-0.0, 0.0));
    }
}
