//! The two schedules with their chained sets, built before any plugin adds a system.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{LogLevel, ScheduleBuildSettings, ScheduleLabel};

use crate::ecs::plan::Plan;
use crate::ecs::sets::{STAGE_SETS, STEP_SETS, SphStage, SphStep};

/// Two unordered systems touching the same data are an error, and systems run on one thread
/// (parallelism lives inside them, on rayon).
fn strict(schedule: &mut Schedule) {
    schedule.set_build_settings(ScheduleBuildSettings {
        ambiguity_detection: LogLevel::Error,
        ..Default::default()
    });
    schedule.set_executor(bevy_ecs::schedule::SingleThreadedExecutor::new());
}

/// Adds [`SphStep`] and [`SphStage`] with their sets chained in order, and an empty plan.
pub fn create_schedules(world: &mut World) {
    let mut step = Schedule::new(SphStep);
    strict(&mut step);
    for pair in STEP_SETS.windows(2) {
        step.configure_sets(pair[0].before(pair[1]));
    }
    let mut stage = Schedule::new(SphStage);
    strict(&mut stage);
    for pair in STAGE_SETS.windows(2) {
        stage.configure_sets(pair[0].before(pair[1]));
    }
    world.add_schedule(step);
    world.add_schedule(stage);
    world.insert_resource(Plan::default());
}

/// The systems of a schedule in the order they execute, by short name; builds the schedule,
/// so an ambiguity between two unordered systems is returned as an error here.
pub fn system_order(world: &mut World, label: impl ScheduleLabel) -> Result<Vec<String>, String> {
    world.schedule_scope(label, |world, schedule| {
        if let Err(e) = schedule.initialize(world) {
            return Err(e.to_string(schedule.graph(), world));
        }
        let systems = schedule.systems().map_err(|e| e.to_string())?;
        Ok(systems
            .map(|(_, s)| s.name().shortname().to_string())
            .collect())
    })
}
