//! Resources: the parameters a scene resolves to, the clock, and the features a scene uses.

use bevy_ecs::prelude::*;
use glam::DVec2;
use std::collections::BTreeSet;

use crate::scene::{
    Diffusion, KernelGradient, PressureTerm, Shifting, SurfaceDetection, ViscousModel,
};

/// Physical and numerical parameters, SI units, fixed for a run.
#[derive(Resource, Clone, Debug)]
pub struct SimParams {
    /// Reference density ρ0, kg/m³.
    pub rho0: f64,
    /// Gravity vector, m/s².
    pub gravity: DVec2,
    /// Initial particle spacing l0, m.
    pub spacing: f64,
    /// Smoothing length h, m.
    pub h: f64,
    /// Artificial sound speed C, m/s.
    pub sound_speed: f64,
    /// Tait exponent γ.
    pub gamma: f64,
    /// Tait stiffness B = ρ0 C² / γ, Pa.
    pub tait_b: f64,
    /// Dynamic viscosity μ, Pa·s.
    pub viscosity: f64,
    /// Free-surface threshold β: fluid with ρ < β ρ0 is free surface.
    pub beta: f64,
    /// δ of the density-diffusion term (0 when off).
    pub delta: f64,
    /// α of the artificial viscosity (0 when not used).
    pub alpha: f64,
    /// Time step Δt, s.
    pub dt: f64,
    /// Initial water depth H, m (the reference length of the dimensionless time).
    pub depth: f64,
    /// Fluid must stay inside this box (lower-left, upper-right), m.
    pub domain: (DVec2, DVec2),
    /// 1 when walls exert viscous shear (no-slip), 0 for slip walls.
    pub no_slip: f64,
    /// Added to every EOS pressure, Pa: keeps closed flows (no free surface) out of tension.
    pub background_pressure: f64,
    /// Support radius of the scene's kernel, m: the cell size of the neighbour grid.
    pub kernel_support: f64,
    /// The tank's planar walls that have wall particles behind them.
    pub walls: WallPlanes,
}

/// The tank's planar walls (floor y = 0, ceiling y = height, sides x = 0 and x = length), each
/// present only where the scene spawns wall particles behind it; for wall models that need a
/// wall particle's normal distance to its wall.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallPlanes {
    /// Inward unit normal n and offset k of each plane: n·x − k is the distance inside, m.
    pub planes: [(DVec2, f64); 4],
    /// How many of `planes` are used.
    pub count: usize,
}

impl WallPlanes {
    /// The walls of a tank `length` × `height`: floor and sides unless periodic across them,
    /// the ceiling only when `ceiling`.
    pub fn of_tank(length: f64, height: f64, ceiling: bool, periodic: (bool, bool)) -> Self {
        let mut w = WallPlanes::default();
        let mut add = |n: DVec2, k: f64| {
            w.planes[w.count] = (n, k);
            w.count += 1;
        };
        if !periodic.1 {
            add(DVec2::Y, 0.0);
            if ceiling {
                add(DVec2::NEG_Y, -height);
            }
        }
        if !periodic.0 {
            add(DVec2::X, 0.0);
            add(DVec2::NEG_X, -length);
        }
        w
    }

    /// The plane that `x` lies farthest behind, as (inward normal, offset, depth behind it, m);
    /// `None` for a point inside every plane (an obstacle's wall particle).
    #[inline(always)]
    pub fn behind(&self, x: DVec2) -> Option<(DVec2, f64, f64)> {
        let mut best: Option<(DVec2, f64, f64)> = None;
        for &(n, k) in &self.planes[..self.count] {
            let depth = k - n.dot(x);
            if depth > 0.0 && best.is_none_or(|b| depth > b.2) {
                best = Some((n, k, depth));
            }
        }
        best
    }
}

impl SimParams {
    /// The dimensionless time t·sqrt(g/H) for physical time `t`.
    pub fn tn(&self, t: f64) -> f64 {
        t * (-self.gravity.y / self.depth).max(0.0).sqrt()
    }

    /// Kernel support radius, m (the cell size of the neighbour grid), from the kernel.
    pub fn support(&self) -> f64 {
        self.kernel_support
    }
}

/// Simulated time and step count.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct SimClock {
    /// Physical time, s.
    pub time: f64,
    /// Completed time steps.
    pub step: u64,
}

/// The current time step, and how it is chosen.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct TimeStep {
    /// Δt of the current step, s.
    pub dt: f64,
    /// `Some(cfl)`: Δt is chosen each step from the sound speed, the fastest particle, the
    /// largest acceleration and the viscosity, capped at the scene's `time_step`.
    pub adaptive: Option<f64>,
    /// Largest fluid acceleration of the last step, m/s² (for the force limit).
    pub max_acc: f64,
}

