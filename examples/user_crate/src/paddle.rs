//! A piston wave maker: the particles of obstacle 0 (a rectangle near the left wall) move
//! horizontally, x = x0 + A sin(ωt) (the amplitude optionally ramped up from 0 over the first
//! `ramp` seconds), with the matching velocity so the solver's wall terms see the paddle's
//! motion. Like the library's moving-gate example it is a
//! component-level system in `StepSystems::First`, before the neighbour rebuild copies the
//! particles to the solver; the paddle stands at its position of the step's start time.
//!
//! Each paddle particle's start position x0 is a component of ours, [`PaddleStart`]. Declared
//! with `SphApp::add_particle_state`, checkpoints save it and a resumed run moves the paddle
//! about the same x0.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sph_ecs::app::state::{StateField, load_vec2, save_vec2};
use sph_ecs::ecs::components::{Obstacle, Position, Velocity};
use sph_ecs::ecs::plan::RunWhen;
use sph_ecs::ecs::resources::SimClock;
use sph_ecs::ecs::sets::StepSystems;
use sph_ecs::plugins::api::{SphPlugin, add_system};

/// The position a paddle particle had at t = 0, m.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct PaddleStart(pub DVec2);

impl StateField for PaddleStart {
    const NAME: &'static str = "paddle_start";
    fn save(&self, out: &mut Vec<u8>) {
        save_vec2(self.0, out);
    }
    fn load(input: &mut &[u8]) -> Result<Self, String> {
        Ok(PaddleStart(load_vec2(input)?))
    }
}

/// The paddle's stroke: amplitude A (m), angular frequency ω (rad/s), and a ramp.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct Paddle {
    /// Amplitude A, m (the stroke is 2A).
    pub amplitude: f64,
    /// Angular frequency ω, rad/s.
    pub omega: f64,
    /// Time over which the amplitude grows smoothly from 0 to A, s (0: full stroke at once).
    /// A sudden start at speed A ω sends a pressure pulse ρ0 C A ω through the water.
    pub ramp: f64,
}

impl Paddle {
    /// The amplitude's share s(t) and its rate ds/dt (1/s): smoothstep 3τ² − 2τ³, τ = t/ramp.
    fn envelope(&self, t: f64) -> (f64, f64) {
        if t >= self.ramp {
            return (1.0, 0.0);
        }
        let tau = t / self.ramp;
        (
            tau * tau * (3.0 - 2.0 * tau),
            6.0 * tau * (1.0 - tau) / self.ramp,
        )
    }

    /// Displacement from the start position at time `t` (s), m: A s(t) sin(ωt).
    pub fn offset(&self, t: f64) -> DVec2 {
        let (s, _) = self.envelope(t);
        DVec2::new(self.amplitude * s * (self.omega * t).sin(), 0.0)
    }

    /// Velocity at time `t` (s), m/s: the rate of [`offset`](Self::offset).
    pub fn velocity(&self, t: f64) -> DVec2 {
        let (s, ds) = self.envelope(t);
        let (sin, cos) = (self.omega * t).sin_cos();
        DVec2::new(self.amplitude * (ds * sin + s * self.omega * cos), 0.0)
    }
}

/// Puts every paddle particle at x0 + [`Paddle::offset`] with [`Paddle::velocity`], at the step's
/// start time.
pub fn move_paddle(
    paddle: Res<Paddle>,
    clock: Res<SimClock>,
    mut q: Query<(&PaddleStart, &mut Position, &mut Velocity)>,
) {
    let (dx, v) = (paddle.offset(clock.time), paddle.velocity(clock.time));
    for (start, mut x, mut u) in &mut q {
        x.0 = start.0 + dx;
        u.0 = v;
    }
}

/// The wave maker: moves obstacle 0 as [`Paddle`] says.
pub struct PaddlePlugin(pub Paddle);

