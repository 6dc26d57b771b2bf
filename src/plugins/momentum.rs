//! The momentum set: the one-pass interaction loop (dρ/dt and du/dt), monomorphised for the
//! scene's kernel, its δ-SPH diffusion and viscous terms and a program's own pair terms.

use bevy_ecs::prelude::*;
use std::marker::PhantomData;

use crate::ecs::plan::RunWhen;
use crate::ecs::resources::{Features, PhysicsChoice, SimParams};
use crate::ecs::sets::StageSystems;
use crate::numerics::corrected::CorrectedGradient;
use crate::numerics::diffusion::{DiffusionTerm as _, Fourtakas, MolteniColagrossi};
use crate::numerics::kernel_correction::{Lattice, Plain, Renormalised};
use crate::numerics::kernels::Kernel;
use crate::numerics::lattice_gradient::LatticeGradient;
use crate::numerics::pair_term::{PairTerm, term_names};
use crate::numerics::riemann::Riemann;
use crate::numerics::viscosity::{Artificial, Morris, PaperLaminar, ViscousTerm as _};
use crate::numerics::wall_viscosity::MorrisWalls;
use crate::plugins::api::{SphPlugin, add_system};
use crate::scene::{Diffusion, KernelGradient, PressureTerm, ViscousModel};
use crate::systems::interactions::{PairTerms, interactions};

/// The pair pass with kernel `K`, the scene's built-in terms, then the extra terms `X`.
pub struct MomentumPlugin<K: Kernel, X: PairTerm> {
    extra: X,
    kernel: PhantomData<K>,
}

impl<K: Kernel, X: PairTerm> MomentumPlugin<K, X> {
    /// The pair pass with `extra` added after the built-in terms.
    pub fn new(extra: X) -> Self {
        MomentumPlugin {
            extra,
            kernel: PhantomData,
        }
    }

    /// Registers the pass with the diffusion term `d` (or none) and the scene's viscous term
    /// (none when μ = 0 or α = 0), then the continuity and pressure terms `P` chooses.
    fn with_diffusion<D: PairTerm, P: PressureChoice>(&self, world: &mut World, d: D) {
        let choice = *world.resource::<PhysicsChoice>();
        let params = world.resource::<SimParams>().clone();
        let p = &params;
        match choice.viscous {
            _ if !world.resource::<Features>().viscosity => P::register(self, world, (d, ())),
            ViscousModel::Laminar => P::register(self, world, (d, PaperLaminar::new(p))),
            ViscousModel::Morris => P::register(self, world, (d, Morris::new(p))),
            ViscousModel::Artificial(_) => P::register(self, world, (d, Artificial::new(p))),
            ViscousModel::MorrisWalls(b) => {
                P::register(self, world, (d, MorrisWalls::new::<K>(p, b)))
            }
        }
    }

    /// Inserts the terms and adds the pass to the Momentum set.
    fn register_terms<B: PairTerm>(&self, world: &mut World, builtin: B) {
        let mut extra = self.extra.clone();
        extra.init(world.resource::<SimParams>());
        let terms = (builtin, extra);
        let base = if B::BASE {
            "continuity + pressure + "
        } else {
            ""
        };
        let note = format!("{} kernel; {base}{}", K::NAME, term_names(&terms));
        world.insert_resource(PairTerms(terms));
        let sys = interactions::<K, (B, X)>;
        add_system(world, StageSystems::Momentum, sys, RunWhen::Always, note);
    }
}

impl<K: Kernel, X: PairTerm> SphPlugin for MomentumPlugin<K, X> {
    fn name(&self) -> &'static str {
        "momentum"
    }
    fn array_level(&self) -> bool {
        true
    }
    fn build(&self, world: &mut World) {
        let params = world.resource::<SimParams>().clone();
        let p = &params;
        let choice = *world.resource::<PhysicsChoice>();
        if choice.pressure == PressureTerm::Riemann {
            // The scene check refuses δ-SPH beside the Riemann terms: no diffusion variants for
            // them, which keeps the loop's instantiations (and compile time) down.
            return self.with_diffusion::<_, RiemannTerms>(world, ());
        }
        match choice.diffusion {
            Diffusion::Off => self.with_diffusion::<_, StandardTerms>(world, ()),
            Diffusion::MolteniColagrossi(_) => {
                self.with_diffusion::<_, StandardTerms>(world, MolteniColagrossi::new(p))
            }
            Diffusion::Fourtakas(_) => {
                self.with_diffusion::<_, StandardTerms>(world, Fourtakas::new(p))
            }
        }
    }
}

/// The continuity and pressure terms a scene's `pressure_term` chooses, put in front of the
/// diffusion and viscous terms `rest`.
trait PressureChoice {
    /// Registers the pass for the scene's kernel-gradient choice.
    fn register<K: Kernel, X: PairTerm, B: PairTerm>(
        plugin: &MomentumPlugin<K, X>,
        world: &mut World,
        rest: B,
    );
}

/// The loop's own continuity and pressure terms (eqs. 10, 11).
struct StandardTerms;

impl PressureChoice for StandardTerms {
    fn register<K: Kernel, X: PairTerm, B: PairTerm>(
        plugin: &MomentumPlugin<K, X>,
        world: &mut World,
        rest: B,
    ) {
        let p = world.resource::<SimParams>().clone();
        match world.resource::<PhysicsChoice>().gradient {
            KernelGradient::Plain => plugin.register_terms(world, rest),
            KernelGradient::LatticeNormalised => {
                plugin.register_terms(world, (rest, LatticeGradient::new::<K>(&p)))
            }
            KernelGradient::Renormalised => plugin.register_terms(world, (CorrectedGradient, rest)),
        }
    }
}

/// Zhang, Hu & Adams's Riemann terms in place of the loop's own.
struct RiemannTerms;

impl PressureChoice for RiemannTerms {
    fn register<K: Kernel, X: PairTerm, B: PairTerm>(
        plugin: &MomentumPlugin<K, X>,
        world: &mut World,
        rest: B,
    ) {
        let p = world.resource::<SimParams>().clone();
        match world.resource::<PhysicsChoice>().gradient {
            KernelGradient::Plain => {
                plugin.register_terms(world, (Riemann::<Plain>::new::<K>(&p), rest))
            }
            KernelGradient::LatticeNormalised => {
                plugin.register_terms(world, (Riemann::<Lattice>::new::<K>(&p), rest))
            }
            KernelGradient::Renormalised => {
                plugin.register_terms(world, (Riemann::<Renormalised>::new::<K>(&p), rest))
            }
        }
    }
}
