//! The particle-shifting pass over the solver arrays, once per step after the neighbour rebuild
//! (and the periodic images): every real fluid particle moves by the δ+-SPH shift of
//! [`ShiftLaw`], computed from the state at the start of the step for all particles before any
//! moves (so the result does not depend on the order or the thread count). Near a free surface
//! (the particle or a neighbour marked by the geometric detection) the shift loses its normal
//! component, so the surface does not diffuse outwards; elsewhere it is applied whole.

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::ecs::resources::{SimParams, TimeStep};
use crate::numerics::kernels::Kernel;
use crate::numerics::shifting::{ShiftLaw, velocity_change};
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};
use crate::systems::periodic::{PeriodicBox, follow_sources};
use crate::systems::surface_geometry::SurfaceGeometry;

/// The fastest real fluid particle's speed, m/s (a maximum: exact whatever the split).
fn max_speed(a: &SolverArrays) -> f64 {
    (0..a.len())
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .filter(|&i| a.is_real_fluid(i))
        .map(|i| a.vel[i].length())
        .reduce(|| 0.0, f64::max)
}

/// (δr, δu) of slot `i`.
fn shift_of<K: Kernel>(
    a: &SolverArrays,
    kernel: &K,
    law: &ShiftLaw,
    factor: f64,
    geo: Option<&SurfaceGeometry>,
    i: usize,
) -> (DVec2, DVec2) {
    let (ua, mut sum, mut grad_u) = (a.vel[i], DVec2::ZERO, [DVec2::ZERO; 2]);
    let mut near = geo.is_some_and(|g| g.surface[i]);
    a.for_each_neighbour(i, kernel.support(), |b, rab, r| {
        let grad = kernel.grad(rab, r);
        let vol = a.mass[b] / a.rho[b];
        sum += grad * (vol * law.pair_weight(kernel.w(r)));
        let du = (a.vel[b] - ua) * vol;
        grad_u[0] += grad * du.x;
        grad_u[1] += grad * du.y;
        near |= geo.is_some_and(|g| g.surface[b]);
    });
    let normal = geo.filter(|_| near).map(|g| g.normal[i]);
    let dr = law.shift(sum, factor, normal);
    let du = if law.velocity_correction {
        velocity_change(grad_u, dr)
    } else {
        DVec2::ZERO
    };
    (dr, du)
}

/// Shifts every real fluid particle (and refreshes the images' positions and velocities).
pub fn shifting_stage<K: Kernel>(
    arrays: &mut SolverArrays,
    law: &ShiftLaw,
    geo: Option<&SurfaceGeometry>,
    (h, dt): (f64, f64),
    images: &[(u32, u32, DVec2)],
) {
    let kernel = K::new(h);
    let u_max = if law.coefficient.is_none() {
        max_speed(arrays)
    } else {
        0.0
    };
    let factor = law.factor(u_max, dt);
    let a = &*arrays;
    let moves: Vec<(DVec2, DVec2)> = (0..a.len())
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|i| match a.is_real_fluid(i) {
            true => shift_of(a, &kernel, law, factor, geo, i),
            false => (DVec2::ZERO, DVec2::ZERO),
        })
        .collect();
    for (i, (dr, du)) in moves.into_iter().enumerate() {
        arrays.pos[i] += dr;
        if law.velocity_correction {
            arrays.vel[i] += du;
        }
    }
    follow_sources(arrays, images);
}

/// System: the shift with kernel `K`, after the detection when the scene has one.
pub fn shift_particles<K: Kernel>(
    mut arrays: ResMut<SolverArrays>,
    law: Option<Res<ShiftLaw>>,
    params: Res<SimParams>,
    ts: Res<TimeStep>,
    geo: Option<Res<SurfaceGeometry>>,
    pb: Option<Res<PeriodicBox>>,
) {
    let Some(law) = law else {
        return; // the plugin inserts the law with the system; a hand-built world may not
    };
    let images = pb.as_ref().map_or(&[][..], |p| &p.images[..]);
    let geo = geo.as_deref();
    shifting_stage::<K>(&mut arrays, &law, geo, (params.h, ts.dt), images);
}
