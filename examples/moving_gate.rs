//! A user's prescribed motion: the dam-break gate lifts at a constant speed, as in the real
//! experiment, instead of vanishing at t = 0. It is a component-level system in
//! `StepSystems::First`: it moves the gate's wall particles (obstacle 0) and gives them the
//! gate's velocity before the neighbour rebuild copies them to the solver.
//!
//! Run: `cargo run --release --example moving_gate` (the whole `sph-ecs` program with the gate,
//! on the gated dam break, into out/moving_gate/); test: `cargo test --release --example moving_gate`.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sph_ecs::app::sph_app::SphApp;
use sph_ecs::ecs::components::{Obstacle, Position, Velocity};
use sph_ecs::ecs::plan::RunWhen;
use sph_ecs::ecs::resources::SimClock;
use sph_ecs::ecs::sets::StepSystems;
use sph_ecs::plugins::api::{SphPlugin, add_system};

/// The gate's lifting speed (m/s) and where its particles started.
#[derive(Resource, Clone, Debug, Default)]
pub struct Gate {
    /// Lifting speed, m/s.
    pub speed: f64,
}

/// The position a gate particle had at t = 0.
#[derive(Component, Clone, Copy, Debug)]
pub struct GateStart(pub DVec2);

/// Moves every particle of obstacle 0 to its start position lifted by speed·t.
pub fn lift_gate(
    mut commands: Commands,
    gate: Res<Gate>,
    clock: Res<SimClock>,
    mut q: Query<(
        Entity,
        &Obstacle,
        &mut Position,
        &mut Velocity,
        Option<&GateStart>,
    )>,
) {
    for (e, o, mut x, mut v, start) in &mut q {
        if o.0 != 0 {
            continue;
        }
        let x0 = match start {
            Some(s) => s.0,
            None => {
                commands.entity(e).insert(GateStart(x.0));
                x.0
            }
        };
        // The particles reach the position of the step's start; the solver sees their velocity.
        x.0 = x0 + DVec2::new(0.0, gate.speed * clock.time);
        v.0 = DVec2::new(0.0, gate.speed);
    }
}

/// The plugin.
pub struct GatePlugin(pub f64);

impl SphPlugin for GatePlugin {
    fn name(&self) -> &'static str {
        "gate"
    }
    fn build(&self, world: &mut World) {
        world.insert_resource(Gate { speed: self.0 });
        let note = "user: obstacle 0 rises";
        add_system(world, StepSystems::First, lift_gate, RunWhen::Always, note);
    }
}

/// The `--set`s that turn the paper's dam break into the gated one: a gate 1 l0 thick just
/// right of the column, on dynamic walls.
const GATE_SETS: [&str; 3] = [
    "boundary=Dynamic(2)",
    "obstacles=[Rectangle(x: 0.1025, y: 0.0, width: 0.005, height: 0.12)]",
    "gauges=[]",
];

/// The gated dam break, ending as `end` (a `--set`) says.
pub fn gated_scene(end: &str) -> sph_ecs::scene::Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/dambreak.ron");
    let mut sets: Vec<String> = GATE_SETS.map(String::from).into();
    sets.push(end.to_string());
    sph_ecs::scene::load(path.as_ref(), &sets)
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

/// The app: the built-in physics and a gate lifting at `speed` m/s.
pub fn app(speed: f64) -> SphApp {
    SphApp::new().add_plugins(GatePlugin(speed))
}

fn main() {
    let mut args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    if args.len() == 1 {
        args.push(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/dambreak.ron").into());
        for s in GATE_SETS.iter().chain(&["name=\"moving_gate\""]) {
            args.extend(["--set".into(), s.into()]);
        }
    }
    // Martin & Moyce's gate opened in a few hundredths of a second: about 1.5 m/s.
    std::process::exit(app(1.5).run_cli_with_args(args));
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_ecs::app::simulation::Simulation;

    #[test]
    fn the_gate_rises_at_its_speed_and_the_fluid_stays_behind_it_at_first() {
        let scene = gated_scene("end=Seconds(0.01)");
        let mut sim = Simulation::from_app(&app(2.0), &scene).unwrap();
        let lowest = |sim: &mut Simulation| {
            let mut q = sim.world.query::<(&Obstacle, &Position)>();
            q.iter(&sim.world)
                .map(|(_, x)| x.0.y)
                .fold(f64::INFINITY, f64::min)
        };
        let y0 = lowest(&mut sim);
        for _ in 0..100 {
            sim.step().unwrap();
        }
        let t = sim.clock().time;
        // The last step moved the gate to its position at the start of that step.
        let lifted = lowest(&mut sim) - y0;
        assert!(
            (lifted - 2.0 * (t - scene.time_step)).abs() < 1e-12,
            "lifted {lifted} after {t} s"
        );
        let mut q = sim.world.query::<(&Obstacle, &Velocity)>();
        assert!(q.iter(&sim.world).all(|(_, v)| v.0 == DVec2::new(0.0, 2.0)));
        let mut f = sim
            .world
            .query::<(&sph_ecs::ecs::components::Kind, &Position)>();
        let front = f
            .iter(&sim.world)
            .filter(|(k, _)| **k == sph_ecs::ecs::components::Kind::Fluid)
            .map(|(_, x)| x.0.x)
            .fold(0.0, f64::max);
        assert!(front < 0.1025, "fluid passed the gate within 5 ms: {front}");
    }
}
