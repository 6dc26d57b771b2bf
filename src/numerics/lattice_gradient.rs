//! Lattice-normalised kernel gradient: the continuity and pressure terms divided by the first
//! moment M of the square lattice at the run's l0 and h, whatever the start lattice
//! (numerics/moments.rs), so that they are exact for a linear field on that lattice, as eq.
//! (17)'s mass makes the density sum exact there. At fixed h / l0 M does not tend to the
//! identity as l0 → 0 (Wendland C2 at h = 1.3 l0: M = 0.964 I), and a still tank then settles
//! 3.8 % above hydrostatic at every resolution.

use glam::DVec2;

use crate::ecs::resources::SimParams;
use crate::numerics::kernels::Kernel;
use crate::numerics::moments::lattice_first_moment;
use crate::numerics::pair_term::{Pair, PairTerm, base_pair_with};

/// Adds (1/M − 1) times the loop's continuity and pressure terms, so the pass sums them with
/// ∇W / M. M is isotropic on the square lattice (M_xx = M_yy, no off-diagonal): one constant
/// for all pairs, so momentum stays exactly conserved and the two terms stay adjoint.
#[derive(Clone, Copy, Debug)]
pub struct LatticeGradient {
    /// 1/M − 1.
    excess: f64,
}

impl LatticeGradient {
    /// The correction for kernel `K` at the run's spacing and smoothing length. The square
    /// lattice's M on any start lattice: the hexagonal start's own (0.974 against 0.964 for
    /// Wendland C2 at h = 1.3 l0) was measured to leave the still tank's pressure 1.2 % off at
    /// 2 s at every resolution, and worse at 10 s (docs/VALIDATION.md, 2026-12-21, evening).
    pub fn new<K: Kernel>(params: &SimParams) -> Self {
        let m = lattice_first_moment::<K>(params.spacing, params.h);
        LatticeGradient {
            excess: 1.0 / m.y_axis.y - 1.0,
        }
    }

    /// 1/M − 1 (dimensionless).
    pub fn excess(&self) -> f64 {
        self.excess
    }
}

impl PairTerm for LatticeGradient {
    // Every part is a multiple of ∇W (or u_ab), zero for a particle with itself.
    const ZERO_AT_SELF: bool = true;
    #[inline(always)]
    fn add(&self, p: &Pair, drho: &mut f64, acc: &mut DVec2) {
        let a = p.arrays;
        let uab = a.vel[p.a] - a.vel[p.b];
        *drho += self.excess * p.m_b * uab.dot(p.grad);
        *acc -= p.grad * (self.excess * p.m_b * (a.p_rho2[p.a] + a.p_rho2[p.b]));
    }
    /// Both halves are m_b (resp. m_a) times one part: u_ab·∇W and the pressure factor do not
    /// change when a and b swap, ∇W does.
    #[inline(always)]
    fn add_pair(
        &self,
        p: &Pair,
        drho_a: &mut f64,
        acc_a: &mut DVec2,
        drho_b: &mut f64,
        acc_b: &mut DVec2,
    ) {
        base_pair_with(p, p.grad * self.excess, (drho_a, acc_a), (drho_b, acc_b));
    }
    fn names(&self, out: &mut Vec<&'static str>) {
        out.push("lattice-normalised gradient");
    }
}
