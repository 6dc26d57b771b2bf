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
    /// (none when μ = 0 or α = 0).
    fn with_diffusion<D: PairTerm>(&self, world: &mut World, d: D, params: &SimParams) {
        let choice = *world.resource::<PhysicsChoice>();
        match choice.viscous {
            _ if !world.resource::<Features>().viscosity => self.register(world, (d, ())),
            ViscousModel::Laminar => self.register(world, (d, PaperLaminar::new(params))),
            ViscousModel::Morris => self.register(world, (d, Morris::new(params))),
            ViscousModel::Artificial(_) => self.register(world, (d, Artificial::new(params))),
            ViscousModel::MorrisWalls(b) => {
                self.register(world, (d, MorrisWalls::new::<K>(params, b)))
            }
        }
    }

    /// Puts the scene's continuity and pressure terms in front of `rest` (none for the loop's
    /// own standard terms).
    fn register<B: PairTerm>(&self, world: &mut World, rest: B) {
        let choice = *world.resource::<PhysicsChoice>();
        let p = world.resource::<SimParams>().clone();
        use KernelGradient as G;
        match (choice.pressure, choice.gradient) {
            (PressureTerm::Standard, G::Plain) => self.register_terms(world, rest),
            (PressureTerm::Standard, G::LatticeNormalised) => {
                self.register_terms(world, (rest, LatticeGradient::new::<K>(&p)))
            }
            (PressureTerm::Standard, G::Renormalised) => {
                self.register_terms(world, (CorrectedGradient, rest))
            }
            (PressureTerm::Riemann, G::Plain) => {
                self.register_terms(world, (Riemann::<Plain>::new::<K>(&p), rest))
            }
            (PressureTerm::Riemann, G::LatticeNormalised) => {
                self.register_terms(world, (Riemann::<Lattice>::new::<K>(&p), rest))
            }
            (PressureTerm::Riemann, G::Renormalised) => {
                self.register_terms(world, (Riemann::<Renormalised>::new::<K>(&p), rest))
            }
        }
    }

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
    fn build(&self, world: &mut World) {
        let params = world.resource::<SimParams>().clone();
        let p = &params;
        match world.resource::<PhysicsChoice>().diffusion {
            Diffusion::Off => self.with_diffusion(world, (), p),
            Diffusion::MolteniColagrossi(_) => {
                self.with_diffusion(world, MolteniColagrossi::new(p), p)
            }
            Diffusion::Fourtakas(_) => self.with_diffusion(world, Fourtakas::new(p), p),
        }
    }
}
