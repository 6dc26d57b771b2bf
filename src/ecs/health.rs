//! The run's health record: whether a check failed and what was dropped. Systems write it, the
//! driver reads it and run conditions test it.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::ecs::components::Kind;
use crate::ecs::resources::SimClock;

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The neighbour grid could not be built.
    Neighbours(String),
    /// A particle failed a check.
    Particle {
        /// Which check, with the offending value and the limit.
        check: String,
        /// Step number (the step whose result failed).
        step: u64,
        /// Time at the end of that step, s.
        time: f64,
        /// The particle.
        entity: Entity,
        /// Its kind.
        kind: Kind,
        /// Its position, m.
        pos: DVec2,
        /// Its velocity, m/s.
        vel: DVec2,
        /// Its density, kg/m³.
        rho: f64,
        /// How many other particles failed a check in the same step.
        others: usize,
    },
    /// A component became non-finite after the health check (found by the finite checks).
    NonFinite(String),
    /// Dropping failing particles would exceed the scene's limit.
    TooManyDropped {
        /// The limit, particles.
        limit: u64,
        /// Dropped before this step.
        dropped: u64,
        /// The first failure of this step.
        first: Box<Failure>,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Neighbours(m) => write!(f, "neighbour search failed: {m}"),
            Failure::NonFinite(m) => write!(f, "non-finite value {m}"),
            Failure::Particle {
                check,
                step,
                time,
                entity,
                kind,
                pos,
                vel,
                rho,
                others,
            } => {
                write!(
                    f,
                    "{check}: step {step}, t = {time:.6} s, {} particle {entity} at ({:.6}, {:.6}) m, velocity ({:.4}, {:.4}) m/s, density {rho:.3} kg/m³",
                    kind.name(),
                    pos.x,
                    pos.y,
                    vel.x,
                    vel.y
                )?;
                if *others > 0 {
                    write!(
                        f,
                        " ({others} other particle{} failed too)",
                        if *others == 1 { "" } else { "s" }
                    )?;
                }
                Ok(())
            }
            Failure::TooManyDropped {
                limit,
                dropped,
                first,
            } => write!(
                f,
                "too many particles dropped ({dropped} so far, at most {limit} allowed by health.action): {first}"
            ),
        }
    }
}

impl Failure {
    /// The time of the failed particle state, s, when the failure names one.
    pub fn time(&self) -> Option<f64> {
        match self {
            Failure::Particle { time, .. } => Some(*time),
            Failure::TooManyDropped { first, .. } => first.time(),
            _ => None,
        }
    }
}

/// Health state of the run.
#[derive(Resource, Default, Debug)]
pub struct Health {
    /// Set once; the driver stops the run when it is.
    pub failure: Option<Failure>,
    /// Fluid particles dropped so far (`health.action: Drop`).
    pub dropped: u64,
    /// The particles dropped by the last step, for the driver to report.
    pub dropped_last_step: Vec<Failure>,
    /// The clock after the last step that passed the checks (a stop rolls back to it).
    pub last_good: SimClock,
    /// Where a non-finite value first appeared, when the finite checks are installed.
    pub first_non_finite: Option<String>,
}

impl Health {
    /// Records a failure (the first one wins).
    pub fn fail(&mut self, f: Failure) {
        self.failure.get_or_insert(f);
    }
}

/// Run condition: no health check has failed in this run.
pub fn no_failure(h: Res<Health>) -> bool {
    h.failure.is_none()
}
