//! The density set: pressure from the equation of state.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StageSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::density;

/// The Tait EOS; dρ/dt is summed with the accelerations in the momentum set's pair pass.
pub struct DensityPlugin;

impl SphPlugin for DensityPlugin {
    fn name(&self) -> &'static str {
        "density"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        let note = "Tait EOS, eq. 12; dρ/dt is summed in the Momentum set";
        add_system(
            world,
            StageSystems::Density,
            density::equation_of_state,
            RunWhen::Always,
            note,
        );
    }
}
