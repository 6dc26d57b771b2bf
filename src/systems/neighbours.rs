//! Neighbour rebuild: gather the components into cell-sorted arrays.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::components::*;
use crate::resources::SimParams;
use crate::solver_arrays::SolverArrays;
use crate::systems::health::{Failure, Health};

/// Storage-order scratch for the gather, kept between steps to avoid allocation.
#[derive(Resource, Default)]
pub struct GatherScratch {
    pos: Vec<DVec2>,
    order: Vec<u32>,
    rows: Vec<(Entity, Kind, DVec2, f64, f64, f64, bool, Option<Entity>)>,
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

/// Copies every particle into [`SolverArrays`], sorted by cell of size 2h (the kernel support).
pub fn rebuild_neighbours(
    mut arrays: ResMut<SolverArrays>,
    mut scratch: ResMut<GatherScratch>,
    mut health: ResMut<Health>,
    params: Res<SimParams>,
    q: GatherQuery,
) {
    let scratch = &mut *scratch;
    scratch.pos.clear();
    scratch.rows.clear();
    for (e, k, x, v, rho, p, m, fs, g) in &q {
        scratch.pos.push(x.0);
        scratch
            .rows
            .push((e, *k, v.0, rho.0, p.0, m.0, fs.0, g.map(|g| g.0)));
    }
    if let Err(e) = arrays
        .grid
        .build(&scratch.pos, params.support(), &mut scratch.order)
    {
        health.fail(Failure::Neighbours(e.to_string()));
        return;
    }
    let a = &mut *arrays;
    let n = scratch.pos.len();
    for v in [&mut a.rho, &mut a.p, &mut a.mass, &mut a.fluid_mask] {
        v.clear();
    }
    a.entity.clear();
    a.kind.clear();
    a.pos.clear();
    a.vel.clear();
    a.free_surface.clear();
    a.ghosts.clear();
    let max_index = scratch
        .rows
        .iter()
        .map(|r| r.0.index_u32())
        .max()
        .map_or(0, |m| m as usize + 1);
    a.slot_of.clear();
    a.slot_of.resize(max_index, u32::MAX);
    for (slot, &src) in scratch.order.iter().enumerate() {
        let (e, k, v, rho, p, m, fs, _) = scratch.rows[src as usize];
        a.slot_of[e.index_u32() as usize] = slot as u32;
        a.entity.push(e);
        a.kind.push(k);
        a.fluid_mask.push(if k == Kind::Fluid { 1.0 } else { 0.0 });
        a.pos.push(scratch.pos[src as usize]);
        a.vel.push(v);
        a.rho.push(rho);
        a.p.push(p);
        a.mass.push(m);
        a.free_surface.push(fs);
    }
    for (slot, &src) in scratch.order.iter().enumerate() {
        if let Some(wall) = scratch.rows[src as usize].7 {
            let w = a
                .slot_of
                .get(wall.index_u32() as usize)
                .copied()
                .unwrap_or(u32::MAX);
            if w != u32::MAX && a.entity[w as usize] == wall {
                a.ghosts.push((slot as u32, w));
            }
        }
    }
    a.drho.clear();
    a.drho.resize(n, 0.0);
    a.acc.clear();
    a.acc.resize(n, DVec2::ZERO);
}
