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

/// Fills the solver arrays from the components in a given slot order (a checkpoint's), with the
/// neighbour lists rebuilt from `pos_build` when given, so the next gather continues that layout.
pub fn restore_layout(
    world: &mut World,
    slot_entities: &[Entity],
    pos_build: Option<&[DVec2]>,
) -> Result<(), String> {
    let support = world.resource::<SimParams>().support();
    let mut arrays = std::mem::take(&mut *world.resource_mut::<SolverArrays>());
    let a = &mut arrays;
    let n = slot_entities.len();
    for v in [
        &mut a.rho,
        &mut a.p,
        &mut a.mass,
        &mut a.fluid_mask,
        &mut a.drho,
    ] {
        v.clear();
    }
    a.entity.clear();
    a.kind.clear();
    a.pos.clear();
    a.vel.clear();
    a.free_surface.clear();
    a.acc.clear();
    for &e in slot_entities {
        let get = |w: &World| -> Option<(Kind, DVec2, DVec2, f64, f64, f64, bool)> {
            Some((
                *w.get::<Kind>(e)?,
                w.get::<Position>(e)?.0,
                w.get::<Velocity>(e)?.0,
                w.get::<Density>(e)?.0,
                w.get::<Pressure>(e)?.0,
                w.get::<Mass>(e)?.0,
                w.get::<FreeSurface>(e)?.0,
            ))
        };
        let (k, x, v, rho, p, m, fs) = get(world).ok_or("a saved slot names no particle")?;
        a.entity.push(e);
        a.kind.push(k);
        a.fluid_mask.push(if k == Kind::Fluid { 1.0 } else { 0.0 });
        a.pos.push(x);
        a.vel.push(v);
        a.rho.push(rho);
        a.p.push(p);
        a.mass.push(m);
        a.free_surface.push(fs);
    }
    a.drho.resize(n, 0.0);
    a.acc.resize(n, DVec2::ZERO);
    let max_index = slot_entities
        .iter()
        .map(|e| e.index_u32() as usize + 1)
        .max()
        .unwrap_or(0);
    a.slot_of.clear();
    a.slot_of.resize(max_index, u32::MAX);
    for (s, e) in slot_entities.iter().enumerate() {
        a.slot_of[e.index_u32() as usize] = s as u32;
    }
    if let Some(pb) = pos_build {
        a.restore_lists(pb, support)?;
    }
    // The gather's rank maps the query's order to the slots.
    let mut q = world.query::<(Entity, &Kind)>();
    let rank: Vec<u32> = q
        .iter(world)
        .map(|(e, _)| arrays.slot_of[e.index_u32() as usize])
        .collect();
    world.resource_mut::<GatherScratch>().rank = rank;
    *world.resource_mut::<SolverArrays>() = arrays;
    Ok(())
}
