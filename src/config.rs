//! Every model parameter, with the paper's set (a) as defaults, and their validation.
//!
//! All values are SI (m, kg, s, Pa) unless the field name says otherwise: lengths of the box
//! are given in mean grain diameters D̄ (`*_diameters`), because the paper states them so.

use crate::error::{
    require_finite, require_non_negative, require_positive, require_range, Error, Result,
};
use crate::interactions::hertz;

/// How new grains reach the pile.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InsertionMode {
    /// Fired: the grain reaches the pile with `impact_speed` (the paper: 0.5 m/s, like a 16 D
    /// free fall).
    Fired,
    /// Gentle: the grain is placed at rest on top of the pile.
    Gentle,
}

/// What the bottom wall does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BottomMode {
    /// No bottom at all.
    None,
    /// The paper's sticky bottom: a touching grain is frozen for good.
    Sticky,
    /// A frictional Hertz wall like the left wall (for user experiments).
    Elastic,
}

/// Which grains leave the system. Each removal is an outflow event.
///
/// The paper: "The particles can leave the system on the right side. The particles are
/// removed from the simulation when their distance from the bottom-right corner is larger than
/// the magnetic interaction cutoff distance." Which grains have *left* it does not say; the two
/// readings below differ only for grains above the corner's level, and only at f > 0 by more
/// than a grain in a few hundred (magnetic chains stand on the pile's end and reach above the
/// cutoff). The default is [`Removal::BeyondCutoffBelowBottom`] (since 2026-12-17; before, it
/// was [`Removal::BeyondCutoff`]): a grain that has passed x = L but still touches the pile has
/// not left the system, and a removal radius equal to the interaction cutoff is there so that
/// removed grains no longer act on the pile; the paper's account of its own avalanches, long
/// clusters falling at the system's boundary with durations set by their free fall (s ∝ τ²),
/// describes grains that fall before they are removed. `runs/README.md` and
/// `runs/outflow_kinematics/` show what each reading does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Removal {
    /// No grain is removed (a grain falling off the bottom's end falls for ever).
    Off,
    /// The paper's sentence read word for word: a grain out of the box, right of the bottom's
    /// end (x > L) or under the bottom (y < 0), is removed once its distance from the
    /// bottom-right corner exceeds the magnetic cutoff, at any height. A grain higher than the
    /// cutoff at the pile's end is out the moment it passes x = L, though it may still touch the
    /// pile. The default before 2026-12-17 (`removal = beyond_cutoff`, written `true` before).
    BeyondCutoff,
    /// The default: as [`Removal::BeyondCutoff`], but only once the grain is also below the
    /// bottom's level (y < 0), i.e. has fallen off the end. A grain that passes x = L above the
    /// corner stays, with its contacts and dipole interactions, until it falls past the cutoff
    /// circle (or comes to rest on the pile's end). `removal = below_bottom`.
    BeyondCutoffBelowBottom,
}

/// How the dipole forces follow the grains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DipoleUpdate {
    /// Every pair within the cutoff evaluated at the current positions, every step: the
    /// paper's model as written (with `magnetic_refresh_interval` = 1). The default.
    Exact,
    /// Every pair force evaluated at reference positions within `dipole_displacement_bound`
    /// of the current ones; a pair is re-evaluated only when one of its grains moved farther
    /// than the bound from its reference. A bound of 0 is the exact model. About twice as fast
    /// as `Exact`, but at the default bound it steepens the f = 6 pile by about 1.2° (a
    /// reference lags its grain by up to δ, which resists slow creep like a small static
    /// friction; `docs/dipole_update.md`): not the default.
    Bounded,
}

impl DipoleUpdate {
    /// The name in `config.txt`, `--param` and the C API's documentation.
    pub fn name(self) -> &'static str {
        match self {
            DipoleUpdate::Exact => "exact",
            DipoleUpdate::Bounded => "bounded",
        }
    }
}

/// The default displacement bound δ of [`DipoleUpdate::Bounded`] (m): 5·10⁻⁴ of the paper's
/// mean diameter of 0.8 mm. Measured in `docs/dipole_update.md`: the largest force error along
/// flowing piles at f = 6 and 25 is more than ten times below that of the multiple-time-step
/// mode with k = 10; the angle of repose at f = 6 is nevertheless about 1.2° steeper.
pub const DEFAULT_DIPOLE_DISPLACEMENT_BOUND: f64 = 4e-7;

/// The paper's three sets of simulations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaperSet {
    /// (a) grains fired into the pile.
    A,
    /// (b) grains placed gently on the pile.
    B,
    /// (c) grains fired, 4 % of the internal pressure on the front and back walls.
    C,
}

