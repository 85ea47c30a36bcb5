//! `magpile_sim`: create / configure / step / query.
//!
//! Per-particle arrays are in the simulation's internal order, which is the same for every
//! query between two steps; `magpile_sim_get_ids` gives the stable id at each position. The
//! order changes when grains are inserted or removed, the ids never do.

use super::config::{magpile_config, read_config, write_config};
use super::status::*;
use crate::interactions::hertz;
use crate::observe::PileObserver;
use crate::{ParticleSpec, World};

/// An opaque simulation. One thread at a time per simulation; a simulation may move between
/// threads; separate simulations can run in parallel.
pub struct magpile_sim {
    world: World,
    /// The paper's measurements, once `magpile_sim_enable_analysis` was called.
    observer: Option<PileObserver>,
}

/// One contact of the last force evaluation, for force-chain pictures.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct magpile_contact {
    /// Id of the first grain.
    pub a: u64,
    /// Id of the second grain, or `MAGPILE_WALL_LEFT` / `MAGPILE_WALL_BOTTOM`.
    pub b: u64,
    /// Normal force magnitude (N), ≥ 0.
    pub normal_force: f64,
    /// Tangential (friction) force (N), signed along the contact tangent.
    pub tangential_force: f64,
}

/// Energies of the current state (J).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct magpile_energies {
    /// Translational plus rotational kinetic energy of the mobile grains (J).
    pub kinetic: f64,
    /// Gravitational energy m·g·y, zero at y = 0 (J).
    pub gravitational: f64,
    /// Elastic energy stored in the Hertz contacts, (2/5)·k·δ^{5/2} each (J).
    pub elastic: f64,
    /// Dipole–dipole energy within the cutoff (J).
    pub magnetic: f64,
}

/// One grain leaving the system.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct magpile_outflow_event {
    /// Id of the grain that left.
    pub id: u64,
    /// Step at the end of which it was removed.
    pub step: u64,
}

/// Counters of the insertion process.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct magpile_insertion_stats {
    /// Grains inserted so far.
    pub inserted: u64,
    /// Insertions that had to wait at least one step (the grain below was not at rest).
    pub postponed_insertions: u64,
    /// Steps of waiting, summed over all insertions.
    pub postponed_steps: u64,
    /// Fired grains raised above a grain in flight in their column (fired from above it).
    pub shifted_insertions: u64,
}

/// `b` of a contact with the left wall.
pub const MAGPILE_WALL_LEFT: u64 = u64::MAX;
/// `b` of a contact with the bottom.
pub const MAGPILE_WALL_BOTTOM: u64 = u64::MAX - 1;

/// Runs `f` on the simulation inside the panic boundary; a panic poisons it.
///
/// # Safety
/// `sim` must be NULL or a live handle from `magpile_sim_create`.
unsafe fn with_sim(
    sim: *mut magpile_sim,
    f: impl FnOnce(&mut World) -> FfiResult,
) -> magpile_status {
    if sim.is_null() {
        return guard(|| Err(FfiError::Null("sim")), || {});
    }
    guard(
        // SAFETY: live handle, one thread at a time (documented contract).
        || f(unsafe { &mut (*sim).world }),
        // SAFETY: as above; the closure above has ended (it unwound).
        || unsafe { (*sim).world.poison() },
    )
}

/// Runs a query `f` on the simulation inside the panic boundary (a `const magpile_sim *`:
/// queries never change the simulation); a panic still poisons it.
///
/// # Safety
/// `sim` must be NULL or a live handle from `magpile_sim_create`.
pub(crate) unsafe fn with_sim_ref(
    sim: *const magpile_sim,
    f: impl FnOnce(&World) -> FfiResult,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_ref_and_observer(sim, |w, _| f(w)) }
}

