//! The standard continuity and pressure terms with the renormalised kernel gradient: what the
//! interaction loop adds itself, m_b u_ab·∇W and −m_b (p_a/ρ_a² + p_b/ρ_b²) ∇W, with ∇W
//! replaced by the corrected gradient (see [`crate::numerics::kernel_correction`]).

use glam::DVec2;

use crate::numerics::kernel_correction::{GradientCorrection, Renormalised};
use crate::numerics::pair_term::{Pair, PairTerm, base_pair_with};

/// Continuity and pressure with ½(L_a + L_b) ∇W in place of ∇W.
#[derive(Clone, Copy, Debug, Default)]
pub struct CorrectedGradient;

impl PairTerm for CorrectedGradient {
    // Every part is a multiple of ∇W (or u_ab), zero for a particle with itself.
    const ZERO_AT_SELF: bool = true;
    const BASE: bool = false;
    #[inline(always)]
    fn add(&self, p: &Pair, drho: &mut f64, acc: &mut DVec2) {
        let g = Renormalised.grad(p);
        let arr = p.arrays;
        *drho += p.m_b * (p.u_a - p.u_b).dot(g);
        *acc -= g * (p.m_b * (arr.p_rho2[p.a] + arr.p_rho2[p.b]));
    }
    /// Between fluid particles ½(L_a + L_b) ∇W only changes sign when a and b swap, so both
    /// halves are m_b (resp. m_a) times one part.
    #[inline(always)]
    fn add_pair(
        &self,
        p: &Pair,
        drho_a: &mut f64,
        acc_a: &mut DVec2,
        drho_b: &mut f64,
        acc_b: &mut DVec2,
    ) {
        base_pair_with(p, Renormalised.grad(p), (drho_a, acc_a), (drho_b, acc_b));
    }
    fn names(&self, out: &mut Vec<&'static str>) {
        out.push("renormalised ∇W in continuity and pressure");
    }
}
