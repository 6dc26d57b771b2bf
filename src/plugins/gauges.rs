//! Gauge sampling after the writeback. Builds nothing for a scene without gauges or obstacles.

use bevy_ecs::prelude::*;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StepSystems;
use crate::plugins::api::{SphPlugin, add_system};
use crate::systems::gauges::{GaugeLog, sample_gauges};

/// Samples the scene's gauges and obstacle loads into `gauges.csv`.
pub struct GaugesPlugin;

impl SphPlugin for GaugesPlugin {
    fn name(&self) -> &'static str {
        "gauges"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        if !world.contains_resource::<GaugeLog>() {
            return;
        }
        add_system(
            world,
            StepSystems::Last,
            sample_gauges,
            RunWhen::Always,
            "gauges.csv",
        );
    }
}
