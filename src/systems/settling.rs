//! The settling phase (`settling: Damped`): after each step until the phase ends, every fluid
//! velocity is divided by 1 + ζΔt, so the start's transients decay at ζ instead of at the
//! laminar rate (seconds for a lattice-scale mode in water).

use bevy_ecs::prelude::*;

use crate::ecs::resources::{SimClock, Stage, TimeStep};
use crate::numerics::solver_arrays::SolverArrays;
use crate::systems::integrate::VerletHistory;

/// The settling phase of the scene: damping rate and end.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct SettlingDamping {
    /// ζ, 1/s.
    pub rate: f64,
    /// The phase damps the steps that end at or before this time, s.
    pub until: f64,
}

/// System, after the integrator: damps the fluid's velocities once per step (after its last
/// stage) while the step ends within the settling phase. Verlet's leapfrog steps from the
/// velocity of the step before, so that one is damped too (else each of its two chains would be
/// damped every other step: half the rate).
pub fn damp_settling(
    mut arrays: ResMut<SolverArrays>,
    damping: Option<Res<SettlingDamping>>,
    mut verlet: Option<ResMut<VerletHistory>>,
    stage: Res<Stage>,
    clock: Res<SimClock>,
    ts: Res<TimeStep>,
) {
    // The predictor is not the end of a step; the clock has already moved to the step's end.
    let Some(damping) = damping else { return };
    if *stage == Stage::Predictor || clock.time > damping.until {
        return;
    }
    let factor = 1.0 / (1.0 + damping.rate * ts.dt);
    let a = &mut *arrays;
    for i in 0..a.len() {
        if !a.is_real_fluid(i) {
            continue;
        }
        a.vel[i] *= factor;
        if let Some(h) = verlet.as_deref_mut() {
            let k = a.entity[i].index_u32() as usize;
            if let Some(u) = h.vel.get_mut(k) {
                *u *= factor;
            }
        }
    }
}
