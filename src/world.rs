//! The simulation: state, the step loop and the queries.
//!
//! One step: forces → integrate → stick → remove → insert → events.
//!
//! 1. **Forces** at positions x(t) with velocity estimates v(t): gravity, grain–grain contacts
//!    ([`hertz`] + [`friction`]), walls ([`walls`]), dipoles ([`dipole`], skipped entirely at
//!    f = 0), side walls ([`side_walls`], skipped at η = 0).
//! 2. **Integrate** (`integrator.rs`): leap-frog translation, Euler rotation.
//! 3. **Stick**: a grain touching the sticky bottom is frozen for good.
//! 4. **Remove**: a grain out of the box (right of the bottom's end, or under the bottom)
//!    whose distance from the bottom-right corner exceeds the magnetic cutoff leaves the
//!    system; an outflow event (id, step) is recorded.
//! 5. **Insert**: when due, a new grain (see `insertion.rs`).
//!
//! Determinism: given the configuration and seed, every operation runs in an order fixed by the
//! state alone, so trajectories are bit-identical run after run on the same build and machine.

use crate::config::{BottomMode, Config, DipoleUpdate, Removal};
use crate::error::{require_finite, require_positive, Error, Result};
use crate::insertion::{self, InsertionStats, PendingGrain};
use crate::integrator::leapfrog_step;
use crate::interactions::{dipole, friction, hertz, side_walls, walls};
use crate::kernels;
use crate::neighbors::{CellGrid, PairList, StripLayout};
use crate::particles::{NewGrain, ParticleId, Particles};
use crate::rng::Rng;

/// The id that stands for the left wall in a [`Contact`].
pub const WALL_LEFT: ParticleId = u64::MAX;
/// The id that stands for the (elastic) bottom in a [`Contact`].
pub const WALL_BOTTOM: ParticleId = u64::MAX - 1;

/// One grain leaving the system on the right.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutflowEvent {
    /// Id of the grain that left.
    pub id: ParticleId,
    /// Step count at the end of the step in which it left (time = step · dt).
    pub step: u64,
}

/// One contact of the last force evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// First grain.
    pub a: ParticleId,
    /// Second grain, or [`WALL_LEFT`] / [`WALL_BOTTOM`].
    pub b: ParticleId,
    /// Normal force (N, ≥ 0, repulsive).
    pub normal_force: f64,
    /// Tangential force on `a` (N) along t = ẑ × n, n the unit vector from a to b (for a wall,
    /// from the wall into the grain, with the sign convention of [`walls`]).
    pub tangential_force: f64,
}

/// Energies of the current state (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// Translational plus rotational kinetic energy (J) of the moving grains.
    pub kinetic: f64,
    /// Σ m·g·y (J), frozen grains included.
    pub gravitational: f64,
    /// Elastic energy of the Hertz contacts, (2/5)·k·δ^{5/2} each (J).
    pub elastic: f64,
    /// Dipole energy of the pairs within the cutoff (J).
    pub magnetic: f64,
}

impl Energies {
    /// Sum of the four energies (J).
    pub fn total(&self) -> f64 {
        self.kinetic + self.gravitational + self.elastic + self.magnetic
    }
}

/// A grain placed by the user.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleSpec {
    /// Centre (m).
    pub x: f64,
    /// Centre (m).
    pub y: f64,
    /// Velocity (m/s).
    pub vx: f64,
    /// Velocity (m/s).
    pub vy: f64,
    /// Angular velocity (rad/s), counter-clockwise positive.
    pub omega: f64,
    /// Diameter (m).
    pub diameter: f64,
}

/// Relative tolerance of a placement in contact ([`World::add_particle`]): an overlap of up to
/// this fraction of the radius (of the sum of radii for two grains) counts as touching.
pub const PLACEMENT_TOLERANCE: f64 = 1e-9;

/// A snapshot of one grain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleState {
    /// Stable id.
    pub id: ParticleId,
    /// Centre (m).
    pub x: f64,
    /// Centre (m).
    pub y: f64,
    /// Velocity (m/s), time-centred estimate.
    pub vx: f64,
    /// Velocity (m/s), time-centred estimate.
    pub vy: f64,
    /// Angular velocity (rad/s).
    pub omega: f64,
    /// Diameter (m).
    pub diameter: f64,
    /// Total force of the last evaluation (N).
    pub fx: f64,
    /// Total force of the last evaluation (N).
    pub fy: f64,
    /// Whether the grain is frozen on the sticky bottom.
    pub frozen: bool,
}

/// Constants derived from the configuration once.
#[derive(Clone, Debug)]
struct Derived {
    dt: f64,
    damping: f64,
    /// (4/3)·E* for grain–grain and grain–wall contacts (Pa).
    k_particle: f64,
    k_wall: f64,
    bottom_length: f64,
    cutoff: f64,
    /// Scaled moment per unit volume: q = moment_per_volume · πd³/6.
    magnetization: f64,
}

/// Verlet skin of the contact list, in mean diameters: the list is rebuilt when a grain has
/// moved half of it (0.1 mm for the paper's grains).
const CONTACT_SKIN_DIAMETERS: f64 = 0.25;
/// Verlet skin of the dipole list, in mean diameters.
const DIPOLE_SKIN_DIAMETERS: f64 = 0.25;

/// Verlet skin of the bounded dipole update's layout, in mean diameters: wider than the exact
/// pass's, as a listed partner costs only when one of its grains moves, while a rebuild costs a
/// sort (0.25, 0.5 and 1.0 D̄ measured within 5 % of each other at f = 25; 0.5 the fastest).
const BOUNDED_DIPOLE_SKIN_DIAMETERS: f64 = 0.5;

/// The bounded dipole update's skin (m) for mean diameter `d` (m).
fn bounded_skin(d: f64) -> f64 {
    BOUNDED_DIPOLE_SKIN_DIAMETERS * d
}