/// All parameters of a simulation. `Config::default()` is the paper's set (a) at f = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Seed of the random generator (diameters, insertion positions).
    pub seed: u64,
    /// Integration time step (s). Paper: 5 µs.
    pub time_step: f64,
    /// Gravitational acceleration (m/s², pointing to −y). Paper: 9.8; 0 switches gravity off.
    pub gravity: f64,
    /// Mass density of the grains (kg/m³). Paper: 7500 (steel).
    pub density: f64,
    /// Smallest diameter of the generated grains (m). Paper: 0.7 mm.
    pub diameter_min: f64,
    /// Largest diameter of the generated grains (m). Paper: 0.9 mm.
    pub diameter_max: f64,
    /// A diameter is the mean of this many uniform draws in [min, max] (paper: 4, "Gauss-like").
    pub diameter_draws: u32,
    /// Young modulus of the grains (Pa). Paper: 0.015 GPa.
    pub youngs_modulus: f64,
    /// Poisson ratio of the grains. The paper does not state it; 0.3 is assumed.
    pub poisson_ratio: f64,
    /// Young modulus of the walls (Pa). Default: the grains' material.
    pub wall_youngs_modulus: f64,
    /// Poisson ratio of the walls. Default: the grains' material.
    pub wall_poisson_ratio: f64,
    /// Damping constant A (s) of the Kuwabara–Kono law. `None`: computed at start so that two
    /// mean grains colliding head-on at `restitution_speed` rebound with `restitution`.
    pub damping_constant: Option<f64>,
    /// Target normal restitution for the calibration of A (paper: 0.86).
    pub restitution: f64,
    /// Impact speed (m/s) at which the restitution is calibrated (0.5 m/s, the firing speed).
    pub restitution_speed: f64,
    /// Sliding friction coefficient grain–grain (paper: 0.5).
    pub friction_particle: f64,
    /// Sliding friction coefficient grain–wall, also used by the side walls (paper: 0.7).
    pub friction_wall: f64,
    /// Viscous coefficient γ_t (kg/s) regularizing Coulomb friction at small slip.
    ///
    /// Default 0.02 kg/s, the largest value without friction *chatter* at dt = 5 µs, measured
    /// with `cargo run --release --example tangential_stability` (docs/tangential_stability.md):
    /// in a settled pile no contact's friction force flips sign from one step to the next at
    /// 0.02, 15 % of the persistent contacts chatter at 0.04 and 72 % at 0.08 (the explicit
    /// step over-shoots the slip once γ_t·dt·7/m approaches 1; the Coulomb cap bounds the
    /// force, so the run does not blow up, but friction then no longer holds the contact).
    /// At 0.02 the viscous branch reaches the Coulomb limit μ·F_n of a resting grain
    /// (≈ 1e-5 N) at slips of ~0.5 mm/s, small against avalanche speeds (~0.1 m/s).
    pub tangential_viscosity: f64,
    /// Interparticle force ratio f = F_m/(m g) of two mean grains (dimensionless, ≥ 0).
    /// f = 0 switches magnetism off entirely.
    pub force_ratio: f64,
    /// g (m/s²) in the definition f = F_m/(m·g) that fixes the magnetization. Default 9.8,
    /// kept apart from `gravity` so that switching gravity off leaves the dipoles as they are.
    pub force_ratio_gravity: f64,
    /// Magnetic cutoff distance in mean diameters (paper: 6.25).
    pub magnetic_cutoff_diameters: f64,
    /// Steps between evaluations of the magnetic forces (a count, ≥ 1). 1, the default, is the
    /// paper's model: every pair every step. k > 1 is the multiple-time-step mode: the magnetic
    /// forces are computed at one step and reused for the next k − 1 (and recomputed at once
    /// when grains are added or removed or f changes); contacts, walls and gravity are
    /// evaluated every step. It divides the cost of the dipoles by about k; how far k can go
    /// without changing a pile's statistics is measured in `docs/multiple_time_step.md`.
    pub magnetic_refresh_interval: u64,
    /// How the dipole forces follow the grains: [`DipoleUpdate::Exact`] (the default, the
    /// paper's model) or [`DipoleUpdate::Bounded`], which needs `magnetic_refresh_interval` = 1.
    pub dipole_update: DipoleUpdate,
    /// Displacement bound δ (m, ≥ 0) of [`DipoleUpdate::Bounded`]: every pair force is the
    /// paper's Eq. (1) at positions within δ of the current ones. Default
    /// [`DEFAULT_DIPOLE_DISPLACEMENT_BOUND`]; ignored (and not allowed to be negative) in the
    /// exact mode.
    pub dipole_displacement_bound: f64,
    /// Whether the frictional left wall at x = 0 is present.
    pub left_wall: bool,
    /// The bottom at y = 0, 0 ≤ x ≤ L.
    pub bottom: BottomMode,
    /// Length L of the bottom in mean diameters (paper: 51.25).
    pub bottom_length_diameters: f64,
    /// Which grains out of the box are removed (outflow events); by default the paper's rule
    /// as [`Removal::BeyondCutoffBelowBottom`] reads it: fallen below the bottom's level past
    /// its right end, once farther than the magnetic cutoff from the bottom-right corner. See
    /// [`Removal`] for the other reading.
    pub removal: Removal,
    /// Total number of grains to insert (paper: 12000); 0 switches insertion off.
    pub insertion_count: u64,
    /// One grain is inserted every this many steps (paper: 3000).
    pub insertion_interval: u64,
    /// Fired or gentle insertion.
    pub insertion_mode: InsertionMode,
    /// Impact speed (m/s) of fired grains (paper: 0.5).
    pub impact_speed: f64,
    /// Fired grains start this far (in mean diameters, gap between surfaces) above the highest
    /// grain under their trajectory, with the downward speed that makes them arrive at
    /// `impact_speed`.
    pub fired_clearance_diameters: f64,
    /// The gap between the left wall and a new grain's surface is uniform in [0, this × d],
    /// d the new grain's diameter (paper: at most one diameter).
    pub insertion_wall_gap_diameters: f64,
    /// Gentle insertion waits while the grain it would rest on moves faster than this (m/s).
    pub insertion_rest_speed: f64,
    /// Fraction η of each grain's summed normal contact forces that presses it on the front
    /// and back walls (paper set (c): 0.04; 0 switches the side-wall model off).
    pub side_wall_fraction: f64,
    /// A grain faster than this (m/s) means the integration blew up (default 50 m/s; a grain
    /// falling freely from the top of a 5 cm pile reaches 1 m/s).
    pub max_speed: f64,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            seed: 1,
            time_step: 5e-6,
            gravity: 9.8,
            density: 7500.0,
            diameter_min: 0.7e-3,
            diameter_max: 0.9e-3,
            diameter_draws: 4,
            youngs_modulus: 1.5e7,
            poisson_ratio: 0.3,
            wall_youngs_modulus: 1.5e7,
            wall_poisson_ratio: 0.3,
            damping_constant: None,
            restitution: 0.86,
            restitution_speed: 0.5,
            friction_particle: 0.5,
            friction_wall: 0.7,
            tangential_viscosity: 0.02,
            force_ratio: 0.0,
            force_ratio_gravity: 9.8,
            magnetic_cutoff_diameters: 6.25,
            left_wall: true,
            bottom: BottomMode::Sticky,
            bottom_length_diameters: 51.25,
            removal: Removal::BeyondCutoffBelowBottom,
            insertion_count: 12_000,
            insertion_interval: 3000,
            insertion_mode: InsertionMode::Fired,
            impact_speed: 0.5,
            fired_clearance_diameters: 1.0,
            insertion_wall_gap_diameters: 1.0,
            insertion_rest_speed: 0.05,
            side_wall_fraction: 0.0,
            max_speed: 50.0,
            magnetic_refresh_interval: 1,
            dipole_update: DipoleUpdate::Exact,
            dipole_displacement_bound: DEFAULT_DIPOLE_DISPLACEMENT_BOUND,
        }
    }
}

