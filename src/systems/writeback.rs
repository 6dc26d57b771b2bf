//! Writeback: scatter the solver arrays back into the components.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::ecs::components::*;
use crate::ecs::health::Health;
use crate::ecs::resources::ComponentSync;
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};

/// The components the writeback sets.
pub type WritebackQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static mut Position,
        &'static mut Velocity,
        &'static mut Density,
        &'static mut Pressure,
        &'static mut FreeSurface,
    ),
>;

/// Copies the integrated state back to the components; under [`ComponentSync::lazy`] only when
/// the step dropped particles (the next gather must see who is left), else it marks the
/// components behind.
pub fn writeback(
    arrays: Res<SolverArrays>,
    health: Res<Health>,
    sync: Option<ResMut<ComponentSync>>,
    q: WritebackQuery,
) {
    // A world built by hand may have no sync resource: it then writes back every step.
    let Some(mut sync) = sync else {
        return write_components(&arrays, q);
    };
    if sync.lazy && health.dropped_last_step.is_empty() {
        sync.behind = true;
        return;
    }
    write_components(&arrays, q);
    sync.behind = false;
}

/// The writeback whatever the sync mode: for outputs and checkpoints of a lazy run.
pub fn force_writeback(
    arrays: Res<SolverArrays>,
    sync: Option<ResMut<ComponentSync>>,
    q: WritebackQuery,
) {
    write_components(&arrays, q);
    if let Some(mut sync) = sync {
        sync.behind = false;
    }
}

/// Copies the integrated state of every particle back to its components, table by table and in
/// parallel over each table's rows (bevy's contiguous access: the rows of a table are slices).
fn write_components(a: &SolverArrays, mut q: WritebackQuery) {
    let tables = q
        .contiguous_iter_mut()
        .expect("the particle components are table-stored (components.rs), so the query is dense");
    for (entities, mut x, mut v, mut rho, mut p, mut fs) in tables {
        // Taking the slices marks the table's rows changed, as writing each row would.
        let rows = x
            .par_iter_mut()
            .zip(v.par_iter_mut())
            .zip(rho.par_iter_mut())
            .zip(p.par_iter_mut())
            .zip(fs.par_iter_mut());
        entities
            .par_iter()
            .zip(rows)
            .with_min_len(PAR_MIN_LEN)
            .for_each(|(&e, ((((x, v), rho), p), fs))| {
                if let Some(i) = slot(a, e) {
                    (x.0, v.0, rho.0, p.0, fs.0) =
                        (a.pos[i], a.vel[i], a.rho[i], a.p[i], a.free_surface[i]);
                }
            });
    }
}

/// The slot of entity `e`, unless it was spawned after the gather (nothing computed for it yet).
#[inline(always)]
fn slot(a: &SolverArrays, e: Entity) -> Option<usize> {
    let s = *a.slot_of.get(e.index_u32() as usize)? as usize;
    (s != u32::MAX as usize && a.entity[s] == e).then_some(s)
}
