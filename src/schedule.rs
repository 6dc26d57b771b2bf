//! The SPH schedule: named, chained system sets, the integrator's stage loop, run conditions
//! that skip what a scene does not need, and the printable plan.
//!
//! Like avian's substepping, one time step ([`SphStep`]) runs an exclusive system that runs the
//! stage schedule ([`SphStage`]) once per integrator stage (twice for the symplectic scheme).

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{LogLevel, ScheduleBuildSettings, ScheduleLabel};
use std::fmt::Write as _;

use crate::gauges::{GaugeLog, sample_gauges};
use crate::kernels::{CubicSpline, Kernel, WendlandC2};
use crate::obstacles::{ObstacleSet, obstacle_loads};
use crate::plugin::{SceneFeatures, SphPlugin, add_stage_systems, add_step_systems, plan};
use crate::resources::{Features, Stage};
use crate::scene::{Diffusion, KernelChoice, ViscousModel};
use crate::systems::density::{DiffusionTerm, Fourtakas, MolteniColagrossi, NoDiffusion};
use crate::systems::health::{Health, check_health};
use crate::systems::interactions::interactions;
use crate::systems::momentum::{Artificial, Inviscid, Morris, PaperLaminar, ViscousTerm};
use crate::systems::periodic::PeriodicBox;
use crate::systems::{
    density, free_surface, ghosts, integrate, neighbours, time_step, wall_pressure, writeback,
};

/// The schedule run once per time step.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SphStep;

/// The schedule run once per integrator stage, on the solver arrays.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SphStage;

/// The sets of [`SphStep`], in order. `First` and `Last` are for user systems on components.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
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

/// The sets of [`SphStage`], in order. User solver-level systems go between them.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StageSystems {
    /// Pressure from the EOS (the built-in `equation_of_state`; dρ/dt is summed in `Momentum`).
    Density,
    /// Ghosts copy density and pressure from their wall particle.
    Ghosts,
    /// Free-surface particles get ambient pressure.
    FreeSurface,
    /// dρ/dt and accelerations, in one pass over the pairs (`interactions`).
    Momentum,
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
pub const STAGE_SETS: [StageSystems; 5] = [
    StageSystems::Density,
    StageSystems::Ghosts,
    StageSystems::FreeSurface,
    StageSystems::Momentum,
    StageSystems::Integrate,
];

/// The time integrator.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Symplectic predictor-corrector (two force evaluations per step).
    #[default]
    Symplectic,
    /// Verlet with a forward-Euler step every `euler_every` steps (one evaluation per step).
    Verlet {
        /// Steps between Euler steps.
        euler_every: u32,
    },
}

impl Integrator {
    /// The stages one step evaluates, in order.
    pub fn stages(self) -> &'static [Stage] {
        match self {
            Integrator::Symplectic => &[Stage::Predictor, Stage::Corrector],
            Integrator::Verlet { .. } => &[Stage::Full],
        }
    }
}

