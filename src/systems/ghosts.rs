//! Ghost mirroring: each ghost copies density and pressure from its wall particle.

use bevy_ecs::prelude::*;

use crate::numerics::solver_arrays::SolverArrays;

/// Copies ρ and p from each ghost's wall particle (the one along the wall normal; in a corner
/// block, the corner particle).
pub fn mirror_ghosts_stage(arrays: &mut SolverArrays) {
    let a = arrays;
    for &(g, w) in &a.ghosts {
        a.rho[g as usize] = a.rho[w as usize];
        a.p[g as usize] = a.p[w as usize];
    }
}

/// System wrapper of [`mirror_ghosts_stage`].
pub fn mirror_ghosts(mut arrays: ResMut<SolverArrays>) {
    mirror_ghosts_stage(&mut arrays);
}
