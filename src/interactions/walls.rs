//! The box: a frictional left wall at x = 0 and a bottom at y = 0 spanning 0 ≤ x ≤ L.
//!
//! * **Left wall** (vertical, infinite height): the plane x = 0 with inward normal +x̂.
//! * **Sticky bottom** (the paper's random base): a grain that touches the segment
//!   {0 ≤ x ≤ L, y = 0} — its distance from the segment, end points included, is at most R — is
//!   frozen there for good: it stops and never moves again, but still pushes and attracts
//!   others. The sticky bottom exerts no force (frozen grains do not need one).
//! * **Elastic bottom** (for user experiments): the same segment acting like the left wall.
//!
//! Beyond x = L the right side is open.
//!
//! A grain touching a fixed surface at the point −R·n from its centre (n the unit normal pointing
//! from the surface into the grain, overlap δ) feels the Hertz force of
//! [`crate::interactions::hertz`] with R* = R and the grain–wall modulus, `F_n·n`, with overlap
//! rate δ̇ = −v·n, and the regularized friction of [`crate::interactions::friction`] with the wall
//! coefficient along the tangent t = ẑ × n = (−n_y, n_x). The contact point moves with
//! v + ω ẑ × (−R n) = v − ωR·t, so the slip is
//!
//! ```text
//!   u = v·t − ω·R,      F = F_n·n + F_t·t,      torque = −R·F_t.
//! ```
//!
//! On the left wall (n = x̂, t = ŷ): u = v_y − ωR. On the bottom (n = ŷ, t = −x̂): u = −v_x − ωR.

/// Contact of a grain with a fixed surface: unit normal into the grain and overlap (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceContact {
    /// x component of the unit normal pointing from the surface into the grain.
    pub nx: f64,
    /// y component of the unit normal.
    pub ny: f64,
    /// Overlap δ (m); positive means contact.
    pub overlap: f64,
}

/// Contact with the left wall (plane x = 0) of a grain of radius `radius` (m) at `x` (m).
#[inline(always)]
pub fn left_wall_contact(x: f64, radius: f64) -> SurfaceContact {
    SurfaceContact {
        nx: 1.0,
        ny: 0.0,
        overlap: radius - x,
    }
}

/// Contact with the bottom segment {0 ≤ x ≤ `length`, y = 0}; beyond its ends the nearest end
/// point is the contact point.
#[inline(always)]
pub fn bottom_contact(x: f64, y: f64, radius: f64, length: f64) -> SurfaceContact {
    if (0.0..=length).contains(&x) {
        // Over the segment the distance is |y|: a grain above it is pushed up (n = +ŷ), one
        // below it (past the open right end, under the bottom) down (n = −ŷ).
        return SurfaceContact {
            nx: 0.0,
            ny: if y < 0.0 { -1.0 } else { 1.0 },
            overlap: radius - y.abs(),
        };
    }
    let ex = if x < 0.0 { x } else { x - length };
    let dist = ex.hypot(y);
    if dist == 0.0 {
        return SurfaceContact {
            nx: 0.0,
            ny: 1.0,
            overlap: radius,
        };
    }
    SurfaceContact {
        nx: ex / dist,
        ny: y / dist,
        overlap: radius - dist,
    }
}

/// Whether a grain touches the sticky bottom (contact or penetration).
#[inline(always)]
pub fn touches_bottom(x: f64, y: f64, radius: f64, length: f64) -> bool {
    bottom_contact(x, y, radius, length).overlap >= 0.0
}

/// Slip velocity (m/s) along t = ẑ × n of the contact point of a grain with velocity (vx, vy)
/// (m/s), spin `omega` (rad/s) and radius `radius` (m).
#[inline(always)]
pub fn slip(c: &SurfaceContact, vx: f64, vy: f64, omega: f64, radius: f64) -> f64 {
    -vx * c.ny + vy * c.nx - omega * radius
}

/// Force (N, as (F_x, F_y)) and torque (N·m) of normal force `normal` and friction `ft` (N).
#[inline(always)]
pub fn force_and_torque(c: &SurfaceContact, normal: f64, ft: f64, radius: f64) -> (f64, f64, f64) {
    (
        normal * c.nx - ft * c.ny,
        normal * c.ny + ft * c.nx,
        -radius * ft,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bottom_segment_and_its_corners() {
        let l = 0.041;
        assert!(touches_bottom(0.02, 0.4e-3, 0.4e-3, l));
        assert!(!touches_bottom(0.02, 0.41e-3, 0.4e-3, l));
        // Just past the right end: the corner point counts.
        assert!(touches_bottom(l + 0.3e-3, 0.2e-3, 0.4e-3, l));
        assert!(!touches_bottom(l + 0.3e-3, 0.3e-3, 0.4e-3, l));
        // Far below, right of the end: not touching.
        assert!(!touches_bottom(l + 1e-3, -5e-3, 0.4e-3, l));
        // Under the segment, just left of its end (where a chain of grains hanging from the
        // corner sits): only a grain within one radius of the segment touches it, from below.
        assert!(!touches_bottom(l - 1e-6, -1.2e-3, 0.4e-3, l));
        assert!(!touches_bottom(0.02, -0.41e-3, 0.4e-3, l));
        assert!(touches_bottom(0.02, -0.39e-3, 0.4e-3, l));
        let under = bottom_contact(0.02, -0.3e-3, 0.4e-3, l);
        assert_eq!((under.nx, under.ny), (0.0, -1.0));
        assert!((under.overlap - 0.1e-3).abs() < 1e-18);
        // Above the segment: unchanged, n = +ŷ.
        let over = bottom_contact(0.02, 0.3e-3, 0.4e-3, l);
        assert_eq!((over.nx, over.ny), (0.0, 1.0));
        assert!((over.overlap - 0.1e-3).abs() < 1e-18);
    }

    #[test]
    fn wall_slip_and_torque_conventions() {
        let r = 0.4e-3;
        let wall = left_wall_contact(0.3e-3, r);
        assert!((wall.overlap - 0.1e-3).abs() < 1e-18);
        // Sliding up the wall without spin: slip +v_y, friction (ft < 0) points down, and its
        // torque spins the grain counter-clockwise (ω > 0), so that ωR grows toward v_y.
        assert_eq!(slip(&wall, 0.0, 0.1, 0.0, r), 0.1);
        let (fx, fy, t) = force_and_torque(&wall, 1.0, -0.5, r);
        assert_eq!((fx, fy), (1.0, -0.5));
        assert!(t > 0.0);
        // Rolling without slip up the wall: v_y = ωR.
        assert_eq!(slip(&wall, 0.0, 0.1, 0.1 / r, r), 0.0);
        // Bottom: rolling to the right means ω = −v_x/R, and the slip vanishes.
        let floor = bottom_contact(0.01, 0.39e-3, r, l());
        assert!(slip(&floor, 0.1, 0.0, -0.1 / r, r).abs() < 1e-15);
        let (fx, fy, _) = force_and_torque(&floor, 1.0, 0.5, r);
        assert_eq!((fx, fy), (-0.5, 1.0));
    }

    fn l() -> f64 {
        0.041
    }
}