/// When a system runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunWhen {
    /// Every time.
    Always,
    /// The scene has ghost particles.
    Ghosts,
    /// The walls are Adami et al. (2012) walls.
    AdamiWalls,
    /// A viscous term is on.
    Viscous,
    /// No viscous term is on.
    Inviscid,
    /// A density-diffusion term is on.
    Diffusion,
    /// No density-diffusion term is on.
    NoDiffusion,
    /// The free-surface threshold is on.
    FreeSurface,
    /// The time step is adaptive.
    AdaptiveDt,
    /// Walls are no-slip.
    NoSlip,
    /// Density diffusion and a viscous term are on or off exactly as given.
    Pairs {
        /// A density-diffusion term is on.
        diffusion: bool,
        /// A viscous term is on.
        viscous: bool,
    },
    /// Not in the schedule at all, for the reason given (shown in the plan only).
    NotInScene(&'static str),
    /// The scene names this optional feature in its `features` list.
    Feature(&'static str),
}

impl RunWhen {
    /// Whether the condition holds for these features.
    pub fn holds(self, f: &Features, named: &SceneFeatures) -> bool {
        match self {
            RunWhen::Always => true,
            RunWhen::Ghosts => f.ghosts,
            RunWhen::AdamiWalls => f.adami_walls,
            RunWhen::Viscous => f.viscosity,
            RunWhen::Inviscid => !f.viscosity,
            RunWhen::Diffusion => f.diffusion,
            RunWhen::NoDiffusion => !f.diffusion,
            RunWhen::FreeSurface => f.free_surface,
            RunWhen::AdaptiveDt => f.adaptive_dt,
            RunWhen::NoSlip => f.no_slip,
            RunWhen::Pairs { diffusion, viscous } => {
                f.diffusion == diffusion && f.viscosity == viscous
            }
            RunWhen::NotInScene(_) => false,
            RunWhen::Feature(name) => named.has(name),
        }
    }

    /// Why a system with this condition does not run.
    pub fn skip_reason(self) -> &'static str {
        match self {
            RunWhen::Always => "",
            RunWhen::Ghosts => {
                "the scene has no ghost particles (no walls, or walls without GhostRows)"
            }
            RunWhen::AdamiWalls => "the walls are not Adami walls",
            RunWhen::Viscous => "no viscous term (μ = 0, or α = 0)",
            RunWhen::Inviscid => "the viscous variant runs instead",
            RunWhen::Diffusion => "no density diffusion",
            RunWhen::NoDiffusion => "the δ-SPH variant runs instead",
            RunWhen::FreeSurface => "free_surface: Off",
            RunWhen::AdaptiveDt => "time_stepping: Fixed",
            RunWhen::NoSlip => "slip walls (no_slip: false)",
            RunWhen::Pairs { diffusion, viscous } => match (diffusion, viscous) {
                (false, false) => "the scene has density diffusion or a viscous term",
                (false, true) => "the scene has density diffusion, or no viscous term",
                (true, false) => "the scene has a viscous term, or no density diffusion",
                (true, true) => "no density diffusion, or no viscous term (μ = 0, or α = 0)",
            },
            RunWhen::NotInScene(why) => why,
            RunWhen::Feature(_) => "the feature is not in the scene's `features` list",
        }
    }

    /// The run condition that tests this.
    pub fn condition(self) -> impl FnMut(Res<Features>, Res<SceneFeatures>) -> bool + Clone {
        move |f: Res<Features>, n: Res<SceneFeatures>| self.holds(&f, &n)
    }
}

/// One system in the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanEntry {
    /// "step" or "stage".
    pub schedule: &'static str,
    /// The set's name.
    pub set: String,
    /// A readable system name.
    pub system: String,
    /// Its run condition.
    pub when: RunWhen,
}

/// The ordered list of systems of both schedules, for `--plan` and tests.
#[derive(Resource, Clone, Debug, Default)]
pub struct Plan {
    /// Entries in execution order within each set.
    pub entries: Vec<PlanEntry>,
}

impl Plan {
    /// Adds an entry (user plugins call this for their systems, so `--plan` shows them).
    pub fn push(
        &mut self,
        schedule: &'static str,
        set: impl std::fmt::Debug,
        system: impl Into<String>,
        when: RunWhen,
    ) {
        self.entries.push(PlanEntry {
            schedule,
            set: format!("{set:?}"),
            system: system.into(),
            when,
        });
    }

    /// Adds an entry before the others of its set (a system ordered before the set's own).
    pub fn push_first(
        &mut self,
        schedule: &'static str,
        set: impl std::fmt::Debug,
        system: impl Into<String>,
        when: RunWhen,
    ) {
        let set = format!("{set:?}");
        let at = self
            .entries
            .iter()
            .position(|e| e.schedule == schedule && e.set == set)
            .unwrap_or(self.entries.len());
        self.entries.insert(
            at,
            PlanEntry {
                schedule,
                set,
                system: system.into(),
                when,
            },
        );
    }

