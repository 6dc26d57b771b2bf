//! The geometric free-surface detection pass (Marrone et al. 2010) over the solver arrays: λ,
//! the outward normal and the surface mark of every fluid particle, by slot, for the shifting.
//! It does not touch the pressure or the `free_surface` flags, which stay the density
//! threshold's (the paper's p = 0 condition); the two are independent.

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::ecs::resources::SimParams;
use crate::numerics::kernels::Kernel;
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};
use crate::numerics::surface_geometry::{GeometrySums, in_scan_region, is_surface};
use crate::systems::periodic::PeriodicBox;

/// The detection's result for the current step, by solver slot (valid until the next sort).
#[derive(Resource, Clone, Debug, Default)]
pub struct SurfaceGeometry {
    /// Smallest eigenvalue of the renormalisation matrix (1 inside, → 0 at a surface).
    pub lambda: Vec<f64>,
    /// Outward unit normal (zero where the support is full and even).
    pub normal: Vec<DVec2>,
    /// On the free surface.
    pub surface: Vec<bool>,
}

/// λ, n and the surface mark of slot `a` (a fluid particle).
fn classify<K: Kernel>(arrays: &SolverArrays, kernel: &K, a: usize) -> (f64, DVec2, bool) {
    let mut sums = GeometrySums::default();
    // Walls and ghosts fill the support like fluid does: a wetted wall is no surface.
    arrays.for_each_neighbour(a, kernel.support(), |b, rab, r| {
        sums.add(rab, kernel.grad(rab, r), arrays.mass[b] / arrays.rho[b]);
    });
    let (lambda, n) = (sums.lambda(), sums.normal());
    let h = kernel.support() * 0.5;
    let surface = is_surface(lambda, || {
        let mut occupied = false;
        arrays.for_each_neighbour(a, kernel.support(), |b, rab, _| {
            occupied |= b != a && in_scan_region(-rab, n, h);
        });
        occupied
    });
    (lambda, n, surface)
}

/// Fills `geo` for every slot: fluid particles classified, the rest interior with λ = 1;
/// periodic images copy their source, whose support is whole where theirs is cut.
pub fn surface_geometry_stage<K: Kernel>(
    arrays: &SolverArrays,
    geo: &mut SurfaceGeometry,
    params: &SimParams,
    images: &[(u32, u32, DVec2)],
) {
    let kernel = K::new(params.h);
    let n = arrays.len();
    let rows: Vec<(f64, DVec2, bool)> = (0..n)
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|a| match arrays.kind[a] {
            Kind::Fluid if arrays.is_real(a) => classify(arrays, &kernel, a),
            _ => (1.0, DVec2::ZERO, false),
        })
        .collect();
    geo.lambda.clear();
    geo.normal.clear();
    geo.surface.clear();
    for (l, nrm, s) in rows {
        geo.lambda.push(l);
        geo.normal.push(nrm);
        geo.surface.push(s);
    }
    for &(img, src, _) in images {
        let (i, s) = (img as usize, src as usize);
        geo.lambda[i] = geo.lambda[s];
        geo.normal[i] = geo.normal[s];
        geo.surface[i] = geo.surface[s];
    }
}

/// System: the geometric detection with kernel `K`.
pub fn detect_surface_geometry<K: Kernel>(
    arrays: Res<SolverArrays>,
    geo: Option<ResMut<SurfaceGeometry>>,
    params: Res<SimParams>,
    pb: Option<Res<PeriodicBox>>,
) {
    let Some(mut geo) = geo else {
        return; // the plugin inserts the resource with the system; a hand-built world may not
    };
    let images = pb.as_ref().map_or(&[][..], |p| &p.images[..]);
    surface_geometry_stage::<K>(&arrays, &mut geo, &params, images);
}
