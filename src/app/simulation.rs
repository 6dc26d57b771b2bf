//! A running simulation: the world with its schedules, stepped by the driver or by tests.

use bevy_ecs::prelude::*;

use crate::app::sph_app::{AppError, SphApp, WorldFactory};
use crate::ecs::components::*;
use crate::ecs::health::{Failure, Health};
use crate::ecs::plan::Plan;
use crate::ecs::resources::{
    ComponentSync, Features, Integrator, SceneFeatures, SetupInfo, SimClock, SimParams,
};
use crate::ecs::sets::SphStep;
use crate::numerics::solver_arrays::{NeighbourMode, PairSums, SolverArrays};
use crate::output::Snapshot;
use crate::scene::Scene;
use crate::systems::writeback::force_writeback;

/// The order of kinds in a snapshot.
const SNAPSHOT_ORDER: [Kind; 3] = [Kind::Fluid, Kind::Wall, Kind::Ghost];

/// Never called: a new `Kind` variant stops this compiling until [`SNAPSHOT_ORDER`] lists it.
#[allow(dead_code)]
fn snapshot_order_is_complete(k: Kind) {
    match k {
        Kind::Fluid | Kind::Wall | Kind::Ghost => {}
    }
}

/// A world built from a scene, ready to step.
pub struct Simulation {
    /// The ECS world: particles, resources, schedules.
    pub world: World,
}

impl Simulation {
    /// Builds the world for a checked scene with the built-in physics ([`SphApp::new`]).
    ///
    /// # Panics
    /// If the scene names a kernel the built-in physics does not have (`kernel: Named(..)`):
    /// build such a scene with [`Simulation::from_app`] and an app that adds the kernel.
    pub fn new(scene: &Scene) -> Self {
        Self::from_app(&SphApp::new(), scene).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Builds the world for a scene with an app's plugins, kernels and pair terms.
    pub fn from_app(app: &dyn WorldFactory, scene: &Scene) -> Result<Self, AppError> {
        Ok(Simulation {
            world: app.build_world(scene)?,
        })
    }

    /// Advances one time step; returns the failure if a health check stopped the run.
    pub fn step(&mut self) -> Result<(), Failure> {
        self.world.run_schedule(SphStep);
        match &self.world.resource::<Health>().failure {
            Some(f) => Err(f.clone()),
            None => Ok(()),
        }
    }

    /// Time and step count.
    pub fn clock(&self) -> SimClock {
        *self.world.resource::<SimClock>()
    }

    /// The run's parameters.
    pub fn params(&self) -> &SimParams {
        self.world.resource::<SimParams>()
    }

    /// Particle counts and mass.
    pub fn info(&self) -> SetupInfo {
        *self.world.resource::<SetupInfo>()
    }

    /// The printable schedule plan, with when the components are written back.
    pub fn plan(&self) -> String {
        let f = *self.world.resource::<Features>();
        let n = self.world.resource::<SceneFeatures>();
        let i = *self.world.resource::<Integrator>();
        let plan = self.world.resource::<Plan>();
        let mut s = plan.render(&f, n, i);
        let lazy = self
            .world
            .get_resource::<ComponentSync>()
            .is_some_and(|c| c.lazy);
        s.push_str(&if lazy {
            "components: written back for outputs, checkpoints and dropped particles only \
             (no system reads them during a step); the gather is skipped likewise\n"
                .to_string()
        } else {
            let users = plan.component_level_systems();
            let why = if users.is_empty() {
                "(Simulation::step's default)".to_string()
            } else {
                format!("(component-level systems: {})", users.join(", "))
            };
            format!("components: written back and gathered every step {why}\n")
        });
        let arrays = self.world.get_resource::<SolverArrays>();
        s.push_str(match arrays.map(|a| (a.pair_sums, a.mode)) {
            Some((PairSums::Once, NeighbourMode::Lists { .. })) => {
                "pair sums: each pair once for both particles (Newton's third law) while the \
                 neighbour lists are valid, row by row otherwise\n"
            }
            Some((PairSums::Once, NeighbourMode::Cells)) => {
                "pair sums: row by row (the cells mode keeps no lists to split the pairs by)\n"
            }
            _ => "pair sums: row by row (each pair twice, in the separate loops' order)\n",
        });
        s
    }

    /// Lets the arrays carry the state between steps and writes the components only when asked
    /// ([`Simulation::sync_components`], which [`Simulation::snapshot`] calls), unless a system
    /// of the schedule reads or writes particle components. Returns whether it is on.
    pub fn set_lazy_components(&mut self, on: bool) -> bool {
        let allowed = self
            .world
            .resource::<Plan>()
            .component_level_systems()
            .is_empty();
        self.sync_components();
        let lazy = on && allowed;
        self.world.get_resource_or_init::<ComponentSync>().lazy = lazy;
        lazy
    }

    /// Writes the arrays' state into the components if a lazy step left them behind (not after
    /// a failed health check: the components then keep the last good state).
    pub fn sync_components(&mut self) {
        let behind = self
            .world
            .get_resource::<ComponentSync>()
            .is_some_and(|c| c.behind);
        if !behind || self.world.resource::<Health>().failure.is_some() {
            return;
        }
        self.world
            .run_system_cached(force_writeback)
            .expect("the writeback's resources exist in a built world");
        let clock = self.clock();
        self.world.resource_mut::<Health>().last_good = clock;
    }

    /// Copies the components into a snapshot (fluid first, then walls, then ghosts), after
    /// [`Simulation::sync_components`]. After a failure in a lazy run the components hold the
    /// state of their last sync, and the snapshot carries its time (a failed neighbour search
    /// does not roll the clock back).
    pub fn snapshot(&mut self) -> Snapshot {
        self.sync_components();
        let health = self.world.resource::<Health>();
        let lazy = self
            .world
            .get_resource::<ComponentSync>()
            .is_some_and(|c| c.lazy);
        // Eager, the clock is the components' time even after a failure (a stop rolls it back).
        let time = match (&health.failure, lazy) {
            (Some(_), true) => health.last_good.time,
            _ => self.clock().time,
        };
        let tn = self.params().tn(time);
        let mut snap = Snapshot {
            time,
            tn,
            ..Default::default()
        };
        let mut q = self.world.query::<(
            &Kind,
            &Position,
            &Velocity,
            &Density,
            &Pressure,
            &Mass,
            &FreeSurface,
        )>();
        // One pass per kind instead of collecting and sorting rows: no scratch allocation, and
        // the order (fluid, walls, ghosts; storage order within a kind) is the same.
        let n = q.iter(&self.world).len();
        snap.kind.reserve_exact(n);
        snap.position.reserve_exact(n);
        snap.velocity.reserve_exact(n);
        snap.density.reserve_exact(n);
        snap.pressure.reserve_exact(n);
        snap.mass.reserve_exact(n);
        snap.free_surface.reserve_exact(n);
        for kind in SNAPSHOT_ORDER {
            for (k, x, v, rho, p, m, fs) in q.iter(&self.world) {
                if *k == kind {
                    snap.kind.push(*k);
                    snap.position.push(x.0);
                    snap.velocity.push(v.0);
                    snap.density.push(rho.0);
                    snap.pressure.push(p.0);
                    snap.mass.push(m.0);
                    snap.free_surface.push(fs.0);
                }
            }
        }
        snap
    }
}
