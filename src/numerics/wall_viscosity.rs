//! The Morris laminar term with Morris, Fox & Zhu's (1997) no-slip walls: a wall particle B
//! behind a planar tank wall takes, in the viscous term of fluid particle A only, the velocity
//! v_B = v_w − (d_B/d_A)(v_A − v_w) (d = normal distance to the wall plane, v_w the wall's own
//! velocity), so u_A − u_B = β (v_A − v_w) with β = min(β_max, 1 + d_B/d_A). That continues a
//! linear profile through the wall exactly, however deep B lies; the Shepard average of Adami
//! et al. (2012) gives every layer nearly the same velocity and so too little shear from the
//! deeper ones. The pair sum is divided by its value on the initial square lattice, so the
//! lattice reproduces the exact Laplacian of a quadratic field: at WendlandC2, h = 1.3 l0 the
//! plain sum (with its 0.01 h² guard and the volume 1/Σ W of eq. 17) is 4.7 % short, a bias that
//! does not fall with l0 because h/l0 is fixed.

use glam::DVec2;

use crate::ecs::components::Kind;
use crate::ecs::resources::{SimParams, WallPlanes};
use crate::numerics::kernels::Kernel;
use crate::numerics::pair_term::{Pair, PairTerm};

/// Morris laminar viscosity with Morris–Fox–Zhu wall velocities at the tank's planar walls.
#[derive(Clone, Copy, Debug)]
pub struct MorrisWalls {
    /// 2μ divided by the lattice value of the pair sum, Pa·s.
    two_mu: f64,
    /// The r → 0 guard 0.01 h², m².
    eta2: f64,
    /// Largest β: bounds the wall shear on a fluid particle that comes close to the wall.
    beta_max: f64,
    /// The walls whose particles take the extrapolated velocity.
    walls: WallPlanes,
}

impl MorrisWalls {
    /// The term for kernel `K` and the scene's parameters, with β capped at `beta_max`.
    pub fn new<K: Kernel>(p: &SimParams, beta_max: f64) -> Self {
        let eta2 = 0.01 * p.h * p.h;
        let lattice = lattice_laplacian(&K::new(p.h), p.spacing, eta2);
        MorrisWalls {
            two_mu: 2.0 * p.viscosity / lattice,
            eta2,
            beta_max,
            walls: p.walls,
        }
    }

    /// u_A − u_B of the viscous term: β (v_A − v_w) for a wall particle behind a planar wall
    /// (zero at slip walls), the loop's `uab` × shear mask for any other neighbour.
    #[inline(always)]
    fn relative_velocity(&self, p: &Pair) -> DVec2 {
        let arr = p.arrays;
        if p.fluid_b == 0.0
            && arr.kind[p.b] == Kind::Wall
            && let Some((n, k, d_b)) = self.walls.behind(arr.pos[p.b])
        {
            let d_a = n.dot(arr.pos[p.a]) - k;
            // A fluid particle on or past the wall line gets the cap, not a division by ~0.
            let beta = if d_a > 0.0 {
                (1.0 + d_b / d_a).min(self.beta_max)
            } else {
                self.beta_max
            };
            return (p.u_a - p.u_b) * (beta * p.shear);
        }
        p.uab * p.shear
    }

    /// 2μ (r_ab·∇W) / (ρ_a ρ_b (r² + η²)), over the lattice value: symmetric in (a, b).
    #[inline(always)]
    fn factor(&self, p: &Pair) -> f64 {
        self.two_mu * p.rab.dot(p.grad) / (p.rho_a * p.rho_b * (p.r * p.r + self.eta2))
    }
}

impl PairTerm for MorrisWalls {
    // Every part is a multiple of ∇W (or u_ab), zero for a particle with itself.
    const ZERO_AT_SELF: bool = true;
    #[inline(always)]
    fn add(&self, p: &Pair, _: &mut f64, acc: &mut DVec2) {
        *acc += self.relative_velocity(p) * (p.m_b * self.factor(p));
    }
    /// Between fluid particles the force is m_b (resp. −m_a) times one antisymmetric part.
    #[inline(always)]
    fn add_pair(&self, p: &Pair, _: &mut f64, acc_a: &mut DVec2, _: &mut f64, acc_b: &mut DVec2) {
        let v = p.uab * (p.shear * self.factor(p));
        *acc_a += v * p.m_b;
        *acc_b -= v * p.m_a;
    }
    fn names(&self, out: &mut Vec<&'static str>) {
        out.push("Morris laminar, Morris–Fox–Zhu no-slip walls");
    }
}

/// The pair sum Σ_b 2 V (u_a − u_b)(r_ab·∇W)/(r² + η²) for u = y²/2 (exact Laplacian 1) at a
/// particle of the square lattice of spacing `l0`, with V = 1/Σ_b W, the volume of eq. (17).
pub fn lattice_laplacian<K: Kernel>(k: &K, l0: f64, eta2: f64) -> f64 {
    let n = (k.support() / l0).ceil() as i32 + 1;
    let (mut sum_w, mut sum) = (0.0, 0.0);
    for i in -n..=n {
        for j in -n..=n {
            // a at the origin, so r_ab = −r_b and u_a − u_b = −y_b²/2.
            let rab = DVec2::new(i as f64 * l0, j as f64 * l0);
            let r = rab.length();
            sum_w += k.w(r);
            if r > 0.0 {
                sum += -rab.y * rab.y * rab.dot(k.grad(rab, r)) / (r * r + eta2);
            }
        }
    }
    sum / sum_w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::kernels::WendlandC2;

    #[test]
    fn the_lattice_sum_of_wendland_at_1_3_is_short_of_the_exact_laplacian() {
        // The bias the normalisation removes (the Poiseuille over-speed it caused was 5 %).
        let l0 = 0.01;
        let h = 1.3 * l0;
        let s = lattice_laplacian(&WendlandC2::new(h), l0, 0.01 * h * h);
        assert!((s - 0.9527).abs() < 1e-3, "lattice Laplacian {s}");
        let wide = lattice_laplacian(&WendlandC2::new(3.0 * l0), l0, 0.0);
        assert!((wide - 1.0).abs() < 1e-3, "a wide kernel converges: {wide}");
    }
}
