//! The physical description: no I/O, no solver.

pub mod beam;
pub mod bridge;
pub mod irregularity;
pub mod plate;
pub mod presets;
pub mod train;
