//! The pair pass of the built-in schedule: dρ/dt (continuity, eq. 10, with the scene's density
//! diffusion) and du/dt (momentum, eq. 11: pressure, viscosity, gravity) in one walk over the
//! neighbour pairs, so the walk, |r_ab| and ∇W are computed once per pair instead of twice.
//!
//! The sums are those of the density system followed by the momentum system, term by term and
//! in the same order, so the results agree bit for bit (tests/systems.rs checks it). Nothing
//! between the two stages may change what dρ/dt reads: the built-in Ghosts and FreeSurface
//! systems (`mirror_ghosts`, `wall_pressure`, `no_slip_walls`, `refresh_image_walls`,
//! `detect_free_surface`) only touch ghost and wall density and pressure, the walls' no-slip
//! velocity and the pressure of free-surface particles, which the continuity sum does not read
//! (diffusion is between fluid particles).

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::components::Kind;
use crate::kernels::Kernel;
use crate::resources::SimParams;
use crate::solver_arrays::{PAR_MIN_LEN, SolverArrays};
use crate::systems::density::{DiffusionTerm, NoDiffusion, continuity_rate, fill_volumes};
use crate::systems::momentum::{ViscousTerm, fill_pressure_factors, no_slip_ready};

/// (dρ/dt, du/dt) of one fluid particle.
#[inline(always)]
pub(crate) fn fluid_rates<K: Kernel, D: DiffusionTerm, V: ViscousTerm, const NO_SLIP: bool>(
    a: &SolverArrays,
    kernel: &K,
    diff: &D,
    visc: &V,
    gravity: DVec2,
    i: usize,
) -> (f64, DVec2) {
    // Slices of one length, so the compiler checks each neighbour index once, not per array.
    let n = a.pos.len();
    let (pos, vel, mass, rho) = (&a.pos[..n], &a.vel[..n], &a.mass[..n], &a.rho[..n]);
    let (fluid, vol, p_rho2) = (&a.fluid_mask[..n], &a.vol[..n], &a.p_rho2[..n]);
    let visc_dv = if NO_SLIP { &a.visc_dv[..n] } else { &[][..] };
    let (ua, rho_a, y_a, pa) = (vel[i], rho[i], pos[i].y, p_rho2[i]);
    let mut drho = 0.0;
    let mut acc = DVec2::ZERO;
    a.for_each_neighbour(i, kernel.support(), |b, rab, r| {
        let grad = kernel.grad(rab, r);
        let (m_b, rho_b, ub) = (mass[b], rho[b], vel[b]);
        let fluid_b = fluid[b];
        drho += m_b * (ua - ub).dot(grad);
        drho += fluid_b * diff.pair(rho_a, rho_b, y_a, pos[b].y, vol[b], rab, r, grad);
        acc -= grad * (m_b * (pa + p_rho2[b]));
        let (uab, shear) = if NO_SLIP {
            (ua - ub - visc_dv[b], 1.0)
        } else {
            // Slip walls: fluid neighbours only.
            (ua - ub, fluid_b)
        };
        acc += visc.pair(m_b, rho_a, rho_b, uab, rab, r, grad, shear);
    });
    (drho, acc + gravity)
}

/// dρ/dt of every fluid and wall particle and du/dt of every fluid particle (0 for the rest).
pub fn interactions_stage<K: Kernel, D: DiffusionTerm, V: ViscousTerm>(
    arrays: &mut SolverArrays,
    params: &SimParams,
) {
    fill_volumes(arrays);
    fill_pressure_factors(arrays);
    if no_slip_ready(arrays, params) {
        rates::<K, D, V, true>(arrays, params);
    } else {
        rates::<K, D, V, false>(arrays, params);
    }
}

/// The pass, for one choice of wall shear.
fn rates<K: Kernel, D: DiffusionTerm, V: ViscousTerm, const NO_SLIP: bool>(
    arrays: &mut SolverArrays,
    params: &SimParams,
) {
    let kernel = K::new(params.h);
    let diff = D::new(params);
    let visc = V::new(params);
    let mut drho = std::mem::take(&mut arrays.drho);
    let mut acc = std::mem::take(&mut arrays.acc);
    let a = &*arrays;
    drho.par_iter_mut()
        .zip(acc.par_iter_mut())
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(i, (d, u))| {
            (*d, *u) = match a.kind[i] {
                Kind::Fluid => {
                    fluid_rates::<K, D, V, NO_SLIP>(a, &kernel, &diff, &visc, params.gravity, i)
                }
                // Diffusion acts between fluid particles only.
                Kind::Wall => (continuity_rate(a, &kernel, &NoDiffusion, i), DVec2::ZERO),
                Kind::Ghost => (0.0, DVec2::ZERO),
            };
        });
    arrays.drho = drho;
    arrays.acc = acc;
}

/// System: the pair pass with kernel `K`, diffusion term `D` and viscous term `V`.
pub fn interactions<K: Kernel, D: DiffusionTerm, V: ViscousTerm>(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
) {
    interactions_stage::<K, D, V>(&mut arrays, &params);
}
