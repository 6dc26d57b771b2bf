//! The damped settling phase of a still-water start (the scene's `settling`).

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StageSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::settling;

/// Damps the fluid's velocities after each step of the settling phase; skipped (visibly, in the
/// plan) when the scene has none. A plugin of its own, so a program that replaces the
/// integrator keeps it.
pub struct SettlingPlugin;

impl SphPlugin for SettlingPlugin {
    fn name(&self) -> &'static str {
        "settling"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        // Built after the integrator, in its set: it damps the step's end state.
        let note = "damps the fluid's velocities during the settling phase";
        add_system(
            world,
            StageSystems::Integrate,
            settling::damp_settling,
            RunWhen::Settling,
            note,
        );
    }
}
