//! The writeback of the solver arrays to the components.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StepSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::writeback;

/// Scatters the integrated state back to the components (skipped after a failed check, so the
/// components keep the last good state).
pub struct WritebackPlugin;

impl SphPlugin for WritebackPlugin {
    fn name(&self) -> &'static str {
        "writeback"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        add_system(
            world,
            StepSystems::Writeback,
            writeback::writeback,
            RunWhen::Healthy,
            "",
        );
    }
}