/// As [`with_sim_ref`], with the observer too.
///
/// # Safety
/// `sim` must be NULL or a live handle from `magpile_sim_create`.
pub(crate) unsafe fn with_ref_and_observer(
    sim: *const magpile_sim,
    f: impl FnOnce(&World, &Option<PileObserver>) -> FfiResult,
) -> magpile_status {
    if sim.is_null() {
        return guard(|| Err(FfiError::Null("sim")), || {});
    }
    guard(
        // SAFETY: live handle, one thread at a time (documented contract).
        || unsafe {
            let s = &*sim;
            f(&s.world, &s.observer)
        },
        // SAFETY: the handle was allocated mutable (Box::into_raw); the shared borrow above
        // has ended (it unwound), so marking the simulation poisoned is sound.
        || unsafe { (*sim.cast_mut()).world.poison() },
    )
}

/// As [`with_sim`], with the observer too.
///
/// # Safety
/// `sim` must be NULL or a live handle from `magpile_sim_create`.
pub(crate) unsafe fn with_world_and_observer(
    sim: *mut magpile_sim,
    f: impl FnOnce(&mut World, &mut Option<PileObserver>) -> FfiResult,
) -> magpile_status {
    if sim.is_null() {
        return guard(|| Err(FfiError::Null("sim")), || {});
    }
    guard(
        // SAFETY: live handle, one thread at a time (documented contract).
        || unsafe {
            let s = &mut *sim;
            f(&mut s.world, &mut s.observer)
        },
        // SAFETY: as above; the closure above has ended (it unwound).
        || unsafe { (*sim).world.poison() },
    )
}

/// Creates a simulation from `*config` and writes its handle to `*out` (NULL on failure).
/// Exactly `config->struct_size` bytes are read (the ABI rule at `magpile_config`).
///
/// # Safety
/// `config` must be NULL or point to a `magpile_config` of `struct_size` bytes; `out` NULL or
/// writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_create(
    config: *const magpile_config,
    out: *mut *mut magpile_sim,
) -> magpile_status {
    guard(
        || {
            if out.is_null() {
                return Err(FfiError::Null("out"));
            }
            // SAFETY: out is writable.
            unsafe { out.write(std::ptr::null_mut()) };
            if config.is_null() {
                return Err(FfiError::Null("config"));
            }
            // SAFETY: config points to a magpile_config of its own struct_size bytes.
            let cfg = unsafe { read_config(config)? };
            let world = World::new(cfg)?;
            // SAFETY: out is writable.
            unsafe {
                out.write(Box::into_raw(Box::new(magpile_sim {
                    world,
                    observer: None,
                })))
            };
            Ok(())
        },
        || {},
    )
}

/// Frees a simulation. NULL is harmless.
///
/// # Safety
/// `sim` must be NULL or a live handle, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_free(sim: *mut magpile_sim) {
    if !sim.is_null() {
        // SAFETY: the handle came from Box::into_raw in magpile_sim_create.
        let _ = std::panic::catch_unwind(|| drop(unsafe { Box::from_raw(sim) }));
    }
}

/// Half-width of the domain, in mean diameters: a grain is placed only with |x| and |y| at
/// most this many mean diameters (8 m for the paper's grains) from the origin, where the
/// left wall meets the bottom. (A grain far from all others, say at y = 1e20 m, would make
/// the magnetic pair search's strips as tall as the whole system.)
pub const MAGPILE_DOMAIN_DIAMETERS: i32 = 10_000;

