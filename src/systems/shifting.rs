//! The particle-shifting pass over the solver arrays, once per step after the neighbour rebuild
//! (and the periodic images): every real fluid particle moves by the δ+-SPH shift of
//! [`ShiftLaw`], computed from the state at the start of the step for all particles before any
//! moves (so the result does not depend on the order or the thread count). Near a free surface
//! (the particle or a neighbour marked by the geometric detection) the shift loses its normal
//! component, so the surface does not diffuse outwards; elsewhere it is applied whole. With
//! valid neighbour lists each pair is visited once for both particles, in the pair pass's
//! blocks; without them, row by row (the same sums, added in another order).

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::ecs::resources::{SimParams, TimeStep};
use crate::numerics::kernels::Kernel;
use crate::numerics::shifting::{ShiftLaw, velocity_change};
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};
use crate::systems::half_pairs::in_half_blocks;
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

/// One particle's sums for its shift: Σ V_b w_ab ∇W_ab (the weighted concentration gradient),
/// Σ (u_b − u_a) V_b ⊗ ∇W_ab (the velocity gradient, by component), and whether it or a
/// neighbour is on the free surface.
#[derive(Clone, Copy, Debug, Default)]
struct ShiftSums {
    sum: DVec2,
    grad_u: [DVec2; 2],
    near: bool,
}

impl ShiftSums {
    /// Adds neighbour b's part: ∇_a W_ab, V_b w_ab, (u_b − u_a) V_b and b's surface mark.
    #[inline(always)]
    fn add(&mut self, grad: DVec2, vol_w: f64, du: DVec2, surface_b: bool) {
        self.sum += grad * vol_w;
        self.grad_u[0] += grad * du.x;
        self.grad_u[1] += grad * du.y;
        self.near |= surface_b;
    }

    /// Adds the sums of another set of pairs.
    #[inline(always)]
    fn merge(&mut self, o: &ShiftSums) {
        self.sum += o.sum;
        self.grad_u[0] += o.grad_u[0];
        self.grad_u[1] += o.grad_u[1];
        self.near |= o.near;
    }
}

/// The sums of slot `i` from its whole row (without valid lists).
fn row_sums<K: Kernel>(
    a: &SolverArrays,
    kernel: &K,
    law: &ShiftLaw,
    surface: Option<&[bool]>,
    i: usize,
) -> ShiftSums {
    let ua = a.vel[i];
    let mut s = ShiftSums {
        near: surface.is_some_and(|f| f[i]),
        ..Default::default()
    };
    a.for_each_neighbour(i, kernel.support(), |b, rab, r| {
        let vol = a.mass[b] / a.rho[b];
        let w = law.pair_weight(kernel.w(r));
        let surf = surface.is_some_and(|f| f[b]);
        s.add(kernel.grad(rab, r), vol * w, (a.vel[b] - ua) * vol, surf);
    });
    s
}

/// Every slot's sums, each pair visited once for both particles (as the pair pass does, with
/// its blocks, so the same on any thread count); `span` is [`SolverArrays::half_pair_span`].
fn half_sums<K: Kernel>(
    a: &SolverArrays,
    kernel: &K,
    law: &ShiftLaw,
    surface: Option<&[bool]>,
    span: usize,
) -> Vec<ShiftSums> {
    let mut sums = vec![ShiftSums::default(); a.len()];
    in_half_blocks(&mut sums, span, |i, lo, blk| {
        if a.kind[i] == Kind::Ghost {
            return;
        }
        let (ui, vol_i, fluid_i) = (a.vel[i], a.mass[i] / a.rho[i], a.is_real_fluid(i));
        let surf_i = surface.is_some_and(|f| f[i]);
        let mut own = ShiftSums {
            near: surf_i,
            ..Default::default()
        };
        a.for_each_half_neighbour(i, kernel.support(), |b, rab, r| {
            let fluid_b = a.is_real_fluid(b);
            // A pair of walls, ghosts or images shifts nobody (the rows never walked them).
            if !fluid_i && !fluid_b {
                return;
            }
            let grad = kernel.grad(rab, r);
            let w = law.pair_weight(kernel.w(r));
            let du = a.vel[b] - ui;
            if fluid_i {
                let vol_b = a.mass[b] / a.rho[b];
                own.add(grad, vol_b * w, du * vol_b, surface.is_some_and(|f| f[b]));
            }
            if fluid_b {
                // ∇_b W_ba = −∇_a W_ab and u_a − u_b = −du.
                blk[b - lo].add(-grad, vol_i * w, -du * vol_i, surf_i);
            }
        });
        blk[i - lo].merge(&own);
    });
    sums
}

/// (δr, δu) of a particle from its sums and its surface normal.
fn move_of(law: &ShiftLaw, factor: f64, s: &ShiftSums, normal: Option<DVec2>) -> (DVec2, DVec2) {
    let dr = law.shift(s.sum, factor, normal.filter(|_| s.near));
    let du = if law.velocity_correction {
        velocity_change(s.grad_u, dr)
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
    let surface = geo.map(|g| &g.surface[..]);
    let sums: Vec<ShiftSums> = match a.half_pair_span(kernel.support()) {
        Some(span) => half_sums(a, &kernel, law, surface, span),
        None => (0..a.len())
            .into_par_iter()
            .with_min_len(PAR_MIN_LEN)
            .map(|i| match a.is_real_fluid(i) {
                true => row_sums(a, &kernel, law, surface, i),
                false => ShiftSums::default(),
            })
            .collect(),
    };
    let moves: Vec<(DVec2, DVec2)> = (0..a.len())
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|i| match a.is_real_fluid(i) {
            true => move_of(law, factor, &sums[i], geo.map(|g| g.normal[i])),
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
