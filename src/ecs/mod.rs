//! Layer 2: the ECS vocabulary. Particle components, resources, and the schedule and set labels
//! every system and plugin names. Imports only the scene data below it.

pub mod components;
pub mod health;
pub mod plan;
pub mod resources;
pub mod sets;