impl Config {
    /// The paper's set `set` at interparticle force ratio `f`.
    pub fn paper(set: PaperSet, f: f64) -> Config {
        let mut c = Config {
            force_ratio: f,
            ..Config::default()
        };
        match set {
            PaperSet::A => {}
            PaperSet::B => c.insertion_mode = InsertionMode::Gentle,
            PaperSet::C => c.side_wall_fraction = 0.04,
        }
        c
    }

    /// An empty world for user experiments: no walls, no bottom, no gravity, no insertion, no
    /// removal; materials, friction and magnetism as in the paper.
    pub fn empty() -> Config {
        Config {
            gravity: 0.0,
            left_wall: false,
            bottom: BottomMode::None,
            removal: Removal::Off,
            insertion_count: 0,
            ..Config::default()
        }
    }

    /// Every parameter by name with its value as text, in declaration order: the
    /// `name = value` lines of a run's `config.txt` and the names `magpile run --param` takes.
    /// Numbers print in Rust's shortest form that reads back to the same bits, so
    /// [`Config::set_parameter`] (or [`Config::from_parameter_text`]) gives back this exact
    /// configuration.
    pub fn parameters(&self) -> Vec<(&'static str, String)> {
        let c = self;
        let b = |v: bool| v.to_string();
        vec![
            ("seed", c.seed.to_string()),
            ("time_step", c.time_step.to_string()),
            ("gravity", c.gravity.to_string()),
            ("density", c.density.to_string()),
            ("diameter_min", c.diameter_min.to_string()),
            ("diameter_max", c.diameter_max.to_string()),
            ("diameter_draws", c.diameter_draws.to_string()),
            ("youngs_modulus", c.youngs_modulus.to_string()),
            ("poisson_ratio", c.poisson_ratio.to_string()),
            ("wall_youngs_modulus", c.wall_youngs_modulus.to_string()),
            ("wall_poisson_ratio", c.wall_poisson_ratio.to_string()),
            (
                "damping_constant",
                c.damping_constant
                    .map_or("calibrated".into(), |a| a.to_string()),
            ),
            ("restitution", c.restitution.to_string()),
            ("restitution_speed", c.restitution_speed.to_string()),
            ("friction_particle", c.friction_particle.to_string()),
            ("friction_wall", c.friction_wall.to_string()),
            ("tangential_viscosity", c.tangential_viscosity.to_string()),
            ("force_ratio", c.force_ratio.to_string()),
            ("force_ratio_gravity", c.force_ratio_gravity.to_string()),
            (
                "magnetic_cutoff_diameters",
                c.magnetic_cutoff_diameters.to_string(),
            ),
            ("left_wall", b(c.left_wall)),
            (
                "bottom",
                match c.bottom {
                    BottomMode::None => "none",
                    BottomMode::Sticky => "sticky",
                    BottomMode::Elastic => "elastic",
                }
                .into(),
            ),
            (
                "bottom_length_diameters",
                c.bottom_length_diameters.to_string(),
            ),
            (
                "removal",
                // Files written before the third rule existed say true (beyond_cutoff) or
                // false (off); they read the same.
                match c.removal {
                    Removal::Off => "false",
                    Removal::BeyondCutoff => "beyond_cutoff",
                    Removal::BeyondCutoffBelowBottom => "below_bottom",
                }
                .into(),
            ),
            ("insertion_count", c.insertion_count.to_string()),
            ("insertion_interval", c.insertion_interval.to_string()),
            (
                "insertion_mode",
                match c.insertion_mode {
                    InsertionMode::Fired => "fired",
                    InsertionMode::Gentle => "gentle",
                }
                .into(),
            ),
            ("impact_speed", c.impact_speed.to_string()),
            (
                "fired_clearance_diameters",
                c.fired_clearance_diameters.to_string(),
            ),
            (
                "insertion_wall_gap_diameters",
                c.insertion_wall_gap_diameters.to_string(),
            ),
            ("insertion_rest_speed", c.insertion_rest_speed.to_string()),
            ("side_wall_fraction", c.side_wall_fraction.to_string()),
            ("max_speed", c.max_speed.to_string()),
            (
                "magnetic_refresh_interval",
                c.magnetic_refresh_interval.to_string(),
            ),
            ("dipole_update", c.dipole_update.name().to_string()),
            (
                "dipole_displacement_bound",
                c.dipole_displacement_bound.to_string(),
            ),
        ]
    }

