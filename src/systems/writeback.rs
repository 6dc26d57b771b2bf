//! Writeback: scatter the solver arrays back into the components.

use bevy_ecs::prelude::*;

use crate::components::*;
use crate::solver_arrays::SolverArrays;

/// Copies the integrated state of every particle back to its components.
pub fn writeback(
    arrays: Res<SolverArrays>,
    mut q: Query<(
        Entity,
        &mut Position,
        &mut Velocity,
        &mut Density,
        &mut Pressure,
        &mut FreeSurface,
    )>,
) {
    for (e, mut x, mut v, mut rho, mut p, mut fs) in &mut q {
        let Some(&slot) = arrays.slot_of.get(e.index_u32() as usize) else {
            continue;
        };
        let i = slot as usize;
        if slot == u32::MAX || arrays.entity[i] != e {
            continue; // spawned after the gather: nothing computed for it yet
        }
        x.0 = arrays.pos[i];
        v.0 = arrays.vel[i];
        rho.0 = arrays.rho[i];
        p.0 = arrays.p[i];
        fs.0 = arrays.free_surface[i];
    }
}
