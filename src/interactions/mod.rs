//! The force laws, one file per interaction, each with the equation it implements.
//!
//! | file | interaction |
//! |---|---|
//! | [`hertz`] | normal contact: Hertz with Kuwabara–Kono damping |
//! | [`friction`] | tangential contact: regularized Coulomb sliding friction |
//! | [`dipole`] | magnetic force between fixed vertical point dipoles, Eq. (1) |
//! | [`walls`] | left wall and bottom (sticky or elastic) |
//! | [`side_walls`] | Hele-Shaw front/back wall friction model |

pub mod dipole;
pub mod friction;
pub mod hertz;
pub mod side_walls;
pub mod walls;
