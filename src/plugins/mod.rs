//! Layer 5: plugins. The plugin API and the built-in physics, one plugin per concern.

pub mod api;
pub mod density;
pub mod free_surface;
pub mod gauges;
pub mod ghosts;
pub mod group;
pub mod health;
pub mod integrator;
pub mod kernel_correction;
pub mod momentum;
pub mod neighbours;
pub mod obstacles;
pub mod periodic;
pub mod settling;
pub mod shifting;
pub mod summation;
pub mod writeback;
