//! Magnetic force between two fixed point dipoles, the paper's Eq. (1).
//!
//! The force on dipole m₂ at distance r from m₁ along the unit vector n = (x₂ − x₁)/r is
//!
//! ```text
//!   F₂₁ = (μ₀/4π)·(3/r⁴)·[(n·m₂)m₁ + (n·m₁)m₂ − 5(n·m₁)(n·m₂)n + (m₁·m₂)n]
//! ```
//!
//! Every grain is magnetized by the vertical external field, m_i = S_i·ŷ with S_i = M·V_i, and
//! the moments never rotate. With c = n_y the bracket reduces to S₁S₂·[2c·ŷ + (1 − 5c²)·n], so
//!
//! ```text
//!   F₂₁ = 3(μ₀/4π)·S₁S₂/r⁵ · [2·dy·ŷ + (1 − 5·dy²/r²)·d],     d = x₂ − x₁,
//! ```
//!
//! which is −∇₂ of the pair energy `U = (μ₀/4π)·S₁S₂·(1 − 3c²)/r³`. Head-to-tail (c = ±1) two
//! equal grains at contact attract with F_m = (μ₀/4π)·6S²/D⁴; side by side (c = 0) they repel
//! with F_m/2. The dipoles exert **no torque** on the grains (the paper decouples moment and
//! rotation), and the walls are not magnetic. The interaction is truncated (not shifted) at the
//! cutoff distance, 6.25 D̄ in the paper.
//!
//! The interparticle force ratio f = F_m/(m g) of two mean grains (diameter D̄) fixes the
//! magnetization, the paper's `M = (f·(4π/μ₀)·ρ g D̄/π)^{1/2}`.

/// μ₀/4π in T·m/A (the classical exact value 1e-7; the 2019 SI value differs by 1e-10).
pub const MU0_OVER_4PI: f64 = 1e-7;

/// Magnetization M (A/m) that gives interparticle force ratio `f` for grains of density
/// `density` (kg/m³) and mean diameter `mean_diameter` (m) under gravity `gravity` (m/s²).
pub fn magnetization_from_force_ratio(
    f: f64,
    density: f64,
    gravity: f64,
    mean_diameter: f64,
) -> f64 {
    (f / MU0_OVER_4PI * density * gravity * mean_diameter / std::f64::consts::PI).sqrt()
}

/// Dipole moment S = M·πD³/6 (A·m²) of a grain of diameter `diameter` (m) with magnetization
/// `magnetization` (A/m).
pub fn dipole_moment(magnetization: f64, diameter: f64) -> f64 {
    magnetization * std::f64::consts::PI * diameter.powi(3) / 6.0
}

/// The scaled moment q = S·√(3μ₀/4π) (√(N·m⁴)) used by the engine: the pair force is
/// q₁q₂/r⁵·[...], saving one multiplication per pair.
pub fn scaled_moment(moment: f64) -> f64 {
    moment * (3.0 * MU0_OVER_4PI).sqrt()
}

/// Force (N) on dipole 2 from dipole 1, both vertical with moments `s1`, `s2` (A·m²), for the
/// separation `(dx, dy) = x₂ − x₁` (m). No cutoff is applied here.
#[inline(always)]
pub fn force_on_second(dx: f64, dy: f64, s1: f64, s2: f64) -> (f64, f64) {
    let q1q2 = scaled_moment(s1) * scaled_moment(s2);
    pair_force_scaled(dx, dy, dx * dx + dy * dy, q1q2)
}

/// Force (N) on 2 for squared distance `r2` (m²) and product of scaled moments
/// `q1q2` = 3(μ₀/4π)S₁S₂ (N·m⁴): `(a·dx, c·dy)` with the coefficients of [`pair_coefficients`].
#[inline(always)]
pub fn pair_force_scaled(dx: f64, dy: f64, r2: f64, q1q2: f64) -> (f64, f64) {
    let (a, c) = pair_coefficients(dy, r2, q1q2);
    (a * dx, c * dy)
}

/// The engine's kernel: the force on 2 is `(a·dx, c·dy)` (N) with
///
/// ```text
///   a = q1q2/r⁵ · (1 − 5·dy²/r²),      c = a + 2·q1q2/r⁵,
/// ```
///
/// for squared distance `r2` = dx² + dy² (m²) and product of scaled moments `q1q2` =
/// 3(μ₀/4π)S₁S₂ (N·m⁴). The dipole pass multiplies by dx and dy in the fused multiply-adds that
/// accumulate the forces.
///
/// 1/r comes from [`inv_sqrt`] (a single-precision guess refined in double precision; no
/// double-precision division or square root, the slow units of a vector pipeline), then
/// 1/r² = (1/r)² and 1/r⁵ = (1/r²)²·(1/r). `1 − 5t` and `a + 2p` are fused multiply-adds
/// (`f64::mul_add`, one rounding, the same result on every machine).
#[inline(always)]
pub fn pair_coefficients(dy: f64, r2: f64, q1q2: f64) -> (f64, f64) {
    let inv_r = inv_sqrt(r2);
    let inv_r2 = inv_r * inv_r;
    let pre = q1q2 * inv_r2 * inv_r2 * inv_r;
    let a = pre * (-5.0f64).mul_add(dy * dy * inv_r2, 1.0);
    (a, 2.0f64.mul_add(pre, a))
}

