//! Time integration: leap-frog (Verlet) for translation, explicit Euler for rotation.
//!
//! ```text
//!   v(t + dt/2) = v(t − dt/2) + F(t)/m · dt          x(t + dt) = x(t) + v(t + dt/2)·dt
//!   ω(t + dt)   = ω(t) + T(t)/I · dt
//! ```
//!
//! A grain added with velocity v(0) gets a half kick first, v(dt/2) = v(0) + F(0)/m·dt/2, so
//! its trajectory is second-order accurate from the start. The velocity-dependent forces
//! (damping, friction) need v(t), which leap-frog does not hold; the engine uses the estimate
//! v(t + dt) ≈ v(t + dt/2) + F(t)/m·dt/2, accurate to O(dt²) like the scheme itself.

use crate::particles::Particles;

/// Advances every mobile grain by one step `dt` (s) under the forces stored in `p`. Returns the
/// index of the first grain whose speed is not finite or exceeds `max_speed` (m/s), if any.
pub(crate) fn leapfrog_step(p: &mut Particles, dt: f64, max_speed: f64) -> Option<usize> {
    let max_speed2 = max_speed * max_speed;
    let mut bad = None;
    for i in 0..p.len() {
        let mobility = p.mobility[i];
        if mobility == 0.0 {
            continue;
        }
        let ax = p.fx[i] * p.inv_mass[i];
        let ay = p.fy[i] * p.inv_mass[i];
        let vx = p.vx[i] + mobility * ax * dt;
        let vy = p.vy[i] + mobility * ay * dt;
        p.vx[i] = vx;
        p.vy[i] = vy;
        p.x[i] += vx * dt;
        p.y[i] += vy * dt;
        p.vx_est[i] = vx + 0.5 * ax * dt;
        p.vy_est[i] = vy + 0.5 * ay * dt;
        p.omega[i] += p.torque[i] * p.inv_inertia[i] * dt;
        p.mobility[i] = 1.0;
        let v2 = vx * vx + vy * vy;
        // `!(v2 <= max)` also catches NaN.
        if bad.is_none() && !(v2 <= max_speed2 && p.omega[i].is_finite()) {
            bad = Some(i);
        }
    }
    bad
}