    /// The systems that run for these features, in order.
    pub fn running(&self, f: &Features, n: &SceneFeatures) -> Vec<&PlanEntry> {
        self.entries.iter().filter(|e| e.when.holds(f, n)).collect()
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
            if *set == StepSystems::Stages {
                let _ = writeln!(
                    s,
                    "       run_stages: SphStage × {} ({})",
                    stages.len(),
                    stages.join(", ")
                );
                for (j, ss) in STAGE_SETS.iter().enumerate() {
                    let _ = writeln!(s, "       {}.{}. {ss:?}", i + 1, j + 1);
                    self.render_set(&mut s, "stage", &format!("{ss:?}"), (f, n), "            ");
                }
            } else {
                self.render_set(&mut s, "step", &format!("{set:?}"), (f, n), "       ");
            }
        }
        s
    }

    fn render_set(
        &self,
        s: &mut String,
        schedule: &str,
        set: &str,
        f: (&Features, &SceneFeatures),
        indent: &str,
    ) {
        let mut any = false;
        for e in self
            .entries
            .iter()
            .filter(|e| e.schedule == schedule && e.set == set)
        {
            any = true;
            if e.when.holds(f.0, f.1) {
                let _ = writeln!(s, "{indent}runs     {}", e.system);
            } else {
                let _ = writeln!(s, "{indent}skipped  {}: {}", e.system, e.when.skip_reason());
            }
        }
        if !any {
            let _ = writeln!(s, "{indent}(empty: for user systems)");
        }
    }
}

/// The physics choices that select monomorphised systems.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct PhysicsChoice {
    /// Smoothing kernel.
    pub kernel: KernelChoice,
    /// Density diffusion.
    pub diffusion: Diffusion,
    /// Viscous term.
    pub viscous: ViscousModel,
    /// Time integrator.
    pub integrator: Integrator,
}

/// Runs [`SphStage`] once per stage of the integrator.
pub fn run_stages(world: &mut World) {
    let integrator = *world.resource::<Integrator>();
    for &stage in integrator.stages() {
        *world.resource_mut::<Stage>() = stage;
        world.run_schedule(SphStage);
    }
}

fn no_failure(h: Res<Health>) -> bool {
    h.failure.is_none()
}

fn strict(schedule: &mut Schedule) {
    schedule.set_build_settings(ScheduleBuildSettings {
        ambiguity_detection: LogLevel::Error,
        ..Default::default()
    });
    schedule.set_executor(bevy_ecs::schedule::SingleThreadedExecutor::new());
}

/// Builds both schedules with their chained sets, then lets the built-in plugins fill them.
pub fn install(world: &mut World, choice: PhysicsChoice) {
    let mut step = Schedule::new(SphStep);
    strict(&mut step);
    step.configure_sets(
        (
            StepSystems::First,
            StepSystems::Neighbours,
            StepSystems::Stages,
            StepSystems::Writeback,
            StepSystems::Last,
        )
            .chain(),
    );
    let mut stage = Schedule::new(SphStage);
    strict(&mut stage);
    stage.configure_sets(
        (
            StageSystems::Density,
            StageSystems::Ghosts,
            StageSystems::FreeSurface,
            StageSystems::Momentum,
            StageSystems::Integrate,
        )
            .chain(),
    );
    world.add_schedule(step);
    world.add_schedule(stage);
    world.insert_resource(Plan::default());
    world.insert_resource(choice);
    world.insert_resource(choice.integrator);
    world.init_resource::<SceneFeatures>();
    for plugin in builtin_plugins() {
        plugin.build(world);
    }
    if world.contains_resource::<PeriodicBox>() {
        PeriodicPlugin.build(world);
    }
    if world.contains_resource::<ObstacleSet>() {
        ObstaclesPlugin.build(world);
    }
    if world.contains_resource::<GaugeLog>() {
        GaugesPlugin.build(world);
    }
}

/// Periodic boundaries: images after the neighbour rebuild, refreshed before each stage,
/// positions wrapped after the writeback.
pub struct PeriodicPlugin;

