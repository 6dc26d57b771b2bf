//! The pair pass of the built-in schedule: dρ/dt (continuity, eq. 10, with the scene's density
//! diffusion) and du/dt (momentum, eq. 11: pressure, viscosity, gravity) in one walk over the
//! neighbour pairs, so the walk, |r_ab| and ∇W are computed once per pair instead of twice.
//!
//! By default ([`PairSums::Once`]) each pair is visited once for both particles
//! (`half_pairs.rs`). Row by row ([`PairSums::PerRow`], and whenever the lists are not valid) the
//! loop adds continuity and pressure, then the scene's [`PairTerm`]s in order (its δ-SPH
//! diffusion, its viscosity, a user's terms): with the built-in terms the sums are those of the
//! density system followed by the momentum system, term by term and in the same order, so the
//! results agree bit for bit (tests/suite/systems.rs checks it). Nothing
//! between the two stages may change what dρ/dt reads: the built-in Ghosts and FreeSurface
//! systems (`mirror_ghosts`, `wall_pressure`, `no_slip_walls`, `refresh_image_walls`,
//! `detect_free_surface`) only touch ghost and wall density and pressure, the walls' no-slip
//! velocity and the pressure of free-surface particles, which the continuity sum does not read
//! (diffusion is between fluid particles).

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::ecs::resources::SimParams;
use crate::numerics::diffusion::NoDiffusion;
use crate::numerics::kernels::Kernel;
use crate::numerics::pair_term::{PairSource, PairTerm};
use crate::numerics::solver_arrays::{PAR_MIN_LEN, PairSums, SolverArrays};
use crate::systems::density::{continuity_rate, fill_volumes};
use crate::systems::half_pairs::half_rates;
use crate::systems::momentum::{fill_pressure_factors, no_slip_ready};

/// The pair terms of a scene's interaction loop, built once.
#[derive(Resource, Clone, Debug, Default)]
pub struct PairTerms<T: PairTerm>(pub T);

/// (dρ/dt, du/dt) of one fluid particle.
#[inline(always)]
pub(crate) fn fluid_rates<K: Kernel, T: PairTerm, const NO_SLIP: bool>(
    a: &SolverArrays,
    kernel: &K,
    terms: &T,
    gravity: DVec2,
    i: usize,
) -> (f64, DVec2) {
    // Slices of one length, so the compiler checks each neighbour index once, not per array.
    let n = a.pos.len();
    let (vel, mass, p_rho2) = (&a.vel[..n], &a.mass[..n], &a.p_rho2[..n]);
    let (ua, pa) = (vel[i], p_rho2[i]);
    let mut drho = 0.0;
    let mut acc = DVec2::ZERO;
    let src = PairSource::<NO_SLIP>::new(a);
    a.for_each_neighbour(i, kernel.support(), |b, rab, r| {
        let grad = kernel.grad(rab, r);
        let (m_b, ub) = (mass[b], vel[b]);
        if T::BASE {
            drho += m_b * (ua - ub).dot(grad);
            acc -= grad * (m_b * (pa + p_rho2[b]));
        }
        let pair = src.pair((i, b), rab, r, grad, ua - ub);
        terms.add(&pair, &mut drho, &mut acc);
    });
    (drho, acc + gravity)
}

/// dρ/dt of every fluid and wall particle and du/dt of every fluid particle (0 for the rest).
pub fn interactions_stage<K: Kernel, T: PairTerm>(
    arrays: &mut SolverArrays,
    params: &SimParams,
    terms: &T,
) {
    fill_volumes(arrays);
    fill_pressure_factors(arrays);
    if no_slip_ready(arrays, params) {
        rates::<K, T, true>(arrays, params, terms);
    } else {
        rates::<K, T, false>(arrays, params, terms);
    }
}

/// The pass, for one choice of wall shear.
fn rates<K: Kernel, T: PairTerm, const NO_SLIP: bool>(
    arrays: &mut SolverArrays,
    params: &SimParams,
    terms: &T,
) {
    let kernel = K::new(params.h);
    let mut drho = std::mem::take(&mut arrays.drho);
    let mut acc = std::mem::take(&mut arrays.acc);
    let a = &*arrays;
    let once = a.pair_sums == PairSums::Once;
    if let Some(span) = a.half_pair_span(kernel.support()).filter(|_| once) {
        half_rates::<K, T, NO_SLIP>(a, &kernel, terms, params.gravity, span, &mut drho, &mut acc);
        arrays.drho = drho;
        arrays.acc = acc;
        return;
    }
    drho.par_iter_mut()
        .zip(acc.par_iter_mut())
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(i, (d, u))| {
            (*d, *u) = match a.kind[i] {
                Kind::Fluid => fluid_rates::<K, T, NO_SLIP>(a, &kernel, terms, params.gravity, i),
                // Diffusion acts between fluid particles only.
                Kind::Wall => (continuity_rate(a, &kernel, &NoDiffusion, i), DVec2::ZERO),
                Kind::Ghost => (0.0, DVec2::ZERO),
            };
        });
    arrays.drho = drho;
    arrays.acc = acc;
}

/// System: the pair pass with kernel `K` and the pair terms `T`.
pub fn interactions<K: Kernel, T: PairTerm>(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
    terms: Res<PairTerms<T>>,
) {
    interactions_stage::<K, T>(&mut arrays, &params, &terms.0);
}
