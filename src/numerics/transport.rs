//! The transport-velocity formulation (Adami, Hu & Adams 2013, JCP 241): particles move with
//! ũ = u + δu, where δu = −(Δt/2) (p_b/m_a) Σ_b (V_a² + V_b²) ∇_a W_ab is the half-step kick of a
//! constant background pressure p_b (zero on a uniform lattice, away from clumps elsewhere), and
//! the momentum equation gains the divergence of A = ρ u ⊗ δu, the momentum the particles carry
//! by moving at ũ instead of u:
//! du_a/dt += (1/m_a) Σ_b (V_a² + V_b²) ½ (A_a + A_b)·∇_a W_ab.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::ecs::resources::SimParams;
use crate::numerics::pair_term::{Pair, PairTerm};
use crate::numerics::shifting::limit;
use crate::scene::TransportOptions;

/// The transport law of a scene, resolved to SI units once.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct TransportLaw {
    /// Background pressure p_b, Pa.
    pub background_pressure: f64,
    /// Largest displacement Δt |δu| per step, m.
    pub max_shift: f64,
}

impl TransportLaw {
    /// The law of `o` for a run with these parameters (p_b = ρ0 C² unless the scene gives it).
    pub fn new(o: &TransportOptions, params: &SimParams) -> Self {
        let c = params.sound_speed;
        TransportLaw {
            background_pressure: o.background_pressure.unwrap_or(params.rho0 * c * c),
            max_shift: o.max_shift * params.h,
        }
    }

    /// δu of a particle of mass `m_a` whose sum Σ_b (V_a² + V_b²) ∇_a W_ab is `sum`, for a step
    /// of `dt`; limited so that the step's displacement Δt |δu| stays within `max_shift`.
    pub fn offset(&self, sum: DVec2, m_a: f64, dt: f64) -> DVec2 {
        let du = sum * (-0.5 * dt * self.background_pressure / m_a);
        limit(du * dt, self.max_shift) / dt
    }
}

/// The stress term ½ (A_a + A_b)·∇W of the transport velocity, A = ρ u ⊗ δu, between fluid
/// particles; reads δu from `SolverArrays::transport`.
#[derive(Clone, Copy, Debug, Default)]
pub struct TransportStress;

impl PairTerm for TransportStress {
    // Both fluxes are multiples of ∇W, zero for a particle with itself.
    const ZERO_AT_SELF: bool = true;
    #[inline(always)]
    fn add(&self, p: &Pair, _drho: &mut f64, acc: &mut DVec2) {
        let a = p.arrays;
        let (i, b) = (p.a, p.b);
        let (vol_a, vol_b) = (a.mass[i] / p.rho_a, p.vol_b);
        // (A·∇W) = ρ u (δu·∇W) for A = ρ u ⊗ δu.
        let flux_a = a.vel[i] * (p.rho_a * a.transport[i].dot(p.grad));
        let flux_b = a.vel[b] * (p.rho_b * a.transport[b].dot(p.grad));
        let w = (vol_a * vol_a + vol_b * vol_b) / a.mass[i] * 0.5 * p.fluid_b;
        *acc += (flux_a + flux_b) * w;
    }
    /// Seen from b both fluxes change sign with ∇W and the weight divides by m_b: one sum
    /// serves both halves.
    #[inline(always)]
    fn add_pair(&self, p: &Pair, _: &mut f64, acc_a: &mut DVec2, _: &mut f64, acc_b: &mut DVec2) {
        let a = p.arrays;
        let (i, b) = (p.a, p.b);
        let (m_a, vol_b) = (a.mass[i], p.vol_b);
        let vol_a = m_a / p.rho_a;
        let flux_a = a.vel[i] * (p.rho_a * a.transport[i].dot(p.grad));
        let flux_b = a.vel[b] * (p.rho_b * a.transport[b].dot(p.grad));
        let s = (flux_a + flux_b) * (0.5 * (vol_a * vol_a + vol_b * vol_b));
        *acc_a += s / m_a;
        *acc_b -= s / p.m_b;
    }
    fn names(&self, out: &mut Vec<&'static str>) {
        out.push("transport-velocity stress");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> TransportLaw {
        TransportLaw {
            background_pressure: 1.0e5,
            max_shift: 1.0e-3,
        }
    }

    #[test]
    fn the_offset_is_a_half_step_kick_of_the_background_pressure() {
        let du = law().offset(DVec2::new(1.0e-9, 0.0), 0.4, 1.0e-4);
        // −(Δt/2)(p_b/m) Σ = −0.5e-4 · 1e5 / 0.4 · 1e-9
        assert!((du.x + 1.25e-8).abs() < 1e-20, "{du}");
        assert_eq!(du.y, 0.0);
    }

    #[test]
    fn the_displacement_is_limited() {
        let du = law().offset(DVec2::new(0.0, 1.0), 0.4, 1.0e-4);
        assert!((du.length() * 1.0e-4 - 1.0e-3).abs() < 1e-15, "{du}");
        assert!(du.y < 0.0);
    }
}
