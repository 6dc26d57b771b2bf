//! Periodic boundaries: images after the neighbour rebuild, refreshed before each stage,
//! positions wrapped after the writeback. Builds nothing for a scene without a periodic box.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::{StageSystems, StepSystems};
use crate::plugins::api::{Placement, SphPlugin, add_system, add_system_at};
use crate::systems::periodic::{self, PeriodicBox};

/// Periodic images and wrapping.
pub struct PeriodicPlugin;

impl SphPlugin for PeriodicPlugin {
    fn name(&self) -> &'static str {
        "periodic"
    }
    fn build(&self, world: &mut World) {
        if !world.contains_resource::<PeriodicBox>() {
            return;
        }
        let always = RunWhen::Always;
        let after_rebuild = Placement::After("rebuild_neighbours");
        let n = StepSystems::Neighbours;
        add_system_at(
            world,
            n,
            after_rebuild,
            periodic::add_periodic_images,
            always,
            "",
        );
        let (d, first) = (StageSystems::Density, Placement::First);
        add_system_at(
            world,
            d,
            first,
            periodic::refresh_periodic_images,
            always,
            "",
        );
        let note = "after the wall state";
        add_system(
            world,
            StageSystems::Ghosts,
            periodic::refresh_image_walls,
            always,
            note,
        );
        let after_wb = Placement::After("writeback");
        let wb = StepSystems::Writeback;
        add_system_at(world, wb, after_wb, periodic::wrap_positions, always, "");
    }
}
