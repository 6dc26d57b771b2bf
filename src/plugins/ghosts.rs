//! The wall state of each stage: ghost mirroring, Adami wall pressure, no-slip wall velocity.

use bevy_ecs::prelude::*;
use std::marker::PhantomData;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StageSystems;
use crate::numerics::kernels::Kernel;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::{ghosts, wall_pressure};

/// Walls with kernel `K`: each system runs only where the scene's walls need it.
pub struct GhostsPlugin<K: Kernel>(PhantomData<K>);

impl<K: Kernel> Default for GhostsPlugin<K> {
    fn default() -> Self {
        GhostsPlugin(PhantomData)
    }
}

impl<K: Kernel> SphPlugin for GhostsPlugin<K> {
    fn name(&self) -> &'static str {
        "ghosts"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        let set = StageSystems::Ghosts;
        let note = "ghosts copy density and pressure from their wall particle";
        add_system(world, set, ghosts::mirror_ghosts, RunWhen::Ghosts, note);
        let note = "Adami et al. 2012 extrapolated wall pressure";
        let wp = wall_pressure::wall_pressure::<K>;
        add_system(world, set, wp, RunWhen::AdamiWalls, note);
        let note = "Adami ghost velocity for the viscous term";
        let ns = wall_pressure::no_slip_walls::<K>;
        add_system(world, set, ns, RunWhen::NoSlip, note);
    }
}