/// Adds a grain at (x, y) (m) with velocity (vx, vy) (m/s), spin ω (rad/s, counter-clockwise)
/// and diameter (m); writes its id to `*id` (may be NULL). Fails with `MAGPILE_OUTSIDE_BOX`
/// inside a wall, overlapping the bottom or outside the domain (|x| or |y| beyond
/// `MAGPILE_DOMAIN_DIAMETERS` mean diameters), `MAGPILE_OVERLAP` on another grain,
/// `MAGPILE_INVALID_ARGUMENT` for a non-finite value, a diameter outside 1e-3 to 1e3 mean
/// diameters, or a speed (or rim speed |ω|·d/2) above `max_speed`. Contact
/// is allowed: a grain may be placed touching a wall, the bottom or another grain (to a
/// relative tolerance of 1e-9 of the radii, for rounding); one placed touching the sticky
/// bottom freezes at the end of the next step, as every grain touching it.
///
/// # Safety
/// `sim` a live handle or NULL; `id` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_add_particle(
    sim: *mut magpile_sim,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    omega: f64,
    diameter: f64,
    id: *mut u64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim(sim, |w| {
            if let Some(e) = w.failure() {
                return Err(e.clone().into());
            }
            let mean = w.mean_diameter();
            if diameter.is_finite() && !(1e-3 * mean..=1e3 * mean).contains(&diameter) {
                return Err(FfiError::Invalid(format!(
                    "diameter {diameter} m is outside 1e-3 to 1e3 mean diameters ({} to {} m)",
                    1e-3 * mean,
                    1e3 * mean
                )));
            }
            // A grain faster than max_speed would stop the simulation as unstable at once, and
            // make the energies infinite before that.
            let max_speed = w.config().max_speed;
            let rim = omega.abs() * 0.5 * diameter;
            if vx.hypot(vy) > max_speed || rim > max_speed {
                return Err(FfiError::Invalid(format!(
                    "velocity ({vx}, {vy}) m/s or rim speed {rim} m/s (spin {omega} rad/s) is \
                     above max_speed {max_speed} m/s"
                )));
            }
            let half = f64::from(MAGPILE_DOMAIN_DIAMETERS) * mean;
            if x.abs() > half || y.abs() > half {
                return Err(FfiError::Engine(crate::Error::OutsideBox(format!(
                    "grain at (x, y) = ({x}, {y}) m is outside the domain |x|, |y| <= {half} m \
                     (MAGPILE_DOMAIN_DIAMETERS = {MAGPILE_DOMAIN_DIAMETERS} mean diameters)"
                ))));
            }
            let new = w.add_particle(ParticleSpec {
                x,
                y,
                vx,
                vy,
                omega,
                diameter,
            })?;
            if !id.is_null() {
                id.write(new);
            }
            Ok(())
        })
    }
}

/// Advances `steps` time steps. On instability the simulation stops at the offending step,
/// returns `MAGPILE_UNSTABLE` (the message says where) and refuses further steps, also 0
/// steps (so does a poisoned simulation, with `MAGPILE_POISONED`). A `steps` that would
/// carry the step counter past `UINT64_MAX` is refused (`MAGPILE_INVALID_ARGUMENT`).
///
/// # Safety
/// `sim` a live handle or NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_step(sim: *mut magpile_sim, steps: u64) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_world_and_observer(sim, |w, observer| {
            if let Some(e) = w.failure() {
                return Err(e.clone().into());
            }
            if w.step_count().checked_add(steps).is_none() {
                return Err(FfiError::Invalid(format!(
                    "steps = {steps} would carry the step counter ({}) past UINT64_MAX",
                    w.step_count()
                )));
            }
            match observer {
                Some(o) => Ok(o.advance(w, steps)?),
                None => Ok(w.step(steps)?),
            }
        })
    }
}

/// Changes the interparticle force ratio f (dimensionless, 0 ≤ f ≤ 1e6) during a run. Refused
/// by a simulation that went unstable or was poisoned (so is `magpile_sim_add_particle`).
///
/// # Safety
/// `sim` a live handle or NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_set_force_ratio(
    sim: *mut magpile_sim,
    force_ratio: f64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim(sim, |w| {
            if let Some(e) = w.failure() {
                return Err(e.clone().into());
            }
            crate::config::require_force_ratio(force_ratio)?;
            Ok(w.set_force_ratio(force_ratio)?)
        })
    }
}

