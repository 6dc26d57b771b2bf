//! Time integration. The paper names no integrator; sph-ecs uses the symplectic
//! predictor-corrector of DualSPHysics (position Verlet in two half steps), which stays stable
//! with density terms where leapfrogging them does not.

use bevy_ecs::prelude::*;

use crate::components::Kind;
use crate::resources::{SimClock, SimParams, Stage};
use crate::solver_arrays::SolverArrays;

/// One half of the symplectic step on the arrays; advances the clock after the corrector.
///
/// Predictor: u½ = uⁿ + Δt/2 aⁿ, r½ = rⁿ + Δt/2 uⁿ, ρ½ = ρⁿ + Δt/2 Dⁿ.
/// Corrector: uⁿ⁺¹ = uⁿ + Δt a½, rⁿ⁺¹ = rⁿ + Δt/2 (uⁿ + uⁿ⁺¹), ρⁿ⁺¹ = ρⁿ (2 − ε)/(2 + ε),
/// ε = −(D½/ρ½) Δt.
///
/// Wall particles never pull fluid: their density is kept ≥ ρ0 (p ≥ 0), as DualSPHysics does for
/// its boundary particles. The paper is silent; without it, fluid sticks to the walls it leaves.
pub fn symplectic_stage(a: &mut SolverArrays, dt: f64, rho0: f64, stage: Stage) {
    let n = a.len();
    match stage {
        Stage::Predictor => {
            a.pos0.clear();
            a.pos0.extend_from_slice(&a.pos);
            a.vel0.clear();
            a.vel0.extend_from_slice(&a.vel);
            a.rho0.clear();
            a.rho0.extend_from_slice(&a.rho);
            let h = 0.5 * dt;
            for i in 0..n {
                match a.kind[i] {
                    Kind::Fluid => {
                        a.vel[i] = a.vel0[i] + a.acc[i] * h;
                        a.pos[i] = a.pos0[i] + a.vel0[i] * h;
                        a.rho[i] = a.rho0[i] + a.drho[i] * h;
                    }
                    Kind::Wall => a.rho[i] = (a.rho0[i] + a.drho[i] * h).max(rho0),
                    Kind::Ghost => {}
                }
            }
        }
        Stage::Corrector => {
            for i in 0..n {
                match a.kind[i] {
                    Kind::Fluid => {
                        let v = a.vel0[i] + a.acc[i] * dt;
                        a.pos[i] = a.pos0[i] + (a.vel0[i] + v) * (0.5 * dt);
                        a.vel[i] = v;
                        let eps = -a.drho[i] / a.rho[i] * dt;
                        a.rho[i] = a.rho0[i] * (2.0 - eps) / (2.0 + eps);
                    }
                    Kind::Wall => {
                        let eps = -a.drho[i] / a.rho[i] * dt;
                        a.rho[i] = (a.rho0[i] * (2.0 - eps) / (2.0 + eps)).max(rho0);
                    }
                    Kind::Ghost => {}
                }
            }
        }
    }
}

/// System: the symplectic integrator for the current [`Stage`].
pub fn symplectic(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
    stage: Res<Stage>,
    mut clock: ResMut<SimClock>,
) {
    symplectic_stage(&mut arrays, params.dt, params.rho0, *stage);
    if *stage == Stage::Corrector {
        clock.step += 1;
        clock.time = clock.step as f64 * params.dt;
    }
}
