//! Density stage: pressure from the Tait EOS and the continuity equation (10).

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::components::Kind;
use crate::eos::Tait;
use crate::kernels::Kernel;
use crate::resources::SimParams;
use crate::solver_arrays::{PAR_MIN_LEN, SolverArrays};

/// dρ_a/dt = Σ_b m_b (u_a − u_b)·∇_a W_ab for one particle (fluid or wall).
#[inline(always)]
pub fn continuity_rate<K: Kernel>(arrays: &SolverArrays, kernel: &K, a: usize) -> f64 {
    let ua = arrays.vel[a];
    let mut sum = 0.0;
    arrays.for_each_neighbour(a, kernel.support(), |b, rab, r| {
        sum += arrays.mass[b] * (ua - arrays.vel[b]).dot(kernel.grad(rab, r));
    });
    sum
}

/// Sets p = EOS(ρ) on fluid and wall particles and dρ/dt on them; ghosts are left to the mirror.
pub fn density_stage<K: Kernel>(arrays: &mut SolverArrays, params: &SimParams) {
    let kernel = K::new(params.h);
    let eos = Tait {
        rho0: params.rho0,
        b: params.tait_b,
        gamma: params.gamma,
    };
    let mut drho = std::mem::take(&mut arrays.drho);
    let mut p = std::mem::take(&mut arrays.p);
    let a = &*arrays;
    drho.par_iter_mut()
        .zip(p.par_iter_mut())
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(i, (d, p))| {
            if a.kind[i] != Kind::Ghost {
                *d = continuity_rate(a, &kernel, i);
                *p = eos.pressure(a.rho[i]);
            } else {
                *d = 0.0;
            }
        });
    arrays.drho = drho;
    arrays.p = p;
}

/// System: the density stage with kernel `K`.
pub fn density<K: Kernel>(mut arrays: ResMut<SolverArrays>, params: Res<SimParams>) {
    density_stage::<K>(&mut arrays, &params);
}
