//! The transport-velocity pass over the solver arrays, once per step after the neighbour
//! rebuild (and the periodic images): every real fluid particle gets δu = ũ − u from the
//! background pressure ([`TransportLaw`]), computed for all particles from the start-of-step
//! state before any moves (so the result does not depend on the order or the thread count), is
//! moved by Δt δu (its drift at ũ beyond the integrator's drift at u), and keeps δu in
//! `SolverArrays::transport` for the stress term of both stages.

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::ecs::resources::{SimParams, TimeStep};
use crate::numerics::kernels::Kernel;
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};
use crate::numerics::transport::TransportLaw;
use crate::systems::periodic::{PeriodicBox, follow_sources};

/// Σ_b (V_a² + V_b²) ∇_a W_ab of slot `i` (every neighbour: walls push particles off too).
fn pressure_sum<K: Kernel>(a: &SolverArrays, kernel: &K, i: usize) -> DVec2 {
    let vol_a = a.mass[i] / a.rho[i];
    let mut sum = DVec2::ZERO;
    a.for_each_neighbour(i, kernel.support(), |b, rab, r| {
        let vol_b = a.mass[b] / a.rho[b];
        sum += kernel.grad(rab, r) * (vol_a * vol_a + vol_b * vol_b);
    });
    sum
}

/// Fills `arrays.transport` and moves every real fluid particle by Δt δu (images follow).
pub fn transport_stage<K: Kernel>(
    arrays: &mut SolverArrays,
    law: &TransportLaw,
    (h, dt): (f64, f64),
    images: &[(u32, u32, DVec2)],
) {
    let kernel = K::new(h);
    let a = &*arrays;
    let du: Vec<DVec2> = (0..a.len())
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|i| match a.is_real_fluid(i) {
            true => law.offset(pressure_sum(a, &kernel, i), a.mass[i], dt),
            false => DVec2::ZERO,
        })
        .collect();
    for (x, d) in arrays.pos.iter_mut().zip(&du) {
        *x += *d * dt;
    }
    arrays.transport = du;
    follow_sources(arrays, images);
    for &(img, src, _) in images {
        arrays.transport[img as usize] = arrays.transport[src as usize];
    }
}

/// System: the transport-velocity pass with kernel `K`.
pub fn transport_velocity<K: Kernel>(
    mut arrays: ResMut<SolverArrays>,
    law: Option<Res<TransportLaw>>,
    params: Res<SimParams>,
    ts: Res<TimeStep>,
    pb: Option<Res<PeriodicBox>>,
) {
    let Some(law) = law else {
        return; // the plugin inserts the law with the system; a hand-built world may not
    };
    let images = pb.as_ref().map_or(&[][..], |p| &p.images[..]);
    transport_stage::<K>(&mut arrays, &law, (params.h, ts.dt), images);
}
