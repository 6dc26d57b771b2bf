//! The time integrator the scene chose.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::resources::Integrator;
use crate::ecs::sets::StageSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::integrate;

/// Symplectic predictor-corrector or Verlet, as the [`Integrator`] resource says.
pub struct IntegratorPlugin;

impl SphPlugin for IntegratorPlugin {
    fn name(&self) -> &'static str {
        "integrator"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        let set = StageSystems::Integrate;
        match *world.resource::<Integrator>() {
            Integrator::Symplectic => {
                let note = "predictor-corrector";
                add_system(world, set, integrate::symplectic, RunWhen::Always, note);
            }
            Integrator::Verlet { euler_every } => {
                let note = format!("forward Euler every {euler_every} steps");
                add_system(world, set, integrate::verlet, RunWhen::Always, note);
                world.insert_resource(integrate::VerletHistory::default());
            }
        }
    }
}
