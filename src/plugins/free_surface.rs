//! The free-surface set: the paper's density threshold.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StageSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::free_surface;

/// Fluid with ρ < β ρ0 gets ambient pressure (eq. 19).
pub struct FreeSurfacePlugin;

impl SphPlugin for FreeSurfacePlugin {
    fn name(&self) -> &'static str {
        "free surface"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        add_system(
            world,
            StageSystems::FreeSurface,
            free_surface::detect_free_surface,
            RunWhen::FreeSurface,
            "ρ < β ρ0 → p = 0",
        );
    }
}
