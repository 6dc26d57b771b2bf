//! The plugin API: how built-in physics and a user's crate add systems, resources and plan
//! entries to a simulation. bevy_app is not a dependency; a plugin is a small trait.
//!
//! Two places to hook in:
//! - component level, in [`StepSystems::First`] (before the neighbour rebuild: move a wall,
//!   spawn fluid) or [`StepSystems::Last`] (after the writeback: gauges, logging);
//! - solver level, in the stage schedule between two [`StageSystems`] sets, on the cell-sorted
//!   [`SolverArrays`](crate::solver_arrays::SolverArrays) (add a force after `Momentum`, read
//!   pressure near a point), with `SolverArrays::for_each_neighbour` for neighbour sums.
//!
//! ```
//! use bevy_ecs::prelude::*;
//! use sph_ecs::plugin::{SphPlugin, add_stage_systems, plan};
//! use sph_ecs::schedule::{RunWhen, StageSystems};
//! use sph_ecs::solver_arrays::SolverArrays;
//!
//! /// A uniform extra acceleration on all fluid, applied after the momentum stage.
//! struct Wind(f64);
//! #[derive(Resource)]
//! struct WindSpeed(f64);
//! fn wind(mut arrays: ResMut<SolverArrays>, w: Res<WindSpeed>) {
//!     let a = &mut *arrays;
//!     for i in 0..a.len() {
//!         a.acc[i].x += w.0 * a.fluid_mask[i];
//!     }
//! }
//! impl SphPlugin for Wind {
//!     fn name(&self) -> &'static str { "wind" }
//!     fn build(&self, world: &mut World) {
//!         world.insert_resource(WindSpeed(self.0));
//!         add_stage_systems(world, wind.after(StageSystems::Momentum).before(StageSystems::Integrate));
//!         plan(world).push("stage", StageSystems::Momentum, "wind (user)", RunWhen::Always);
//!     }
//! }
//! ```
//!
//! [`StepSystems::First`]: crate::schedule::StepSystems::First
//! [`StepSystems::Last`]: crate::schedule::StepSystems::Last
//! [`StageSystems`]: crate::schedule::StageSystems

use bevy_ecs::prelude::*;
use bevy_ecs::system::ScheduleSystem;
use std::collections::BTreeSet;

use crate::schedule::{Plan, SphStage, SphStep};

/// Adds systems, components and resources to a simulation's world and schedules.
pub trait SphPlugin {
    /// Name shown in messages.
    fn name(&self) -> &'static str;
    /// Adds the plugin's systems (with [`add_step_systems`] / [`add_stage_systems`]), resources
    /// and plan entries to the world.
    fn build(&self, world: &mut World);
}

/// The optional feature names a scene lists in `features`; run conditions test them.
#[derive(Resource, Clone, Debug, Default, PartialEq, Eq)]
pub struct SceneFeatures(pub BTreeSet<String>);

impl SceneFeatures {
    /// Whether the scene names `feature`.
    pub fn has(&self, feature: &str) -> bool {
        self.0.contains(feature)
    }
}

/// Run condition: the scene lists `name` in its `features`.
pub fn feature(name: &'static str) -> impl FnMut(Res<SceneFeatures>) -> bool + Clone {
    move |f: Res<SceneFeatures>| f.has(name)
}

/// Adds systems to the per-step schedule ([`SphStep`]), on components.
pub fn add_step_systems<M>(
    world: &mut World,
    systems: impl IntoScheduleConfigs<ScheduleSystem, M>,
) {
    world.schedule_scope(SphStep, |_, s| {
        s.add_systems(systems);
    });
}

/// Adds systems to the per-stage schedule ([`SphStage`]), on the solver arrays.
pub fn add_stage_systems<M>(
    world: &mut World,
    systems: impl IntoScheduleConfigs<ScheduleSystem, M>,
) {
    world.schedule_scope(SphStage, |_, s| {
        s.add_systems(systems);
    });
}

/// The plan, to list a plugin's systems in `--plan`.
pub fn plan(world: &mut World) -> Mut<'_, Plan> {
    world.resource_mut::<Plan>()
}
