//! Free-surface detection, eqs. (19, 20): fluid with ρ < β ρ0 gets the ambient pressure.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::ecs::resources::SimParams;
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};

/// Flags free-surface fluid particles and sets their pressure to 0 (gauge).
pub fn free_surface_stage(arrays: &mut SolverArrays, params: &SimParams) {
    let threshold = params.beta * params.rho0;
    let SolverArrays {
        kind,
        rho,
        p,
        free_surface,
        ..
    } = arrays;
    let (kind, rho) = (&kind[..], &rho[..]);
    free_surface
        .par_iter_mut()
        .zip(p.par_iter_mut())
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(i, (flag, p))| {
            *flag = kind[i] == Kind::Fluid && rho[i] < threshold;
            if *flag {
                *p = 0.0;
            }
        });
}

/// System wrapper of [`free_surface_stage`].
pub fn detect_free_surface(mut arrays: ResMut<SolverArrays>, params: Res<SimParams>) {
    free_surface_stage(&mut arrays, &params);
}
