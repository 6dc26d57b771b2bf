//! wave-tank: a user's crate on sph-ecs that adds physics without touching the library. It adds
//! a kernel ([`quintic`]), a pair term ([`repulsive_wall`]) and a plugin with checkpointed
//! particle state ([`paddle`]), and runs them through the whole `sph-ecs` program: scene
//! loading with `--set`, `--plan`, snapshots, CSV, gauges, health checks, checkpoints.

pub mod paddle;
pub mod quintic;
pub mod repulsive_wall;

use sph_ecs::app::sph_app::SphApp;
use sph_ecs::numerics::kernels::BuiltinKernels;

use crate::paddle::{Paddle, PaddlePlugin, PaddleStart};
use crate::quintic::Quintic;
use crate::repulsive_wall::RepulsiveWall;

/// The paddle's stroke: 1 cm amplitude, a 0.5 s period (waves 0.37 m long in 0.1 m of water),
/// reached over the first period.
pub const STROKE: Paddle = Paddle {
    amplitude: 0.01,
    omega: 2.0 * std::f64::consts::PI / 0.5,
    ramp: 0.5,
};

/// The program: the built-in physics plus the quintic kernel, the repulsive walls and the paddle.
pub fn app() -> SphApp<(Quintic, BuiltinKernels), ((), RepulsiveWall)> {
    // Monaghan's choice for free-surface flows: r0 = l0, D = 5 g H.
    SphApp::new()
        .add_kernel::<Quintic>()
        .add_pair_term(RepulsiveWall::new(1.0, 5.0))
        .add_plugins(PaddlePlugin(STROKE))
        .add_particle_state::<PaddleStart>()
}
