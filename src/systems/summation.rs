//! Summation density: ρ_a = Σ_b m_b W_ab (a included) of every real fluid particle from the
//! current positions, at the start of each stage before the equation of state, so the density
//! follows the particles wherever a shift or the transport velocity moved them. The
//! integrator's continuity update is overwritten by it at the next stage. Walls keep their
//! integrated density; periodic images copy their source's.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::ecs::resources::SimParams;
use crate::numerics::kernels::Kernel;
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};
use crate::systems::periodic::PeriodicBox;

/// Σ_b m_b W_ab of slot `i`.
pub fn summed_density<K: Kernel>(a: &SolverArrays, kernel: &K, i: usize) -> f64 {
    let mut rho = 0.0;
    a.for_each_neighbour(i, kernel.support(), |b, _, r| {
        rho += a.mass[b] * kernel.w(r)
    });
    rho
}

/// Sets ρ of every real fluid particle to its sum (images copy their source).
pub fn summation_stage<K: Kernel>(
    arrays: &mut SolverArrays,
    h: f64,
    images: &[(u32, u32, glam::DVec2)],
) {
    let kernel = K::new(h);
    let a = &*arrays;
    let rho: Vec<f64> = (0..a.len())
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|i| match a.is_real_fluid(i) {
            true => summed_density(a, &kernel, i),
            false => a.rho[i],
        })
        .collect();
    arrays.rho = rho;
    for &(img, src, _) in images {
        arrays.rho[img as usize] = arrays.rho[src as usize];
    }
}

/// System: summation density with kernel `K`.
pub fn summation_density<K: Kernel>(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
    pb: Option<Res<PeriodicBox>>,
) {
    let images = pb.as_ref().map_or(&[][..], |p| &p.images[..]);
    summation_stage::<K>(&mut arrays, params.h, images);
}
