//! Periodic boundaries by image particles: after the neighbour rebuild, every particle within
//! reach of a periodic edge gets a copy shifted by one period, appended to the solver arrays
//! and sorted in with them, so pair loops need no minimum-image test. Images carry no entity;
//! each stage refreshes them from their source before the density stage, and positions are
//! wrapped back into the box after the writeback.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::ecs::components::Position;
use crate::ecs::resources::SimParams;
use crate::numerics::solver_arrays::SolverArrays;
use crate::systems::health::{Failure, Health};
use crate::systems::neighbours::GatherScratch;

/// The periodic box and the images of the current step.
#[derive(Resource, Clone, Debug, Default)]
pub struct PeriodicBox {
    /// Lower-left corner, m.
    pub lo: DVec2,
    /// Periods in x and y, m.
    pub len: DVec2,
    /// Which directions wrap.
    pub wrap: (bool, bool),
    /// (image slot, source slot, shift) of every image.
    pub images: Vec<(u32, u32, DVec2)>,
    /// The arrays' rebuild count when the images were added: they hold until the next rebuild.
    pub lists_at: Option<u64>,
}

/// Appends the images of particles within `reach` of a periodic edge, then re-sorts everything;
/// nothing while the arrays keep the lists (and images) of the last rebuild, since the images
/// cover the support plus the skin and follow their sources.
pub fn add_periodic_images(
    mut arrays: ResMut<SolverArrays>,
    mut pb: ResMut<PeriodicBox>,
    params: Res<SimParams>,
    mut health: ResMut<Health>,
    mut scratch: ResMut<GatherScratch>,
) {
    let a = &mut *arrays;
    if pb.lists_at == Some(a.lists.rebuilds) && a.image_slots == pb.images.len() {
        // The passes of the Neighbours set (shifting, surface detection) read the images.
        copy_sources(a, &pb.images);
        return;
    }
    let support = params.support();
    // Images must cover the support plus the lists' skin, up to a full skin of 0.3 support.
    let reach = 1.3 * support;
    let n = a.len();
    let (lo, len) = (pb.lo, pb.len);
    let mut new: Vec<(u32, DVec2)> = Vec::new();
    for i in 0..n {
        let x = a.pos[i] - lo;
        let sx: &[f64] = match pb.wrap.0 {
            true if x.x < reach => &[0.0, 1.0],
            true if x.x > len.x - reach => &[0.0, -1.0],
            _ => &[0.0],
        };
        let sy: &[f64] = match pb.wrap.1 {
            true if x.y < reach => &[0.0, 1.0],
            true if x.y > len.y - reach => &[0.0, -1.0],
            _ => &[0.0],
        };
        for &fx in sx {
            for &fy in sy {
                if fx != 0.0 || fy != 0.0 {
                    new.push((i as u32, DVec2::new(fx * len.x, fy * len.y)));
                }
            }
        }
    }
    for &(src, shift) in &new {
        let s = src as usize;
        a.entity.push(Entity::PLACEHOLDER);
        a.kind.push(a.kind[s]);
        a.fluid_mask.push(a.fluid_mask[s]);
        a.pos.push(a.pos[s] + shift);
        a.vel.push(a.vel[s]);
        a.rho.push(a.rho[s]);
        a.p.push(a.p[s]);
        a.mass.push(a.mass[s]);
        a.free_surface.push(a.free_surface[s]);
        a.drho.push(0.0);
        a.acc.push(DVec2::ZERO);
    }
    for v in [&mut a.pos0, &mut a.vel0] {
        v.resize(a.pos.len(), DVec2::ZERO);
    }
    a.rho0.resize(a.pos.len(), 0.0);
    match a.refresh_neighbours(support, params.dt, true) {
        Err(e) => health.fail(Failure::Neighbours(e.to_string())),
        Ok(_) => {
            let moved = a.grid.slot_of_input();
            pb.images.clear();
            for (k, &(src, shift)) in new.iter().enumerate() {
                pb.images.push((moved[n + k], moved[src as usize], shift));
            }
            // The gather's map from query positions to slots follows the sort, and the ghost
            // pairs are set for the sorted arrays (the gather leaves them to this sort when it
            // dropped the images).
            scratch.follow_resort(moved, a.len());
            scratch.set_ghost_pairs(a);
            a.image_slots = new.len();
            pb.lists_at = Some(a.lists.rebuilds);
        }
    }
}

/// Copies each image's state from its source (run before each stage's density).
pub fn refresh_periodic_images(mut arrays: ResMut<SolverArrays>, pb: Res<PeriodicBox>) {
    copy_sources(&mut arrays, &pb.images);
}

/// Sets each image's position (its source's plus the shift), velocity, density, pressure and
/// free-surface flag from its source.
fn copy_sources(a: &mut SolverArrays, images: &[(u32, u32, DVec2)]) {
    for &(img, src, shift) in images {
        let (i, s) = (img as usize, src as usize);
        a.pos[i] = a.pos[s] + shift;
        a.vel[i] = a.vel[s];
        a.rho[i] = a.rho[s];
        a.p[i] = a.p[s];
        a.free_surface[i] = a.free_surface[s];
    }
}

/// Moves each image with its source after a pass that moved real particles (shifting, the
/// transport velocity): position plus the image's shift, and velocity.
pub fn follow_sources(a: &mut SolverArrays, images: &[(u32, u32, DVec2)]) {
    for &(img, src, shift) in images {
        let (i, s) = (img as usize, src as usize);
        a.pos[i] = a.pos[s] + shift;
        a.vel[i] = a.vel[s];
    }
}

/// Wraps the components' positions back into the box after the writeback.
pub fn wrap_positions(pb: Res<PeriodicBox>, mut q: Query<&mut Position>) {
    for mut x in &mut q {
        let mut p = x.0 - pb.lo;
        if pb.wrap.0 {
            p.x = p.x.rem_euclid(pb.len.x);
        }
        if pb.wrap.1 {
            p.y = p.y.rem_euclid(pb.len.y);
        }
        let wrapped = p + pb.lo;
        if wrapped != x.0 {
            x.0 = wrapped;
        }
    }
}

/// Copies the boundary state the Ghosts set computes (Adami pressure and density, no-slip
/// velocity) from each image's source, so image walls agree with the walls they copy.
pub fn refresh_image_walls(mut arrays: ResMut<SolverArrays>, pb: Res<PeriodicBox>) {
    let a = &mut *arrays;
    let has_dv = a.visc_dv.len() == a.len();
    for &(img, src, _) in &pb.images {
        let (i, s) = (img as usize, src as usize);
        a.p[i] = a.p[s];
        a.rho[i] = a.rho[s];
        if has_dv {
            a.visc_dv[i] = a.visc_dv[s];
        }
    }
}
