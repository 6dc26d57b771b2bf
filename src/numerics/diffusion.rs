//! Density-diffusion (δ-SPH) terms of the continuity equation, each a type: the separate
//! density loop takes them as [`DiffusionTerm`], the one-pass interaction loop as
//! [`PairTerm`].

use glam::DVec2;

use crate::ecs::resources::SimParams;
use crate::numerics::pair_term::{Pair, PairTerm};

/// A density-diffusion term added to the continuity equation, resolved at compile time.
pub trait DiffusionTerm: Copy + Send + Sync + 'static {
    /// Name shown in the plan.
    const NAME: &'static str;
    /// Builds the term from the run's parameters.
    fn new(params: &SimParams) -> Self;
    /// Contribution of fluid neighbour b to dρ_a/dt (both fluid; the caller masks the rest).
    // Scalars, not a struct, so the separate density loop inlines it without building one.
    #[allow(clippy::too_many_arguments)]
    fn pair(
        &self,
        rho_a: f64,
        rho_b: f64,
        y_a: f64,
        y_b: f64,
        vol_b: f64,
        rab: DVec2,
        r: f64,
        grad: DVec2,
    ) -> f64;
}

/// No diffusion: the paper's plain continuity equation.
#[derive(Clone, Copy, Debug)]
pub struct NoDiffusion;

impl DiffusionTerm for NoDiffusion {
    const NAME: &'static str = "no diffusion";
    fn new(_: &SimParams) -> Self {
        NoDiffusion
    }
    #[inline(always)]
    fn pair(&self, _: f64, _: f64, _: f64, _: f64, _: f64, _: DVec2, _: f64, _: DVec2) -> f64 {
        0.0
    }
}

/// Brookshaw's Laplacian factor shared by the δ-SPH terms: 2 δ h C (r_ab·∇W)/(r² + η²) V_b.
/// r² is |r_ab|² from r_ab itself, not the square of the root's r, and the division comes before
/// the product with ∇W: so it runs beside the square root and the kernel instead of after them
/// (the pair pass waits on that chain; measured in docs/PERFORMANCE.md).
#[inline(always)]
fn laplacian_weight(coef: f64, eta2: f64, vol_b: f64, rab: DVec2, grad: DVec2) -> f64 {
    coef * vol_b / (rab.length_squared() + eta2) * rab.dot(grad)
}

/// Molteni & Colagrossi (2009): δ h C ∇²ρ. Drifts still-water pressure downward, because it
/// also diffuses the hydrostatic density gradient.
#[derive(Clone, Copy, Debug)]
pub struct MolteniColagrossi {
    coef: f64,
    eta2: f64,
}

impl DiffusionTerm for MolteniColagrossi {
    const NAME: &'static str = "δ-SPH Molteni-Colagrossi";
    fn new(p: &SimParams) -> Self {
        MolteniColagrossi {
            coef: 2.0 * p.delta * p.h * p.sound_speed,
            eta2: 0.01 * p.h * p.h,
        }
    }
    #[inline(always)]
    fn pair(
        &self,
        rho_a: f64,
        rho_b: f64,
        _: f64,
        _: f64,
        vol_b: f64,
        rab: DVec2,
        _: f64,
        grad: DVec2,
    ) -> f64 {
        (rho_a - rho_b) * laplacian_weight(self.coef, self.eta2, vol_b, rab, grad)
    }
}

/// Fourtakas et al. (2019): diffuses only the dynamic part of the density, ρ − ρ_hydrostatic,
/// so a still tank stays hydrostatic. The hydrostatic part is that of the hydrostatic start.
#[derive(Clone, Copy, Debug)]
pub struct Fourtakas {
    coef: f64,
    eta2: f64,
    rho0: f64,
    /// ρ0 g / B: the hydrostatic density slope factor, 1/m.
    k: f64,
    /// Initial water depth H (the free surface of the hydrostatic start), m.
    depth: f64,
    inv_gamma: f64,
}

impl DiffusionTerm for Fourtakas {
    const NAME: &'static str = "δ-SPH Fourtakas";
    fn new(p: &SimParams) -> Self {
        Fourtakas {
            coef: 2.0 * p.delta * p.h * p.sound_speed,
            eta2: 0.01 * p.h * p.h,
            rho0: p.rho0,
            k: p.rho0 * (-p.gravity.y).max(0.0) / p.tait_b,
            depth: p.depth,
            inv_gamma: 1.0 / p.gamma,
        }
    }
    #[inline(always)]
    fn pair(
        &self,
        rho_a: f64,
        rho_b: f64,
        y_a: f64,
        y_b: f64,
        vol_b: f64,
        rab: DVec2,
        _: f64,
        grad: DVec2,
    ) -> f64 {
        // Hydrostatic ρ_a − ρ_b of the hydrostatic start (18), ρ^H(y) = ρ0 (1 + k (H − y))^(1/γ),
        // expanded about the pair's mean depth d: ρ0/γ · x · (1 + (1/γ − 1) k d), x = k (y_b − y_a).
        // Fourtakas et al. write ρ0((1 + x)^(1/γ) − 1), which leaves ~1.5 % of the hydrostatic
        // gradient to diffuse at mid-depth; this form leaves ~1e-4 and needs no powf per pair
        // (the powf tripled the density loop's cost).
        let x = self.k * (y_b - y_a);
        let depth = self.depth - 0.5 * (y_a + y_b);
        let hydro =
            self.rho0 * self.inv_gamma * x * (1.0 + (self.inv_gamma - 1.0) * self.k * depth);
        (rho_a - rho_b - hydro) * laplacian_weight(self.coef, self.eta2, vol_b, rab, grad)
    }
}

