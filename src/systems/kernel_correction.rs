//! The kernel-correction pass: the renormalisation matrix L_a of every fluid particle from the
//! current positions and densities, before the pair pass reads it. Periodic images copy their
//! source's matrix, since their own neighbourhoods are cut at the edge of the image band.

use bevy_ecs::prelude::*;
use glam::DMat2;
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::ecs::resources::SimParams;
use crate::numerics::kernel_correction::{correction_from_moment, moment_term};
use crate::numerics::kernels::Kernel;
use crate::numerics::moments::lattice_first_moment;
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};
use crate::systems::periodic::PeriodicBox;

/// M_a = Σ_b V_b ∇_a W_ab ⊗ (r_b − r_a) over every neighbour of `a` (walls and ghosts too: they
/// fill the support the way the pair pass sees it).
pub fn first_moment<K: Kernel>(arrays: &SolverArrays, kernel: &K, a: usize) -> DMat2 {
    let mut m = DMat2::ZERO;
    arrays.for_each_neighbour(a, kernel.support(), |b, rab, r| {
        let vol = arrays.mass[b] / arrays.rho[b];
        m += moment_term(vol, kernel.grad(rab, r), rab);
    });
    m
}

/// Fills `arrays.kgc`: L = M⁻¹ (blended to I at a truncated support) on fluid, I elsewhere.
pub fn kernel_correction_stage<K: Kernel>(
    arrays: &mut SolverArrays,
    params: &SimParams,
    periodic: Option<&PeriodicBox>,
) {
    let kernel = K::new(params.h);
    let det_full = lattice_first_moment::<K>(params.spacing, params.h).determinant();
    let mut kgc = std::mem::take(&mut arrays.kgc);
    kgc.resize(arrays.len(), DMat2::IDENTITY);
    let a = &*arrays;
    kgc.par_iter_mut()
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(i, l)| {
            *l = match a.kind[i] {
                Kind::Fluid => correction_from_moment(first_moment(a, &kernel, i), det_full),
                Kind::Wall | Kind::Ghost => DMat2::IDENTITY,
            };
        });
    for &(img, src, _) in periodic.map_or(&[][..], |p| &p.images[..]) {
        kgc[img as usize] = kgc[src as usize];
    }
    arrays.kgc = kgc;
}

/// System: the kernel-correction pass with kernel `K`.
pub fn kernel_correction<K: Kernel>(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
    periodic: Option<Res<PeriodicBox>>,
) {
    kernel_correction_stage::<K>(&mut arrays, &params, periodic.as_deref());
}
