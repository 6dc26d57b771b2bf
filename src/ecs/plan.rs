//! Run conditions and the schedule plan: when each registered system runs, and the printable
//! list of every system in execution order with the reason any is skipped. The plan is filled
//! by the plugin API's one registration call, never by hand.

use bevy_ecs::prelude::*;
use std::fmt::Write as _;

use crate::ecs::health::Health;
use crate::ecs::resources::{Features, Integrator, SceneFeatures};
use crate::ecs::sets::{STAGE_SETS, STEP_SETS, Slot, StepSystems};

/// When a system runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunWhen {
    /// Every time.
    Always,
    /// While no health check has failed (the step's remaining systems stop on a failure).
    Healthy,
    /// The scene has ghost particles.
    Ghosts,
    /// The walls are Adami et al. (2012) walls.
    AdamiWalls,
    /// A viscous term is on.
    Viscous,
    /// A density-diffusion term is on.
    Diffusion,
    /// The free-surface threshold is on.
    FreeSurface,
    /// The time step is adaptive.
    AdaptiveDt,
    /// Walls are no-slip.
    NoSlip,
    /// The kernel gradient is renormalised.
    KernelCorrection,
    /// δ+-SPH particle shifting is on.
    Shifting,
    /// The transport-velocity formulation is on.
    TransportVelocity,
    /// The density is summed from the positions.
    Summation,
    /// The geometric free-surface detection is on.
    SurfaceGeometry,
    /// The scene starts with a damped settling phase.
    Settling,
    /// The scene names this optional feature in its `features` list.
    Feature(&'static str),
}

impl RunWhen {
    /// Whether the condition holds for these features (`Healthy` counts as holding: the plan
    /// describes a run that has not failed).
    pub fn holds(self, f: &Features, named: &SceneFeatures) -> bool {
        match self {
            RunWhen::Always | RunWhen::Healthy => true,
            RunWhen::Ghosts => f.ghosts,
            RunWhen::AdamiWalls => f.adami_walls,
            RunWhen::Viscous => f.viscosity,
            RunWhen::Diffusion => f.diffusion,
            RunWhen::FreeSurface => f.free_surface,
            RunWhen::AdaptiveDt => f.adaptive_dt,
            RunWhen::NoSlip => f.no_slip,
            RunWhen::KernelCorrection => f.kernel_correction,
            RunWhen::Shifting => f.shifting,
            RunWhen::TransportVelocity => f.transport_velocity,
            RunWhen::Summation => f.summation,
            RunWhen::SurfaceGeometry => f.surface_geometry,
            RunWhen::Settling => f.settling,
            RunWhen::Feature(name) => named.has(name),
        }
    }

    /// Why a system with this condition does not run.
    pub fn skip_reason(self) -> &'static str {
        match self {
            RunWhen::Always => "",
            RunWhen::Healthy => "a health check failed",
            RunWhen::Ghosts => {
                "the scene has no ghost particles (no walls, or walls without GhostRows)"
            }
            RunWhen::AdamiWalls => "the walls are not Adami walls",
            RunWhen::Viscous => "no viscous term (μ = 0, or α = 0)",
            RunWhen::Diffusion => "no density diffusion",
            RunWhen::FreeSurface => "free_surface: Off",
            RunWhen::AdaptiveDt => "time_stepping: Fixed",
            RunWhen::NoSlip => "slip walls (no_slip: false)",
            RunWhen::KernelCorrection => "kernel_gradient is not Renormalised",
            RunWhen::Shifting => "shifting is not DeltaPlus",
            RunWhen::TransportVelocity => "shifting is not TransportVelocity",
            RunWhen::Summation => "density_scheme: Continuity",
            RunWhen::SurfaceGeometry => "surface_detection: Off",
            RunWhen::Settling => "settling: Off",
            RunWhen::Feature(_) => "the feature is not in the scene's `features` list",
        }
    }

    /// The run condition that tests this.
    pub fn condition(
        self,
    ) -> impl FnMut(Res<Features>, Res<SceneFeatures>, Option<Res<Health>>) -> bool + Clone {
        move |f: Res<Features>, n: Res<SceneFeatures>, h: Option<Res<Health>>| match self {
            RunWhen::Healthy => h.is_none_or(|h| h.failure.is_none()),
            _ => self.holds(&f, &n),
        }
    }
}

