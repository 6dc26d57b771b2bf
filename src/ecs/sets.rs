//! Schedule and set labels: the two schedules of a step and their chained sets, named in one
//! place so systems, plugins and the driver all refer to the same order.
//!
//! Like avian's substepping, one time step ([`SphStep`]) runs an exclusive system that runs the
//! stage schedule ([`SphStage`]) once per integrator stage (twice for the symplectic scheme).

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;

/// The schedule run once per time step.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SphStep;

/// The schedule run once per integrator stage, on the solver arrays.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SphStage;

/// The sets of [`SphStep`], in order. `First` and `Last` are for user systems on components.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StepSystems {
    /// User systems before the gather (move a wall, spawn fluid).
    First,
    /// Neighbour rebuild: gather components into cell-sorted arrays.
    Neighbours,
    /// The integrator's stages, each a run of [`SphStage`].
    Stages,
    /// Health checks, then scatter the arrays back to the components.
    Writeback,
    /// User systems after the writeback (gauges, output).
    Last,
}

/// The sets of [`SphStage`], in order. User solver-level systems go into them.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StageSystems {
    /// Pressure from the EOS (the built-in `equation_of_state`; dρ/dt is summed in `Momentum`).
    Density,
    /// Ghosts copy density and pressure from their wall particle.
    Ghosts,
    /// Free-surface particles get ambient pressure.
    FreeSurface,
    /// dρ/dt and accelerations, in one pass over the pairs (`interactions`).
    Momentum,
    /// Forces added to the accelerations after the pair pass (obstacle loads, user forces).
    Forces,
    /// Advance the state.
    Integrate,
}

/// The step sets in their chained order (the plan and the debug checks walk them).
pub const STEP_SETS: [StepSystems; 5] = [
    StepSystems::First,
    StepSystems::Neighbours,
    StepSystems::Stages,
    StepSystems::Writeback,
    StepSystems::Last,
];

/// The stage sets in their chained order.
pub const STAGE_SETS: [StageSystems; 6] = [
    StageSystems::Density,
    StageSystems::Ghosts,
    StageSystems::FreeSurface,
    StageSystems::Momentum,
    StageSystems::Forces,
    StageSystems::Integrate,
];

/// Where a registered system runs: a set of the step schedule or of the stage schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Slot {
    /// A set of [`SphStep`], on components.
    Step(StepSystems),
    /// A set of [`SphStage`], on the solver arrays.
    Stage(StageSystems),
}

impl From<StepSystems> for Slot {
    fn from(s: StepSystems) -> Self {
        Slot::Step(s)
    }
}

impl From<StageSystems> for Slot {
    fn from(s: StageSystems) -> Self {
        Slot::Stage(s)
    }
}

impl Slot {
    /// "step" or "stage".
    pub fn schedule_name(self) -> &'static str {
        match self {
            Slot::Step(_) => "step",
            Slot::Stage(_) => "stage",
        }
    }

    /// The set's name, e.g. "Momentum".
    pub fn set_name(self) -> String {
        match self {
            Slot::Step(s) => format!("{s:?}"),
            Slot::Stage(s) => format!("{s:?}"),
        }
    }
}

/// The set of one registered system, so the next system of its slot can be ordered after it.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Registered(pub u32);
