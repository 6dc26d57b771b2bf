//! Viscous terms of the momentum equation, each a type: the separate momentum loop takes them
//! as [`ViscousTerm`], the one-pass interaction loop as [`PairTerm`].

use glam::DVec2;

use crate::ecs::resources::SimParams;
use crate::numerics::pair_term::{Pair, PairTerm};

/// A viscous pair term, resolved per scene into the momentum loop at compile time.
pub trait ViscousTerm: Copy + Send + Sync + 'static {
    /// Name shown in the plan.
    const NAME: &'static str;
    /// Builds the term from the run's parameters.
    fn new(params: &SimParams) -> Self;
    /// Contribution of b to du_a/dt; `fluid_b` is 1 for a fluid neighbour, 0 for a wall or ghost.
    // Scalars, not a struct, so the separate momentum loop inlines it without building one.
    #[allow(clippy::too_many_arguments)]
    fn pair(
        &self,
        m_b: f64,
        rho_a: f64,
        rho_b: f64,
        uab: DVec2,
        rab: DVec2,
        r: f64,
        grad: DVec2,
        fluid_b: f64,
    ) -> DVec2;
}

/// No viscous term (μ = 0).
#[derive(Clone, Copy, Debug)]
pub struct Inviscid;

impl ViscousTerm for Inviscid {
    const NAME: &'static str = "inviscid";
    fn new(_: &SimParams) -> Self {
        Inviscid
    }
    #[inline(always)]
    fn pair(&self, _: f64, _: f64, _: f64, _: DVec2, _: DVec2, _: f64, _: DVec2, _: f64) -> DVec2 {
        DVec2::ZERO
    }
}

/// The shared part of the laminar terms: m_b 2μ/D · u_ab (r_ab·∇W)/(|r_ab|² + 0.01h²), D the
/// density factor that distinguishes them. The 0.01h² guard keeps r → 0 finite. Fluid neighbours
/// only: the walls are slip walls, so they exert no shear.
#[derive(Clone, Copy, Debug)]
pub struct Laminar {
    two_mu: f64,
    eta2: f64,
}

impl Laminar {
    fn new(p: &SimParams) -> Self {
        Laminar {
            two_mu: 2.0 * p.viscosity,
            eta2: 0.01 * p.h * p.h,
        }
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn term(
        &self,
        m_b: f64,
        density_factor: f64,
        uab: DVec2,
        rab: DVec2,
        grad: DVec2,
        fluid_b: f64,
    ) -> DVec2 {
        // One division, of scalars known before the square root: it overlaps the kernel's chain.
        let d = density_factor * (rab.length_squared() + self.eta2);
        uab * (fluid_b * m_b * self.two_mu / d * rab.dot(grad))
    }
}

/// The paper's laminar term, eq. (11): density factor (ρ_a+ρ_b)² (the paper has no r → 0 guard).
#[derive(Clone, Copy, Debug)]
pub struct PaperLaminar(Laminar);

impl ViscousTerm for PaperLaminar {
    const NAME: &'static str = "laminar (paper eq. 11)";
    fn new(p: &SimParams) -> Self {
        PaperLaminar(Laminar::new(p))
    }
    #[inline(always)]
    fn pair(
        &self,
        m_b: f64,
        rho_a: f64,
        rho_b: f64,
        uab: DVec2,
        rab: DVec2,
        _: f64,
        grad: DVec2,
        fluid_b: f64,
    ) -> DVec2 {
        let s = rho_a + rho_b;
        self.0.term(m_b, s * s, uab, rab, grad, fluid_b)
    }
}

/// Morris et al. (1997): density factor ρ_a ρ_b.
#[derive(Clone, Copy, Debug)]
pub struct Morris(Laminar);

impl ViscousTerm for Morris {
    const NAME: &'static str = "Morris laminar";
    fn new(p: &SimParams) -> Self {
        Morris(Laminar::new(p))
    }
    #[inline(always)]
    fn pair(
        &self,
        m_b: f64,
        rho_a: f64,
        rho_b: f64,
        uab: DVec2,
        rab: DVec2,
        _: f64,
        grad: DVec2,
        fluid_b: f64,
    ) -> DVec2 {
        self.0.term(m_b, rho_a * rho_b, uab, rab, grad, fluid_b)
    }
}

/// Monaghan (1992) artificial viscosity: −m_b Π_ab ∇W with Π_ab = −α C h (u_ab·r_ab)/(ρ̄ (r² + η²))
/// for approaching pairs, walls included (as DualSPHysics does).
#[derive(Clone, Copy, Debug)]
pub struct Artificial {
    alpha_c_h: f64,
    eta2: f64,
}

impl ViscousTerm for Artificial {
    const NAME: &'static str = "artificial (Monaghan α)";
    fn new(p: &SimParams) -> Self {
        Artificial {
            alpha_c_h: p.alpha * p.sound_speed * p.h,
            eta2: 0.01 * p.h * p.h,
        }
    }
    #[inline(always)]
    fn pair(
        &self,
        m_b: f64,
        rho_a: f64,
        rho_b: f64,
        uab: DVec2,
        rab: DVec2,
        _: f64,
        grad: DVec2,
        _: f64,
    ) -> DVec2 {
        // Only approaching pairs (u·r < 0) are damped; min() keeps the loop branch-free.
        let ur = uab.dot(rab).min(0.0);
        // |r_ab|² from r_ab, not r: Π then does not wait on the square root.
        let pi =
            -self.alpha_c_h * ur / (0.5 * (rho_a + rho_b) * (rab.length_squared() + self.eta2));
        -grad * (m_b * pi)
    }
}

/// The viscous terms as pair terms, with the shear mask of the walls.
macro_rules! viscous_pair_term {
    ($($t:ty),*) => {$(
        impl PairTerm for $t {
            // Every part is a multiple of ∇W, zero at r = 0.
            const ZERO_AT_SELF: bool = true;
            #[inline(always)]
            fn add(&self, p: &Pair, _: &mut f64, acc: &mut DVec2) {
                *acc += self.pair(p.m_b, p.rho_a, p.rho_b, p.uab, p.rab, p.r, p.grad, p.shear);
            }
            /// Each term is m_b times a part antisymmetric in (a, b): computed once, b's half
            /// is −m_a times it.
            #[inline(always)]
            fn add_pair(
                &self,
                p: &Pair,
                _: &mut f64,
                acc_a: &mut DVec2,
                _: &mut f64,
                acc_b: &mut DVec2,
            ) {
                let f = self.pair(1.0, p.rho_a, p.rho_b, p.uab, p.rab, p.r, p.grad, p.shear);
                *acc_a += f * p.m_b;
                *acc_b -= f * p.m_a;
            }
            fn names(&self, out: &mut Vec<&'static str>) {
                out.push(<$t as ViscousTerm>::NAME);
            }
        }
    )*};
}

viscous_pair_term!(PaperLaminar, Morris, Artificial);

/// No viscous term adds nothing.
impl PairTerm for Inviscid {
    // Every part is a multiple of ∇W (or u_ab), zero for a particle with itself.
    const ZERO_AT_SELF: bool = true;
    #[inline(always)]
    fn add(&self, _: &Pair, _: &mut f64, _: &mut DVec2) {}
    #[inline(always)]
    fn add_pair(&self, _: &Pair, _: &mut f64, _: &mut DVec2, _: &mut f64, _: &mut DVec2) {}
    fn names(&self, _: &mut Vec<&'static str>) {}
}
