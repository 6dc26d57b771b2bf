//! A user's custom force as a plugin: the tank is shaken sideways, a_x(t) = A sin(ωt), which in
//! the tank's frame is a body force on the fluid (a sloshing case). The system runs at solver
//! level, after the momentum stage, on the cell-sorted arrays, and only when the scene lists
//! the feature "shaking".
//!
//! Run: `cargo run --release --example custom_force`; test: `cargo test --release --example custom_force`.

use bevy_ecs::prelude::*;
use sph_ecs::app::schedule::{RunWhen, StageSystems};
use sph_ecs::app::simulation::Simulation;
use sph_ecs::ecs::resources::{SimClock, SimParams, Stage};
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::plugins::api::{SphPlugin, add_stage_systems, feature, plan};

/// Sideways shaking of the tank: amplitude (m/s²) and angular frequency (rad/s).
#[derive(Resource, Clone, Copy, Debug)]
pub struct Shaking {
    /// Acceleration amplitude A, m/s².
    pub amplitude: f64,
    /// Angular frequency ω, rad/s.
    pub omega: f64,
}

/// Adds −a_tank(t) to every fluid particle's acceleration (the frame is the tank's).
pub fn shake(
    mut arrays: ResMut<SolverArrays>,
    s: Res<Shaking>,
    clock: Res<SimClock>,
    stage: Res<Stage>,
    p: Res<SimParams>,
) {
    // The corrector evaluates forces at mid-step.
    let t = clock.time
        + if *stage == Stage::Corrector {
            0.5 * p.dt
        } else {
            0.0
        };
    let ax = -s.amplitude * (s.omega * t).sin();
    let a = &mut *arrays;
    for i in 0..a.len() {
        a.acc[i].x += ax * a.fluid_mask[i];
    }
}

/// The plugin: a peer of the built-in physics plugins.
pub struct ShakingPlugin(pub Shaking);

impl SphPlugin for ShakingPlugin {
    fn name(&self) -> &'static str {
        "shaking"
    }
    fn build(&self, world: &mut World) {
        world.insert_resource(self.0);
        add_stage_systems(
            world,
            shake
                .after(StageSystems::Momentum)
                .before(StageSystems::Integrate)
                .run_if(feature("shaking")),
        );
        plan(world).push(
            "stage",
            StageSystems::Momentum,
            "shake (user: sideways tank acceleration)",
            RunWhen::Feature("shaking"),
        );
    }
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/dambreak.ron");
    let sets: Vec<String> = [
        "column.width=0.5",
        "end=Seconds(0.5)",
        "features=[\"shaking\"]",
        "gauges=[]",
    ]
    .map(String::from)
    .into();
    let scene = sph_ecs::scene::load(path.as_ref(), &sets).unwrap_or_else(|e| panic!("{e}"));
    let plugin = ShakingPlugin(Shaking {
        amplitude: 1.0,
        omega: 2.0 * std::f64::consts::PI * 1.5,
    });
    let mut sim = Simulation::with_plugins(&scene.scene, &[&plugin]);
    print!("{}", sim.plan());
    let mass = sim.info().mass;
    for step in 0..scene.scene.step_count() {
        sim.step().expect("healthy");
        if step % 2000 == 0 {
            let s = sph_ecs::output::diagnostics::sample(
                &sim.snapshot(),
                mass,
                scene.scene.spacing,
                scene.scene.gravity,
            );
            println!(
                "t = {:.3} s: kinetic energy {:.4e} J/m, max |u| {:.3} m/s",
                s.t, s.e_kin, s.max_speed
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use sph_ecs::ecs::components::Kind;
    use sph_ecs::testing::TinyWorld;

    fn accel_after_stage(features: &str) -> DVec2 {
        let scene = TinyWorld::scene(&[features, "viscosity=0.0"]);
        let mut w = TinyWorld::empty(&scene);
        w.add_plugin(&ShakingPlugin(Shaking {
            amplitude: 2.0,
            omega: 1.0,
        }));
        let e = w.spawn(Kind::Fluid, DVec2::new(0.05, 0.05), DVec2::ZERO, 1000.0);
        // Half a period in, so sin(ωt) = 1 at the predictor.
        w.world.resource_mut::<SimClock>().time = std::f64::consts::FRAC_PI_2;
        w.gather();
        w.world.run_schedule(sph_ecs::app::schedule::SphStage);
        let a = w.world.resource::<SolverArrays>();
        a.acc[a.slot_of[e.index_u32() as usize] as usize]
    }

    #[test]
    fn shaking_adds_the_frame_acceleration_only_when_the_feature_is_on() {
        let on = accel_after_stage("features=[\"shaking\"]");
        let off = accel_after_stage("features=[]");
        assert!((on.x - (off.x - 2.0)).abs() < 1e-9, "on {on:?} off {off:?}");
        assert_eq!(on.y, off.y);
    }
}