impl SphPlugin for PaddlePlugin {
    fn name(&self) -> &'static str {
        "paddle"
    }

    /// Tags obstacle 0's particles with their start position (the scene's particles exist when
    /// plugins are built) and adds the motion.
    fn build(&self, world: &mut World) {
        world.insert_resource(self.0);
        let paddle: Vec<(Entity, DVec2)> = world
            .query::<(Entity, &Obstacle, &Position)>()
            .iter(world)
            .filter(|(_, o, _)| o.0 == 0)
            .map(|(e, _, x)| (e, x.0))
            .collect();
        for (e, x0) in paddle {
            world.entity_mut(e).insert(PaddleStart(x0));
        }
        let note = "user: obstacle 0 moves as a piston, x0 + A sin(ωt)";
        add_system(
            world,
            StepSystems::First,
            move_paddle,
            RunWhen::Always,
            note,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_ecs::app::simulation::Simulation;
    use sph_ecs::app::sph_app::SphApp;
    use sph_ecs::ecs::components::Kind;
    use sph_ecs::testing::TinyWorld;

    const STROKE: Paddle = Paddle {
        amplitude: 0.005,
        omega: 50.0,
        ramp: 0.0,
    };

    /// The tiny tank with a paddle 2 l0 wide standing in its water, on dynamic walls.
    fn paddle_tank() -> Simulation {
        let scene = TinyWorld::scene(&[
            "boundary=Dynamic(2)",
            "column.width=0.1",
            "obstacles=[Rectangle(x: 0.025, y: 0.0, width: 0.02, height: 0.06)]",
            "free_surface=Off",
        ]);
        let app = SphApp::new()
            .add_plugins(PaddlePlugin(STROKE))
            .add_particle_state::<PaddleStart>();
        Simulation::from_app(&app, &scene).unwrap()
    }

    #[test]
    fn the_paddle_follows_its_stroke_and_only_the_paddle_moves_so() {
        let mut sim = paddle_tank();
        let starts: Vec<(Entity, DVec2)> = sim
            .world
            .query::<(Entity, &PaddleStart)>()
            .iter(&sim.world)
            .map(|(e, s)| (e, s.0))
            .collect();
        let obstacle0 = sim
            .world
            .query::<&Obstacle>()
            .iter(&sim.world)
            .filter(|o| o.0 == 0)
            .count();
        assert!(!starts.is_empty());
        assert_eq!(
            starts.len(),
            obstacle0,
            "every obstacle-0 particle has a start"
        );
        for _ in 0..100 {
            sim.step().unwrap();
        }
        // The last step moved the paddle to its place at that step's start.
        let t = sim.clock().time - sim.params().dt;
        let (dx, v) = (STROKE.offset(t), STROKE.velocity(t));
        assert!(
            dx.x.abs() > 0.4 * STROKE.amplitude,
            "a visible stroke: {dx:?} at {t} s"
        );
        for (e, x0) in starts {
            let x = sim.world.get::<Position>(e).unwrap().0;
            let u = sim.world.get::<Velocity>(e).unwrap().0;
            assert_eq!(x, x0 + dx, "at t = {t} s");
            assert_eq!(u, v);
            assert_eq!(*sim.world.get::<Kind>(e).unwrap(), Kind::Wall);
        }
        // The tank's own walls stay put.
        let mut q = sim
            .world
            .query_filtered::<(&Kind, &Velocity), Without<PaddleStart>>();
        assert!(
            q.iter(&sim.world)
                .all(|(k, u)| *k == Kind::Fluid || u.0 == DVec2::ZERO)
        );
    }

    #[test]
    fn a_ramped_stroke_starts_at_rest_and_its_velocity_is_the_rate_of_its_offset() {
        let p = Paddle {
            ramp: 0.5,
            ..STROKE
        };
        assert_eq!(p.offset(0.0), DVec2::ZERO);
        assert_eq!(p.velocity(0.0), DVec2::ZERO);
        let eps = 1e-7;
        for i in 0..100 {
            let t = 0.0123 + i as f64 * 0.01;
            let fd = (p.offset(t + eps) - p.offset(t - eps)) / (2.0 * eps);
            let v = p.velocity(t);
            assert!((fd - v).length() < 1e-6, "t = {t}: {fd:?} vs {v:?}");
        }
        // After the ramp, the full stroke.
        assert_eq!(p.offset(0.7), STROKE.offset(0.7));
        assert_eq!(p.velocity(0.7), STROKE.velocity(0.7));
    }
}
