//! The neighbour rebuild, the adaptive time step and the stage loop.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StepSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::{neighbours, stages, time_step};

/// Gathers the components into cell-sorted arrays, picks Δt, runs the integrator's stages.
pub struct NeighboursPlugin;

impl SphPlugin for NeighboursPlugin {
    fn name(&self) -> &'static str {
        "neighbours"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        let set = StepSystems::Neighbours;
        let note = "gather into cell-sorted arrays, cells of the kernel support";
        add_system(
            world,
            set,
            neighbours::rebuild_neighbours,
            RunWhen::Always,
            note,
        );
        let note = "acoustic, force and viscous limits";
        add_system(
            world,
            set,
            time_step::choose_time_step,
            RunWhen::AdaptiveDt,
            note,
        );
        let note = "the stage schedule once per integrator stage";
        add_system(
            world,
            StepSystems::Stages,
            stages::run_stages,
            RunWhen::Healthy,
            note,
        );
    }
}
