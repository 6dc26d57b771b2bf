//! Health checks after each step: a run that goes wrong stops with a reason instead of
//! writing garbage.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::components::Kind;
use crate::resources::{SimClock, SimParams};
use crate::solver_arrays::SolverArrays;

/// Health-check settings of a scene (the `health` field).
#[derive(serde::Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct HealthConfig {}

impl HealthConfig {
    /// Checks the values; returns the offending field path (as in the scene) and the message.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        Ok(())
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The neighbour grid could not be built.
    Neighbours(String),
    /// A particle failed a check.
    Particle {
        /// Which check.
        check: &'static str,
        /// Step number.
        step: u64,
        /// Time, s.
        time: f64,
        /// The particle.
        entity: Entity,
        /// Its position, m.
        pos: DVec2,
        /// Its velocity, m/s.
        vel: DVec2,
        /// Its density, kg/m³.
        rho: f64,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Neighbours(m) => write!(f, "neighbour search failed: {m}"),
            Failure::Particle {
                check,
                step,
                time,
                entity,
                pos,
                vel,
                rho,
            } => write!(
                f,
                "{check}: step {step}, t = {time:.6} s, particle {entity} at ({:.6}, {:.6}) m, velocity ({:.4}, {:.4}) m/s, density {rho:.3} kg/m³",
                pos.x, pos.y, vel.x, vel.y
            ),
        }
    }
}

/// The first failure of the run, if any.
#[derive(Resource, Default, Debug)]
pub struct Health {
    /// Set once; the driver stops the run when it is.
    pub failure: Option<Failure>,
}

impl Health {
    /// Records a failure (the first one wins).
    pub fn fail(&mut self, f: Failure) {
        self.failure.get_or_insert(f);
    }
}

/// Checks every fluid particle is finite and inside the domain after the step.
pub fn check_health(
    arrays: Res<SolverArrays>,
    params: Res<SimParams>,
    clock: Res<SimClock>,
    mut health: ResMut<Health>,
) {
    let (lo, hi) = params.domain;
    for i in 0..arrays.len() {
        if arrays.kind[i] != Kind::Fluid {
            continue;
        }
        let (pos, vel, rho) = (arrays.pos[i], arrays.vel[i], arrays.rho[i]);
        let check = if !(pos.is_finite() && vel.is_finite() && rho.is_finite()) {
            "non-finite value"
        } else if pos.cmplt(lo).any() || pos.cmpgt(hi).any() {
            "particle left the domain"
        } else if rho <= 0.0 {
            "non-positive density"
        } else {
            continue;
        };
        health.fail(Failure::Particle {
            check,
            step: clock.step,
            time: clock.time,
            entity: arrays.entity[i],
            pos,
            vel,
            rho,
        });
        return;
    }
}