    /// The unit and meaning of the parameter `name` of [`Config::parameters`], one line (for
    /// `magpile run --list-params`); `None` for an unknown name.
    pub fn parameter_help(name: &str) -> Option<&'static str> {
        Some(match name {
            "seed" => "random seed (diameters, insertion positions)",
            "time_step" => "s; integration time step (paper: 5e-6)",
            "gravity" => "m/s^2, along -y (paper: 9.8; 0: none)",
            "density" => "kg/m^3; grain density (paper: 7500, steel)",
            "diameter_min" => "m; smallest grain diameter (paper: 0.7 mm)",
            "diameter_max" => "m; largest grain diameter (paper: 0.9 mm)",
            "diameter_draws" => "a diameter is the mean of this many uniform draws (paper: 4)",
            "youngs_modulus" => "Pa; grains (paper: 0.015 GPa)",
            "poisson_ratio" => "grains (not in the paper; assumed)",
            "wall_youngs_modulus" => "Pa; walls and bottom",
            "wall_poisson_ratio" => "walls and bottom",
            "damping_constant" => {
                "s; Kuwabara-Kono A, or `calibrated` from restitution at restitution_speed"
            }
            "restitution" => "normal restitution the calibration aims at (paper: 0.86)",
            "restitution_speed" => "m/s; head-on speed of the calibration",
            "friction_particle" => "sliding friction grain-grain (paper: 0.5)",
            "friction_wall" => "sliding friction grain-wall and side walls (paper: 0.7)",
            "tangential_viscosity" => "kg/s; viscous regularization of Coulomb friction",
            "force_ratio" => "interparticle force ratio f = F_m/(m g) of two mean grains",
            "force_ratio_gravity" => "m/s^2; the g in the definition of f",
            "magnetic_cutoff_diameters" => "mean diameters; dipole cutoff (paper: 6.25)",
            "left_wall" => "true/false; the frictional wall at x = 0",
            "bottom" => "sticky (paper) | elastic | none",
            "bottom_length_diameters" => "mean diameters; bottom length L (paper: 51.25)",
            "removal" => {
                "below_bottom (fallen below the bottom past its end, beyond the cutoff from the \
                 corner) | beyond_cutoff (right of the end or under the bottom, any height) | false"
            }
            "insertion_count" => "grains to insert (paper: 12000; 0: none)",
            "insertion_interval" => "steps between insertions (paper: 3000)",
            "insertion_mode" => "fired (sets a, c) | gentle (set b)",
            "impact_speed" => "m/s; speed of a fired grain at impact (paper: 0.5)",
            "fired_clearance_diameters" => {
                "mean diameters; start height of a fired grain above the pile"
            }
            "insertion_wall_gap_diameters" => "grain diameters; largest gap to the left wall",
            "insertion_rest_speed" => "m/s; gentle insertion waits while its support is faster",
            "side_wall_fraction" => {
                "eta; share of the normal forces on the side walls (set c: 0.04)"
            }
            "max_speed" => "m/s; a faster grain stops the run as unstable",
            "magnetic_refresh_interval" => {
                "steps; magnetic forces every k steps (1: the paper's model)"
            }
            "dipole_update" => {
                "exact (every pair every step) | bounded (pair forces at positions within the bound)"
            }
            "dipole_displacement_bound" => {
                "m; bounded mode: largest distance of a pair force's positions from the current ones"
            }
            _ => return None,
        })
    }

    /// Sets one parameter by name from its text, as `magpile run --param NAME=VALUE` does
    /// (names and forms as [`Config::parameters`] writes them; booleans also as 1/0, yes/no,
    /// on/off). Fails with [`Error::InvalidArgument`] on an unknown name or a value that does
    /// not parse; the range checks are [`Config::validate`]'s (run by `World::new`).
    pub fn set_parameter(&mut self, name: &str, v: &str) -> Result<()> {
        let c = self;
        let num = |v: &str| parse_number::<f64>(name, v);
        let int = |v: &str| parse_number::<u64>(name, v);
        let flag = |v: &str| match v {
            "true" | "1" | "yes" | "on" => Ok(true),
            "false" | "0" | "no" | "off" => Ok(false),
            _ => Err(Error::InvalidArgument(format!(
                "{name}: `{v}` is not true/false"
            ))),
        };
        match name {
            "seed" => c.seed = int(v)?,
            "time_step" => c.time_step = num(v)?,
            "gravity" => c.gravity = num(v)?,
            "density" => c.density = num(v)?,
            "diameter_min" => c.diameter_min = num(v)?,
            "diameter_max" => c.diameter_max = num(v)?,
            "diameter_draws" => c.diameter_draws = parse_number(name, v)?,
            "youngs_modulus" => c.youngs_modulus = num(v)?,
            "poisson_ratio" => c.poisson_ratio = num(v)?,
            "wall_youngs_modulus" => c.wall_youngs_modulus = num(v)?,
            "wall_poisson_ratio" => c.wall_poisson_ratio = num(v)?,
            "damping_constant" => {
                c.damping_constant = if v == "calibrated" {
                    None
                } else {
                    Some(num(v)?)
                }
            }
            "restitution" => c.restitution = num(v)?,
            "restitution_speed" => c.restitution_speed = num(v)?,
            "friction_particle" => c.friction_particle = num(v)?,
            "friction_wall" => c.friction_wall = num(v)?,
            "tangential_viscosity" => c.tangential_viscosity = num(v)?,
            "force_ratio" => c.force_ratio = num(v)?,
            "force_ratio_gravity" => c.force_ratio_gravity = num(v)?,
            "magnetic_cutoff_diameters" => c.magnetic_cutoff_diameters = num(v)?,
            "left_wall" => c.left_wall = flag(v)?,
            "bottom" => {
                c.bottom = match v {
                    "none" => BottomMode::None,
                    "sticky" => BottomMode::Sticky,
                    "elastic" => BottomMode::Elastic,
                    _ => {
                        return Err(Error::InvalidArgument(format!(
                            "bottom: none|sticky|elastic, got `{v}`"
                        )))
                    }
                }
            }
            "bottom_length_diameters" => c.bottom_length_diameters = num(v)?,
            "removal" => {
                c.removal = match v {
                    "below_bottom" => Removal::BeyondCutoffBelowBottom,
                    // `true` is what files written before 0.2.0 say for beyond_cutoff. Other
                    // spellings of "on" (1, yes, on) are refused: they could be meant as the
                    // default, which is below_bottom.
                    "beyond_cutoff" | "true" => Removal::BeyondCutoff,
                    "false" | "off" | "no" | "0" => Removal::Off,
                    _ => {
                        return Err(Error::InvalidArgument(format!(
                            "removal: below_bottom (the default), beyond_cutoff (the sentence \
                             word for word; `true` in older files) or false, got `{v}`"
                        )))
                    }
                }
            }
            "insertion_count" => c.insertion_count = int(v)?,
            "insertion_interval" => c.insertion_interval = int(v)?,
            "insertion_mode" => {
                c.insertion_mode = match v {
                    "fired" => InsertionMode::Fired,
                    "gentle" => InsertionMode::Gentle,
                    _ => {
                        return Err(Error::InvalidArgument(format!(
                            "insertion_mode: fired|gentle, got `{v}`"
                        )))
                    }
                }
            }
            "impact_speed" => c.impact_speed = num(v)?,
            "fired_clearance_diameters" => c.fired_clearance_diameters = num(v)?,
            "insertion_wall_gap_diameters" => c.insertion_wall_gap_diameters = num(v)?,
            "insertion_rest_speed" => c.insertion_rest_speed = num(v)?,
            "side_wall_fraction" => c.side_wall_fraction = num(v)?,
            "max_speed" => c.max_speed = num(v)?,
            "magnetic_refresh_interval" => c.magnetic_refresh_interval = int(v)?,
            "dipole_update" => {
                c.dipole_update = match v {
                    "exact" => DipoleUpdate::Exact,
                    "bounded" => DipoleUpdate::Bounded,
                    _ => {
                        return Err(Error::InvalidArgument(format!(
                            "dipole_update: `{v}` is not `exact` or `bounded`"
                        )))
                    }
                }
            }
            "dipole_displacement_bound" => c.dipole_displacement_bound = num(v)?,
            _ => {
                return Err(Error::InvalidArgument(format!(
                    "unknown parameter `{name}`"
                )))
            }
        }
        Ok(())
    }

    /// Reads `name = value` lines, as a run's `config.txt` holds them, over
    /// `Config::default()` (blank lines and `#` comments, also after a setting, are skipped; so
    /// `magpile run --list-params` reads back as the defaults): a run's file gives back its
    /// configuration to the bit. A name the text does not give keeps its default, so a file
    /// written before a parameter existed reads as that parameter's default (e.g.
    /// `magnetic_refresh_interval = 1`, every step, and `dipole_update = exact`). Every
    /// `config.txt` ever written names `removal`, whose default changed in 0.2.0. Fails on
    /// a line without ` = `, a repeated name, or what [`Config::set_parameter`] refuses; the
    /// message gives the line.
    pub fn from_parameter_text(text: &str) -> Result<Config> {
        let mut c = Config::default();
        let mut seen: Vec<&str> = Vec::new();
        for (n, line) in text.lines().enumerate() {
            // `#` starts a comment, also after a setting (no value contains one).
            let line = line.split('#').next().unwrap_or_default().trim();
            if line.is_empty() {
                continue;
            }
            let (name, value) = line.split_once('=').ok_or_else(|| {
                Error::InvalidArgument(format!("line {}: `{line}` is not NAME = VALUE", n + 1))
            })?;
            let (name, value) = (name.trim(), value.trim());
            if seen.contains(&name) {
                return Err(Error::InvalidArgument(format!(
                    "line {}: `{name}` is given twice",
                    n + 1
                )));
            }
            seen.push(name);
            c.set_parameter(name, value)
                .map_err(|e| Error::InvalidArgument(format!("line {}: {}", n + 1, e.message())))?;
        }
        Ok(c)
    }

    /// Mean diameter D̄ (m) of generated grains: the mean of a uniform draw, (min + max)/2.
    pub fn mean_diameter(&self) -> f64 {
        0.5 * (self.diameter_min + self.diameter_max)
    }

    /// Mass (kg) of a grain of diameter `d` (m): ρπd³/6.
    pub fn mass_of(&self, d: f64) -> f64 {
        self.density * std::f64::consts::PI * d * d * d / 6.0
    }

    /// Bottom length L (m).
    pub fn bottom_length(&self) -> f64 {
        self.bottom_length_diameters * self.mean_diameter()
    }

    /// Magnetic cutoff distance (m).
    pub fn magnetic_cutoff(&self) -> f64 {
        self.magnetic_cutoff_diameters * self.mean_diameter()
    }

    /// Effective modulus E* (Pa) of a grain–grain contact.
    pub fn particle_modulus(&self) -> f64 {
        hertz::effective_modulus(
            self.youngs_modulus,
            self.poisson_ratio,
            self.youngs_modulus,
            self.poisson_ratio,
        )
    }

    /// Effective modulus E* (Pa) of a grain–wall contact.
    pub fn wall_modulus(&self) -> f64 {
        hertz::effective_modulus(
            self.youngs_modulus,
            self.poisson_ratio,
            self.wall_youngs_modulus,
            self.wall_poisson_ratio,
        )
    }

    /// The damping constant A (s) in use: the explicit one, or the calibrated one.
    pub fn resolved_damping_constant(&self) -> Result<f64> {
        if let Some(a) = self.damping_constant {
            require_non_negative("damping constant", a)?;
            return Ok(a);
        }
        let d = self.mean_diameter();
        let k = hertz::stiffness(
            self.particle_modulus(),
            hertz::effective_radius(d / 2.0, d / 2.0),
        );
        hertz::damping_for_restitution(
            self.restitution,
            self.restitution_speed,
            k,
            0.5 * self.mass_of(d),
        )
    }

    /// Checks every value: finite, in range and consistent. Returns the first problem found.
    pub fn validate(&self) -> Result<()> {
        require_positive("time_step", self.time_step)?;
        if self.time_step > 1e-3 {
            return Err(Error::InvalidArgument(format!(
                "time_step {} s is far above any contact time of these grains",
                self.time_step
            )));
        }
        require_non_negative("gravity", self.gravity)?;
        require_positive("density", self.density)?;
        require_positive("diameter_min", self.diameter_min)?;
        require_positive("diameter_max", self.diameter_max)?;
        if self.diameter_min > self.diameter_max {
            return Err(Error::InvalidArgument(format!(
                "empty diameter range: diameter_min {} > diameter_max {}",
                self.diameter_min, self.diameter_max
            )));
        }
        // Each insertion makes this many draws: a bound keeps an insertion cheap.
        if !(1..=1000).contains(&self.diameter_draws) {
            return Err(Error::InvalidArgument(format!(
                "diameter_draws must be 1 to 1000, got {}",
                self.diameter_draws
            )));
        }
        require_positive("youngs_modulus", self.youngs_modulus)?;
        require_poisson_ratio("poisson_ratio", self.poisson_ratio)?;
        // A rigid wall: wall_youngs_modulus = +inf, the grain takes all the deformation
        // (1/E* = (1 − ν²)/E of the grain alone).
        if self.wall_youngs_modulus != f64::INFINITY {
            require_positive("wall_youngs_modulus", self.wall_youngs_modulus)?;
        }
        require_poisson_ratio("wall_poisson_ratio", self.wall_poisson_ratio)?;
        if let Some(a) = self.damping_constant {
            require_non_negative("damping_constant", a)?;
        } else {
            require_range("restitution", self.restitution, 0.0, 1.0)?;
            if self.restitution <= 0.0 {
                return Err(Error::InvalidArgument("restitution must be > 0".into()));
            }
            require_positive("restitution_speed", self.restitution_speed)?;
        }
        require_non_negative("friction_particle", self.friction_particle)?;
        require_non_negative("friction_wall", self.friction_wall)?;
        require_non_negative("tangential_viscosity", self.tangential_viscosity)?;
        require_force_ratio(self.force_ratio)?;
        require_positive("force_ratio_gravity", self.force_ratio_gravity)?;
        require_positive("magnetic_cutoff_diameters", self.magnetic_cutoff_diameters)?;
        require_positive("bottom_length_diameters", self.bottom_length_diameters)?;
        if self.insertion_count > 0 && self.insertion_interval == 0 {
            return Err(Error::InvalidArgument(
                "insertion_interval must be >= 1".into(),
            ));
        }
        require_non_negative("impact_speed", self.impact_speed)?;
        require_non_negative("fired_clearance_diameters", self.fired_clearance_diameters)?;
        if self.insertion_mode == InsertionMode::Fired {
            let drop = self.fired_clearance_diameters * self.mean_diameter();
            if self.impact_speed * self.impact_speed < 2.0 * self.gravity * drop {
                return Err(Error::InvalidArgument(format!(
                    "impact_speed {} m/s is below the free-fall speed over the fired clearance \
                     ({} m): lower fired_clearance_diameters",
                    self.impact_speed, drop
                )));
            }
        }
        require_non_negative(
            "insertion_wall_gap_diameters",
            self.insertion_wall_gap_diameters,
        )?;
        require_non_negative("insertion_rest_speed", self.insertion_rest_speed)?;
        require_range("side_wall_fraction", self.side_wall_fraction, 0.0, 1.0)?;
        require_positive("max_speed", self.max_speed)?;
        require_finite("max_speed", self.max_speed)?;
        if !(1..=10_000).contains(&self.magnetic_refresh_interval) {
            return Err(Error::InvalidArgument(format!(
                "magnetic_refresh_interval must be 1 (every step) to 10000 steps, got {}",
                self.magnetic_refresh_interval
            )));
        }
        require_non_negative("dipole_displacement_bound", self.dipole_displacement_bound)?;
        require_finite("dipole_displacement_bound", self.dipole_displacement_bound)?;
        // Half the dipole list's skin (0.25 D̄): a reference always lies within the list's
        // reach; far below it in practice (the default is 5e-4 D̄).
        if self.dipole_displacement_bound > 0.1 * self.mean_diameter() {
            return Err(Error::InvalidArgument(format!(
                "dipole_displacement_bound {} m is more than 0.1 mean diameters ({} m): the \
                 bound is a small tolerance (default {DEFAULT_DIPOLE_DISPLACEMENT_BOUND} m)",
                self.dipole_displacement_bound,
                0.1 * self.mean_diameter()
            )));
        }
        if self.dipole_update == DipoleUpdate::Bounded && self.magnetic_refresh_interval != 1 {
            return Err(Error::InvalidArgument(format!(
                "magnetic_refresh_interval = {} holds the magnetic forces for several steps, \
                 which the bounded dipole update does not combine with: set dipole_update = \
                 exact for the multiple-time-step mode",
                self.magnetic_refresh_interval
            )));
        }
        Ok(())
    }
}

