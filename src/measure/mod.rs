//! Measurement layer: consumes snapshots (disks) and outflow events, never the engine itself,
//! so it can analyse data produced by any code (LAMMPS, LIGGGHTS, YADE dumps).

pub mod alpha_shape;
pub mod analysis;
pub mod avalanches;
pub mod snapshot;
pub mod statistics;
pub mod steady_state;
pub mod surface;

/// One disk of a snapshot: centre and radius, all in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// Horizontal centre coordinate (m).
    pub x: f64,
    /// Vertical centre coordinate (m), y up.
    pub y: f64,
    /// Radius (m).
    pub radius: f64,
}
