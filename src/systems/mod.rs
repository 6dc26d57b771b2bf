//! The systems of the SPH step, one file per stage.

pub mod density;
pub mod free_surface;
pub mod gauges;
pub mod ghosts;
pub mod half_pairs;
pub mod health;
pub mod integrate;
pub mod interactions;
pub mod kernel_correction;
pub mod momentum;
pub mod neighbours;
pub mod obstacles;
pub mod pair_pass;
pub mod periodic;
pub mod settling;
pub mod shifting;
pub mod stages;
pub mod summation;
pub mod surface_geometry;
pub mod time_step;
pub mod transport;
pub mod wall_pressure;
pub mod writeback;