/// A simulation.
#[derive(Clone, Debug)]
pub struct World {
    cfg: Config,
    d: Derived,
    p: Particles,
    rng: Rng,
    step: u64,
    next_id: ParticleId,
    max_radius: f64,
    contacts: Vec<Contact>,
    outflow: Vec<OutflowEvent>,
    outflow_total: u64,
    insertion: InsertionStats,
    next_insertion_step: u64,
    pending: Option<PendingGrain>,
    /// Grain pairs closer than R_i + R_j + contact skin, frozen–frozen pairs left out.
    contact_list: PairList,
    /// Hertz stiffness of each pair of `contact_list`.
    contact_stiffness: Vec<f64>,
    /// The grains in strips, for the dipole pass (partners within cutoff + dipole skin).
    dipole_layout: StripLayout,
    /// The dipole pass's sorted copies of the grains (not saved: rebuilt every step).
    dipole_scratch: kernels::DipoleScratch,
    /// Multiple-time-step mode (`magnetic_refresh_interval` k > 1): the magnetic forces (N)
    /// of the last evaluation, per grain, reused until `magnetic_age` reaches k or
    /// `magnetic_stale` is set (grains added or removed, f changed).
    magnetic_fx: Vec<f64>,
    magnetic_fy: Vec<f64>,
    magnetic_age: u64,
    magnetic_stale: bool,
    /// Bounded dipole update (`dipole_update = bounded`): reference positions, cached pair
    /// forces and their running sums.
    bounded_dipoles: kernels::BoundedDipoles,
    failure: Option<Error>,
}

/// The checks every new grain passes: finite position (m), velocity (m/s) and spin (rad/s)
/// in the order x, y, vx, vy, ω, and a positive diameter (m) no larger than 1 m.
fn validate_grain(values: [f64; 5], diameter: f64) -> Result<()> {
    for (name, v) in ["x", "y", "vx", "vy", "omega"].into_iter().zip(values) {
        require_finite(name, v)?;
    }
    require_positive("diameter", diameter)?;
    if diameter > 1.0 {
        return Err(Error::InvalidArgument(format!(
            "diameter {diameter} m is not a grain"
        )));
    }
    Ok(())
}

impl World {
    /// A new world with no grains. Validates `config` and calibrates the damping constant.
    pub fn new(config: Config) -> Result<World> {
        config.validate()?;
        let mut world = World {
            d: Derived {
                dt: config.time_step,
                damping: config.resolved_damping_constant()?,
                k_particle: 4.0 / 3.0 * config.particle_modulus(),
                k_wall: 4.0 / 3.0 * config.wall_modulus(),
                bottom_length: config.bottom_length(),
                cutoff: config.magnetic_cutoff(),
                magnetization: 0.0,
            },
            rng: Rng::new(config.seed),
            cfg: config,
            p: Particles::default(),
            step: 0,
            next_id: 0,
            max_radius: 0.0,
            contacts: Vec::new(),
            outflow: Vec::new(),
            outflow_total: 0,
            insertion: InsertionStats::default(),
            next_insertion_step: 0,
            pending: None,
            contact_list: PairList::default(),
            contact_stiffness: Vec::new(),
            dipole_layout: StripLayout::default(),
            dipole_scratch: kernels::DipoleScratch::default(),
            magnetic_fx: Vec::new(),
            magnetic_fy: Vec::new(),
            magnetic_age: 0,
            magnetic_stale: true,
            bounded_dipoles: kernels::BoundedDipoles::default(),
            failure: None,
        };
        world.set_force_ratio(world.cfg.force_ratio)?;
        Ok(world)
    }

    /// The configuration in use.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The damping constant A (s) in use (explicit or calibrated).
    pub fn damping_constant(&self) -> f64 {
        self.d.damping
    }

    /// Changes the interparticle force ratio f during a run; every grain's moment follows.
    pub fn set_force_ratio(&mut self, f: f64) -> Result<()> {
        require_finite("force_ratio", f)?;
        if f < 0.0 {
            return Err(Error::InvalidArgument(format!(
                "force_ratio must be >= 0, got {f}"
            )));
        }
        self.cfg.force_ratio = f;
        let c = &self.cfg;
        let m = dipole::magnetization_from_force_ratio(
            f,
            c.density,
            c.force_ratio_gravity,
            c.mean_diameter(),
        );
        self.d.magnetization = m;
        for i in 0..self.p.len() {
            self.p.moment[i] =
                dipole::scaled_moment(dipole::dipole_moment(m, 2.0 * self.p.radius[i]));
        }
        self.magnetic_stale = true;
        self.bounded_dipoles.invalidate();
        Ok(())
    }

    /// Adds a grain; fails if a value is not finite, the diameter not positive, the grain lies
    /// inside a wall or overlaps the bottom, or it overlaps a grain already there. (The bottom
    /// is a segment: a grain more than its radius under it, past the open right end, is
    /// outside it.)
    ///
    /// Contact is allowed, with a tolerance of [`PLACEMENT_TOLERANCE`] of the radius (or of the
    /// sum of radii) for rounding: a grain placed touching the wall, the bottom or another
    /// grain is accepted (one touching the sticky bottom freezes at the end of the first step,
    /// as every grain touching it).
    pub fn add_particle(&mut self, s: ParticleSpec) -> Result<ParticleId> {
        validate_grain([s.x, s.y, s.vx, s.vy, s.omega], s.diameter)?;
        let r = 0.5 * s.diameter;
        let tol = PLACEMENT_TOLERANCE * r;
        if self.cfg.left_wall && s.x - r < -tol {
            return Err(Error::OutsideBox(format!(
                "grain at x = {} m with radius {r} m is inside the left wall",
                s.x
            )));
        }
        let bottom_overlap = walls::bottom_contact(s.x, s.y, r, self.d.bottom_length).overlap;
        if self.cfg.bottom != BottomMode::None && bottom_overlap > tol {
            return Err(Error::OutsideBox(format!(
                "grain at (x, y) = ({}, {}) m with radius {r} m overlaps the bottom",
                s.x, s.y
            )));
        }
        for j in 0..self.p.len() {
            let reach = (r + self.p.radius[j]) * (1.0 - PLACEMENT_TOLERANCE);
            let (dx, dy) = (self.p.x[j] - s.x, self.p.y[j] - s.y);
            if dx * dx + dy * dy < reach * reach {
                return Err(Error::Overlap(format!(
                    "grain at ({}, {}) m overlaps grain {} at ({}, {}) m",
                    s.x, s.y, self.p.id[j], self.p.x[j], self.p.y[j]
                )));
            }
        }
        Ok(self.push_grain(s.x, s.y, s.vx, s.vy, s.omega, s.diameter))
    }