/// Writes the configuration in use to `*config`, `size` bytes as for `magpile_config_default`.
/// The damping constant is the one in use, explicit: `calibrate_damping` = 0 and
/// `damping_constant` = A (calibrated or not), so the struct re-creates the same simulation.
///
/// # Safety
/// `sim` a live handle or NULL; `config` NULL or valid for `size` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_config(
    sim: *const magpile_sim,
    config: *mut magpile_config,
    size: usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            let mut c = magpile_config::from_config(w.config());
            c.damping_constant = w.damping_constant();
            c.calibrate_damping = 0;
            write_config(config, size, c)
        })
    }
}

const _: () =
    assert!(MAGPILE_WALL_LEFT == crate::WALL_LEFT && MAGPILE_WALL_BOTTOM == crate::WALL_BOTTOM);

fn energies(w: &World) -> magpile_energies {
    let e = w.energies();
    magpile_energies {
        kinetic: e.kinetic,
        gravitational: e.gravitational,
        elastic: e.elastic,
        magnetic: e.magnetic,
    }
}

fn insertion_stats(w: &World) -> magpile_insertion_stats {
    let s = w.insertion_stats();
    magpile_insertion_stats {
        inserted: s.inserted,
        postponed_insertions: s.postponed_insertions,
        postponed_steps: s.postponed_steps,
        shifted_insertions: s.shifted_insertions,
    }
}

fn interleave(out: &mut [f64], a: &[f64], b: &[f64]) {
    for (i, pair) in out.chunks_exact_mut(2).enumerate() {
        pair[0] = a[i];
        pair[1] = b[i];
    }
}

/// Simulated time (s).
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_time(
    sim: *const magpile_sim,
    out: *mut f64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.time())) }
}

/// Steps taken so far.
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_step_count(
    sim: *const magpile_sim,
    out: *mut u64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.step_count())) }
}

/// Grains in the system (including frozen ones).
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_particle_count(
    sim: *const magpile_sim,
    out: *mut u64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.particle_count() as u64)) }
}

/// Grains frozen on the sticky bottom.
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_frozen_count(
    sim: *const magpile_sim,
    out: *mut u64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.frozen_count() as u64)) }
}

/// Grains removed since the start (outflow events, taken or not).
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_outflow_total(
    sim: *const magpile_sim,
    out: *mut u64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.outflow_total())) }
}

/// Outflow events waiting to be taken with `magpile_sim_take_outflow`.
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_outflow_pending(
    sim: *const magpile_sim,
    out: *mut u64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_out(out, "out", w.pending_outflow().len() as u64)
        })
    }
}

/// Damping constant A in use (s).
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_damping_constant(
    sim: *const magpile_sim,
    out: *mut f64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.damping_constant())) }
}

/// Interparticle force ratio f in use (dimensionless).
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_force_ratio(
    sim: *const magpile_sim,
    out: *mut f64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.config().force_ratio)) }
}

/// Mean grain diameter D̄ (m).
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_mean_diameter(
    sim: *const magpile_sim,
    out: *mut f64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.mean_diameter())) }
}

/// Length of the bottom L (m); the bottom spans 0 ≤ x ≤ L at y = 0.
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_bottom_length(
    sim: *const magpile_sim,
    out: *mut f64,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", w.bottom_length())) }
}

/// Energies of the current state (J). Costs one pair search.
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_energies(
    sim: *const magpile_sim,
    out: *mut magpile_energies,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", energies(w))) }
}

/// Insertion counters.
///
/// # Safety
/// `sim` a live handle or NULL; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_insertion_stats(
    sim: *const magpile_sim,
    out: *mut magpile_insertion_stats,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe { with_sim_ref(sim, |w| write_out(out, "out", insertion_stats(w))) }
}

