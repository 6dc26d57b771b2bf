//! Free-surface detection, eqs. (19, 20): fluid with ρ < β ρ0 gets the ambient pressure.

use bevy_ecs::prelude::*;

use crate::components::Kind;
use crate::resources::SimParams;
use crate::solver_arrays::SolverArrays;

/// Flags free-surface fluid particles and sets their pressure to 0 (gauge).
pub fn free_surface_stage(arrays: &mut SolverArrays, params: &SimParams) {
    let threshold = params.beta * params.rho0;
    let a = arrays;
    for i in 0..a.len() {
        let fs = a.kind[i] == Kind::Fluid && a.rho[i] < threshold;
        a.free_surface[i] = fs;
        if fs {
            a.p[i] = 0.0;
        }
    }
}

/// System wrapper of [`free_surface_stage`].
pub fn detect_free_surface(mut arrays: ResMut<SolverArrays>, params: Res<SimParams>) {
    free_surface_stage(&mut arrays, &params);
}
