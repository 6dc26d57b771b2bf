//! Discrete kernel moments on the initial square lattice: how far the SPH sums the solver uses
//! are from their continuum values at a given h / l0. They explain the still tank's
//! hydrostatic errors (docs/still-tank-paper.md).

use glam::{DMat2, DVec2};

use crate::numerics::kernels::Kernel;

/// The lattice offsets (i, j)·l0 that can lie within `support` of the origin, origin included.
fn lattice_offsets(l0: f64, support: f64) -> impl Iterator<Item = DVec2> {
    let n = (support / l0).ceil() as i32 + 1;
    (-n..=n).flat_map(move |j| (-n..=n).map(move |i| DVec2::new(i as f64 * l0, j as f64 * l0)))
}

/// The volume V = m/ρ0 = 1/Σ_b W_ab of a lattice particle with the mass of eq. (17), m².
pub fn lattice_volume<K: Kernel>(l0: f64, h: f64) -> f64 {
    let k = K::new(h);
    1.0 / lattice_offsets(l0, k.support())
        .map(|x| k.w(x.length()))
        .sum::<f64>()
}

/// The first moment M = Σ_b V_b (r_b − r_a) ⊗ ∇_a W_ab at a particle of the full square lattice,
/// V the eq.-(17) volume. The continuum value is the identity; the momentum equation's pressure
/// term is −(M ∇p)/ρ for a linear p, so a still column settles with ∇p = ρ g M⁻¹.
pub fn lattice_first_moment<K: Kernel>(l0: f64, h: f64) -> DMat2 {
    let k = K::new(h);
    let v = lattice_volume::<K>(l0, h);
    let mut m = DMat2::ZERO;
    for rb in lattice_offsets(l0, k.support()) {
        let r = rb.length();
        if r > 0.0 && r < k.support() {
            // r_ab = r_a − r_b = −r_b with particle a at the origin.
            m += moment_term(v, k.grad(-rb, r), -rb);
        }
    }
    m
}

/// One neighbour's term V_b ∇_a W_ab ⊗ (r_b − r_a) of the first moment (`rab` = r_a − r_b);
/// symmetric, since ∇W is parallel to r_ab.
#[inline(always)]
pub fn moment_term(vol_b: f64, grad: DVec2, rab: DVec2) -> DMat2 {
    // Column j of the outer product g ⊗ d is g d_j.
    let d = -rab * vol_b;
    DMat2::from_cols(grad * d.x, grad * d.y)
}

/// The upward push per unit pressure, Σ_b V |∂_y W_ab| · l0 (dimensionless), that rows of
/// particles at heights `rows` (m, relative to particle a; negative = below) and on the lattice
/// columns x = `x_shift` + i·l0 exert on a particle a. For a fluid particle in a full lattice the
/// rows below give half of M_yy / l0; a wall row closer than l0 gives more.
pub fn rows_push<K: Kernel>(l0: f64, h: f64, rows: &[f64], x_shift: f64) -> f64 {
    let k = K::new(h);
    let v = lattice_volume::<K>(l0, h);
    let n = (k.support() / l0).ceil() as i32 + 1;
    let mut sum = 0.0;
    for &y in rows {
        for i in -n..=n {
            let rb = DVec2::new(x_shift + i as f64 * l0, y);
            let r = rb.length();
            if r > 0.0 && r < k.support() {
                sum += v * k.grad(-rb, r).y.abs();
            }
        }
    }
    sum * l0
}
