//! A repulsive wall force as a pair term: Monaghan (1994), "Simulating free surface flows with
//! SPH", J. Comput. Phys. 110, eq. (3.3): a wall particle b within r0 of a fluid particle a
//! pushes it away with the Lennard-Jones-like acceleration
//!
//! a_a += D [(r0/r)^12 − (r0/r)^4] r_ab / r²,   r < r0,
//!
//! with r0 = l0 (the initial spacing, so the walls exert nothing on water at rest a spacing away)
//! and D of the order of the largest squared speed, 5 g H for a wave tank of depth H. It keeps
//! fluid from leaking through a moving paddle, on top of the walls' pressure.
//!
//! The term is given to `SphApp::add_pair_term` before any scene is read, relative to the
//! scene; `PairTerm::init` turns it into r0 and D (m, m²/s²) of the world being built.

use glam::DVec2;
use sph_ecs::ecs::resources::SimParams;
use sph_ecs::numerics::pair_term::{Pair, PairTerm};

/// Monaghan's repulsive wall force, its range and strength given relative to the scene.
#[derive(Clone, Debug)]
pub struct RepulsiveWall {
    /// r0 / l0: the range in initial spacings.
    pub range: f64,
    /// D / (g H): the strength in units of g times the water depth.
    pub strength: f64,
    /// r0, m, once resolved for a scene (0 before).
    r0: f64,
    /// D, m²/s², once resolved for a scene (0 before).
    d: f64,
}

impl RepulsiveWall {
    /// A force of range `range` · l0 and strength `strength` · g H.
    pub fn new(range: f64, strength: f64) -> Self {
        RepulsiveWall {
            range,
            strength,
            r0: 0.0,
            d: 0.0,
        }
    }

    /// r0 (m) and D (m²/s²) once resolved for a scene; 0 before.
    pub fn constants(&self) -> (f64, f64) {
        (self.r0, self.d)
    }
}

impl PairTerm for RepulsiveWall {
    fn init(&mut self, p: &SimParams) {
        self.r0 = self.range * p.spacing;
        self.d = self.strength * (-p.gravity.y).max(0.0) * p.depth;
    }

    #[inline(always)]
    fn add(&self, p: &Pair, _drho: &mut f64, acc: &mut DVec2) {
        if p.fluid_b != 0.0 {
            return;
        }
        let (r0, d) = (self.r0, self.d);
        if p.r >= r0 || p.r == 0.0 {
            return;
        }
        let s2 = (r0 * r0) / (p.r * p.r);
        let s4 = s2 * s2;
        let s12 = s4 * s4 * s4;
        *acc += p.rab * (d * (s12 - s4) / (p.r * p.r));
    }

    fn names(&self, out: &mut Vec<&'static str>) {
        out.push("repulsive wall (Monaghan 1994)");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_ecs::ecs::components::Kind;
    use sph_ecs::numerics::kernels::CubicSpline;
    use sph_ecs::numerics::solver_arrays::SolverArrays;
    use sph_ecs::systems::interactions::interactions_stage;
    use sph_ecs::testing::TinyWorld;

    /// The acceleration the term adds to a fluid particle at `gap` from a wall particle (to its
    /// left), through the library's interaction loop: with the term minus without it.
    fn push_at(gap: f64) -> DVec2 {
        let scene = TinyWorld::scene(&["viscosity=0.0", "free_surface=Off"]);
        let mut w = TinyWorld::empty(&scene);
        let x = DVec2::new(0.05, 0.05);
        let a = w.spawn(Kind::Fluid, x, DVec2::ZERO, 1000.0);
        w.spawn(Kind::Wall, x - DVec2::new(gap, 0.0), DVec2::ZERO, 1000.0);
        w.gather();
        let params = w.world.resource::<SimParams>().clone();
        let mut wall = RepulsiveWall::new(1.0, 5.0);
        wall.init(&params);
        let mut acc = |with: bool| {
            let mut arrays = w.world.resource_mut::<SolverArrays>();
            if with {
                interactions_stage::<CubicSpline, _>(&mut arrays, &params, &wall);
            } else {
                interactions_stage::<CubicSpline, _>(&mut arrays, &params, &());
            }
            arrays.acc[arrays.slot_of[a.index_u32() as usize] as usize]
        };
        acc(true) - acc(false)
    }

    #[test]
    fn a_wall_particle_pushes_fluid_within_r0_away_and_nothing_beyond() {
        // The tiny scene: l0 = 0.01 m, g = 9.81 m/s², H = 0.04 m, so r0 = 0.01 m and
        // D = 5 g H = 1.962 m²/s².
        let (r0, d) = (0.01, 5.0 * 9.81 * 0.04);
        let gap = 0.5 * r0;
        let push = push_at(gap);
        // (r0/r)^12 − (r0/r)^4 = 4096 − 16 at r = r0/2, along r_ab = (+gap, 0).
        let expect = d * (4096.0 - 16.0) / gap;
        assert!(push.x > 0.0, "pushed towards the wall: {push:?}");
        assert!(
            (push.x - expect).abs() < 1e-9 * expect,
            "{} vs {expect}",
            push.x
        );
        assert_eq!(push.y, 0.0);
        // At and beyond r0 the term adds exactly nothing.
        assert_eq!(push_at(r0), DVec2::ZERO);
        assert_eq!(push_at(1.5 * r0), DVec2::ZERO);
    }

    #[test]
    fn fluid_neighbours_feel_no_wall_force() {
        let scene = TinyWorld::scene(&["viscosity=0.0", "free_surface=Off"]);
        let mut w = TinyWorld::empty(&scene);
        let x = DVec2::new(0.05, 0.05);
        w.spawn(Kind::Fluid, x, DVec2::ZERO, 1000.0);
        w.spawn(Kind::Fluid, x + DVec2::new(0.004, 0.0), DVec2::ZERO, 1000.0);
        w.gather();
        let params = w.world.resource::<SimParams>().clone();
        let mut wall = RepulsiveWall::new(1.0, 5.0);
        wall.init(&params);
        let mut arrays = w.world.resource_mut::<SolverArrays>();
        interactions_stage::<CubicSpline, _>(&mut arrays, &params, &wall);
        let with = arrays.acc.clone();
        interactions_stage::<CubicSpline, _>(&mut arrays, &params, &());
        assert_eq!(with, arrays.acc);
    }
}
