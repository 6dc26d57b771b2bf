//! Time integration. The paper names no integrator; sph-ecs uses the symplectic
//! predictor-corrector of DualSPHysics (position Verlet in two half steps), which stays stable
//! with density terms where leapfrogging them does not.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::ecs::resources::{Integrator, SimClock, SimParams, Stage, TimeStep};
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};

/// One half of the symplectic step on the arrays; advances the clock after the corrector.
///
/// Predictor: u½ = uⁿ + Δt/2 aⁿ, r½ = rⁿ + Δt/2 uⁿ, ρ½ = ρⁿ + Δt/2 Dⁿ.
/// Corrector: uⁿ⁺¹ = uⁿ + Δt a½, rⁿ⁺¹ = rⁿ + Δt/2 (uⁿ + uⁿ⁺¹), ρⁿ⁺¹ = ρⁿ (2 − ε)/(2 + ε),
/// ε = −(D½/ρ½) Δt.
///
/// Wall particles never pull fluid: their density is kept ≥ ρ0 (p ≥ 0), as DualSPHysics does for
/// its boundary particles. The paper is silent; without it, fluid sticks to the walls it leaves.
pub fn symplectic_stage(a: &mut SolverArrays, dt: f64, rho0: f64, stage: Stage) {
    let SolverArrays {
        kind,
        pos,
        vel,
        rho,
        acc,
        drho,
        pos0,
        vel0,
        rho0: rho_start,
        ..
    } = a;
    let (kind, acc, drho) = (&kind[..], &acc[..], &drho[..]);
    match stage {
        Stage::Predictor => {
            // The start-of-step copies are taken in the same parallel pass, not by a serial
            // memcpy before it (it did not scale with threads).
            let n = pos.len();
            pos0.resize(n, glam::DVec2::ZERO);
            vel0.resize(n, glam::DVec2::ZERO);
            rho_start.resize(n, 0.0);
            let h = 0.5 * dt;
            let starts = pos0
                .par_iter_mut()
                .zip(vel0.par_iter_mut())
                .zip(rho_start.par_iter_mut());
            pos.par_iter_mut()
                .zip(vel.par_iter_mut())
                .zip(rho.par_iter_mut())
                .zip(starts)
                .enumerate()
                .with_min_len(PAR_MIN_LEN)
                .for_each(|(i, (((x, u), r), ((x0, u0), r0)))| {
                    (*x0, *u0, *r0) = (*x, *u, *r);
                    match kind[i] {
                        Kind::Fluid => {
                            *u = *u0 + acc[i] * h;
                            *x = *x0 + *u0 * h;
                            *r = *r0 + drho[i] * h;
                        }
                        Kind::Wall => *r = (*r0 + drho[i] * h).max(rho0),
                        Kind::Ghost => {}
                    }
                });
        }
        Stage::Corrector => {
            let (pos0, vel0, rho_start) = (&pos0[..], &vel0[..], &rho_start[..]);
            for_each_state(pos, vel, rho, |i, x, u, r| match kind[i] {
                Kind::Fluid => {
                    let v = vel0[i] + acc[i] * dt;
                    *x = pos0[i] + (vel0[i] + v) * (0.5 * dt);
                    *u = v;
                    let eps = -drho[i] / *r * dt;
                    *r = rho_start[i] * (2.0 - eps) / (2.0 + eps);
                }
                Kind::Wall => {
                    let eps = -drho[i] / *r * dt;
                    *r = (rho_start[i] * (2.0 - eps) / (2.0 + eps)).max(rho0);
                }
                Kind::Ghost => {}
            });
        }
        Stage::Full => debug_assert!(false, "the symplectic scheme has no single-stage step"),
    }
}

/// Calls `f(i, x, u, ρ)` on every slot's position, velocity and density, in parallel.
fn for_each_state(
    pos: &mut [glam::DVec2],
    vel: &mut [glam::DVec2],
    rho: &mut [f64],
    f: impl Fn(usize, &mut glam::DVec2, &mut glam::DVec2, &mut f64) + Sync + Send,
) {
    pos.par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(rho.par_iter_mut())
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(i, ((x, u), r))| f(i, x, u, r));
}

/// System: the symplectic integrator for the current [`Stage`].
pub fn symplectic(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
    stage: Res<Stage>,
    mut clock: ResMut<SimClock>,
    mut ts: ResMut<TimeStep>,
) {
    symplectic_stage(&mut arrays, ts.dt, params.rho0, *stage);
    if *stage == Stage::Corrector {
        advance_clock(&mut clock, &mut ts, &arrays);
    }
}