    /// Builds a world from a snapshot of grains, e.g. one taken with [`World::particles`] or
    /// read from a file, so that a run can restart from a settled pile.
    ///
    /// Unlike [`World::add_particle`], grains may overlap each other and the walls (a settled
    /// pile has small Hertz overlaps) and may be frozen on the sticky bottom; `fx`, `fy` are
    /// ignored (forces are recomputed by the first step). The velocities are taken as the
    /// time-centred v(t) that [`World::particles`] reports, so a moving grain gets a half kick
    /// first, like a grain added by [`World::add_particle`]; a frozen grain's velocities are
    /// ignored (it is at rest). Ids are kept (they must be distinct and below
    /// [`WALL_BOTTOM`]); new grains get ids above the largest one. The step counter, the
    /// insertion schedule and the random generator start afresh from `config`, as in
    /// [`World::new`]. Fails on a non-finite value, a non-positive diameter or a repeated id.
    pub fn from_snapshot(config: Config, grains: &[ParticleState]) -> Result<World> {
        let mut world = World::new(config)?;
        let mut ids: Vec<ParticleId> = grains.iter().map(|g| g.id).collect();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::InvalidArgument(format!(
                "grain id {} appears twice in the snapshot",
                w[0]
            )));
        }
        if ids.last().is_some_and(|&id| id >= WALL_BOTTOM) {
            return Err(Error::InvalidArgument(
                "grain ids must be below WALL_BOTTOM".into(),
            ));
        }
        for g in grains {
            validate_grain([g.x, g.y, g.vx, g.vy, g.omega], g.diameter)?;
        }
        for g in grains {
            world.next_id = g.id;
            world.push_grain(g.x, g.y, g.vx, g.vy, g.omega, g.diameter);
            if g.frozen {
                let i = world.p.len() - 1;
                world.p.freeze(i);
            }
        }
        world.next_id = ids.last().map_or(0, |&id| id + 1);
        Ok(world)
    }

    fn push_grain(
        &mut self,
        x: f64,
        y: f64,
        vx: f64,
        vy: f64,
        omega: f64,
        diameter: f64,
    ) -> ParticleId {
        let id = self.next_id;
        self.next_id += 1;
        let r = 0.5 * diameter;
        self.max_radius = self.max_radius.max(r);
        let moment = dipole::scaled_moment(dipole::dipole_moment(self.d.magnetization, diameter));
        self.invalidate_pair_lists();
        self.p.push(NewGrain {
            id,
            x,
            y,
            vx,
            vy,
            omega,
            radius: r,
            mass: self.cfg.mass_of(diameter),
            moment,
        });
        id
    }

    /// The grain indices changed (added, removed) or a grain froze: the pair lists must be
    /// rebuilt before the next force evaluation.
    fn invalidate_pair_lists(&mut self) {
        self.contact_list.invalidate();
        self.dipole_layout.invalidate();
        self.magnetic_stale = true;
        self.bounded_dipoles.invalidate();
    }

    /// Advances `steps` steps. On numerical instability the world stops at the offending step,
    /// reports [`Error::Unstable`] and refuses further steps.
    pub fn step(&mut self, steps: u64) -> Result<()> {
        if let Some(e) = &self.failure {
            return Err(e.clone());
        }
        for _ in 0..steps {
            if let Err(e) = self.step_once() {
                self.failure = Some(e.clone());
                return Err(e);
            }
        }
        Ok(())
    }

    /// Marks the world unusable (used by the FFI layer after a panic).
    pub fn poison(&mut self) {
        self.failure = Some(Error::Poisoned);
    }

    /// The error that stopped this world, if any.
    pub fn failure(&self) -> Option<&Error> {
        self.failure.as_ref()
    }

    fn step_once(&mut self) -> Result<()> {
        self.compute_forces()?;
        if let Some(i) = leapfrog_step(&mut self.p, self.d.dt, self.cfg.max_speed) {
            // A grain that leaves the pile with removal off falls for ever, and reaches
            // max_speed in max_speed/g seconds: the message says so.
            let fall = if self.cfg.gravity > 0.0 {
                format!(
                    "; or, if it fell off the bottom's end (removal off: it falls freely and \
                     reaches max_speed after {:.1} s), raise max_speed or switch removal on",
                    self.cfg.max_speed / self.cfg.gravity
                )
            } else {
                String::new()
            };
            return Err(Error::Unstable(format!(
                "grain {} at ({}, {}) m reached velocity ({}, {}) m/s, spin {} rad/s at step {} \
                 (max_speed {} m/s): reduce time_step or tangential_viscosity{fall}",
                self.p.id[i],
                self.p.x[i],
                self.p.y[i],
                self.p.vx[i],
                self.p.vy[i],
                self.p.omega[i],
                self.step + 1,
                self.cfg.max_speed
            )));
        }
        self.step += 1;
        if self.cfg.bottom == BottomMode::Sticky {
            for i in 0..self.p.len() {
                // The distance to the bottom segment is at least |y|: a grain higher than its
                // radius cannot touch it (the cheap test first).
                if self.p.y[i] <= self.p.radius[i]
                    && !self.p.is_frozen(i)
                    && walls::touches_bottom(
                        self.p.x[i],
                        self.p.y[i],
                        self.p.radius[i],
                        self.d.bottom_length,
                    )
                {
                    self.p.freeze(i);
                    self.invalidate_pair_lists();
                }
            }
        }
        if self.cfg.removal != Removal::Off {
            self.remove_outflow();
        }
        if self.insertion.inserted < self.cfg.insertion_count
            && self.step >= self.next_insertion_step
        {
            self.insert_due_grain();
        }
        Ok(())
    }

    fn remove_outflow(&mut self) {
        let (l, cut2) = (self.d.bottom_length, self.d.cutoff * self.d.cutoff);
        let mut i = 0;
        while i < self.p.len() {
            let dx = self.p.x[i] - l;
            let y = self.p.y[i];
            // Out of the box: past the open right end, or under the bottom (reached from the
            // open end: a grain under the segment has left the box too, and would otherwise
            // fall for ever). The other reading of the paper's rule also asks for the grain to
            // be below the bottom's level: fallen off the end.
            let out = match self.cfg.removal {
                Removal::BeyondCutoffBelowBottom => y < 0.0,
                _ => dx > 0.0 || y < 0.0,
            };
            if out && dx * dx + y * y > cut2 {
                self.outflow.push(OutflowEvent {
                    id: self.p.id[i],
                    step: self.step,
                });
                self.outflow_total += 1;
                self.p.swap_remove(i);
                self.invalidate_pair_lists();
            } else {
                i += 1;
            }
        }
    }

    fn insert_due_grain(&mut self) {
        let grain = match self.pending.take() {
            Some(g) => g,
            None => insertion::draw_grain(&self.cfg, &mut self.rng),
        };
        match insertion::placement(&self.cfg, &self.p, &grain) {
            Some(place) => {
                self.push_grain(grain.x, place.y, 0.0, place.vy, 0.0, grain.diameter);
                self.insertion.inserted += 1;
                self.insertion.shifted_insertions += place.shifted as u64;
                self.next_insertion_step += self.cfg.insertion_interval;
            }
            None => {
                if !grain.waited {
                    self.insertion.postponed_insertions += 1;
                }
                self.insertion.postponed_steps += 1;
                self.pending = Some(PendingGrain {
                    waited: true,
                    ..grain
                });
            }
        }
    }

    fn compute_forces(&mut self) -> Result<()> {
        let g = self.cfg.gravity;
        let p = &mut self.p;
        let n = p.len();
        for i in 0..n {
            p.fx[i] = 0.0;
            p.fy[i] = -p.mass[i] * g;
            p.torque[i] = 0.0;
            p.normal_sum[i] = 0.0;
        }
        self.contacts.clear();
        let d = &self.d;
        let (mu_p, mu_w, gamma) = (
            self.cfg.friction_particle,
            self.cfg.friction_wall,
            self.cfg.tangential_viscosity,
        );
        let mut worst: Option<(usize, usize, f64)> = None;

        // Grain–grain contacts, from the Verlet list (rebuilt only when needed).
        let skin = CONTACT_SKIN_DIAMETERS * self.cfg.mean_diameter();
        {
            let (x, y, radius, mobility) = (&p.x, &p.y, &p.radius, &p.mobility);
            let rebuilt =
                self.contact_list
                    .update(x, y, 2.0 * self.max_radius + skin, skin, |i, j, r2| {
                        let reach = radius[i] + radius[j] + skin;
                        r2 < reach * reach && (mobility[i] != 0.0 || mobility[j] != 0.0)
                    });
            if rebuilt {
                // Hertz stiffness k = (4/3)E*·√R* of each listed pair, fixed by the radii.
                let list = &self.contact_list;
                self.contact_stiffness.clear();
                self.contact_stiffness
                    .extend(list.first.iter().zip(&list.second).map(|(&i, &j)| {
                        let (ri, rj) = (radius[i as usize], radius[j as usize]);
                        d.k_particle * (ri * rj / (ri + rj)).sqrt()
                    }));
            }
        }
        let contacts = &mut self.contacts;
        let list = &self.contact_list;
        let pairs = list.first.iter().zip(&list.second);
        // Every per-grain slice cut to one length: one bounds check per index, not per load.
        let (x, y, radius, id) = (&p.x[..n], &p.y[..n], &p.radius[..n], &p.id[..n]);
        let (vx, vy, omega) = (&p.vx_est[..n], &p.vy_est[..n], &p.omega[..n]);
        let (fxs, fys) = (&mut p.fx[..n], &mut p.fy[..n]);
        let (torque, normal_sum) = (&mut p.torque[..n], &mut p.normal_sum[..n]);
        for ((&i, &j), &k) in pairs.zip(&self.contact_stiffness) {
            let (i, j) = (i as usize, j as usize);
            assert!(i < n && j < n);
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            let reach = radius[i] + radius[j];
            let r2 = dx * dx + dy * dy;
            if r2 >= reach * reach {
                continue;
            }
            let r = r2.sqrt();
            let overlap = reach - r;
            let inv_r = 1.0 / r;
            let (nx, ny) = (dx * inv_r, dy * inv_r);
            let (dvx, dvy) = (vx[j] - vx[i], vy[j] - vy[i]);
            let normal = hertz::normal_force(k, d.damping, overlap, -(dvx * nx + dvy * ny));
            // Lever arms from each centre to the contact point, which sits in the middle of the
            // overlap: a_i + a_j = r, so friction conserves angular momentum exactly.
            let (arm_i, arm_j) = (radius[i] - 0.5 * overlap, radius[j] - 0.5 * overlap);
            // t = z × n; slip of i's contact point relative to j's along t.
            let slip = -(dvx * -ny + dvy * nx) + omega[i] * arm_i + omega[j] * arm_j;
            let ft = friction::tangential_force(slip, gamma, mu_p, normal);
            let (fx, fy) = (-normal * nx - ft * ny, -normal * ny + ft * nx);
            fxs[i] += fx;
            fys[i] += fy;
            fxs[j] -= fx;
            fys[j] -= fy;
            torque[i] += arm_i * ft;
            torque[j] += arm_j * ft;
            normal_sum[i] += normal;
            normal_sum[j] += normal;
            contacts.push(Contact {
                a: id[i],
                b: id[j],
                normal_force: normal,
                tangential_force: ft,
            });
            // Only overlaps near the 0.5 limit below matter; the division waits for them.
            let r_min = radius[i].min(radius[j]);
            if overlap > 0.4 * r_min {
                let depth = overlap / r_min;
                if worst.is_none_or(|w| depth > w.2) {
                    worst = Some((i, j, depth));
                }
            }
        }
        if let Some((i, j, depth)) = worst {
            if depth > 0.5 {
                return Err(Error::Unstable(format!(
                    "grains {} and {} overlap by {:.3} of the smaller radius at step {}: the contact \
                     law broke down (time step too large or grains driven together too fast)",
                    p.id[i], p.id[j], depth, self.step
                )));
            }
        }

        // Walls.
        let bottom_elastic = self.cfg.bottom == BottomMode::Elastic;
        for i in 0..n {
            if p.mobility[i] == 0.0 {
                continue;
            }
            let r = p.radius[i];
            // Cheap pre-test: a wall can only touch a grain whose centre is closer than r to
            // its line (x = 0, y = 0); most grains are far from both.
            if !((self.cfg.left_wall && p.x[i] < r) || (bottom_elastic && p.y[i] < r)) {
                continue;
            }
            let mut surfaces = [None, None];
            if self.cfg.left_wall {
                surfaces[0] = Some((walls::left_wall_contact(p.x[i], r), WALL_LEFT));
            }
            if bottom_elastic {
                surfaces[1] = Some((
                    walls::bottom_contact(p.x[i], p.y[i], r, d.bottom_length),
                    WALL_BOTTOM,
                ));
            }
            for (c, wall_id) in surfaces.into_iter().flatten() {
                if c.overlap <= 0.0 {
                    continue;
                }
                if c.overlap > 0.5 * r {
                    return Err(Error::Unstable(format!(
                        "grain {} is {:.3} radii deep in a wall at step {}",
                        p.id[i],
                        c.overlap / r,
                        self.step
                    )));
                }
                let (vx, vy) = (p.vx_est[i], p.vy_est[i]);
                let k = d.k_wall * r.sqrt();
                let normal = hertz::normal_force(k, d.damping, c.overlap, -(vx * c.nx + vy * c.ny));
                let ft = friction::tangential_force(
                    walls::slip(&c, vx, vy, p.omega[i], r),
                    gamma,
                    mu_w,
                    normal,
                );
                let (fx, fy, torque) = walls::force_and_torque(&c, normal, ft, r);
                p.fx[i] += fx;
                p.fy[i] += fy;
                p.torque[i] += torque;
                p.normal_sum[i] += normal;
                self.contacts.push(Contact {
                    a: p.id[i],
                    b: wall_id,
                    normal_force: normal,
                    tangential_force: ft,
                });
            }
        }

        // Dipoles: skipped entirely at f = 0.
        if self.cfg.force_ratio > 0.0 && self.cfg.dipole_update == DipoleUpdate::Bounded {
            self.bounded_dipoles.add_forces(
                &p.x,
                &p.y,
                &p.moment,
                d.cutoff,
                bounded_skin(self.cfg.mean_diameter()),
                self.cfg.dipole_displacement_bound,
                &mut p.fx,
                &mut p.fy,
            );
        } else if self.cfg.force_ratio > 0.0 {
            let cut2 = d.cutoff * d.cutoff;
            let skin = DIPOLE_SKIN_DIAMETERS * self.cfg.mean_diameter();
            let every = self.cfg.magnetic_refresh_interval;
            // Exact mode: the forces go straight into the step's sums. Multiple time steps:
            // into the held arrays, evaluated when due, added every step.
            let exact = every == 1;
            let due =
                self.magnetic_stale || self.magnetic_age >= every || self.magnetic_fx.len() != n;
            if exact || due {
                self.dipole_layout.update(&p.x, &p.y, d.cutoff + skin, skin);
                let (fx, fy) = if exact {
                    (&mut p.fx, &mut p.fy)
                } else {
                    self.magnetic_fx.clear();
                    self.magnetic_fx.resize(n, 0.0);
                    self.magnetic_fy.clear();
                    self.magnetic_fy.resize(n, 0.0);
                    self.magnetic_age = 0;
                    self.magnetic_stale = false;
                    (&mut self.magnetic_fx, &mut self.magnetic_fy)
                };
                kernels::dipole_forces(
                    &self.dipole_layout,
                    &mut self.dipole_scratch,
                    &p.x,
                    &p.y,
                    &p.moment,
                    cut2,
                    fx,
                    fy,
                );
            }
            if !exact {
                for i in 0..n {
                    p.fx[i] += self.magnetic_fx[i];
                    p.fy[i] += self.magnetic_fy[i];
                }
                self.magnetic_age += 1;
            }
        }

        // Side walls: skipped at eta = 0.
        let eta = self.cfg.side_wall_fraction;
        if eta > 0.0 {
            for i in 0..n {
                if p.mobility[i] == 0.0 {
                    continue;
                }
                let (fx, fy) = side_walls::side_wall_force(
                    p.vx_est[i],
                    p.vy_est[i],
                    p.normal_sum[i],
                    eta,
                    gamma,
                    mu_w,
                );
                p.fx[i] += fx;
                p.fy[i] += fy;
            }
        }
        Ok(())
    }

    // ----- queries -----

    /// Steps taken so far.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Simulated time (s): steps × dt.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.d.dt
    }

    /// Grains in the system (frozen ones included).
    pub fn particle_count(&self) -> usize {
        self.p.len()
    }

    /// Grains frozen on the sticky bottom.
    pub fn frozen_count(&self) -> usize {
        (0..self.p.len()).filter(|&i| self.p.is_frozen(i)).count()
    }

    /// Ids in internal order (the order of every other per-grain query).
    pub fn ids(&self) -> &[ParticleId] {
        &self.p.id
    }

    /// Centres (m), x coordinates in internal order.
    pub fn x(&self) -> &[f64] {
        &self.p.x
    }

    /// Centres (m), y coordinates in internal order.
    pub fn y(&self) -> &[f64] {
        &self.p.y
    }

    /// Radii (m) in internal order.
    pub fn radii(&self) -> &[f64] {
        &self.p.radius
    }

    /// Velocity estimates (m/s) at the current time, in internal order.
    pub fn velocities(&self) -> (&[f64], &[f64]) {
        (&self.p.vx_est, &self.p.vy_est)
    }

    /// Angular velocities (rad/s) in internal order.
    pub fn angular_velocities(&self) -> &[f64] {
        &self.p.omega
    }

    /// Total forces (N) of the last force evaluation, in internal order.
    pub fn forces(&self) -> (&[f64], &[f64]) {
        (&self.p.fx, &self.p.fy)
    }

    /// Torques (N·m, counter-clockwise positive) of the last force evaluation, internal order.
    pub fn torques(&self) -> &[f64] {
        &self.p.torque
    }

    /// Whether grain `index` (internal order) is frozen on the sticky bottom.
    pub fn is_frozen(&self, index: usize) -> bool {
        self.p.is_frozen(index)
    }

    /// Snapshot of the grain with id `id`, if it is in the system.
    pub fn particle(&self, id: ParticleId) -> Option<ParticleState> {
        let i = self.p.id.iter().position(|&x| x == id)?;
        Some(self.state_at(i))
    }

    /// Snapshot of every grain, in internal order.
    pub fn particles(&self) -> Vec<ParticleState> {
        (0..self.p.len()).map(|i| self.state_at(i)).collect()
    }

    fn state_at(&self, i: usize) -> ParticleState {
        let p = &self.p;
        ParticleState {
            id: p.id[i],
            x: p.x[i],
            y: p.y[i],
            vx: p.vx_est[i],
            vy: p.vy_est[i],
            omega: p.omega[i],
            diameter: 2.0 * p.radius[i],
            fx: p.fx[i],
            fy: p.fy[i],
            frozen: p.is_frozen(i),
        }
    }

    /// Contacts of the last force evaluation (at the positions before the last step).
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Outflow events not yet taken.
    pub fn pending_outflow(&self) -> &[OutflowEvent] {
        &self.outflow
    }

    /// Takes the first `count` pending outflow events (all if `count` ≥ pending).
    pub fn take_outflow(&mut self, count: usize) -> Vec<OutflowEvent> {
        let count = count.min(self.outflow.len());
        self.outflow.drain(..count).collect()
    }

    /// Outflow events since the start.
    pub fn outflow_total(&self) -> u64 {
        self.outflow_total
    }

    /// Insertion counters.
    pub fn insertion_stats(&self) -> InsertionStats {
        self.insertion
    }

    /// Energies of the current state (J). Costs one pair search.
    pub fn energies(&self) -> Energies {
        let p = &self.p;
        let g = self.cfg.gravity;
        let mut e = Energies::default();
        for i in 0..p.len() {
            e.gravitational += p.mass[i] * g * p.y[i];
            if !p.is_frozen(i) {
                let v2 = p.vx_est[i] * p.vx_est[i] + p.vy_est[i] * p.vy_est[i];
                e.kinetic +=
                    0.5 * p.mass[i] * v2 + 0.5 * p.omega[i] * p.omega[i] / p.inv_inertia[i];
            }
            let r = p.radius[i];
            if self.cfg.left_wall {
                e.elastic += hertz::elastic_energy(self.d.k_wall * r.sqrt(), r - p.x[i]);
            }
            if self.cfg.bottom == BottomMode::Elastic {
                let c = walls::bottom_contact(p.x[i], p.y[i], r, self.d.bottom_length);
                e.elastic += hertz::elastic_energy(self.d.k_wall * r.sqrt(), c.overlap);
            }
        }
        let mut grid = CellGrid::default();
        grid.build(&p.x, &p.y, 2.0 * self.max_radius.max(1e-12));
        grid.for_each_candidate_pair(|i, j| {
            let (dx, dy) = (p.x[j] - p.x[i], p.y[j] - p.y[i]);
            let reach = p.radius[i] + p.radius[j];
            let r = dx.hypot(dy);
            if r < reach {
                let k = self.d.k_particle * (p.radius[i] * p.radius[j] / reach).sqrt();
                e.elastic += hertz::elastic_energy(k, reach - r);
            }
        });
        if self.cfg.force_ratio > 0.0 {
            let mut grid = CellGrid::default();
            grid.build(&p.x, &p.y, self.d.cutoff);
            let scale = 1.0 / (3.0 * dipole::MU0_OVER_4PI);
            grid.for_each_candidate_pair(|i, j| {
                let (dx, dy) = (p.x[j] - p.x[i], p.y[j] - p.y[i]);
                if dx * dx + dy * dy < self.d.cutoff * self.d.cutoff {
                    // moment = S·sqrt(3 mu0/4pi): S1 S2 = q1 q2 / (3 mu0/4pi)
                    let s1s2 = p.moment[i] * p.moment[j] * scale;
                    e.magnetic += dipole::energy(dx, dy, 1.0, s1s2);
                }
            });
        }
        e
    }

    /// How often the contact list and the dipole layout were rebuilt, and their current sizes
    /// (contact pairs listed, dipole candidate pairs)
    /// (diagnostics for the benchmark; not part of the stable API).
    #[doc(hidden)]
    pub fn pair_list_stats(&self) -> [u64; 4] {
        [
            self.contact_list.rebuilds,
            self.dipole_layout.rebuilds,
            self.contact_list.second.len() as u64,
            self.dipole_layout.candidates(),
        ]
    }

    /// The magnetic forces (N) the next step would add, per grain in the order of
    /// [`World::ids`], and those of the paper's exact model at the current positions:
    /// `[used_x, used_y, exact_x, exact_y]`. In the bounded mode the first pair comes from the
    /// cache brought to the current positions (as the next step does it, on a copy); in the
    /// exact mode both pairs are the exact forces (the held forces of the multiple-time-step
    /// mode are measured by `examples/mts_force_error.rs`). All zero at f = 0. For tests and
    /// measurements of the bounded mode's error; it costs a full evaluation.
    #[doc(hidden)]
    pub fn dipole_force_check(&self) -> [Vec<f64>; 4] {
        let n = self.p.len();
        let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        if self.cfg.force_ratio == 0.0 {
            return out;
        }
        let p = &self.p;
        let d = &self.d;
        let skin = DIPOLE_SKIN_DIAMETERS * self.cfg.mean_diameter();
        let [ux, uy, ex, ey] = &mut out;
        let mut layout = StripLayout::default();
        layout.update(&p.x, &p.y, d.cutoff + skin, skin);
        let mut scratch = kernels::DipoleScratch::default();
        let cut2 = d.cutoff * d.cutoff;
        kernels::dipole_forces(&layout, &mut scratch, &p.x, &p.y, &p.moment, cut2, ex, ey);
        if self.cfg.dipole_update == DipoleUpdate::Bounded {
            let mut cache = self.bounded_dipoles.clone();
            cache.add_forces(
                &p.x,
                &p.y,
                &p.moment,
                d.cutoff,
                bounded_skin(self.cfg.mean_diameter()),
                self.cfg.dipole_displacement_bound,
                ux,
                uy,
            );
        } else {
            ux.copy_from_slice(ex);
            uy.copy_from_slice(ey);
        }
        out
    }

    /// The bounded dipole update's running sums (N) and the sums of a full evaluation at the
    /// same reference positions (N), per grain in the order of [`World::ids`]:
    /// `[sum_x, sum_y, fresh_x, fresh_y]`; empty in the exact mode or before the first step
    /// after grains changed. For the test that the sums do not drift.
    #[doc(hidden)]
    pub fn dipole_sum_drift(&self) -> [Vec<f64>; 4] {
        if self.cfg.dipole_update != DipoleUpdate::Bounded {
            return Default::default();
        }
        self.bounded_dipoles.sums_and_recomputed(self.d.cutoff)
    }

    /// Counters of the bounded dipole update (all zero in the exact mode): steps, references
    /// moved, pair evaluations and full evaluations so far (diagnostics for the benchmark;
    /// saved in checkpoints).
    pub fn dipole_update_stats(&self) -> kernels::BoundedStats {
        self.bounded_dipoles.stats
    }

    /// Mean diameter D̄ (m) of the configuration.
    pub fn mean_diameter(&self) -> f64 {
        self.cfg.mean_diameter()
    }

    /// Bottom length L (m).
    pub fn bottom_length(&self) -> f64 {
        self.d.bottom_length
    }
}