impl SphPlugin for PeriodicPlugin {
    fn name(&self) -> &'static str {
        "periodic"
    }
    fn build(&self, world: &mut World) {
        use crate::systems::periodic::*;
        add_step_systems(
            world,
            add_periodic_images
                .in_set(StepSystems::Neighbours)
                .after(neighbours::rebuild_neighbours)
                .before(time_step::choose_time_step),
        );
        add_step_systems(
            world,
            wrap_positions
                .in_set(StepSystems::Writeback)
                .after(writeback::writeback),
        );
        add_stage_systems(world, refresh_periodic_images.before(StageSystems::Density));
        add_stage_systems(
            world,
            refresh_image_walls
                .after(StageSystems::Ghosts)
                .before(StageSystems::FreeSurface),
        );
        let p = &mut plan(world);
        p.push(
            "step",
            StepSystems::Neighbours,
            "add_periodic_images",
            RunWhen::Always,
        );
        p.push_first(
            "stage",
            StageSystems::Density,
            "refresh_periodic_images",
            RunWhen::Always,
        );
        let what = "refresh_image_walls (after the wall state)";
        p.push("stage", StageSystems::Ghosts, what, RunWhen::Always);
        p.push(
            "step",
            StepSystems::Writeback,
            "wrap_positions",
            RunWhen::Always,
        );
    }
}

/// The fluid's force and moment on obstacles, after the momentum stage.
pub struct ObstaclesPlugin;

impl SphPlugin for ObstaclesPlugin {
    fn name(&self) -> &'static str {
        "obstacles"
    }
    fn build(&self, world: &mut World) {
        let sys = match world.resource::<PhysicsChoice>().kernel {
            KernelChoice::CubicSpline => add_stage_systems(
                world,
                obstacle_loads::<CubicSpline>
                    .after(StageSystems::Momentum)
                    .before(StageSystems::Integrate),
            ),
            KernelChoice::WendlandC2 => add_stage_systems(
                world,
                obstacle_loads::<WendlandC2>
                    .after(StageSystems::Momentum)
                    .before(StageSystems::Integrate),
            ),
        };
        let _ = sys;
        plan(world).push(
            "stage",
            StageSystems::Momentum,
            "obstacle_loads (pressure force and moment on obstacles)",
            RunWhen::Always,
        );
    }
}

/// Gauge sampling after the writeback.
pub struct GaugesPlugin;

impl SphPlugin for GaugesPlugin {
    fn name(&self) -> &'static str {
        "gauges"
    }
    fn build(&self, world: &mut World) {
        match world.resource::<PhysicsChoice>().kernel {
            KernelChoice::CubicSpline => add_step_systems(
                world,
                sample_gauges::<CubicSpline>.in_set(StepSystems::Last),
            ),
            KernelChoice::WendlandC2 => {
                add_step_systems(world, sample_gauges::<WendlandC2>.in_set(StepSystems::Last))
            }
        }
        plan(world).push(
            "step",
            StepSystems::Last,
            "sample_gauges (gauges.csv)",
            RunWhen::Always,
        );
    }
}

/// The built-in physics, in the order their systems appear: each is a plugin like a user's.
pub fn builtin_plugins() -> Vec<Box<dyn SphPlugin>> {
    vec![
        Box::new(NeighboursPlugin),
        Box::new(StagePhysicsPlugin),
        Box::new(IntegratorPlugin),
        Box::new(WritebackPlugin),
    ]
}

/// Neighbour rebuild and the stage loop.
pub struct NeighboursPlugin;

impl SphPlugin for NeighboursPlugin {
    fn name(&self) -> &'static str {
        "neighbours"
    }
    fn build(&self, world: &mut World) {
        add_step_systems(
            world,
            (
                neighbours::rebuild_neighbours,
                time_step::choose_time_step.run_if(RunWhen::AdaptiveDt.condition()),
            )
                .chain()
                .in_set(StepSystems::Neighbours),
        );
        let what = "rebuild_neighbours (gather into cell-sorted arrays, cell = 2h)";
        plan(world).push("step", StepSystems::Neighbours, what, RunWhen::Always);
        let what = "choose_time_step (acoustic, force and viscous limits)";
        plan(world).push("step", StepSystems::Neighbours, what, RunWhen::AdaptiveDt);
        add_step_systems(
            world,
            run_stages.in_set(StepSystems::Stages).run_if(no_failure),
        );
    }
}

