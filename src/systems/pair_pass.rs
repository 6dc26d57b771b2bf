//! A pair pass of its own for pair terms outside the scene's one-pass interaction loop: it
//! walks the neighbours again after that loop and adds the terms' dρ/dt and du/dt to every
//! fluid particle's. It costs a second walk, but keeps an optional term (the transport
//! velocity's stress, a program's own) from multiplying the loop's instantiations. Walls act
//! as slip walls here (`uab` has no no-slip ghost velocity, `shear` is `fluid_b`). The pass does
//! not add the loop's own continuity and pressure terms whatever [`PairTerm::BASE`] says, and
//! whoever inserts `PairTerms<T>` calls [`PairTerm::init`] first if the terms need it.

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::ecs::resources::SimParams;
use crate::numerics::kernels::Kernel;
use crate::numerics::pair_term::{PairSource, PairTerm};
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};
use crate::systems::density::fill_volumes;
use crate::systems::interactions::PairTerms;

/// (dρ/dt, du/dt) of the terms `T` on fluid slot `i`.
fn rates_of<K: Kernel, T: PairTerm>(
    a: &SolverArrays,
    kernel: &K,
    terms: &T,
    i: usize,
) -> (f64, DVec2) {
    let ua = a.vel[i];
    let (mut drho, mut acc) = (0.0, DVec2::ZERO);
    // Slip walls here (no no-slip ghost velocity, shear only from fluid neighbours).
    let src = PairSource::<false>::new(a);
    a.for_each_neighbour(i, kernel.support(), |b, rab, r| {
        let pair = src.pair((i, b), rab, r, kernel.grad(rab, r), ua - a.vel[b]);
        terms.add(&pair, &mut drho, &mut acc);
    });
    (drho, acc)
}

/// Adds the rates of `terms` to `arrays.drho` and `arrays.acc` of every fluid slot.
pub fn pair_pass_stage<K: Kernel, T: PairTerm>(arrays: &mut SolverArrays, h: f64, terms: &T) {
    fill_volumes(arrays);
    let kernel = K::new(h);
    let a = &*arrays;
    let rates: Vec<(f64, DVec2)> = (0..a.len())
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|i| match a.kind[i] {
            Kind::Fluid => rates_of(a, &kernel, terms, i),
            _ => (0.0, DVec2::ZERO),
        })
        .collect();
    for (i, (d, u)) in rates.into_iter().enumerate() {
        arrays.drho[i] += d;
        arrays.acc[i] += u;
    }
}

/// System: the separate pass of the pair terms `T` (held in `PairTerms<T>`) with kernel `K`.
pub fn pair_pass<K: Kernel, T: PairTerm>(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
    terms: Res<PairTerms<T>>,
) {
    pair_pass_stage::<K, T>(&mut arrays, params.h, &terms.0);
}
