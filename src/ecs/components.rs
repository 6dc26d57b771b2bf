//! Particle components: the authoritative, user-facing state of every particle.
//!
//! Every particle is one entity with a [`Kind`]; `Kind` requires the rest, so all particles share
//! one table (an enum, not marker types, for that reason).

use bevy_ecs::prelude::*;
use glam::DVec2;

/// Position, m.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Position(pub DVec2);

/// Velocity, m/s.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Velocity(pub DVec2);

/// Density, kg/m³.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Density(pub f64);

impl Default for Density {
    fn default() -> Self {
        Density(1000.0)
    }
}

/// Gauge pressure, Pa (0 is ambient).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Pressure(pub f64);

/// Particle mass, kg per metre of depth (2D). One value for all particles, eq. (17).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Mass(pub f64);

/// Set on fluid particles the free-surface system marked (ρ < β ρ0, eq. 19).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FreeSurface(pub bool);

/// The wall particle a ghost copies density and pressure from (along the wall normal).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct GhostOf(pub Entity);

/// What a particle is. Wall and ghost particles never move.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[require(Position, Velocity, Density, Pressure, Mass, FreeSurface)]
#[repr(u8)]
pub enum Kind {
    /// Moves with the flow.
    #[default]
    Fluid = 0,
    /// Fixed particle on a wall line; density from the continuity equation.
    Wall = 1,
    /// Fixed particle behind a wall; copies its wall particle's density and pressure.
    Ghost = 2,
}

impl Kind {
    /// Numeric code written to VTK files (0 fluid, 1 wall, 2 ghost).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fluid => "fluid",
            Kind::Wall => "wall",
            Kind::Ghost => "ghost",
        }
    }
}

/// Marks the wall and ghost particles of obstacle number `0` (its index in the scene's list).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Obstacle(pub u32);
