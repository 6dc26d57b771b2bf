//! The Riemann-solver continuity and pressure terms of Zhang, Hu & Adams (2017): along each
//! pair the linearised (acoustic) Riemann problem between a and b gives an interface pressure
//! P* and velocity u*, used in place of the pressure average and of u_b:
//! dρ_a/dt = 2 ρ_a Σ V_b (u_a − u*)·∇W, du_a/dt = −2 Σ m_b P*/(ρ_a ρ_b) ∇W. The pressure jump
//! in u* diffuses density (in place of δ-SPH; its hydrostatic part left out); the velocity jump in P* is limited to
//! compressing pairs, ∝ (ΔU)² while small (the low-dissipation limiter), so it damps shocks
//! without the shear dissipation of artificial viscosity. Both jumps act between fluid particles
//! only: against a wall particle P* is the pressure mean and u* the velocity mean (see
//! `pair_state` for why).

use glam::DVec2;

use crate::ecs::resources::SimParams;
use crate::numerics::kernel_correction::GradientCorrection;
use crate::numerics::kernels::Kernel;
use crate::numerics::pair_term::{Pair, PairTerm};

/// The limiter's slope: full acoustic dissipation from ΔU = c0/3 on.
const LIMITER_SLOPE: f64 = 3.0;

/// The Riemann continuity and pressure terms, with ∇W taken as `G` gives it.
#[derive(Clone, Copy, Debug)]
pub struct Riemann<G: GradientCorrection> {
    /// ρ0 c0, the acoustic impedance, kg/(m² s).
    impedance: f64,
    /// 1/c0, s/m.
    inv_c: f64,
    /// 1/(2 ρ0 c0), m² s/kg.
    inv_2z: f64,
    /// ρ0 g, Pa/m: the hydrostatic part of a pressure jump, which must not diffuse.
    rho0_g: DVec2,
    grad: G,
}

impl<G: GradientCorrection> Riemann<G> {
    /// The terms for the run's ρ0 and sound speed, with kernel `K`'s gradient correction.
    pub fn new<K: Kernel>(params: &SimParams) -> Self {
        Riemann {
            impedance: params.rho0 * params.sound_speed,
            inv_c: 1.0 / params.sound_speed,
            inv_2z: 0.5 / (params.rho0 * params.sound_speed),
            rho0_g: params.gravity * params.rho0,
            grad: G::new::<K>(params),
        }
    }

    /// (P*, u*) of the pair: left state a, right state b, along e from a to b; `jump` is the
    /// part of p_a − p_b that drives u* (the non-hydrostatic part), `damp` scales the velocity
    /// jump's dissipation in P* (1 between fluid particles, 0 against a wall).
    #[inline(always)]
    pub fn star_state(
        &self,
        (pa, pb, jump): (f64, f64, f64),
        ua: DVec2,
        ub: DVec2,
        e: DVec2,
        damp: f64,
    ) -> (f64, DVec2) {
        // Positive when a and b approach each other.
        let du = (ua - ub).dot(e);
        let limiter = damp * (LIMITER_SLOPE * (du * self.inv_c).max(0.0)).min(1.0);
        let p_star = 0.5 * (pa + pb) + 0.5 * self.impedance * du * limiter;
        let u_star = 0.5 * (ua + ub) + e * (jump * self.inv_2z);
        (p_star, u_star)
    }

    /// (P*, u*) of pair `p`, its pressure jump scaled by `fluid_b` (1 between fluid particles).
    #[inline(always)]
    fn pair_state(&self, p: &Pair, fluid_b: f64) -> (f64, DVec2) {
        // r_ab = r_a − r_b, so the direction from a to b is −r_ab/r; the row loop visits a
        // itself (r = 0, ∇W = 0), where the guard keeps e finite.
        let e = p.rab * (-1.0 / p.r.max(f64::MIN_POSITIVE));
        let (pa, pb) = (p.p_a, p.p_b);
        // The pressure jump diffuses density. Its hydrostatic part ρ0 g·r_ab is left out (as
        // Fourtakas et al. do for δ-SPH), else a still tank's density gradient diffuses away
        // and the water sinks; and it acts between fluid particles only, since a wall
        // particle's density holds the fluid off the wall and would pull the fluid's up.
        let jump = fluid_b * (pa - pb - self.rho0_g.dot(p.rab));
        // Nor is the velocity jump damped against a wall particle: along e it has a tangential
        // part for every oblique pair, so a fluid particle sliding along a slip wall was braked
        // (friction the wall does not have), and the dynamic wall's own density already holds
        // the fluid off. With it the accurate preset's surge front lagged the other presets'
        // and its far-wall plateau sat a third below theirs (docs/VALIDATION.md, 2026-12-22).
        self.star_state((pa, pb, jump), p.u_a, p.u_b, e, fluid_b)
    }
}

impl<G: GradientCorrection> PairTerm for Riemann<G> {
    // Every part is a multiple of ∇W (or u_ab), zero for a particle with itself.
    const ZERO_AT_SELF: bool = true;
    const BASE: bool = false;
    #[inline(always)]
    fn add(&self, p: &Pair, drho: &mut f64, acc: &mut DVec2) {
        let ua = p.u_a;
        let (p_star, u_star) = self.pair_state(p, p.fluid_b);
        let g = self.grad.grad(p);
        *drho += 2.0 * p.rho_a * p.vol_b * (ua - u_star).dot(g);
        *acc -= g * (2.0 * p.m_b * p_star / (p.rho_a * p.rho_b));
    }
    /// P* and u* are the same seen from a or from b (e, the velocity jump's sign and the
    /// pressure jump all turn over together), so one star state serves both halves.
    #[inline(always)]
    fn add_pair(
        &self,
        p: &Pair,
        drho_a: &mut f64,
        acc_a: &mut DVec2,
        drho_b: &mut f64,
        acc_b: &mut DVec2,
    ) {
        let (ua, ub) = (p.u_a, p.u_b);
        let (p_star, u_star) = self.pair_state(p, 1.0);
        let (ga, gb) = self.grad.grad_both(p);
        *drho_a += 2.0 * p.rho_a * p.vol_b * (ua - u_star).dot(ga);
        *drho_b += 2.0 * p.rho_b * p.vol_a * (ub - u_star).dot(gb);
        let q = 2.0 * p_star / (p.rho_a * p.rho_b);
        *acc_a -= ga * (p.m_b * q);
        *acc_b -= gb * (p.m_a * q);
    }
    fn names(&self, out: &mut Vec<&'static str>) {
        out.push("Riemann continuity and pressure (Zhang et al. 2017)");
        if !G::NAME.is_empty() {
            out.push(
                G::NAME
                    .trim_start()
                    .trim_start_matches('(')
                    .trim_end_matches(')'),
            );
        }
    }
}