impl World {
    /// The complete state as a checkpoint (see [`crate::checkpoint`]): a world restored with
    /// [`World::from_checkpoint`] continues bit-identically. Fails for a world that went
    /// unstable or was poisoned.
    pub fn checkpoint(&self) -> Result<Vec<u8>> {
        if let Some(e) = &self.failure {
            return Err(Error::InvalidArgument(format!(
                "a failed world cannot be checkpointed: {e}"
            )));
        }
        let mut w = crate::checkpoint::Writer::default();
        w.str(env!("CARGO_PKG_VERSION"));
        self.cfg.save(&mut w);
        self.p.save(&mut w);
        for s in self.rng.state() {
            w.u64(s);
        }
        w.u64(self.step);
        w.u64(self.next_id);
        w.f64(self.max_radius);
        w.u64(self.contacts.len() as u64);
        for c in &self.contacts {
            w.u64(c.a);
            w.u64(c.b);
            w.f64(c.normal_force);
            w.f64(c.tangential_force);
        }
        w.u64(self.outflow.len() as u64);
        for e in &self.outflow {
            w.u64(e.id);
            w.u64(e.step);
        }
        w.u64(self.outflow_total);
        let s = self.insertion;
        for v in [
            s.inserted,
            s.postponed_insertions,
            s.postponed_steps,
            s.shifted_insertions,
        ] {
            w.u64(v);
        }
        w.u64(self.next_insertion_step);
        match self.pending {
            None => w.u8(0),
            Some(g) => {
                w.u8(1);
                w.f64(g.x);
                w.f64(g.diameter);
                w.bool(g.waited);
            }
        }
        self.contact_list.save(&mut w);
        w.f64s(&self.contact_stiffness);
        self.dipole_layout.save(&mut w);
        w.f64s(&self.magnetic_fx);
        w.f64s(&self.magnetic_fy);
        w.u64(self.magnetic_age);
        w.bool(self.magnetic_stale);
        self.bounded_dipoles.save(&mut w);
        Ok(crate::checkpoint::seal(&w.buf))
    }