/// Stable ids of the grains, one per grain.
/// Buffer convention: `capacity` in elements; `*needed` always receives the length; the data
/// is written only if it fits (else `MAGPILE_BUFFER_TOO_SMALL`); a NULL buffer with capacity 0
/// asks for the length.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` elements; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_ids(
    sim: *const magpile_sim,
    buffer: *mut u64,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_buffer(buffer, capacity, needed, w.particle_count(), |out| {
                out.copy_from_slice(w.ids())
            })
        })
    }
}

/// Centres (m), interleaved x0, y0, x1, y1, … (2 per grain; a Fortran `pos(2, n)`).
/// Buffer convention: `capacity` in elements; `*needed` always receives the length; the data
/// is written only if it fits (else `MAGPILE_BUFFER_TOO_SMALL`); a NULL buffer with capacity 0
/// asks for the length.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` elements; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_positions(
    sim: *const magpile_sim,
    buffer: *mut f64,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_buffer(buffer, capacity, needed, 2 * w.particle_count(), |out| {
                interleave(out, w.x(), w.y())
            })
        })
    }
}

/// Velocities at the current time (m/s), interleaved vx0, vy0, … (2 per grain).
/// Buffer convention: `capacity` in elements; `*needed` always receives the length; the data
/// is written only if it fits (else `MAGPILE_BUFFER_TOO_SMALL`); a NULL buffer with capacity 0
/// asks for the length.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` elements; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_velocities(
    sim: *const magpile_sim,
    buffer: *mut f64,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_buffer(buffer, capacity, needed, 2 * w.particle_count(), |out| {
                let (vx, vy) = w.velocities();
                interleave(out, vx, vy)
            })
        })
    }
}

/// Angular velocities (rad/s, counter-clockwise), one per grain.
/// Buffer convention: `capacity` in elements; `*needed` always receives the length; the data
/// is written only if it fits (else `MAGPILE_BUFFER_TOO_SMALL`); a NULL buffer with capacity 0
/// asks for the length.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` elements; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_angular_velocities(
    sim: *const magpile_sim,
    buffer: *mut f64,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_buffer(buffer, capacity, needed, w.particle_count(), |out| {
                out.copy_from_slice(w.angular_velocities())
            })
        })
    }
}

/// Diameters (m), one per grain.
/// Buffer convention: `capacity` in elements; `*needed` always receives the length; the data
/// is written only if it fits (else `MAGPILE_BUFFER_TOO_SMALL`); a NULL buffer with capacity 0
/// asks for the length.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` elements; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_diameters(
    sim: *const magpile_sim,
    buffer: *mut f64,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_buffer(buffer, capacity, needed, w.particle_count(), |out| {
                for (o, r) in out.iter_mut().zip(w.radii()) {
                    *o = 2.0 * r;
                }
            })
        })
    }
}

/// Total force of the last force evaluation (N), interleaved fx0, fy0, … (2 per grain).
/// Buffer convention: `capacity` in elements; `*needed` always receives the length; the data
/// is written only if it fits (else `MAGPILE_BUFFER_TOO_SMALL`); a NULL buffer with capacity 0
/// asks for the length.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` elements; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_forces(
    sim: *const magpile_sim,
    buffer: *mut f64,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_buffer(buffer, capacity, needed, 2 * w.particle_count(), |out| {
                let (fx, fy) = w.forces();
                interleave(out, fx, fy)
            })
        })
    }
}

/// Torques of the last force evaluation (N·m, counter-clockwise positive), one per grain.
/// Buffer convention: `capacity` in elements; `*needed` always receives the length; the data
/// is written only if it fits (else `MAGPILE_BUFFER_TOO_SMALL`); a NULL buffer with capacity 0
/// asks for the length.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` elements; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_torques(
    sim: *const magpile_sim,
    buffer: *mut f64,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_buffer(buffer, capacity, needed, w.particle_count(), |out| {
                out.copy_from_slice(w.torques())
            })
        })
    }
}