/// 1/√x for `x` in 1e-36 … 1e36 (m² in the engine: squared distances of about 1e-8 … 1),
/// to about one unit in the last place (relative error below 4.5e-16).
///
/// The first guess y₀ is single precision: `1/√x` of x rounded to f32, with a correctly
/// rounded square root and division (relative error below 1.8e-7). One third-order
/// (Householder) step then refines it: with the residual e = 1 − x·y₀² (one fused
/// multiply-add, so e is exact to ~1e-16 absolute),
///
/// ```text
///   1/√x = y₀·(1 − e)^{−1/2} = y₀·(1 + e/2 + 3e²/8 + 5e³/16 + …)  ≈  y₀·(1 + e·(1/2 + 3e/8)),
/// ```
///
/// whose truncation error, (5/16)·e³ ≈ 2e-21, is far below the rounding: five operations
/// instead of the two Newton steps' seven for the same full double precision. Every operation
/// is a correctly rounded IEEE one or a fused multiply-add (`f64::mul_add`, exactly rounded by
/// definition), so the result is the same on every machine and in every vector width; the
/// vector units do the single-precision √ and ÷ at twice the lanes of double precision.
#[inline(always)]
pub fn inv_sqrt(x: f64) -> f64 {
    let y0 = f64::from(1.0f32 / (x as f32).sqrt());
    let e = (-x * y0).mul_add(y0, 1.0);
    y0 * e.mul_add(e.mul_add(0.375, 0.5), 1.0)
}

/// Pair energy (J) `(μ₀/4π)·S₁S₂·(1 − 3c²)/r³` of two vertical dipoles at separation (dx, dy).
pub fn energy(dx: f64, dy: f64, s1: f64, s2: f64) -> f64 {
    let r2 = dx * dx + dy * dy;
    let r = r2.sqrt();
    MU0_OVER_4PI * s1 * s2 * (1.0 - 3.0 * dy * dy / r2) / (r2 * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: f64 = 0.8e-3;
    const RHO: f64 = 7500.0;
    const G: f64 = 9.8;

    fn mean_grain(f: f64) -> (f64, f64) {
        let m = RHO * std::f64::consts::PI * D.powi(3) / 6.0;
        let s = dipole_moment(magnetization_from_force_ratio(f, RHO, G, D), D);
        (m, s)
    }

    #[test]
    fn head_to_tail_attracts_with_f_m_g_and_side_by_side_repels_with_half() {
        for f in [0.5, 1.0, 6.0, 25.0] {
            let (m, s) = mean_grain(f);
            let (fx, fy) = force_on_second(0.0, D, s, s);
            // Pure algebra: equal to rounding (relative 1e-12).
            assert!(fx.abs() < 1e-20);
            assert!(
                (fy + f * m * G).abs() < 1e-12 * f * m * G,
                "{fy} vs {}",
                f * m * G
            );
            let (fx, fy) = force_on_second(D, 0.0, s, s);
            assert!((fx - 0.5 * f * m * G).abs() < 1e-12 * f * m * G);
            assert!(fy.abs() < 1e-20);
        }
    }

    #[test]
    fn force_is_minus_gradient_of_energy_and_newton_third_law() {
        let (_, s) = mean_grain(6.0);
        let s2 = 1.3 * s;
        for &(dx, dy) in &[
            (0.9e-3, 0.2e-3),
            (-0.3e-3, 0.85e-3),
            (2e-3, -1.5e-3),
            (0.5e-3, 0.5e-3),
        ] {
            let (fx, fy) = force_on_second(dx, dy, s, s2);
            // Central differences with h = 1e-9 m: truncation O(h^2 U''') ~ 1e-6 relative,
            // rounding ~ eps*U/h ~ 1e-7 relative; 1e-5 covers both.
            let h = 1e-9;
            let gx = -(energy(dx + h, dy, s, s2) - energy(dx - h, dy, s, s2)) / (2.0 * h);
            let gy = -(energy(dx, dy + h, s, s2) - energy(dx, dy - h, s, s2)) / (2.0 * h);
            let scale = fx.hypot(fy);
            assert!((fx - gx).abs() < 1e-5 * scale, "{fx} {gx}");
            assert!((fy - gy).abs() < 1e-5 * scale, "{fy} {gy}");
            // Force on 1 from 2: swap roles, separation reversed: exactly opposite.
            let (bx, by) = force_on_second(-dx, -dy, s2, s);
            assert_eq!(bx, -fx);
            assert_eq!(by, -fy);
        }
    }

    #[test]
    fn magnetization_reproduces_force_ratio_definition() {
        // f = (mu0/4pi) 6 S^2 / (m g D^4), the paper's Eq. (f_def).
        let (m, s) = mean_grain(7.0);
        let f = MU0_OVER_4PI * 6.0 * s * s / (m * G * D.powi(4));
        assert!((f - 7.0).abs() < 1e-12);
    }
}
