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
    let n = p.len();
    // Every slice cut to one length: the loop runs without bounds checks.
    let (fx, fy, inv_mass, inv_inertia) = (
        &p.fx[..n],
        &p.fy[..n],
        &p.inv_mass[..n],
        &p.inv_inertia[..n],
    );
    let (mobility, torque) = (&mut p.mobility[..n], &p.torque[..n]);
    let (x, y, vxs, vys) = (&mut p.x[..n], &mut p.y[..n], &mut p.vx[..n], &mut p.vy[..n]);
    let (vx_est, vy_est, omega) = (&mut p.vx_est[..n], &mut p.vy_est[..n], &mut p.omega[..n]);
    let mut bad = None;
    for i in 0..n {
        let m = mobility[i];
        if m == 0.0 {
            continue;
        }
        let ax = fx[i] * inv_mass[i];
        let ay = fy[i] * inv_mass[i];
        let vx = vxs[i] + m * ax * dt;
        let vy = vys[i] + m * ay * dt;
        vxs[i] = vx;
        vys[i] = vy;
        x[i] += vx * dt;
        y[i] += vy * dt;
        vx_est[i] = vx + 0.5 * ax * dt;
        vy_est[i] = vy + 0.5 * ay * dt;
        omega[i] += torque[i] * inv_inertia[i] * dt;
        mobility[i] = 1.0;
        let v2 = vx * vx + vy * vy;
        // `!(v2 <= max)` also catches NaN.
        if bad.is_none() && !(v2 <= max_speed2 && omega[i].is_finite()) {
            bad = Some(i);
        }
    }
    bad
}