/// 1 for a grain frozen on the sticky bottom, 0 otherwise, one per grain.
/// Buffer convention: `capacity` in elements; `*needed` always receives the length; the data
/// is written only if it fits (else `MAGPILE_BUFFER_TOO_SMALL`); a NULL buffer with capacity 0
/// asks for the length.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` elements; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_frozen(
    sim: *const magpile_sim,
    buffer: *mut i32,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            write_buffer(buffer, capacity, needed, w.particle_count(), |out| {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = w.is_frozen(i) as i32;
                }
            })
        })
    }
}

/// Contacts of the last force evaluation (grain–grain and grain–wall; frozen–frozen pairs are
/// not evaluated). Buffer convention as for the per-grain arrays, in contacts.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` contacts; `needed` NULL
/// or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_get_contacts(
    sim: *const magpile_sim,
    buffer: *mut magpile_contact,
    capacity: usize,
    needed: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim_ref(sim, |w| {
            let c = w.contacts();
            write_buffer(buffer, capacity, needed, c.len(), |out| {
                for (o, c) in out.iter_mut().zip(c) {
                    *o = magpile_contact {
                        a: c.a,
                        b: c.b,
                        normal_force: c.normal_force,
                        tangential_force: c.tangential_force,
                    };
                }
            })
        })
    }
}

/// Takes up to `capacity` of the pending outflow events, oldest first, into `buffer`, and
/// writes how many it took to `*taken` and how many are still pending to `*remaining` (may be
/// NULL). Events that do not fit stay queued for the next call: none is ever lost. NULL buffer
/// with capacity 0 takes nothing and reports the pending count in `*remaining`.
///
/// # Safety
/// `sim` a live handle or NULL; `buffer` NULL or valid for `capacity` events; `taken` NULL or
/// writable; `remaining` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_sim_take_outflow(
    sim: *mut magpile_sim,
    buffer: *mut magpile_outflow_event,
    capacity: usize,
    taken: *mut usize,
    remaining: *mut usize,
) -> magpile_status {
    // SAFETY: forwarded contract.
    unsafe {
        with_sim(sim, |w| {
            if taken.is_null() {
                return Err(FfiError::Null("taken"));
            }
            if buffer.is_null() && capacity > 0 {
                return Err(FfiError::Null("buffer (with non-zero capacity)"));
            }
            let events = w.take_outflow(capacity);
            for (i, e) in events.iter().enumerate() {
                buffer.add(i).write(magpile_outflow_event {
                    id: e.id,
                    step: e.step,
                });
            }
            taken.write(events.len());
            if !remaining.is_null() {
                remaining.write(w.pending_outflow().len());
            }
            Ok(())
        })
    }
}

/// State of one grain by id: position (m), velocity (m/s), spin (rad/s, counter-clockwise),
/// diameter (m), and the total force (N, 2 doubles) and torque (N·m, counter-clockwise) of
/// the last force evaluation. Any output pointer may be NULL. `MAGPILE_NOT_FOUND` if the
/// grain is not (or no longer) there.
///
/// # Safety
/// `sim` a live handle or NULL; each output NULL or writable (`position`, `velocity`, `force`:
/// 2 doubles).
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn magpile_sim_get_particle(
    sim: *const magpile_sim,
    id: u64,
    position: *mut f64,
    velocity: *mut f64,
    omega: *mut f64,
    diameter: *mut f64,
    force: *mut f64,
    torque: *mut f64,
) -> magpile_status {
    // SAFETY: forwarded contract; position/velocity/force point to 2 doubles each.
    unsafe {
        with_sim_ref(sim, |w| {
            let i = w
                .ids()
                .iter()
                .position(|&x| x == id)
                .ok_or(FfiError::NotFound(id))?;
            let s = w.particle(id).ok_or(FfiError::NotFound(id))?;
            if !force.is_null() {
                force.write(s.fx);
                force.add(1).write(s.fy);
            }
            if !torque.is_null() {
                torque.write(w.torques()[i]);
            }
            if !position.is_null() {
                position.write(s.x);
                position.add(1).write(s.y);
            }
            if !velocity.is_null() {
                velocity.write(s.vx);
                velocity.add(1).write(s.vy);
            }
            if !omega.is_null() {
                omega.write(s.omega);
            }
            if !diameter.is_null() {
                diameter.write(s.diameter);
            }
            Ok(())
        })
    }
}

