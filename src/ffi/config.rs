//! `magpile_config`: the C mirror of [`crate::Config`], filled by a defaults function.

use super::status::*;
use crate::{BottomMode, Config, DipoleUpdate, InsertionMode, PaperSet, Removal};

/// Insertion mode `fired`: the grain reaches the pile with `impact_speed` (paper sets a, c).
pub const MAGPILE_INSERTION_FIRED: i32 = 0;
/// Insertion mode `gentle`: the grain is laid at rest on the pile (paper set b).
pub const MAGPILE_INSERTION_GENTLE: i32 = 1;
/// No bottom at all.
pub const MAGPILE_BOTTOM_NONE: i32 = 0;
/// Sticky bottom: a grain touching it is frozen for good (the paper's random base).
pub const MAGPILE_BOTTOM_STICKY: i32 = 1;
/// Elastic, frictional bottom of the same material as the left wall.
pub const MAGPILE_BOTTOM_ELASTIC: i32 = 2;
/// Removal off: no grain leaves.
pub const MAGPILE_REMOVAL_OFF: i32 = 0;
/// The paper's removal sentence read word for word (the default before 2026-12-17): a grain
/// right of the bottom's end or under the bottom is removed once farther than the magnetic
/// cutoff from the bottom-right corner, at any height (also while it still touches the pile).
pub const MAGPILE_REMOVAL_BEYOND_CUTOFF: i32 = 1;
/// The default: as `MAGPILE_REMOVAL_BEYOND_CUTOFF`, but only once the grain is also below the
/// bottom's level (y < 0): a grain passing x = L above the corner stays until it has fallen off
/// the end. Why this is the default: `magpile::Removal` (Rust docs) and `runs/README.md`.
pub const MAGPILE_REMOVAL_BEYOND_CUTOFF_BELOW_BOTTOM: i32 = 2;
/// Dipole update `exact` (the default): every pair within the cutoff at the current positions,
/// every step (the paper's model).
pub const MAGPILE_DIPOLE_UPDATE_EXACT: i32 = 0;
/// Dipole update `bounded`: every pair force evaluated at positions within
/// `dipole_displacement_bound` of the current ones, re-evaluated when a grain moves farther;
/// about twice as fast, but it steepens the f = 6 pile by about 1.2° at the default bound.
pub const MAGPILE_DIPOLE_UPDATE_BOUNDED: i32 = 1;
/// `calibrate_damping` = 0: the explicit `damping_constant` is used.
pub const MAGPILE_DAMPING_EXPLICIT: i32 = 0;
/// `calibrate_damping` = 1 (the default): A is calibrated from `restitution`.
pub const MAGPILE_DAMPING_CALIBRATED: i32 = 1;
/// `left_wall` = 0: no left wall.
pub const MAGPILE_LEFT_WALL_NONE: i32 = 0;
/// `left_wall` = 1 (the default): a frictional wall at x = 0.
pub const MAGPILE_LEFT_WALL_FRICTIONAL: i32 = 1;
/// The paper's set (a): fired insertion, no side walls.
pub const MAGPILE_SET_A: i32 = 0;
/// The paper's set (b): gentle insertion, no side walls.
pub const MAGPILE_SET_B: i32 = 1;
/// The paper's set (c): fired insertion, 4 % side-wall friction.
pub const MAGPILE_SET_C: i32 = 2;