/// One registered system.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanEntry {
    /// The set it runs in.
    pub slot: Slot,
    /// Its short name (the function's name, with type parameters).
    pub system: String,
    /// What it does, briefly (may be empty).
    pub note: String,
    /// Its run condition.
    pub when: RunWhen,
    /// The plugin that registered it.
    pub plugin: &'static str,
    /// Its plugin declared that it touches no particle component (SphPlugin::array_level).
    pub array_level: bool,
    /// Its [`Registered`](crate::ecs::sets::Registered) set.
    pub id: u32,
}

/// Every registered system of both schedules; [`Plan::in_slot`] gives a set's systems in
/// execution order.
#[derive(Resource, Clone, Debug, Default)]
pub struct Plan {
    /// Entries; within one slot they are in execution order, slots are interleaved as registered.
    pub entries: Vec<PlanEntry>,
}

impl Plan {
    /// The systems that may read or write particle components during a step: those of every
    /// plugin that does not declare itself array-level (`SphPlugin::array_level`): every user
    /// system unless its plugin says so, the periodic box's and the particle-state columns'.
    /// While there is one, components are written back every step.
    pub fn component_level_systems(&self) -> Vec<&str> {
        self.entries
            .iter()
            .filter(|e| !e.array_level)
            .map(|e| e.system.as_str())
            .collect()
    }

    /// The entries of one slot, in execution order.
    pub fn in_slot(&self, slot: Slot) -> impl Iterator<Item = &PlanEntry> {
        self.entries.iter().filter(move |e| e.slot == slot)
    }

    /// A readable plan: every set in order, each system, and for each skipped one why.
    pub fn render(&self, f: &Features, n: &SceneFeatures, integrator: Integrator) -> String {
        let mut s = String::new();
        let stages: Vec<String> = integrator
            .stages()
            .iter()
            .map(|s| format!("{s:?}").to_lowercase())
            .collect();
        let _ = writeln!(s, "SphStep, once per time step:");
        for (i, set) in STEP_SETS.iter().enumerate() {
            let _ = writeln!(s, "  {}. {set:?}", i + 1);
            self.render_slot(&mut s, Slot::Step(*set), (f, n), "       ");
            if *set == StepSystems::Stages {
                let _ = writeln!(
                    s,
                    "       SphStage × {} ({}):",
                    stages.len(),
                    stages.join(", ")
                );
                for (j, ss) in STAGE_SETS.iter().enumerate() {
                    let _ = writeln!(s, "       {}.{}. {ss:?}", i + 1, j + 1);
                    self.render_slot(&mut s, Slot::Stage(*ss), (f, n), "            ");
                }
            }
        }
        s
    }

    fn render_slot(
        &self,
        s: &mut String,
        slot: Slot,
        f: (&Features, &SceneFeatures),
        indent: &str,
    ) {
        let mut any = false;
        for e in self.in_slot(slot) {
            any = true;
            let note = if e.note.is_empty() {
                String::new()
            } else {
                format!(" ({})", e.note)
            };
            if e.when.holds(f.0, f.1) {
                let _ = writeln!(s, "{indent}runs     {}{note}  [{}]", e.system, e.plugin);
            } else {
                let _ = writeln!(
                    s,
                    "{indent}skipped  {}: {}  [{}]",
                    e.system,
                    e.when.skip_reason(),
                    e.plugin
                );
            }
        }
        if !any {
            let _ = writeln!(s, "{indent}(empty: for user systems)");
        }
    }
}