/// Density, boundary, free surface and momentum, monomorphised for the scene's choices.
pub struct StagePhysicsPlugin;

impl SphPlugin for StagePhysicsPlugin {
    fn name(&self) -> &'static str {
        "stage physics"
    }
    fn build(&self, world: &mut World) {
        let choice = *world.resource::<PhysicsChoice>();
        world.resource_scope(|world, mut plan: Mut<Plan>| {
            world.schedule_scope(SphStage, |_, stage| match choice.kernel {
                KernelChoice::CubicSpline => add_physics::<CubicSpline>(stage, &mut plan, choice),
                KernelChoice::WendlandC2 => add_physics::<WendlandC2>(stage, &mut plan, choice),
            })
        });
    }
}

/// The time integrator.
pub struct IntegratorPlugin;

impl SphPlugin for IntegratorPlugin {
    fn name(&self) -> &'static str {
        "integrator"
    }
    fn build(&self, world: &mut World) {
        match *world.resource::<Integrator>() {
            Integrator::Symplectic => {
                add_stage_systems(world, integrate::symplectic.in_set(StageSystems::Integrate));
                let what = "symplectic (predictor-corrector)";
                plan(world).push("stage", StageSystems::Integrate, what, RunWhen::Always);
            }
            Integrator::Verlet { euler_every } => {
                add_stage_systems(world, integrate::verlet.in_set(StageSystems::Integrate));
                let what = format!("verlet (forward Euler every {euler_every} steps)");
                plan(world).push("stage", StageSystems::Integrate, what, RunWhen::Always);
                world.insert_resource(integrate::VerletHistory::default());
            }
        }
    }
}

/// Health checks and the writeback to components.
pub struct WritebackPlugin;

impl SphPlugin for WritebackPlugin {
    fn name(&self) -> &'static str {
        "writeback"
    }
    fn build(&self, world: &mut World) {
        add_step_systems(
            world,
            (check_health, writeback::writeback)
                .chain()
                .in_set(StepSystems::Writeback)
                .distributive_run_if(no_failure),
        );
        plan(world).push(
            "step",
            StepSystems::Writeback,
            "check_health",
            RunWhen::Always,
        );
        plan(world).push("step", StepSystems::Writeback, "writeback", RunWhen::Always);
    }
}

fn add_physics<K: Kernel>(stage: &mut Schedule, plan: &mut Plan, choice: PhysicsChoice) {
    stage.add_systems(density::equation_of_state.in_set(StageSystems::Density));
    plan.push(
        "stage",
        StageSystems::Density,
        "equation_of_state (Tait EOS, eq. 12; dρ/dt is summed in the Momentum set)",
        RunWhen::Always,
    );
    stage.add_systems(
        (
            ghosts::mirror_ghosts.run_if(RunWhen::Ghosts.condition()),
            wall_pressure::wall_pressure::<K>.run_if(RunWhen::AdamiWalls.condition()),
            wall_pressure::no_slip_walls::<K>.run_if(RunWhen::NoSlip.condition()),
        )
            .chain()
            .in_set(StageSystems::Ghosts),
    );
    plan.push(
        "stage",
        StageSystems::Ghosts,
        "mirror_ghosts",
        RunWhen::Ghosts,
    );
    plan.push(
        "stage",
        StageSystems::Ghosts,
        format!("wall_pressure<{}> (Adami et al. 2012)", K::NAME),
        RunWhen::AdamiWalls,
    );
    plan.push(
        "stage",
        StageSystems::Ghosts,
        format!(
            "no_slip_walls<{}> (Adami ghost velocity for the viscous term)",
            K::NAME
        ),
        RunWhen::NoSlip,
    );
    stage.add_systems(
        free_surface::detect_free_surface
            .in_set(StageSystems::FreeSurface)
            .run_if(RunWhen::FreeSurface.condition()),
    );
    plan.push(
        "stage",
        StageSystems::FreeSurface,
        "detect_free_surface (ρ < β ρ0 → p = 0)",
        RunWhen::FreeSurface,
    );
    match choice.diffusion {
        Diffusion::Off => add_pairs_for::<K, NoDiffusion>(stage, plan, false, choice),
        Diffusion::MolteniColagrossi(_) => {
            add_pairs_for::<K, MolteniColagrossi>(stage, plan, true, choice)
        }
        Diffusion::Fourtakas(_) => add_pairs_for::<K, Fourtakas>(stage, plan, true, choice),
    }
}