/// Every model parameter, SI units. Fill it with `magpile_config_default(&c, sizeof c)` (or
/// `_paper`, `_empty`), change fields, pass it to `magpile_sim_create`. New fields are only
/// appended. ABI rule: the library reads and writes only the caller's `struct_size` bytes; a
/// shorter struct (an older header) gets the defaults for the fields it lacks, a longer one (a
/// newer header) is accepted only if its bytes beyond the library's fields are zero.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct magpile_config {
    /// `sizeof(magpile_config)` of the caller's header (bytes), set by the defaults functions
    /// from their `size` argument.
    pub struct_size: u64,
    /// Seed of the random generator (insertion positions and diameters).
    pub seed: u64,
    /// Integration time step (s); paper: 5e-6.
    pub time_step: f64,
    /// Gravitational acceleration (m/s²), pointing to −y; paper: 9.8.
    pub gravity: f64,
    /// Grain density (kg/m³); paper: 7500.
    pub density: f64,
    /// Smallest diameter of one uniform draw (m); paper: 0.7e-3.
    pub diameter_min: f64,
    /// Largest diameter of one uniform draw (m); paper: 0.9e-3.
    pub diameter_max: f64,
    /// Young modulus of the grains (Pa); paper: 1.5e7.
    pub youngs_modulus: f64,
    /// Poisson ratio of the grains (dimensionless); 0.3 assumed (the paper does not give it).
    pub poisson_ratio: f64,
    /// Young modulus of the walls and bottom (Pa); `INFINITY` for rigid walls (the grain takes
    /// all the deformation: 1/E* = (1 − ν²)/E of the grain alone).
    pub wall_youngs_modulus: f64,
    /// Poisson ratio of the walls and bottom (dimensionless).
    pub wall_poisson_ratio: f64,
    /// Kuwabara–Kono damping constant A (s); used only when `calibrate_damping` is 0, and must
    /// be 0 (the defaults' value) when it is 1.
    pub damping_constant: f64,
    /// Target restitution of a head-on collision of two mean grains (dimensionless); paper 0.86.
    pub restitution: f64,
    /// Impact speed at which `restitution` holds (m/s); 0.5.
    pub restitution_speed: f64,
    /// Coulomb friction coefficient grain–grain (dimensionless); paper: 0.5.
    pub friction_particle: f64,
    /// Coulomb friction coefficient grain–wall and side walls (dimensionless); paper: 0.7.
    pub friction_wall: f64,
    /// Viscous regularization γ_t of the tangential force (kg/s).
    pub tangential_viscosity: f64,
    /// Interparticle force ratio f (dimensionless): head-to-tail attraction of two mean grains
    /// at contact over their weight. 0 switches magnetism off at no cost.
    pub force_ratio: f64,
    /// The g (m/s²) in the definition of f; kept separate so f stays meaningful with gravity off.
    pub force_ratio_gravity: f64,
    /// Magnetic cutoff (mean diameters); paper: 6.25.
    pub magnetic_cutoff_diameters: f64,
    /// Length of the bottom (mean diameters); paper: 51.25.
    pub bottom_length_diameters: f64,
    /// Fired insertion: speed at which the grain reaches the pile (m/s); paper: 0.5.
    pub impact_speed: f64,
    /// Fired insertion: gap between the new grain and the pile below it (mean diameters).
    pub fired_clearance_diameters: f64,
    /// Largest random gap between a new grain and the left wall (its diameters); paper: 1.
    pub insertion_wall_gap_diameters: f64,
    /// Speed (m/s) below which a grain touching something counts as at rest for insertion.
    pub insertion_rest_speed: f64,
    /// Side-wall (Hele-Shaw) fraction η of the summed normal forces (dimensionless); set (c): 0.04.
    pub side_wall_fraction: f64,
    /// A grain faster than this (m/s) marks the simulation unstable.
    pub max_speed: f64,
    /// Number of grains to insert (0: no insertion); paper: 12000.
    pub insertion_count: u64,
    /// Steps between insertions; paper: 3000.
    pub insertion_interval: u64,
    /// Number of uniform draws averaged into a diameter; paper: 4.
    pub diameter_draws: i32,
    /// 1 (the defaults): A is calibrated from `restitution` at `restitution_speed` and
    /// `damping_constant` must be 0; 0: `damping_constant` is used.
    pub calibrate_damping: i32,
    /// `MAGPILE_LEFT_WALL_FRICTIONAL` (1): frictional left wall at x = 0;
    /// `MAGPILE_LEFT_WALL_NONE` (0): none.
    pub left_wall: i32,
    /// `MAGPILE_BOTTOM_NONE`, `_STICKY` or `_ELASTIC` (bottom on y = 0, 0 ≤ x ≤ L).
    pub bottom_mode: i32,
    /// Which grains are removed (outflow events):
    /// `MAGPILE_REMOVAL_BEYOND_CUTOFF_BELOW_BOTTOM` (2, the default: fallen below the bottom's
    /// level and beyond the cutoff from the bottom-right corner),
    /// `MAGPILE_REMOVAL_BEYOND_CUTOFF` (1: beyond the cutoff right of the end or under the
    /// bottom, at any height) or `MAGPILE_REMOVAL_OFF` (0).
    pub removal: i32,
    /// `MAGPILE_INSERTION_FIRED` or `MAGPILE_INSERTION_GENTLE`.
    pub insertion_mode: i32,
    /// Steps between evaluations of the magnetic forces (≥ 1): 1 (default) is the paper's
    /// model, k > 1 reuses them for k − 1 steps (multiple-time-step mode).
    pub magnetic_refresh_interval: u64,
    /// Bounded dipole update: largest distance (m) of the positions at which a pair force is
    /// evaluated from the grains' current ones (≥ 0, at most 0.1 mean diameters; default
    /// 4e-7, i.e. 5e-4 mean diameters). Ignored in the exact mode.
    pub dipole_displacement_bound: f64,
    /// `MAGPILE_DIPOLE_UPDATE_EXACT` (the default) or `MAGPILE_DIPOLE_UPDATE_BOUNDED`; the
    /// bounded mode needs `magnetic_refresh_interval` = 1.
    pub dipole_update: i32,
    /// Must be 0 (keeps the struct free of padding; room for a later field).
    pub reserved0: i32,
}

