//! Health checks after the stages, and in debug builds finiteness checks after every set.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StepSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::health;

/// Stops (or drops particles from) a run that goes wrong, before the writeback.
pub struct HealthPlugin;

impl SphPlugin for HealthPlugin {
    fn name(&self) -> &'static str {
        "health"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        let note = "the scene's health limits";
        add_system(
            world,
            StepSystems::Writeback,
            health::check_health,
            RunWhen::Healthy,
            note,
        );
        // Debug builds check every component stays finite after each set, naming where it broke.
        #[cfg(debug_assertions)]
        health::install_finite_checks(world);
    }
}