/// Largest interparticle force ratio f accepted (the paper's range ends near 25): beyond it
/// the dipole energies and forces of touching grains overflow.
pub const MAX_FORCE_RATIO: f64 = 1e6;

/// f in [0, [`MAX_FORCE_RATIO`]].
pub(crate) fn require_force_ratio(f: f64) -> Result<()> {
    require_non_negative("force_ratio", f)?;
    if f > MAX_FORCE_RATIO {
        return Err(Error::InvalidArgument(format!(
            "force_ratio must be <= {MAX_FORCE_RATIO:e}, got {f}"
        )));
    }
    Ok(())
}

/// A Poisson ratio in (−1, 0.5]: at −1 the effective modulus E/(1 − ν²) is infinite.
fn require_poisson_ratio(name: &str, v: f64) -> Result<()> {
    require_range(name, v, -1.0, 0.5)?;
    if v <= -1.0 {
        return Err(Error::InvalidArgument(format!(
            "{name} must be > -1 (at -1 the effective modulus is infinite), got {v}"
        )));
    }
    Ok(())
}

impl Config {
    /// Saves every field for a checkpoint.
    pub(crate) fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.u64(self.seed);
        for v in [
            self.time_step,
            self.gravity,
            self.density,
            self.diameter_min,
            self.diameter_max,
            self.youngs_modulus,
            self.poisson_ratio,
            self.wall_youngs_modulus,
            self.wall_poisson_ratio,
            self.damping_constant.unwrap_or(f64::NAN),
            self.restitution,
            self.restitution_speed,
            self.friction_particle,
            self.friction_wall,
            self.tangential_viscosity,
            self.force_ratio,
            self.force_ratio_gravity,
            self.magnetic_cutoff_diameters,
            self.bottom_length_diameters,
            self.impact_speed,
            self.fired_clearance_diameters,
            self.insertion_wall_gap_diameters,
            self.insertion_rest_speed,
            self.side_wall_fraction,
            self.max_speed,
        ] {
            w.f64(v);
        }
        w.u32(self.diameter_draws);
        w.bool(self.damping_constant.is_some());
        w.bool(self.left_wall);
        w.u8(match self.bottom {
            BottomMode::None => 0,
            BottomMode::Sticky => 1,
            BottomMode::Elastic => 2,
        });
        w.u8(match self.removal {
            Removal::Off => 0,
            Removal::BeyondCutoff => 1,
            Removal::BeyondCutoffBelowBottom => 2,
        });
        w.u64(self.insertion_count);
        w.u64(self.insertion_interval);
        w.u8(match self.insertion_mode {
            InsertionMode::Fired => 0,
            InsertionMode::Gentle => 1,
        });
        w.u64(self.magnetic_refresh_interval);
        w.u8(match self.dipole_update {
            DipoleUpdate::Exact => 0,
            DipoleUpdate::Bounded => 1,
        });
        w.f64(self.dipole_displacement_bound);
    }

    /// Restores a configuration saved by [`Config::save`].
    pub(crate) fn load(r: &mut crate::checkpoint::Reader<'_>) -> Result<Config> {
        let seed = r.u64("config")?;
        let mut f = [0.0; 25];
        for v in f.iter_mut() {
            *v = r.f64("config")?;
        }
        let diameter_draws = r.u32("config")?;
        let has_damping = r.bool("config")?;
        let left_wall = r.bool("config")?;
        let bottom = match r.u8("config")? {
            0 => BottomMode::None,
            1 => BottomMode::Sticky,
            2 => BottomMode::Elastic,
            _ => {
                return Err(Error::InvalidArgument(
                    "checkpoint is corrupt: bottom mode".into(),
                ))
            }
        };
        // 0 and 1 as the bool of the checkpoints written before the third rule.
        let removal = match r.u8("config")? {
            0 => Removal::Off,
            1 => Removal::BeyondCutoff,
            2 => Removal::BeyondCutoffBelowBottom,
            _ => {
                return Err(Error::InvalidArgument(
                    "checkpoint is corrupt: removal rule".into(),
                ))
            }
        };
        let insertion_count = r.u64("config")?;
        let insertion_interval = r.u64("config")?;
        let insertion_mode = match r.u8("config")? {
            0 => InsertionMode::Fired,
            1 => InsertionMode::Gentle,
            _ => {
                return Err(Error::InvalidArgument(
                    "checkpoint is corrupt: insertion mode".into(),
                ))
            }
        };
        let magnetic_refresh_interval = r.u64("config")?;
        let dipole_update = match r.u8("config")? {
            0 => DipoleUpdate::Exact,
            1 => DipoleUpdate::Bounded,
            _ => {
                return Err(Error::InvalidArgument(
                    "checkpoint is corrupt: dipole update".into(),
                ))
            }
        };
        let dipole_displacement_bound = r.f64("config")?;
        let c = Config {
            dipole_update,
            dipole_displacement_bound,
            seed,
            magnetic_refresh_interval,
            time_step: f[0],
            gravity: f[1],
            density: f[2],
            diameter_min: f[3],
            diameter_max: f[4],
            youngs_modulus: f[5],
            poisson_ratio: f[6],
            wall_youngs_modulus: f[7],
            wall_poisson_ratio: f[8],
            damping_constant: has_damping.then_some(f[9]),
            restitution: f[10],
            restitution_speed: f[11],
            friction_particle: f[12],
            friction_wall: f[13],
            tangential_viscosity: f[14],
            force_ratio: f[15],
            force_ratio_gravity: f[16],
            magnetic_cutoff_diameters: f[17],
            bottom_length_diameters: f[18],
            impact_speed: f[19],
            fired_clearance_diameters: f[20],
            insertion_wall_gap_diameters: f[21],
            insertion_rest_speed: f[22],
            side_wall_fraction: f[23],
            max_speed: f[24],
            diameter_draws,
            left_wall,
            bottom,
            removal,
            insertion_count,
            insertion_interval,
            insertion_mode,
        };
        c.validate()?;
        Ok(c)
    }
}

