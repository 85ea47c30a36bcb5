//! Tangential contact force: Coulomb sliding friction regularized by viscous friction.
//!
//! ```text
//!     F_t = −min(γ_t·|u|, μ·F_n)·sign(u)
//! ```
//!
//! with u the slip velocity of the contact point (translation and rotation of both bodies), F_n
//! the normal contact force, μ the sliding friction coefficient (0.5 grain–grain, 0.7 grain–wall
//! in the paper) and γ_t (kg/s) the "large" viscous coefficient that makes the law continuous at
//! u = 0. There is no static (spring) and no rolling friction.
//!
//! γ_t cannot be arbitrarily large with an explicit integrator: a slip relaxes at the rate
//! λ = γ_t·(1/m₁ + R₁²/I₁ + 1/m₂ + R₂²/I₂) = 3.5·γ_t·(1/m₁ + 1/m₂) for solid spheres, and the
//! step is stable only while λ·dt stays below about 2 (less in a pile, where contacts add up).
//! The default value and its measurement are documented at `Config::tangential_viscosity`.

/// The regularized Coulomb force (N) along the slip direction for slip velocity `slip` (m/s),
/// viscous coefficient `gamma` (kg/s), friction coefficient `mu` and normal force `normal`
/// (N, ≥ 0). The result has the opposite sign of `slip`.
#[inline(always)]
pub fn tangential_force(slip: f64, gamma: f64, mu: f64, normal: f64) -> f64 {
    let viscous = gamma * slip.abs();
    let coulomb = mu * normal;
    // The smaller of the two with a plain comparison (see `hertz::normal_force`): a NaN slip
    // stays NaN.
    let magnitude = if coulomb < viscous { coulomb } else { viscous };
    -magnitude.copysign(slip)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viscous_below_and_coulomb_above_the_crossover() {
        // crossover at |u| = mu F_n / gamma = 0.5 * 1e-3 / 0.01 = 0.05 m/s
        assert_eq!(tangential_force(0.01, 0.01, 0.5, 1e-3), -1e-4);
        assert_eq!(tangential_force(-0.01, 0.01, 0.5, 1e-3), 1e-4);
        assert_eq!(tangential_force(1.0, 0.01, 0.5, 1e-3), -5e-4);
        assert_eq!(tangential_force(-1.0, 0.01, 0.5, 1e-3), 5e-4);
        assert_eq!(tangential_force(0.0, 0.01, 0.5, 1e-3), 0.0);
        assert_eq!(tangential_force(1.0, 0.01, 0.5, 0.0), 0.0);
    }
}