/// The diffusion terms as pair terms: between fluid particles only.
macro_rules! diffusion_pair_term {
    ($($t:ty),*) => {$(
        impl PairTerm for $t {
            // Every part is a multiple of ∇W, zero at r = 0.
            const ZERO_AT_SELF: bool = true;
            #[inline(always)]
            fn add(&self, p: &Pair, drho: &mut f64, _: &mut DVec2) {
                *drho += p.fluid_b
                    * self.pair(p.rho_a, p.rho_b, p.y_a, p.y_b, p.vol_b, p.rab, p.r, p.grad);
            }
            /// Each term is V_b times a part antisymmetric in (a, b) (the density difference
            /// changes sign, r_ab·∇W does not): computed once, b's half is −V_a times it.
            #[inline(always)]
            fn add_pair(
                &self,
                p: &Pair,
                drho_a: &mut f64,
                _: &mut DVec2,
                drho_b: &mut f64,
                _: &mut DVec2,
            ) {
                let d = self.pair(p.rho_a, p.rho_b, p.y_a, p.y_b, 1.0, p.rab, p.r, p.grad);
                *drho_a += d * p.vol_b;
                *drho_b -= d * p.vol_a;
            }
            fn names(&self, out: &mut Vec<&'static str>) {
                out.push(<$t as DiffusionTerm>::NAME);
            }
        }
    )*};
}

diffusion_pair_term!(MolteniColagrossi, Fourtakas);

/// The plain continuity equation adds nothing.
impl PairTerm for NoDiffusion {
    // Every part is a multiple of ∇W (or u_ab), zero for a particle with itself.
    const ZERO_AT_SELF: bool = true;
    #[inline(always)]
    fn add(&self, _: &Pair, _: &mut f64, _: &mut DVec2) {}
    #[inline(always)]
    fn add_pair(&self, _: &Pair, _: &mut f64, _: &mut DVec2, _: &mut f64, _: &mut DVec2) {}
    fn names(&self, _: &mut Vec<&'static str>) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::eos::Tait;
    use crate::numerics::kernels::Kernel;

    #[test]
    fn fourtakas_cancels_a_hydrostatic_density_difference() {
        let p = SimParams {
            rho0: 1000.0,
            gravity: DVec2::new(0.0, -9.81),
            spacing: 0.005,
            h: 0.0065,
            sound_speed: 14.0,
            gamma: 7.0,
            tait_b: 1000.0 * 14.0 * 14.0 / 7.0,
            viscosity: 0.0,
            beta: 0.0,
            delta: 0.1,
            alpha: 0.0,
            dt: 1e-5,
            depth: 0.1,
            domain: (DVec2::ZERO, DVec2::ONE),
            no_slip: 0.0,
            background_pressure: 0.0,
            kernel_support: 0.013,
            walls: Default::default(),
        };
        let eos = Tait {
            rho0: p.rho0,
            b: p.tait_b,
            gamma: p.gamma,
        };
        let f = Fourtakas::new(&p);
        let m = MolteniColagrossi::new(&p);
        // Two particles one spacing apart vertically, both at their hydrostatic density.
        let (ya, yb) = (0.05, 0.05 + p.spacing);
        let (ra, rb) = (
            eos.hydrostatic_density(0.1 - ya, 9.81),
            eos.hydrostatic_density(0.1 - yb, 9.81),
        );
        let rab = DVec2::new(0.0, ya - yb);
        let grad = crate::numerics::kernels::WendlandC2::new(p.h).grad(rab, rab.length());
        let mol = m.pair(ra, rb, ya, yb, 1e-3 * 0.025, rab, rab.length(), grad);
        let fou = f.pair(ra, rb, ya, yb, 1e-3 * 0.025, rab, rab.length(), grad);
        assert!(
            mol.abs() > 0.0,
            "Molteni–Colagrossi diffuses the hydrostatic gradient"
        );
        // What is left is the expansion's second-order error, (k d)² ~ 3e-4 at this depth.
        assert!(
            fou.abs() < 1e-3 * mol.abs(),
            "Fourtakas leaves it: {fou} vs {mol}"
        );
        // Both smooth a dynamic bump: the denser particle loses density.
        let bump = f.pair(ra + 1.0, rb, ya, yb, 1e-3 * 0.025, rab, rab.length(), grad);
        assert!(bump < 0.0);
    }
}