fn flag(name: &str, v: i32) -> Result<bool, FfiError> {
    match v {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(FfiError::Invalid(format!("{name} must be 0 or 1, got {v}"))),
    }
}

impl magpile_config {
    pub(crate) fn from_config(c: &Config) -> magpile_config {
        magpile_config {
            struct_size: std::mem::size_of::<magpile_config>() as u64,
            seed: c.seed,
            time_step: c.time_step,
            gravity: c.gravity,
            density: c.density,
            diameter_min: c.diameter_min,
            diameter_max: c.diameter_max,
            youngs_modulus: c.youngs_modulus,
            poisson_ratio: c.poisson_ratio,
            wall_youngs_modulus: c.wall_youngs_modulus,
            wall_poisson_ratio: c.wall_poisson_ratio,
            // Unused while calibrating: 0, so that a value the caller sets is not silently
            // ignored (`to_config` refuses a non-zero one with calibrate_damping = 1).
            damping_constant: c.damping_constant.unwrap_or(0.0),
            restitution: c.restitution,
            restitution_speed: c.restitution_speed,
            friction_particle: c.friction_particle,
            friction_wall: c.friction_wall,
            tangential_viscosity: c.tangential_viscosity,
            force_ratio: c.force_ratio,
            force_ratio_gravity: c.force_ratio_gravity,
            magnetic_cutoff_diameters: c.magnetic_cutoff_diameters,
            bottom_length_diameters: c.bottom_length_diameters,
            impact_speed: c.impact_speed,
            fired_clearance_diameters: c.fired_clearance_diameters,
            insertion_wall_gap_diameters: c.insertion_wall_gap_diameters,
            insertion_rest_speed: c.insertion_rest_speed,
            side_wall_fraction: c.side_wall_fraction,
            max_speed: c.max_speed,
            insertion_count: c.insertion_count,
            insertion_interval: c.insertion_interval,
            diameter_draws: c.diameter_draws as i32,
            calibrate_damping: c.damping_constant.is_none() as i32,
            left_wall: c.left_wall as i32,
            bottom_mode: match c.bottom {
                BottomMode::None => MAGPILE_BOTTOM_NONE,
                BottomMode::Sticky => MAGPILE_BOTTOM_STICKY,
                BottomMode::Elastic => MAGPILE_BOTTOM_ELASTIC,
            },
            removal: match c.removal {
                Removal::Off => MAGPILE_REMOVAL_OFF,
                Removal::BeyondCutoff => MAGPILE_REMOVAL_BEYOND_CUTOFF,
                Removal::BeyondCutoffBelowBottom => MAGPILE_REMOVAL_BEYOND_CUTOFF_BELOW_BOTTOM,
            },
            insertion_mode: match c.insertion_mode {
                InsertionMode::Fired => MAGPILE_INSERTION_FIRED,
                InsertionMode::Gentle => MAGPILE_INSERTION_GENTLE,
            },
            magnetic_refresh_interval: c.magnetic_refresh_interval,
            dipole_displacement_bound: c.dipole_displacement_bound,
            dipole_update: match c.dipole_update {
                DipoleUpdate::Exact => MAGPILE_DIPOLE_UPDATE_EXACT,
                DipoleUpdate::Bounded => MAGPILE_DIPOLE_UPDATE_BOUNDED,
            },
            reserved0: 0,
        }
    }

