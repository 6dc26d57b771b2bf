//! The solver-owned copy of particle state: structure-of-arrays, sorted by cell every step.
//! Components stay the source of truth; the neighbour-rebuild system gathers them in here and
//! the writeback system scatters them back, so pair loops never look entities up.

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::components::Kind;
use crate::neighbours::CellGrid;

/// Cell-sorted particle arrays; index `i` is the same particle in every array.
#[derive(Resource, Default, Debug)]
pub struct SolverArrays {
    /// Entity of each slot, for the writeback.
    pub entity: Vec<Entity>,
    /// Particle kind.
    pub kind: Vec<Kind>,
    /// 1.0 for fluid, 0.0 otherwise: multiplies fluid-only pair terms without a branch.
    pub fluid_mask: Vec<f64>,
    /// Position, m.
    pub pos: Vec<DVec2>,
    /// Velocity, m/s.
    pub vel: Vec<DVec2>,
    /// Density, kg/m³.
    pub rho: Vec<f64>,
    /// Pressure, Pa.
    pub p: Vec<f64>,
    /// Mass, kg/m.
    pub mass: Vec<f64>,
    /// Free-surface flag.
    pub free_surface: Vec<bool>,
    /// (ghost slot, wall slot) pairs.
    pub ghosts: Vec<(u32, u32)>,
    /// dρ/dt from the continuity equation, kg/m³/s.
    pub drho: Vec<f64>,
    /// Acceleration, m/s².
    pub acc: Vec<DVec2>,
    /// Start-of-step position, kept by the integrator.
    pub pos0: Vec<DVec2>,
    /// Start-of-step velocity.
    pub vel0: Vec<DVec2>,
    /// Start-of-step density.
    pub rho0: Vec<f64>,
    /// The cell grid the arrays are sorted by.
    pub grid: CellGrid,
    /// Slot of each entity, indexed by `Entity::index_u32()`.
    pub slot_of: Vec<u32>,
}

impl SolverArrays {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Calls `f(b, r_ab, |r_ab|)` for every particle b within `radius` of slot `a` (a included).
    #[inline(always)]
    pub fn for_each_neighbour(&self, a: usize, radius: f64, mut f: impl FnMut(usize, DVec2, f64)) {
        let pa = self.pos[a];
        let r2max = radius * radius;
        for range in self.grid.candidates(pa) {
            for b in range {
                let rab = pa - self.pos[b];
                let r2 = rab.length_squared();
                if r2 < r2max {
                    f(b, rab, r2.sqrt());
                }
            }
        }
    }
}

/// Below this many particles a loop runs on one thread: waking the pool costs more than it saves.
pub const PAR_MIN_LEN: usize = 2048;