/// The damping constant A (s) that gives restitution `restitution` (0 < e ≤ 1) in a head-on
/// collision at relative speed `speed` (m/s) of two identical spheres of diameter `diameter`
/// (m), density (kg/m³), Young modulus (Pa) and Poisson ratio. Solves the contact ODE
/// F = k(δ^{3/2} + (3/2)·A·δ^{1/2}·δ̇) with k = (4/3)E*√R*, E* = E/(2(1−ν²)), R* = d/4,
/// m* = m/2.
///
/// # Safety
/// `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_contact_damping_for_restitution(
    restitution: f64,
    speed: f64,
    diameter: f64,
    density: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
    out: *mut f64,
) -> magpile_status {
    guard(
        || {
            let c = crate::Config {
                diameter_min: diameter,
                diameter_max: diameter,
                density,
                youngs_modulus,
                poisson_ratio,
                wall_youngs_modulus: youngs_modulus,
                wall_poisson_ratio: poisson_ratio,
                restitution,
                restitution_speed: speed,
                damping_constant: None,
                ..crate::Config::default()
            };
            c.validate()?;
            // SAFETY: forwarded contract.
            unsafe { write_out(out, "out", c.resolved_damping_constant()?) }
        },
        || {},
    )
}

/// The restitution (dimensionless) of a collision with effective stiffness `stiffness`
/// (N/m^{3/2}), effective mass (kg), damping constant A (s) and relative impact speed (m/s),
/// from the same ODE solved by RK4. The inverse of `magpile_contact_damping_for_restitution`.
///
/// # Safety
/// `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_contact_restitution(
    stiffness: f64,
    effective_mass: f64,
    damping_constant: f64,
    speed: f64,
    out: *mut f64,
) -> magpile_status {
    guard(
        || {
            for (n, v) in [
                ("stiffness", stiffness),
                ("effective_mass", effective_mass),
                ("speed", speed),
            ] {
                crate::error::require_positive(n, v)?;
            }
            crate::error::require_non_negative("damping_constant", damping_constant)?;
            // The integration runs over the undamped contact time, from the largest overlap:
            // both must be finite and positive for the ODE to be integrated at all.
            let t = hertz::contact_time(stiffness, effective_mass, speed);
            let delta = hertz::max_overlap(stiffness, effective_mass, speed);
            if !(t.is_finite() && t > 0.0 && delta.is_finite() && delta > 0.0) {
                return Err(FfiError::Invalid(format!(
                    "stiffness {stiffness}, effective_mass {effective_mass} and speed {speed} \
                     give a contact time of {t} s and a largest overlap of {delta} m: out of \
                     the range the collision can be integrated in"
                )));
            }
            let e = hertz::restitution(stiffness, effective_mass, damping_constant, speed);
            if !e.is_finite() {
                return Err(FfiError::Invalid(format!(
                    "the collision could not be integrated (restitution {e}) for stiffness \
                     {stiffness}, effective_mass {effective_mass}, damping_constant \
                     {damping_constant} and speed {speed}"
                )));
            }
            // SAFETY: forwarded contract.
            unsafe { write_out(out, "out", e) }
        },
        || {},
    )
}

/// `kind` of `magpile_contact_stiffness`: two grains.
pub const MAGPILE_CONTACT_PAIR: i32 = 0;
/// `kind` of `magpile_contact_stiffness`: a grain on the left wall or the bottom.
pub const MAGPILE_CONTACT_WALL: i32 = 1;