    pub(crate) fn to_config(self) -> Result<Config, FfiError> {
        // The size was checked when the caller's struct was read (`read_config`).
        if self.reserved0 != 0 {
            return Err(FfiError::Invalid(format!(
                "magpile_config.reserved0 must be 0, got {}",
                self.reserved0
            )));
        }
        if self.diameter_draws < 1 {
            return Err(FfiError::Invalid(format!(
                "diameter_draws must be >= 1, got {}",
                self.diameter_draws
            )));
        }
        let c = Config {
            seed: self.seed,
            time_step: self.time_step,
            gravity: self.gravity,
            density: self.density,
            diameter_min: self.diameter_min,
            diameter_max: self.diameter_max,
            diameter_draws: self.diameter_draws as u32,
            youngs_modulus: self.youngs_modulus,
            poisson_ratio: self.poisson_ratio,
            wall_youngs_modulus: self.wall_youngs_modulus,
            wall_poisson_ratio: self.wall_poisson_ratio,
            damping_constant: if flag("calibrate_damping", self.calibrate_damping)? {
                if self.damping_constant != 0.0 {
                    return Err(FfiError::Invalid(format!(
                        "damping_constant is {} s but calibrate_damping is 1, which calibrates A \
                         from restitution and would ignore it: set calibrate_damping = 0 to use \
                         this damping_constant, or leave damping_constant at 0",
                        self.damping_constant
                    )));
                }
                None
            } else {
                Some(self.damping_constant)
            },
            restitution: self.restitution,
            restitution_speed: self.restitution_speed,
            friction_particle: self.friction_particle,
            friction_wall: self.friction_wall,
            tangential_viscosity: self.tangential_viscosity,
            force_ratio: self.force_ratio,
            force_ratio_gravity: self.force_ratio_gravity,
            magnetic_cutoff_diameters: self.magnetic_cutoff_diameters,
            left_wall: flag("left_wall", self.left_wall)?,
            bottom: match self.bottom_mode {
                MAGPILE_BOTTOM_NONE => BottomMode::None,
                MAGPILE_BOTTOM_STICKY => BottomMode::Sticky,
                MAGPILE_BOTTOM_ELASTIC => BottomMode::Elastic,
                v => {
                    return Err(FfiError::Invalid(format!(
                        "bottom_mode must be MAGPILE_BOTTOM_NONE/STICKY/ELASTIC, got {v}"
                    )))
                }
            },
            bottom_length_diameters: self.bottom_length_diameters,
            removal: match self.removal {
                MAGPILE_REMOVAL_OFF => Removal::Off,
                MAGPILE_REMOVAL_BEYOND_CUTOFF => Removal::BeyondCutoff,
                MAGPILE_REMOVAL_BEYOND_CUTOFF_BELOW_BOTTOM => Removal::BeyondCutoffBelowBottom,
                v => {
                    return Err(FfiError::Invalid(format!(
                        "removal must be MAGPILE_REMOVAL_OFF/BEYOND_CUTOFF/BEYOND_CUTOFF_BELOW_BOTTOM (0/1/2), got {v}"
                    )))
                }
            },
            insertion_count: self.insertion_count,
            insertion_interval: self.insertion_interval,
            insertion_mode: match self.insertion_mode {
                MAGPILE_INSERTION_FIRED => InsertionMode::Fired,
                MAGPILE_INSERTION_GENTLE => InsertionMode::Gentle,
                v => {
                    return Err(FfiError::Invalid(format!(
                        "insertion_mode must be MAGPILE_INSERTION_FIRED/GENTLE, got {v}"
                    )))
                }
            },
            impact_speed: self.impact_speed,
            fired_clearance_diameters: self.fired_clearance_diameters,
            insertion_wall_gap_diameters: self.insertion_wall_gap_diameters,
            insertion_rest_speed: self.insertion_rest_speed,
            side_wall_fraction: self.side_wall_fraction,
            max_speed: self.max_speed,
            magnetic_refresh_interval: self.magnetic_refresh_interval,
            dipole_update: match self.dipole_update {
                MAGPILE_DIPOLE_UPDATE_EXACT => DipoleUpdate::Exact,
                MAGPILE_DIPOLE_UPDATE_BOUNDED => DipoleUpdate::Bounded,
                v => {
                    return Err(FfiError::Invalid(format!(
                        "dipole_update must be MAGPILE_DIPOLE_UPDATE_EXACT/BOUNDED (0/1), got {v}"
                    )))
                }
            },
            dipole_displacement_bound: self.dipole_displacement_bound,
        };
        c.validate()?;
        Ok(c)
    }
}

