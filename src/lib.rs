//! magpile: a 2-D discrete element engine for piles of magnetized spherical grains
//! (Fazekas, Kertész, Wolf, *Piling and avalanches of magnetized particles*, PRE 71, 061303,
//! 2005), with a C ABI.
//!
//! Layout: the engine ([`config`], [`world`], [`interactions`], integrator, neighbour grid,
//! insertion) has no FFI; [`measure`] analyses snapshots and outflow events from any code;
//! `ffi` is the thin C layer where all `unsafe` lives.
//!
//! ```
//! use magpile::{Config, PaperSet, World};
//! let mut world = World::new(Config::paper(PaperSet::A, 6.0)).unwrap();
//! world.step(30_000).unwrap();
//! // One grain is due at the first step and then one every 3000 steps: 0, 3000, …, 30 000.
//! assert_eq!(world.insertion_stats().inserted, 11);
//! ```

pub mod checkpoint;
pub mod config;
pub mod error;
#[allow(non_camel_case_types)]
pub mod ffi;
mod insertion;
mod integrator;
pub mod interactions;
mod kernels;
pub mod measure;
mod neighbors;
pub mod observe;
mod particles;
pub mod rng;
pub mod world;

pub use config::{BottomMode, Config, DipoleUpdate, InsertionMode, PaperSet, Removal};
pub use error::{Error, Result};
pub use insertion::InsertionStats;
pub use kernels::{check_simd_request, instruction_set, BoundedStats};
pub use particles::ParticleId;
pub use world::{
    Contact, Energies, OutflowEvent, ParticleSpec, ParticleState, World, PLACEMENT_TOLERANCE,
    WALL_BOTTOM, WALL_LEFT,
};
