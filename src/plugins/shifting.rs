//! Particle regularisation: the geometric free-surface detection, the δ+-SPH shift and the
//! transport velocity, once per step at the end of the `Neighbours` set (after the rebuild, the
//! periodic images and Δt), so they see the gathered state with valid neighbour lists and every
//! stage sees the moved one. All are registered for every scene and skipped by their run
//! conditions when off.

use bevy_ecs::prelude::*;
use std::marker::PhantomData;

use crate::ecs::plan::RunWhen;
use crate::ecs::resources::{RegularisationChoice, SimParams};
use crate::ecs::sets::{StageSystems, StepSystems};
use crate::numerics::kernels::Kernel;
use crate::numerics::shifting::ShiftLaw;
use crate::numerics::solver_arrays::SolverArrays;
use crate::numerics::transport::{TransportLaw, TransportStress};
use crate::plugins::api::{SphPlugin, add_system};
use crate::scene::{Shifting, SurfaceDetection};
use crate::systems::interactions::PairTerms;
use crate::systems::pair_pass::pair_pass;
use crate::systems::shifting::shift_particles;
use crate::systems::surface_geometry::{SurfaceGeometry, detect_surface_geometry};
use crate::systems::transport::transport_velocity;

/// Surface detection and particle shifting with kernel `K`, as the scene chose.
pub struct ShiftingPlugin<K: Kernel>(PhantomData<K>);

impl<K: Kernel> Default for ShiftingPlugin<K> {
    fn default() -> Self {
        ShiftingPlugin(PhantomData)
    }
}

impl<K: Kernel> SphPlugin for ShiftingPlugin<K> {
    fn name(&self) -> &'static str {
        "shifting"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        let choice = world
            .get_resource::<RegularisationChoice>()
            .copied()
            .unwrap_or_default();
        let params = world.resource::<SimParams>().clone();
        if choice.surface == SurfaceDetection::Geometric {
            world.insert_resource(SurfaceGeometry::default());
        }
        let set = StepSystems::Neighbours;
        let note = "Marrone et al. 2010: λ of the renormalisation matrix, normals; p untouched";
        let detect = detect_surface_geometry::<K>;
        add_system(world, set, detect, RunWhen::SurfaceGeometry, note);
        let mut note = String::from("δ+-SPH (Sun et al. 2017)");
        if let Shifting::DeltaPlus(o) = choice.shifting {
            let law = ShiftLaw::new(&o, params.h, K::new(params.h).w(params.spacing));
            // The shift moves particles after the lists were checked: keep room for it (twice,
            // with the velocity correction, for the predictor's drift at the corrected speed).
            let room = if o.velocity_correction { 2.0 } else { 1.0 };
            world.resource_mut::<SolverArrays>().move_allowance = room * law.max_shift;
            note = match o.coefficient {
                Some(c) => format!("{note}, C = {c}"),
                None => format!("{note}, C = 4 u_max Δt / h"),
            };
            if choice.surface == SurfaceDetection::Geometric {
                note += ", tangential near the surface";
            }
            world.insert_resource(law);
        }
        add_system(world, set, shift_particles::<K>, RunWhen::Shifting, note);
        transport_systems::<K>(world, choice.shifting, &params);
    }
}

/// The transport-velocity pass (always registered, skipped unless chosen) and, only when the
/// scene chose it with its stress term, the stress term's pair pass.
fn transport_systems<K: Kernel>(world: &mut World, shifting: Shifting, params: &SimParams) {
    let mut note = String::from("Adami, Hu & Adams 2013: δu from a background pressure");
    let mut stress = false;
    if let Shifting::TransportVelocity(o) = shifting {
        stress = o.stress;
        let law = TransportLaw::new(&o, params);
        world.resource_mut::<SolverArrays>().move_allowance = law.max_shift;
        note = format!("{note}, p_b = {:.4e} Pa", law.background_pressure);
        world.insert_resource(law);
    }
    let (set, when) = (StepSystems::Neighbours, RunWhen::TransportVelocity);
    add_system(world, set, transport_velocity::<K>, when, note);
    if stress {
        // The stress term walks the pairs again after the interaction loop, in each stage; it
        // reads the δu the pass fills, so it exists only beside a law.
        world.insert_resource(PairTerms(TransportStress));
        let pass = pair_pass::<K, TransportStress>;
        let note = "∇·(ρ u ⊗ δu)/ρ, a pair pass of its own";
        add_system(world, StageSystems::Momentum, pass, when, note);
    }
}
