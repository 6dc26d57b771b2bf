//! The step's stage loop: runs the stage schedule once per integrator stage, telling each run
//! which force evaluation it computes.

use bevy_ecs::prelude::*;

use crate::ecs::resources::{ForceEval, Integrator, SimClock, Stage, TimeStep};
use crate::ecs::sets::SphStage;

/// Exclusive system: runs [`SphStage`] once per stage of the integrator, with [`Stage`] and
/// [`ForceEval`] set for it.
pub fn run_stages(world: &mut World) {
    let integrator = *world.resource::<Integrator>();
    for &stage in integrator.stages() {
        let clock = *world.resource::<SimClock>();
        let dt = world.resource::<TimeStep>().dt;
        let time = match stage {
            Stage::Predictor | Stage::Full => clock.time,
            // The corrector evaluates the mid-step state of the predictor.
            Stage::Corrector => clock.time + 0.5 * dt,
        };
        *world.resource_mut::<Stage>() = stage;
        world.insert_resource(ForceEval {
            stage,
            time,
            dt,
            step: clock.step,
        });
        world.run_schedule(SphStage);
    }
}
