//! Kernel-gradient correction (renormalisation of ∇W, Bonet & Lok 1999): the matrix
//! L_a = M_a⁻¹ with M_a = Σ_b V_b ∇_a W_ab ⊗ (r_b − r_a), so that L_a Σ_b V_b (f_b − f_a) ∇_a W_ab
//! is the exact gradient of any linear f. With few neighbours (the paper's h = 0.8 l0) or near
//! a wall M_a is far from the identity, and the uncorrected pressure gradient is off by it.

use glam::{DMat2, DVec2};

use crate::ecs::resources::SimParams;
use crate::numerics::kernels::Kernel;
use crate::numerics::moments::lattice_first_moment;
pub use crate::numerics::moments::moment_term;
use crate::numerics::pair_term::Pair;

/// Below this fraction of the full lattice's det M the support is too truncated (a free surface
/// halves both eigenvalues, a quarter of det M) to trust M⁻¹: L blends to I.
pub const DET_TRUSTED: f64 = 0.5;
/// At or below this fraction, L = I.
pub const DET_DROPPED: f64 = 0.25;

/// L = M⁻¹ where M is well conditioned, blending smoothly to the identity as det M falls from
/// [`DET_TRUSTED`] to [`DET_DROPPED`] of the full lattice's `det_full` (see
/// [`crate::numerics::moments::lattice_first_moment`]), so a particle reaching the free surface
/// is not kicked.
pub fn correction_from_moment(m: DMat2, det_full: f64) -> DMat2 {
    let det = m.determinant() / det_full;
    if det <= DET_DROPPED || !det.is_finite() {
        return DMat2::IDENTITY;
    }
    let inv = m.inverse();
    if det >= DET_TRUSTED {
        return inv;
    }
    let s = (det - DET_DROPPED) / (DET_TRUSTED - DET_DROPPED);
    let w = s * s * (3.0 - 2.0 * s);
    inv * w + DMat2::IDENTITY * (1.0 - w)
}

/// How a pair term takes ∇W: as the kernel gives it, over the lattice's first moment, or
/// renormalised per particle.
pub trait GradientCorrection: Copy + Send + Sync + 'static {
    /// Name shown in the plan.
    const NAME: &'static str;
    /// The correction for kernel `K` and the run's spacing and h.
    fn new<K: Kernel>(params: &SimParams) -> Self;
    /// The gradient the pair's continuity and pressure terms use.
    fn grad(&self, p: &Pair) -> DVec2;
    /// The gradients of a's and of b's half of a pair of two fluid particles, for a pass that
    /// visits the pair once. By default `grad` of the pair and of the pair seen from b.
    #[inline(always)]
    fn grad_both(&self, p: &Pair) -> (DVec2, DVec2) {
        (self.grad(p), self.grad(&p.swapped()))
    }
}

/// ∇W as the kernel gives it.
#[derive(Clone, Copy, Debug, Default)]
pub struct Plain;

impl GradientCorrection for Plain {
    const NAME: &'static str = "";
    fn new<K: Kernel>(_: &SimParams) -> Self {
        Plain
    }
    #[inline(always)]
    fn grad(&self, p: &Pair) -> DVec2 {
        p.grad
    }
    #[inline(always)]
    fn grad_both(&self, p: &Pair) -> (DVec2, DVec2) {
        (p.grad, -p.grad)
    }
}

/// ∇W / M with M the first moment of the initial lattice (one constant: it corrects the
/// lattice's bias, not a disordered neighbourhood).
#[derive(Clone, Copy, Debug)]
pub struct Lattice {
    inv_m: f64,
}

impl GradientCorrection for Lattice {
    const NAME: &'static str = " (lattice-normalised ∇W)";
    fn new<K: Kernel>(params: &SimParams) -> Self {
        Lattice {
            inv_m: 1.0 / lattice_first_moment::<K>(params.spacing, params.h).y_axis.y,
        }
    }
    #[inline(always)]
    fn grad(&self, p: &Pair) -> DVec2 {
        p.grad * self.inv_m
    }
    #[inline(always)]
    fn grad_both(&self, p: &Pair) -> (DVec2, DVec2) {
        let g = self.grad(p);
        (g, -g)
    }
}

/// ½(L_a + L_b) ∇W between fluid particles (symmetric, so momentum is conserved), L_a ∇W
/// towards a wall or ghost; reads the matrices the kernel-correction system stored.
#[derive(Clone, Copy, Debug, Default)]
pub struct Renormalised;

impl GradientCorrection for Renormalised {
    const NAME: &'static str = " (renormalised ∇W)";
    fn new<K: Kernel>(_: &SimParams) -> Self {
        Renormalised
    }
    #[inline(always)]
    fn grad(&self, p: &Pair) -> DVec2 {
        let (la, lb) = (p.arrays.kgc[p.a], p.arrays.kgc[p.b]);
        let l = la + (lb - la) * (0.5 * p.fluid_b);
        l * p.grad
    }
    /// Between fluid particles ½(L_a + L_b) is the same from either side and ∇W changes sign.
    #[inline(always)]
    fn grad_both(&self, p: &Pair) -> (DVec2, DVec2) {
        let g = self.grad(p);
        (g, -g)
    }
}
