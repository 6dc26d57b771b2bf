//! Layer 6: the application. Builds a world from a scene and the plugins, steps it, writes the
//! outputs and checkpoints.

pub mod checkpoint;
pub mod driver;
pub mod install;
pub mod setup;
pub mod simulation;
pub mod sph_app;
pub mod state;