/// The Hertz stiffness k (N/m^{3/2}) of the elastic normal force F = k·δ^{3/2} the simulation
/// created from `*config` uses: k = (4/3)·E*·√R*, for two grains of diameters `d1`, `d2` (m)
/// (`MAGPILE_CONTACT_PAIR`: E* of two grains, R* = r1·r2/(r1 + r2)) or for a grain of
/// diameter `d1` on a wall (`MAGPILE_CONTACT_WALL`: E* of grain and wall, R* = r1; `d2` is
/// ignored). `*config` is read and validated as by `magpile_sim_create`.
///
/// # Safety
/// `config` NULL or valid for its `struct_size` bytes; `k` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_contact_stiffness(
    config: *const magpile_config,
    kind: i32,
    d1: f64,
    d2: f64,
    k: *mut f64,
) -> magpile_status {
    guard(
        || {
            if config.is_null() {
                return Err(FfiError::Null("config"));
            }
            // SAFETY: forwarded contract.
            let c = unsafe { read_config(config)? };
            crate::error::require_positive("d1", d1)?;
            let (modulus, radius) = match kind {
                MAGPILE_CONTACT_PAIR => {
                    crate::error::require_positive("d2", d2)?;
                    (
                        c.particle_modulus(),
                        hertz::effective_radius(0.5 * d1, 0.5 * d2),
                    )
                }
                MAGPILE_CONTACT_WALL => (c.wall_modulus(), 0.5 * d1),
                v => {
                    return Err(FfiError::Invalid(format!(
                        "kind must be MAGPILE_CONTACT_PAIR or MAGPILE_CONTACT_WALL (0/1), got {v}"
                    )))
                }
            };
            let value = hertz::stiffness(modulus, radius);
            if !(value.is_finite() && value > 0.0) {
                return Err(FfiError::Invalid(format!(
                    "the stiffness of diameters {d1} m and {d2} m is {value}: out of range"
                )));
            }
            // SAFETY: forwarded contract.
            unsafe { write_out(k, "k", value) }
        },
        || {},
    )
}

#[cfg(test)]
mod tests {
    use super::super::config::{magpile_config_empty, MAGPILE_BOTTOM_NONE};
    use super::super::measure::{
        magpile_analysis_options, magpile_analysis_options_default, magpile_sim_enable_analysis,
    };
    use super::*;

    /// Issue #31, defect 3: a poisoned simulation refuses every step request, also 0 steps,
    /// with and without the analysis (a C program cannot poison a simulation on purpose).
    #[test]
    fn a_poisoned_simulation_refuses_zero_steps() {
        for analysis in [false, true] {
            unsafe {
                let mut c = std::mem::MaybeUninit::<magpile_config>::uninit();
                let size = std::mem::size_of::<magpile_config>();
                assert_eq!(magpile_config_empty(c.as_mut_ptr(), size), MAGPILE_OK);
                let c = c.assume_init();
                assert_eq!(c.bottom_mode, MAGPILE_BOTTOM_NONE);
                let mut sim = std::ptr::null_mut();
                assert_eq!(magpile_sim_create(&c, &mut sim), MAGPILE_OK);
                if analysis {
                    let mut o = std::mem::MaybeUninit::<magpile_analysis_options>::uninit();
                    let size = std::mem::size_of::<magpile_analysis_options>();
                    assert_eq!(
                        magpile_analysis_options_default(o.as_mut_ptr(), size),
                        MAGPILE_OK
                    );
                    assert_eq!(magpile_sim_enable_analysis(sim, o.as_ptr()), MAGPILE_OK);
                }
                assert_eq!(magpile_sim_step(sim, 0), MAGPILE_OK);
                (*sim).world.poison();
                assert_eq!(magpile_sim_step(sim, 0), MAGPILE_POISONED);
                assert_eq!(magpile_sim_step(sim, 1), MAGPILE_POISONED);
                assert_eq!(magpile_sim_step(sim, u64::MAX), MAGPILE_POISONED);
                magpile_sim_free(sim);
            }
        }
    }
}
