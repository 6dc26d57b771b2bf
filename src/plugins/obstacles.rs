//! The fluid's force and moment on obstacles. Builds nothing for a scene without obstacles.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StageSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::obstacles::{ObstacleSet, obstacle_loads};

/// Obstacle loads after the pair pass.
pub struct ObstaclesPlugin;

impl SphPlugin for ObstaclesPlugin {
    fn name(&self) -> &'static str {
        "obstacles"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        if !world.contains_resource::<ObstacleSet>() {
            return;
        }
        let note = "pressure force and moment on obstacles";
        add_system(
            world,
            StageSystems::Forces,
            obstacle_loads,
            RunWhen::Always,
            note,
        );
    }
}