    /// Restores a world from [`World::checkpoint`] bytes. A truncated or corrupt checkpoint,
    /// or one written by another magpile version, is refused with a message.
    pub fn from_checkpoint(bytes: &[u8]) -> Result<World> {
        let payload = crate::checkpoint::open(bytes)?;
        let mut r = crate::checkpoint::Reader::new(payload);
        let version = r.str("version")?;
        if version != env!("CARGO_PKG_VERSION") {
            return Err(Error::InvalidArgument(format!(
                "checkpoint written by magpile {version}, this is {}: trajectories would not be \
                 bit-identical",
                env!("CARGO_PKG_VERSION")
            )));
        }
        let cfg = Config::load(&mut r)?;
        let mut world = World::new(cfg)?;
        world.p = Particles::load(&mut r)?;
        let mut s = [0u64; 4];
        for v in s.iter_mut() {
            *v = r.u64("generator")?;
        }
        world.rng = Rng::from_state(s);
        world.step = r.u64("step")?;
        world.next_id = r.u64("ids")?;
        world.max_radius = r.f64("radius")?;
        let n = r.u64("contacts")?;
        world.contacts = (0..n)
            .map(|_| {
                Ok(Contact {
                    a: r.u64("contacts")?,
                    b: r.u64("contacts")?,
                    normal_force: r.f64("contacts")?,
                    tangential_force: r.f64("contacts")?,
                })
            })
            .collect::<Result<_>>()?;
        let n = r.u64("outflow")?;
        world.outflow = (0..n)
            .map(|_| {
                Ok(OutflowEvent {
                    id: r.u64("outflow")?,
                    step: r.u64("outflow")?,
                })
            })
            .collect::<Result<_>>()?;
        world.outflow_total = r.u64("outflow")?;
        world.insertion = InsertionStats {
            inserted: r.u64("insertion")?,
            postponed_insertions: r.u64("insertion")?,
            postponed_steps: r.u64("insertion")?,
            shifted_insertions: r.u64("insertion")?,
        };
        world.next_insertion_step = r.u64("insertion")?;
        world.pending = match r.u8("insertion")? {
            0 => None,
            1 => Some(PendingGrain {
                x: r.f64("insertion")?,
                diameter: r.f64("insertion")?,
                waited: r.bool("insertion")?,
            }),
            _ => {
                return Err(Error::InvalidArgument(
                    "checkpoint is corrupt: pending grain".into(),
                ))
            }
        };
        world.contact_list = PairList::load(&mut r)?;
        world.contact_stiffness = r.f64s("stiffness")?;
        world.dipole_layout = StripLayout::load(&mut r)?;
        world.magnetic_fx = r.f64s("magnetic forces")?;
        world.magnetic_fy = r.f64s("magnetic forces")?;
        world.magnetic_age = r.u64("magnetic forces")?;
        world.magnetic_stale = r.bool("magnetic forces")?;
        world.bounded_dipoles = kernels::BoundedDipoles::load(&mut r, world.p.len())?;
        if world.magnetic_fx.len() != world.magnetic_fy.len() {
            return Err(Error::InvalidArgument(
                "checkpoint is corrupt: magnetic forces".into(),
            ));
        }
        if !r.finished() {
            return Err(Error::InvalidArgument(
                "checkpoint is corrupt: trailing data".into(),
            ));
        }
        let n = world.p.len();
        let in_range = |l: &PairList| l.first.iter().chain(&l.second).all(|&i| (i as usize) < n);
        if !in_range(&world.contact_list) {
            return Err(Error::InvalidArgument(
                "checkpoint is corrupt: pair index out of range".into(),
            ));
        }
        Ok(world)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PaperSet;

    #[test]
    fn a_grain_falling_past_max_speed_is_reported_with_the_removal_hint() {
        // With removal off, a grain beyond the bottom's end falls for ever: at g = 9.8 m/s²
        // it passes max_speed = 0.5 m/s after 0.051 s (10 204 steps of 5 µs). The world stops
        // there and the message names both causes, with the free-fall time.
        let mut cfg = Config::paper(PaperSet::A, 0.0);
        cfg.insertion_count = 0;
        cfg.removal = Removal::Off;
        cfg.max_speed = 0.5;
        let mut w = World::new(cfg).unwrap();
        let x = w.bottom_length() + 0.01;
        w.add_particle(ParticleSpec {
            x,
            y: 0.01,
            vx: 0.0,
            vy: 0.0,
            omega: 0.0,
            diameter: 8e-4,
        })
        .unwrap();
        let e = w.step(20_000).unwrap_err();
        let m = e.message();
        assert!(matches!(e, Error::Unstable(_)), "{e}");
        assert!(m.contains("at step 1020"), "{m}");
        assert!(m.contains("reaches max_speed after 0.1 s"), "{m}");
        assert!(m.contains("raise max_speed or switch removal on"), "{m}");
    }

    #[test]
    fn from_snapshot_restores_grains_overlaps_and_frozen_flags() {
        let mut w = World::new(Config::paper(PaperSet::A, 6.0)).unwrap();
        w.step(40_000).unwrap();
        let snap = w.particles();
        assert!(snap.iter().any(|s| s.frozen) && snap.len() > 10);
        let r = World::from_snapshot(Config::paper(PaperSet::A, 6.0), &snap).unwrap();
        for (a, b) in snap.iter().zip(r.particles()) {
            assert_eq!(
                (a.id, a.x, a.y, a.diameter, a.frozen),
                (b.id, b.x, b.y, b.diameter, b.frozen)
            );
            assert_eq!((a.vx, a.vy, a.omega), (b.vx, b.vy, b.omega));
        }
        // Two overlapping grains are accepted (add_particle refuses them).
        let g = |id, x| ParticleState {
            id,
            x,
            y: 0.01,
            vx: 0.0,
            vy: 0.0,
            omega: 0.0,
            diameter: 0.8e-3,
            fx: 0.0,
            fy: 0.0,
            frozen: false,
        };
        let mut o = World::from_snapshot(Config::empty(), &[g(3, 0.0), g(7, 0.79e-3)]).unwrap();
        o.step(1).unwrap();
        assert_eq!(o.contacts().len(), 1);
        // New grains get ids above the largest one; repeated ids are refused.
        assert_eq!(
            o.add_particle(ParticleSpec {
                x: 0.1,
                y: 0.1,
                vx: 0.0,
                vy: 0.0,
                omega: 0.0,
                diameter: 0.8e-3
            })
            .unwrap(),
            8
        );
        assert!(World::from_snapshot(Config::empty(), &[g(1, 0.0), g(1, 0.01)]).is_err());
    }
}