/// Which optional parts of the physics a scene uses; run conditions read it. The pair pass is
/// monomorphised from `viscosity` and `diffusion` when the world is built, so changing those two
/// afterwards does not change it.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Features {
    /// The scene has wall particles with ghost rows behind them.
    pub ghosts: bool,
    /// A viscous term is on (μ > 0 for the laminar forms, α > 0 for artificial viscosity).
    pub viscosity: bool,
    /// A density-diffusion (δ-SPH) term is on.
    pub diffusion: bool,
    /// Wall particles take the Adami et al. (2012) extrapolated pressure.
    pub adami_walls: bool,
    /// The density-threshold free-surface condition is on.
    pub free_surface: bool,
    /// The time step is chosen every step.
    pub adaptive_dt: bool,
    /// Walls are no-slip (their viscous velocity is extrapolated).
    pub no_slip: bool,
    /// The pair pass uses the renormalised kernel gradient.
    pub kernel_correction: bool,
    /// δ+-SPH particle shifting is on.
    pub shifting: bool,
    /// The transport-velocity formulation is on.
    pub transport_velocity: bool,
    /// The density is summed from the positions instead of integrated.
    pub summation: bool,
    /// The geometric free-surface detection is on.
    pub surface_geometry: bool,
    /// The scene starts with a damped settling phase.
    pub settling: bool,
}

/// The integrator stage being evaluated (a symplectic step evaluates forces twice).
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Stage {
    /// First half: forces at the start-of-step state.
    #[default]
    Predictor,
    /// Second half: forces at the mid-step state.
    Corrector,
    /// The only evaluation of a one-stage scheme (Verlet).
    Full,
}

/// The force evaluation being computed: which stage, the time of the state it evaluates, and
/// the step's Δt. Set before each run of the stage schedule, so a user system reads it instead
/// of working it out from `SimParams::dt` (wrong with adaptive steps).
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceEval {
    /// The integrator stage.
    pub stage: Stage,
    /// Time of the state whose rates are computed, s: tⁿ for the predictor and a one-stage
    /// scheme, tⁿ + Δt/2 for the symplectic corrector.
    pub time: f64,
    /// Δt of the step being taken, s (fixed or adaptive).
    pub dt: f64,
    /// The step being taken (completed steps before it).
    pub step: u64,
}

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

/// The scene's pair-term choices, which select the monomorphised pair pass (the kernel is
/// resolved to a type by the app, the integrator is its own resource).
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct PhysicsChoice {
    /// Density diffusion.
    pub diffusion: Diffusion,
    /// Viscous term.
    pub viscous: ViscousModel,
    /// Continuity and pressure terms.
    pub pressure: PressureTerm,
    /// ∇W of the continuity and pressure terms.
    pub gradient: KernelGradient,
}

/// The scene's particle regularisation: the shifting and the surface detection it needs.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Default)]
pub struct RegularisationChoice {
    /// Particle shifting.
    pub shifting: Shifting,
    /// Geometric free-surface detection.
    pub surface: SurfaceDetection,
}

/// The optional feature names a scene lists in `features`; run conditions test them.
#[derive(Resource, Clone, Debug, Default, PartialEq, Eq)]
pub struct SceneFeatures(pub BTreeSet<String>);

impl SceneFeatures {
    /// Whether the scene names `feature`.
    pub fn has(&self, feature: &str) -> bool {
        self.0.contains(feature)
    }
}

/// Particle counts and the particle mass, as built.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct SetupInfo {
    /// Fluid particles.
    pub fluid: usize,
    /// Wall particles.
    pub wall: usize,
    /// Ghost particles.
    pub ghost: usize,
    /// Mass of every particle, kg/m (eq. 17).
    pub mass: f64,
}

impl SetupInfo {
    /// All particles.
    pub fn total(&self) -> usize {
        self.fluid + self.wall + self.ghost
    }
}

/// When the solver arrays are copied back into the particle components.
///
/// By default every step ends with the writeback, so a system or a test reading components sees
/// the step's state. The `sph-ecs` driver turns `lazy` on when no system in the schedule reads
/// or writes particle components ([`crate::ecs::plan::Plan::component_level_systems`]): the
/// arrays then carry the state from step to step, and the components are written only for an
/// output, a checkpoint or a dropped particle (`Simulation::sync_components`). Code that edits,
/// spawns or despawns particles between lazy steps must sync first: the gather does not read
/// components while they are behind (it stops the run only when the particle count changed).
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct ComponentSync {
    /// Skip the per-step writeback and gather.
    pub lazy: bool,
    /// The arrays are ahead of the components (a lazy step skipped the writeback).
    pub behind: bool,
}
