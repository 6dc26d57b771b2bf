//! The kernel-correction pass, first in the momentum set so the pair pass reads this step's
//! matrices.

use bevy_ecs::prelude::*;
use std::marker::PhantomData;

use crate::ecs::plan::RunWhen;
use crate::ecs::sets::StageSystems;
use crate::numerics::kernels::Kernel;
use crate::plugins::api::{Placement, SphPlugin, add_system_at};
use crate::systems::kernel_correction::kernel_correction;

/// Renormalisation matrices L = M⁻¹ of the fluid, with kernel `K`.
pub struct KernelCorrectionPlugin<K: Kernel>(PhantomData<K>);

impl<K: Kernel> Default for KernelCorrectionPlugin<K> {
    fn default() -> Self {
        KernelCorrectionPlugin(PhantomData)
    }
}

impl<K: Kernel> SphPlugin for KernelCorrectionPlugin<K> {
    fn name(&self) -> &'static str {
        "kernel correction"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        add_system_at(
            world,
            StageSystems::Momentum,
            Placement::First,
            kernel_correction::<K>,
            RunWhen::KernelCorrection,
            "L = (Σ V_b ∇W ⊗ r_ba)⁻¹ for the renormalised ∇W",
        );
    }
}
