//! Everything the run writes to disk: VTK snapshots, the CSV time series, PNG figures.

pub mod atomic;
pub mod csv;
pub mod diagnostics;
pub mod plot;
pub mod vtk;
mod vtk_binary;

use glam::DVec2;

use crate::ecs::components::Kind;

/// A copy of the particle state at one instant, read from the components, for writers.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    /// Physical time, s.
    pub time: f64,
    /// Dimensionless time t·sqrt(g/H), H the initial water depth.
    pub tn: f64,
    /// Positions, m.
    pub position: Vec<DVec2>,
    /// Velocities, m/s.
    pub velocity: Vec<DVec2>,
    /// Densities, kg/m³.
    pub density: Vec<f64>,
    /// Gauge pressures, Pa.
    pub pressure: Vec<f64>,
    /// Masses, kg per metre of depth (one for all unless the masses carry the start density).
    pub mass: Vec<f64>,
    /// Particle kinds.
    pub kind: Vec<Kind>,
    /// Free-surface flags (fluid only; false for walls and ghosts).
    pub free_surface: Vec<bool>,
}

impl Snapshot {
    /// Number of particles in the snapshot.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when the snapshot holds no particle.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}
