//! Helpers for unit-testing systems on a tiny world: build one from a scene snippet or from a
//! few hand-placed particles, run one system or one step, read components back.
//!
//! ```
//! use sph_ecs::testing::TinyWorld;
//! use sph_ecs::ecs::components::{Kind, Density};
//! let mut w = TinyWorld::empty(&TinyWorld::scene(&[]));
//! let e = w.spawn(Kind::Fluid, glam::DVec2::ZERO, glam::DVec2::ZERO, 985.0);
//! w.gather();
//! w.run(sph_ecs::systems::free_surface::detect_free_surface);
//! w.writeback();
//! assert!(w.get::<sph_ecs::ecs::components::FreeSurface>(e).0);
//! ```

use bevy_ecs::prelude::*;
use bevy_ecs::system::RunSystemOnce;
use glam::DVec2;
use std::path::Path;

use crate::app::simulation::Simulation;
use crate::app::sph_app::{SphApp, WorldFactory};
use crate::ecs::components::*;
use crate::ecs::resources::Features;
use crate::ecs::resources::SetupInfo;
use crate::ecs::sets::SphStep;
use crate::scene::{self, Scene};

/// A small scene whose fields can be overridden by a snippet of `field: value,` lines.
const BASE: &str = r#"Scene(
    name: "tiny",
    spacing: 0.01,
    viscosity: 1e-3,
    time_step: 1e-4,
    end: Seconds(0.01),
    tank: (length: 0.1, height: 0.1),
    column: (width: 0.04, height: 0.04),
)"#;

/// The settings of [`TinyWorld::periodic_box_scene`] on top of the tiny scene.
pub const PERIODIC_BOX: [&str; 11] = [
    "gravity=0.0",
    "sound_speed=Fixed(10.0)",
    "boundary=NoWalls",
    "free_surface=Off",
    "periodic=(x: true, y: true)",
    "tank=(length: 0.2, height: 0.2)",
    "column=(width: 0.2, height: 0.2)",
    "h_ratio=1.3",
    "kernel=WendlandC2",
    "viscosity=0.0",
    "time_step=2e-4",
];

/// A world for tests, with the resources and schedules of a scene.
pub struct TinyWorld {
    /// The world.
    pub world: World,
}

impl TinyWorld {
    /// A checked scene: a 0.04 m column in a 0.1 m tank at l0 = 0.01 m, changed by `sets`
    /// written as on the command line (`"viscosity=0.0"`, `"end=Tn(0.5)"`).
    pub fn scene(sets: &[&str]) -> Scene {
        Self::scene_from(&[], sets)
    }

    /// A checked scene: a 0.2 m doubly periodic box filled with a 20 × 20 lattice at rest, no
    /// gravity, no walls, Wendland C2 at h = 1.3 l0, C = 10 m/s, inviscid, then `sets`.
    pub fn periodic_box_scene(sets: &[&str]) -> Scene {
        Self::scene_from(&PERIODIC_BOX, sets)
    }

    /// [`TinyWorld::scene`] with `base` applied before `sets`.
    fn scene_from(base: &[&str], sets: &[&str]) -> Scene {
        let sets: Vec<String> = base.iter().chain(sets).map(|s| s.to_string()).collect();
        scene::parse(BASE, Path::new("tiny.ron"), &sets)
            .unwrap_or_else(|e| panic!("bad test scene: {e}"))
    }

    /// The full world of a scene: particles, resources, schedules.
    pub fn from_scene(s: &Scene) -> Self {
        Self::from_app(&SphApp::new(), s)
    }

    /// The full world of a scene built by a program's app (its kernels, terms and plugins).
    pub fn from_app(app: &dyn WorldFactory, s: &Scene) -> Self {
        TinyWorld {
            world: app.build_world(s).unwrap_or_else(|e| panic!("{e}")),
        }
    }

    /// A world with a scene's resources and schedules but no particles; spawn them by hand.
    /// Ghost mirroring and the free surface are on whatever the scene says; the rest follows it
    /// (the pair pass is the scene's, chosen when the world is built).
    pub fn empty(s: &Scene) -> Self {
        let mut w = Self::from_scene(s);
        let all: Vec<Entity> = w
            .world
            .query_filtered::<Entity, With<Kind>>()
            .iter(&w.world)
            .collect();
        for e in all {
            w.world.despawn(e);
        }
        let mut info = w.world.resource_mut::<SetupInfo>();
        (info.fluid, info.wall, info.ghost) = (0, 0, 0);
        let mut f = w.world.resource_mut::<Features>();
        (f.ghosts, f.free_surface) = (true, true);
        // The scene's obstacles are gone with their particles.
        if let Some(mut set) = w
            .world
            .get_resource_mut::<crate::systems::obstacles::ObstacleSet>()
        {
            set.members.iter_mut().for_each(Vec::clear);
        }
        w
    }

    /// Adds a plugin's systems and resources.
    pub fn add_plugin(&mut self, plugin: &dyn crate::plugins::api::SphPlugin) {
        plugin.build(&mut self.world);
    }

    /// Spawns a particle with the scene's mass and the EOS pressure of its density left at 0
    /// (the density stage computes it).
    pub fn spawn(&mut self, kind: Kind, pos: DVec2, vel: DVec2, rho: f64) -> Entity {
        let mass = self.world.resource::<SetupInfo>().mass;
        self.world
            .spawn((kind, Position(pos), Velocity(vel), Density(rho), Mass(mass)))
            .id()
    }

    /// Spawns a ghost that mirrors `wall`.
    pub fn spawn_ghost(&mut self, pos: DVec2, rho: f64, wall: Entity) -> Entity {
        let e = self.spawn(Kind::Ghost, pos, DVec2::ZERO, rho);
        self.world.entity_mut(e).insert(GhostOf(wall));
        e
    }

    /// Runs one system once.
    pub fn run<M>(&mut self, system: impl IntoSystem<(), (), M>) {
        self.world.run_system_once(system).expect("system ran");
    }

    /// Runs the neighbour rebuild (gather into the solver arrays).
    pub fn gather(&mut self) {
        self.run(crate::systems::neighbours::rebuild_neighbours);
    }

    /// Runs the writeback (solver arrays into components).
    pub fn writeback(&mut self) {
        self.run(crate::systems::writeback::writeback);
    }

    /// Runs one whole time step through the real schedule.
    pub fn step(&mut self) {
        self.world.run_schedule(SphStep);
    }

    /// A component of an entity.
    pub fn get<C: Component + Copy>(&self, e: Entity) -> C {
        *self.world.get::<C>(e).expect("entity has the component")
    }

    /// Turns into a [`Simulation`].
    pub fn into_simulation(self) -> Simulation {
        Simulation { world: self.world }
    }
}
