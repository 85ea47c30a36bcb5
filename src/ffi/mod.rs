//! The C ABI: a thin layer over [`crate::World`]. All of the crate's `unsafe` lives here.
//!
//! Conventions (see `include/magpile.h` for the user-facing text):
//! * every function returns a `magpile_status` (0 = OK) unless it cannot fail;
//! * outputs come last, through pointers; a bulk query takes `(buffer, capacity in elements,
//!   *needed)`: it always writes the needed length, writes the data only when it fits, and a
//!   NULL buffer with capacity 0 just asks for the size;
//! * no panic crosses the boundary: a panic becomes `MAGPILE_PANIC` and poisons the simulation;
//! * a thread-local message describes the last failure on the calling thread.

// Declared in the header's order (cbindgen keeps the order of the modules within each kind
// of item; blank lines keep rustfmt from sorting them): status and version, configuration,
// simulation, measurement.
mod status;

mod config;

mod sim;

mod measure;

pub use config::*;
pub use measure::*;
pub use sim::*;
pub use status::*;