fn parse_number<T: std::str::FromStr>(name: &str, s: &str) -> Result<T> {
    s.parse()
        .map_err(|_| Error::InvalidArgument(format!("{name}: `{s}` is not a valid number")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_the_paper_sets_differ_by_one_setting() {
        Config::default().validate().unwrap();
        assert_eq!(
            Config::paper(PaperSet::B, 0.0).insertion_mode,
            InsertionMode::Gentle
        );
        assert_eq!(Config::paper(PaperSet::C, 0.0).side_wall_fraction, 0.04);
        assert!((Config::default().bottom_length() - 0.041).abs() < 1e-15);
        assert!((Config::default().magnetic_cutoff() - 0.005).abs() < 1e-15);
    }

    #[test]
    fn bad_values_are_rejected_with_a_message() {
        let cases: Vec<(Config, &str)> = vec![
            (
                Config {
                    time_step: 0.0,
                    ..Config::default()
                },
                "time_step",
            ),
            (
                Config {
                    time_step: f64::NAN,
                    ..Config::default()
                },
                "time_step",
            ),
            (
                Config {
                    force_ratio: -1.0,
                    ..Config::default()
                },
                "force_ratio",
            ),
            (
                Config {
                    diameter_min: 1e-3,
                    ..Config::default()
                },
                "empty diameter range",
            ),
            (
                Config {
                    density: f64::INFINITY,
                    ..Config::default()
                },
                "density",
            ),
            (
                Config {
                    diameter_min: -1.0,
                    ..Config::default()
                },
                "diameter_min",
            ),
            (
                Config {
                    poisson_ratio: 0.7,
                    ..Config::default()
                },
                "poisson_ratio",
            ),
            (
                Config {
                    side_wall_fraction: 2.0,
                    ..Config::default()
                },
                "side_wall_fraction",
            ),
            (
                Config {
                    fired_clearance_diameters: 100.0,
                    ..Config::default()
                },
                "impact_speed",
            ),
        ];
        for (c, needle) in cases {
            let e = c.validate().unwrap_err();
            assert!(
                e.to_string().contains(needle),
                "{e} should mention {needle}"
            );
        }
    }
    #[test]
    fn the_parameter_text_reads_back_every_setting_to_the_bit() {
        // Every field spelled out (a new field does not compile here until it is given a
        // value) and none at its default, with long mantissas and non-default enum variants:
        // a field that is written but not read, or read into another field, shows.
        let third = 1.0 / 3.0;
        let c = Config {
            seed: 987_654_321,
            time_step: 5e-6 * third,
            gravity: 9.8 + third,
            density: 7500.0 + third,
            diameter_min: 0.7e-3 + 1e-6 * third,
            diameter_max: 0.9e-3 + 1e-6 * third,
            diameter_draws: 3,
            youngs_modulus: 1.5e7 + third,
            poisson_ratio: 0.3 + 1e-3 * third,
            wall_youngs_modulus: 2.5e7 + third,
            wall_poisson_ratio: 0.25 + 1e-3 * third,
            damping_constant: Some(std::f64::consts::PI * 1e-6),
            restitution: 0.86 - 1e-3 * third,
            restitution_speed: 0.5 + third,
            friction_particle: 0.5 + 1e-3 * third,
            friction_wall: 0.7 + 1e-3 * third,
            tangential_viscosity: 0.02 + 1e-3 * third,
            force_ratio: 6.0 + third,
            force_ratio_gravity: 9.81 + third,
            magnetic_cutoff_diameters: 6.25 + third,
            left_wall: false,
            bottom: BottomMode::Elastic,
            bottom_length_diameters: 51.25 + third,
            removal: Removal::BeyondCutoff,
            insertion_count: 12_345,
            insertion_interval: 2999,
            insertion_mode: InsertionMode::Gentle,
            impact_speed: 0.5 + third,
            fired_clearance_diameters: 1.0 + third,
            insertion_wall_gap_diameters: 1.0 + 2.0 * third,
            insertion_rest_speed: 0.05 + 1e-3 * third,
            side_wall_fraction: 0.04 + 1e-3 * third,
            max_speed: 50.0 + third,
            magnetic_refresh_interval: 7,
            // (With k = 7 not a valid configuration, which the text form does not check;
            // the checkpoint's form below does, and takes the two fields one at a time.)
            dipole_update: DipoleUpdate::Bounded,
            dipole_displacement_bound: 3e-7 * third,
        };
        let defaults = Config::default().parameters();
        for ((name, value), (_, default)) in c.parameters().iter().zip(&defaults) {
            assert_ne!(value, default, "{name} is at its default in this test");
        }
        let text: String = c
            .parameters()
            .iter()
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect();
        assert_eq!(Config::from_parameter_text(&text).unwrap(), c);
        // And the paper's sets, calibrated damping included.
        for set in [PaperSet::A, PaperSet::B, PaperSet::C] {
            let p = Config::paper(set, 25.0);
            let text: String = p
                .parameters()
                .iter()
                .map(|(k, v)| format!("{k} = {v}\n"))
                .collect();
            assert_eq!(Config::from_parameter_text(&text).unwrap(), p);
        }
        // The checkpoint's binary form keeps every field too.
        for c in [
            Config {
                dipole_update: DipoleUpdate::Exact,
                ..c.clone()
            },
            Config {
                magnetic_refresh_interval: 1,
                ..c.clone()
            },
        ] {
            let mut w = crate::checkpoint::Writer::default();
            c.save(&mut w);
            let mut r = crate::checkpoint::Reader::new(&w.buf);
            assert_eq!(Config::load(&mut r).unwrap(), c);
            assert!(r.finished());
        }
        // Every name once.
        let mut names: Vec<&str> = c.parameters().iter().map(|(k, _)| *k).collect();
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n);
    }

    #[test]
    fn every_parameter_has_a_help_line() {
        for (name, _) in Config::default().parameters() {
            let help = Config::parameter_help(name);
            assert!(
                help.is_some_and(|h| !h.is_empty()),
                "{name} has no help line"
            );
        }
        assert_eq!(Config::parameter_help("friction_wal"), None);
    }

    #[test]
    fn a_missing_parameter_keeps_its_default_and_a_bad_line_names_itself() {
        let old = "# magpile 0.1.0 configuration (set a)\n\nforce_ratio = 6\nseed = 3\n";
        let c = Config::from_parameter_text(old).unwrap();
        assert_eq!(c.magnetic_refresh_interval, 1);
        assert_eq!((c.force_ratio, c.seed), (6.0, 3));
        for (text, needle) in [
            (
                "seed = 1\nfriction_wal = 0.5\n",
                "line 2: unknown parameter `friction_wal`",
            ),
            (
                "time_step = fast\n",
                "line 1: time_step: `fast` is not a valid number",
            ),
            (
                "removal = on\n",
                "removal: below_bottom (the default), beyond_cutoff",
            ),
            (
                "removal = maybe\n",
                "removal: below_bottom (the default), beyond_cutoff",
            ),
            ("bottom = soft\n", "bottom: none|sticky|elastic"),
            ("seed 1\n", "line 1: `seed 1` is not NAME = VALUE"),
            ("seed = 1\nseed = 2\n", "line 2: `seed` is given twice"),
            ("seed = -1\n", "seed: `-1` is not a valid number"),
        ] {
            let e = Config::from_parameter_text(text).unwrap_err();
            assert!(e.message().contains(needle), "{e} should contain {needle}");
        }
    }
}