/// The pair pass with the scene's diffusion term `D`, for its viscous term.
fn add_pairs_for<K: Kernel, D: DiffusionTerm>(
    stage: &mut Schedule,
    plan: &mut Plan,
    diffusion: bool,
    choice: PhysicsChoice,
) {
    match choice.viscous {
        ViscousModel::Laminar => add_pairs::<K, D, PaperLaminar>(stage, plan, diffusion),
        ViscousModel::Morris => add_pairs::<K, D, Morris>(stage, plan, diffusion),
        ViscousModel::Artificial(_) => add_pairs::<K, D, Artificial>(stage, plan, diffusion),
    }
}

/// The one-pass interactions (dρ/dt and du/dt): the variants without diffusion and without
/// viscosity beside the scene's diffusion term `D` (when it has one) and viscous term `V`; each
/// runs only when the features call for exactly it.
fn add_pairs<K: Kernel, D: DiffusionTerm, V: ViscousTerm>(
    stage: &mut Schedule,
    plan: &mut Plan,
    diffusion: bool,
) {
    // Without a diffusion term in the scene only the viscosity selects (whatever `Features`
    // says of diffusion), so exactly one variant runs in every case.
    let when = |d, viscous| match (diffusion, viscous) {
        (true, _) => RunWhen::Pairs {
            diffusion: d,
            viscous,
        },
        (false, true) => RunWhen::Viscous,
        (false, false) => RunWhen::Inviscid,
    };
    let set = StageSystems::Momentum;
    if diffusion {
        stage.add_systems(
            (
                interactions::<K, NoDiffusion, Inviscid>.run_if(when(false, false).condition()),
                interactions::<K, NoDiffusion, V>.run_if(when(false, true).condition()),
                interactions::<K, D, Inviscid>.run_if(when(true, false).condition()),
                interactions::<K, D, V>.run_if(when(true, true).condition()),
            )
                .chain()
                .in_set(set),
        );
    } else {
        stage.add_systems(
            (
                interactions::<K, NoDiffusion, Inviscid>.run_if(when(false, false).condition()),
                interactions::<K, NoDiffusion, V>.run_if(when(false, true).condition()),
            )
                .chain()
                .in_set(set),
        );
    }
    let name = |d: &str, v: &str| {
        format!(
            "interactions<{}, {d}, {v}> (continuity + momentum in one pass)",
            K::NAME
        )
    };
    plan.push(
        "stage",
        set,
        name(NoDiffusion::NAME, Inviscid::NAME),
        when(false, false),
    );
    plan.push(
        "stage",
        set,
        name(NoDiffusion::NAME, V::NAME),
        when(false, true),
    );
    if diffusion {
        plan.push(
            "stage",
            set,
            name(D::NAME, Inviscid::NAME),
            when(true, false),
        );
        plan.push("stage", set, name(D::NAME, V::NAME), when(true, true));
    } else {
        let why = RunWhen::NotInScene("density_diffusion: Off");
        plan.push("stage", set, "interactions with δ-SPH diffusion", why);
    }
}

/// The systems of a schedule in the order they execute, by short name; builds the schedule,
/// so an ambiguity between two unordered systems is returned as an error here.
pub fn system_order(world: &mut World, label: impl ScheduleLabel) -> Result<Vec<String>, String> {
    world.schedule_scope(label, |world, schedule| {
        if let Err(e) = schedule.initialize(world) {
            return Err(e.to_string(schedule.graph(), world));
        }
        let systems = schedule.systems().map_err(|e| e.to_string())?;
        Ok(systems
            .map(|(_, s)| s.name().shortname().to_string())
            .collect())
    })
}
