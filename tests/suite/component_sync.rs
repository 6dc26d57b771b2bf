//! Lazy component sync: a run whose arrays carry the state between steps, writing the
//! components only for outputs, equals the run that writes them every step, bit for bit.

use bevy_ecs::prelude::*;
use sph_ecs::app::simulation::Simulation;
use sph_ecs::app::sph_app::SphApp;
use sph_ecs::ecs::components::{Kind, Position};
use sph_ecs::ecs::health::Health;
use sph_ecs::ecs::plan::RunWhen;
use sph_ecs::ecs::sets::StepSystems;
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::output::Snapshot;
use sph_ecs::perf::paper_scene;
use sph_ecs::plugins::api::{SphPlugin, add_system};

/// Every field of two snapshots, compared exactly.
fn assert_same(a: &Snapshot, b: &Snapshot) {
    assert_eq!(a.time, b.time);
    assert_eq!(a.kind, b.kind);
    assert_eq!(a.position, b.position);
    assert_eq!(a.velocity, b.velocity);
    assert_eq!(a.density, b.density);
    assert_eq!(a.pressure, b.pressure);
    assert_eq!(a.free_surface, b.free_surface);
}

/// Snapshots every 20 steps up to `steps`.
fn run(lazy: bool, steps: u32) -> Vec<Snapshot> {
    let mut sim = Simulation::new(&paper_scene());
    assert_eq!(sim.set_lazy_components(lazy), lazy);
    let mut snaps = Vec::new();
    for k in 1..=steps {
        sim.step().unwrap();
        if k % 20 == 0 {
            snaps.push(sim.snapshot());
        }
    }
    snaps
}

#[test]
fn a_lazy_run_equals_an_eager_one_bit_for_bit() {
    let (eager, lazy) = (run(false, 120), run(true, 120));
    assert_eq!(eager.len(), 6);
    for (e, l) in eager.iter().zip(&lazy) {
        assert_same(e, l);
    }
}

/// The position component of the first fluid particle, and its slot's array value.
fn first_fluid(sim: &mut Simulation) -> (glam::DVec2, glam::DVec2) {
    let mut q = sim.world.query::<(Entity, &Kind, &Position)>();
    let (e, _, x) = q
        .iter(&sim.world)
        .find(|(_, k, _)| **k == Kind::Fluid)
        .unwrap();
    let a = sim.world.resource::<SolverArrays>();
    let slot = a.entity.iter().position(|&s| s == e).unwrap();
    (x.0, a.pos[slot])
}

#[test]
fn lazy_steps_leave_the_components_behind_until_a_sync() {
    let mut sim = Simulation::new(&paper_scene());
    assert!(sim.set_lazy_components(true));
    assert!(sim.plan().contains("components: written back for outputs"));
    for _ in 0..30 {
        sim.step().unwrap();
    }
    let (component, array) = first_fluid(&mut sim);
    assert_ne!(component, array, "the writeback ran in a lazy step");
    sim.sync_components();
    let (component, array) = first_fluid(&mut sim);
    assert_eq!(component, array);
}

#[test]
fn despawning_behind_the_arrays_is_a_clear_failure_not_a_silent_mixup() {
    let mut sim = Simulation::new(&paper_scene());
    sim.set_lazy_components(true);
    sim.step().unwrap();
    let e = sim.world.resource::<SolverArrays>().entity[0];
    sim.world.despawn(e);
    let f = sim.step().unwrap_err().to_string();
    assert!(f.contains("sync_components"), "{f}");
    assert!(sim.world.resource::<Health>().failure.is_some());
}

/// A user plugin, under the name given, with a system of its own in the step.
struct Counting(&'static str);

#[derive(Resource, Default)]
struct Steps(u32);

fn count(mut s: ResMut<Steps>) {
    s.0 += 1;
}

impl SphPlugin for Counting {
    fn name(&self) -> &'static str {
        self.0
    }
    fn build(&self, world: &mut World) {
        world.init_resource::<Steps>();
        add_system(world, StepSystems::Last, count, RunWhen::Always, "");
    }
}

#[test]
fn a_user_system_keeps_the_writeback_in_every_step_and_the_plan_says_why() {
    let app = SphApp::new().add_plugins(Counting("counter"));
    let mut sim = Simulation::from_app(&app, &paper_scene()).unwrap();
    assert!(!sim.set_lazy_components(true));
    let plan = sim.plan();
    assert!(plan.contains("component-level systems: count"), "{plan}");
    sim.step().unwrap();
    let (component, array) = first_fluid(&mut sim);
    assert_eq!(component, array);
}

#[test]
fn a_replacement_under_a_built_in_name_is_not_taken_for_array_level() {
    let app = SphApp::new().replace_plugin("gauges", Counting("gauges"));
    let mut sim = Simulation::from_app(&app, &paper_scene()).unwrap();
    assert!(!sim.set_lazy_components(true), "{}", sim.plan());
}
