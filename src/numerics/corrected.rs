//! The standard continuity and pressure terms with the renormalised kernel gradient: what the
//! interaction loop adds itself, m_b u_ab·∇W and −m_b (p_a/ρ_a² + p_b/ρ_b²) ∇W, with ∇W
//! replaced by the corrected gradient (see [`crate::numerics::kernel_correction`]).

use glam::DVec2;

use crate::numerics::kernel_correction::{GradientCorrection, Renormalised};
use crate::numerics::pair_term::{Pair, PairTerm};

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
        *drho += p.m_b * (arr.vel[p.a] - arr.vel[p.b]).dot(g);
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
        let g = Renormalised.grad(p);
        let arr = p.arrays;
        let m_a = arr.mass[p.a];
        let c = (arr.vel[p.a] - arr.vel[p.b]).dot(g);
        *drho_a += p.m_b * c;
        *drho_b += m_a * c;
        let f = g * (arr.p_rho2[p.a] + arr.p_rho2[p.b]);
        *acc_a -= f * p.m_b;
        *acc_b += f * m_a;
    }
    fn names(&self, out: &mut Vec<&'static str>) {
        out.push("renormalised ∇W in continuity and pressure");
    }
}