/// Counts the step and advances the time; records the largest fluid acceleration for the next
/// adaptive step. A fixed step's time is step × Δt, so it does not accumulate rounding.
fn advance_clock(clock: &mut SimClock, ts: &mut TimeStep, arrays: &SolverArrays) {
    clock.step += 1;
    clock.time = match ts.adaptive {
        Some(_) => clock.time + ts.dt,
        None => clock.step as f64 * ts.dt,
    };
    if ts.adaptive.is_some() {
        // Periodic images' one-sided accelerations do not count.
        ts.max_acc = (0..arrays.len())
            .filter(|&i| arrays.is_real(i))
            .map(|i| arrays.acc[i].length() * arrays.fluid_mask[i])
            .fold(0.0, f64::max);
    }
}

/// Start-of-step velocity and density of the previous step, per entity, for the Verlet scheme.
#[derive(Resource, Default, Debug)]
pub struct VerletHistory {
    /// uⁿ⁻¹ by `Entity::index_u32()`.
    pub vel: Vec<glam::DVec2>,
    /// ρⁿ⁻¹ by `Entity::index_u32()`.
    pub rho: Vec<f64>,
    /// Whether the entry holds a value (false until the particle's first step).
    pub valid: Vec<bool>,
}

/// Monaghan's Verlet step: uⁿ⁺¹ = uⁿ⁻¹ + 2Δt aⁿ, rⁿ⁺¹ = rⁿ + Δt uⁿ + Δt²/2 aⁿ, ρⁿ⁺¹ = ρⁿ⁻¹ + 2Δt Dⁿ,
/// with a forward-Euler step instead every `euler_every` steps (and on a particle's first step)
/// to damp the leapfrog's odd-even decoupling.
pub fn verlet_stage(
    a: &mut SolverArrays,
    hist: &mut VerletHistory,
    dt: f64,
    rho0: f64,
    euler: bool,
) {
    let need = a
        .entity
        .iter()
        .filter(|e| **e != Entity::PLACEHOLDER)
        .map(|e| e.index_u32() as usize + 1)
        .max()
        .unwrap_or(0);
    if hist.vel.len() < need {
        hist.vel.resize(need, glam::DVec2::ZERO);
        hist.rho.resize(need, 0.0);
        hist.valid.resize(need, false);
    }
    for i in 0..a.len() {
        if !a.is_real(i) {
            continue; // a periodic image: refreshed from its source, not integrated
        }
        let k = a.entity[i].index_u32() as usize;
        let leap = !euler && hist.valid[k];
        let (u, rho) = (a.vel[i], a.rho[i]);
        match a.kind[i] {
            Kind::Fluid => {
                a.pos[i] += u * dt + a.acc[i] * (0.5 * dt * dt);
                a.vel[i] = if leap {
                    hist.vel[k] + a.acc[i] * (2.0 * dt)
                } else {
                    u + a.acc[i] * dt
                };
                a.rho[i] = if leap {
                    hist.rho[k] + a.drho[i] * (2.0 * dt)
                } else {
                    rho + a.drho[i] * dt
                };
            }
            Kind::Wall => {
                let next = if leap {
                    hist.rho[k] + a.drho[i] * (2.0 * dt)
                } else {
                    rho + a.drho[i] * dt
                };
                a.rho[i] = next.max(rho0);
            }
            Kind::Ghost => {}
        }
        hist.vel[k] = u;
        hist.rho[k] = rho;
        hist.valid[k] = true;
    }
}

/// System: the Verlet integrator, Euler every `euler_every` steps as the [`Integrator`] says.
pub fn verlet(
    mut arrays: ResMut<SolverArrays>,
    mut hist: ResMut<VerletHistory>,
    params: Res<SimParams>,
    integrator: Res<Integrator>,
    mut clock: ResMut<SimClock>,
    mut ts: ResMut<TimeStep>,
) {
    let every = match *integrator {
        Integrator::Verlet { euler_every } => euler_every.max(1) as u64,
        _ => 1,
    };
    let euler = clock.step.is_multiple_of(every);
    verlet_stage(&mut arrays, &mut hist, ts.dt, params.rho0, euler);
    advance_clock(&mut clock, &mut ts, &arrays);
}