/// Reads a caller's config by its `struct_size` (the ABI rule of [`read_sized`]): the fields
/// an older header lacks get the defaults' values.
///
/// # Safety
/// `config` non-NULL and valid for its own `struct_size` bytes.
pub(crate) unsafe fn read_config(config: *const magpile_config) -> Result<Config, FfiError> {
    let defaults = magpile_config::from_config(&Config::default());
    // SAFETY: forwarded contract.
    unsafe { read_sized(config, "magpile_config", defaults) }?.to_config()
}

/// Writes `c` into the caller's struct of `size` bytes.
///
/// # Safety
/// `config` NULL or valid for `size` bytes.
pub(crate) unsafe fn write_config(
    config: *mut magpile_config,
    size: usize,
    c: magpile_config,
) -> FfiResult {
    // SAFETY: forwarded contract.
    unsafe { write_sized(config, size, "magpile_config", c, true) }
}

/// Fills `*config` with the paper's set (a) at f = 0 (the defaults). `size` is
/// `sizeof(magpile_config)` of the caller's header: exactly that many bytes are written (the
/// library's fields up to it, zeros beyond them) and it is stored in `struct_size`.
///
/// # Safety
/// `config` must be NULL or point to `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_config_default(
    config: *mut magpile_config,
    size: usize,
) -> magpile_status {
    guard(
        // SAFETY: forwarded contract.
        || unsafe {
            write_config(
                config,
                size,
                magpile_config::from_config(&Config::default()),
            )
        },
        || {},
    )
}

/// Fills `*config` with the paper's set `set` (`MAGPILE_SET_A/B/C`) at force ratio `f`;
/// `size` as for `magpile_config_default`.
///
/// # Safety
/// `config` must be NULL or point to `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_config_paper(
    set: i32,
    force_ratio: f64,
    config: *mut magpile_config,
    size: usize,
) -> magpile_status {
    guard(
        || {
            let set = match set {
                MAGPILE_SET_A => PaperSet::A,
                MAGPILE_SET_B => PaperSet::B,
                MAGPILE_SET_C => PaperSet::C,
                v => {
                    return Err(FfiError::Invalid(format!(
                        "set must be MAGPILE_SET_A/B/C, got {v}"
                    )))
                }
            };
            let c = Config::paper(set, force_ratio);
            c.validate()?;
            // SAFETY: forwarded contract.
            unsafe { write_config(config, size, magpile_config::from_config(&c)) }
        },
        || {},
    )
}

/// Fills `*config` for an empty world: no walls, no bottom, no gravity, no insertion, no
/// removal; materials and friction as in the paper, f = 0. Add grains with
/// `magpile_sim_add_particle` and switch on what the experiment needs. `size` as for
/// `magpile_config_default`.
///
/// # Safety
/// `config` must be NULL or point to `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_config_empty(
    config: *mut magpile_config,
    size: usize,
) -> magpile_status {
    guard(
        // SAFETY: forwarded contract.
        || unsafe { write_config(config, size, magpile_config::from_config(&Config::empty())) },
        || {},
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_every_field() {
        for c in [
            Config::default(),
            Config::empty(),
            Config::paper(PaperSet::C, 6.0),
            Config {
                removal: Removal::BeyondCutoffBelowBottom,
                ..Config::default()
            },
        ] {
            let back = magpile_config::from_config(&c).to_config().ok().unwrap();
            // The calibrated A is passed as "calibrate", so the configs are equal as written.
            assert_eq!(format!("{back:?}"), format!("{c:?}"));
        }
        let mut bad = magpile_config::from_config(&Config::default());
        bad.removal = 3;
        match bad.to_config() {
            Err(FfiError::Invalid(m)) => assert!(m.contains("removal must be"), "{m}"),
            _ => panic!("removal 3 must be refused as invalid"),
        }
    }
}
