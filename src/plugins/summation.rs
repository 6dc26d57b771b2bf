//! Summation density: the first system of the density set (after the periodic images'
//! refresh), before the equation of state. Registered always, skipped unless the scene's
//! `density_scheme` is `Summation`.

use bevy_ecs::prelude::*;
use std::marker::PhantomData;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StageSystems;
use crate::numerics::kernels::Kernel;
use crate::plugins::api::{Placement, SphPlugin, add_system_at};
use crate::systems::summation::summation_density;

/// ρ_a = Σ_b m_b W_ab with kernel `K`, each stage.
pub struct SummationPlugin<K: Kernel>(PhantomData<K>);

impl<K: Kernel> Default for SummationPlugin<K> {
    fn default() -> Self {
        SummationPlugin(PhantomData)
    }
}

impl<K: Kernel> SphPlugin for SummationPlugin<K> {
    fn name(&self) -> &'static str {
        "summation"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        let note = "fluid ρ = Σ m W from the positions, in place of its continuity update (walls keep theirs)";
        let (set, first) = (StageSystems::Density, Placement::First);
        add_system_at(
            world,
            set,
            first,
            summation_density::<K>,
            RunWhen::Summation,
            note,
        );
    }
}
