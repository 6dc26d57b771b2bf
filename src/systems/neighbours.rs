//! Neighbour rebuild: gather the components into the cell-sorted arrays.
//!
//! While the set of particles and their storage order are unchanged, every component is copied
//! straight into the slot it had last step (no scratch rows, no sort); the arrays are re-sorted
//! and the neighbour lists rebuilt only when a particle has moved more than half the skin
//! (see [`SolverArrays::refresh_neighbours`]) or particles were spawned or despawned.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::components::*;
use crate::resources::SimParams;
use crate::solver_arrays::SolverArrays;
use crate::systems::health::{Failure, Health};

/// What the gather keeps between steps to avoid allocation and re-sorting.
#[derive(Resource, Default)]
pub struct GatherScratch {
    /// Slot of the particle at each query (storage) position.
    rank: Vec<u32>,
    /// (storage position of a ghost, its wall entity), rebuilt each step.
    ghost_src: Vec<(u32, Entity)>,
}

/// The particle data the gather reads.
pub type GatherQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static Kind,
        &'static Position,
        &'static Velocity,
        &'static Density,
        &'static Pressure,
        &'static Mass,
        &'static FreeSurface,
        Option<&'static GhostOf>,
    ),
>;

/// Copies every particle into [`SolverArrays`] and refreshes the neighbour structure for the
/// kernel support 2h.
pub fn rebuild_neighbours(
    mut arrays: ResMut<SolverArrays>,
    mut scratch: ResMut<GatherScratch>,
    mut health: ResMut<Health>,
    params: Res<SimParams>,
    q: GatherQuery,
) {
    let scratch = &mut *scratch;
    let a = &mut *arrays;
    scratch.ghost_src.clear();
    let mut same = scratch.rank.len() == a.len();
    if same {
        for (k, (e, kind, x, v, rho, p, m, fs, g)) in q.iter().enumerate() {
            let Some(&s) = scratch.rank.get(k) else {
                same = false;
                break;
            };
            let s = s as usize;
            if a.entity[s] != e {
                same = false;
                break;
            }
            a.kind[s] = *kind;
            a.fluid_mask[s] = if *kind == Kind::Fluid { 1.0 } else { 0.0 };
            a.pos[s] = x.0;
            a.vel[s] = v.0;
            a.rho[s] = rho.0;
            a.p[s] = p.0;
            a.mass[s] = m.0;
            a.free_surface[s] = fs.0;
            if let Some(g) = g {
                scratch.ghost_src.push((k as u32, g.0));
            }
        }
        same &= q.iter().len() == scratch.rank.len();
    }
    if !same {
        gather_in_storage_order(a, scratch, &q);
    }
    let n = a.len();
    a.drho.clear();
    a.drho.resize(n, 0.0);
    a.acc.clear();
    a.acc.resize(n, DVec2::ZERO);
    match a.refresh_neighbours(params.support(), params.dt, !same) {
        Err(e) => {
            health.fail(Failure::Neighbours(e.to_string()));
            return;
        }
        Ok(true) => {
            let new_slot = a.grid.slot_of_input();
            for r in &mut scratch.rank {
                *r = new_slot[*r as usize];
            }
        }
        Ok(false) => {}
    }
    a.ghosts.clear();
    for &(k, wall) in &scratch.ghost_src {
        let w = a
            .slot_of
            .get(wall.index_u32() as usize)
            .copied()
            .unwrap_or(u32::MAX);
        if w != u32::MAX && a.entity[w as usize] == wall {
            a.ghosts.push((scratch.rank[k as usize], w));
        }
    }
}

/// The slow path, after spawns or despawns: every array is refilled in query order (slot = query
/// position); the caller then forces a re-sort.
fn gather_in_storage_order(a: &mut SolverArrays, scratch: &mut GatherScratch, q: &GatherQuery) {
    scratch.ghost_src.clear();
    // Their slots refer to the old arrays; rebuilt from `ghost_src` after the sort.
    a.ghosts.clear();
    a.entity.clear();
    a.kind.clear();
    a.fluid_mask.clear();
    a.pos.clear();
    a.vel.clear();
    a.rho.clear();
    a.p.clear();
    a.mass.clear();
    a.free_surface.clear();
    for (k, (e, kind, x, v, rho, p, m, fs, g)) in q.iter().enumerate() {
        a.entity.push(e);
        a.kind.push(*kind);
        a.fluid_mask
            .push(if *kind == Kind::Fluid { 1.0 } else { 0.0 });
        a.pos.push(x.0);
        a.vel.push(v.0);
        a.rho.push(rho.0);
        a.p.push(p.0);
        a.mass.push(m.0);
        a.free_surface.push(fs.0);
        if let Some(g) = g {
            scratch.ghost_src.push((k as u32, g.0));
        }
    }
    // Stale slots of despawned entities must not match a reused index.
    a.slot_of.clear();
    scratch.rank.clear();
    scratch.rank.extend(0..a.len() as u32);
}
