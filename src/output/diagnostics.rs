//! Measurements of a snapshot: surge front, residual column height, energies, extremes.

use std::borrow::Cow;

use glam::DVec2;

use crate::ecs::components::Kind;
use crate::ecs::resources::SimParams;
use crate::numerics::cell_grid::CellGrid;
use crate::numerics::eos::Tait;
use crate::output::Snapshot;
use crate::scene::start::StartCell;

/// One row of the time series.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Dimensionless time t·sqrt(g/H).
    pub tn: f64,
    /// Surge front: the right edge of the rightmost fluid particle with a fluid neighbour within
    /// 2 l0 (so lone spray does not count), m from the back wall; the edge is the start
    /// lattice's gap from the column's side to its outermost particles, so that a column reads
    /// its width at t = 0 on any lattice.
    pub front: f64,
    /// Residual column height at the back wall: the top edge (as for `front`) of the highest
    /// connected fluid particle within 2 l0 of the wall, m.
    pub column_height: f64,
    /// Kinetic energy of the fluid, J per metre of depth.
    pub e_kin: f64,
    /// Potential energy of the fluid above y = 0, J per metre of depth.
    pub e_pot: f64,
    /// Elastic energy of the fluid, Σ m e(ρ) with e the EOS's work per unit mass
    /// ([`Tait::elastic_energy`]), J per metre of depth (0 where not measured).
    pub e_elastic: f64,
    /// Largest fluid speed, m/s.
    pub max_speed: f64,
    /// Smallest fluid density, kg/m³.
    pub rho_min: f64,
    /// Largest fluid density, kg/m³.
    pub rho_max: f64,
}

/// Measures a snapshot with its particles' masses; `l0` is the spacing, `cell` the lattice the
/// fluid started on (its edge gaps), `g` gravity (m/s²).
pub fn sample(snap: &Snapshot, l0: f64, cell: StartCell, g: f64) -> Sample {
    let (gap_x, gap_y) = cell.edge_gaps();
    let fluid = || (0..snap.len()).filter(|&i| snap.kind[i] == Kind::Fluid);
    let connected = connected_mask(&fluid_positions(snap, fluid()), 2.0 * l0);
    let mut s = Sample {
        t: snap.time,
        tn: snap.tn,
        rho_min: f64::INFINITY,
        rho_max: f64::NEG_INFINITY,
        ..Default::default()
    };
    // Fixed order, one thread: the same sums whatever the thread count.
    for (k, i) in fluid().enumerate() {
        let (x, u, rho, mass) = (
            snap.position[i],
            snap.velocity[i],
            snap.density[i],
            snap.mass[i],
        );
        s.e_kin += 0.5 * mass * u.length_squared();
        s.e_pot += mass * g * x.y;
        s.max_speed = s.max_speed.max(u.length());
        s.rho_min = s.rho_min.min(rho);
        s.rho_max = s.rho_max.max(rho);
        if connected[k] {
            s.front = s.front.max(x.x + gap_x);
            if x.x < 2.0 * l0 {
                s.column_height = s.column_height.max(x.y + gap_y);
            }
        }
    }
    if connected.is_empty() {
        s.rho_min = 0.0;
        s.rho_max = 0.0;
    }
    s
}

/// The elastic energy stored in the fluid's compression, Σ m e(ρ), J per metre of depth, for the
/// run's EOS and background pressure. Fluid only, like the other energies. With the paper's
/// free-surface threshold a particle below β ρ0 has p = 0, so compression work stops there: e is
/// taken at β ρ0.
pub fn elastic_energy(snap: &Snapshot, params: &SimParams) -> f64 {
    let (eos, floor) = (Tait::of(params), params.beta * params.rho0);
    (0..snap.len())
        .filter(|&i| snap.kind[i] == Kind::Fluid)
        .map(|i| {
            let e = eos.elastic_energy(snap.density[i].max(floor), params.background_pressure);
            snap.mass[i] * e
        })
        .sum()
}

/// The positions of the fluid (`fluid`: its indices in order): borrowed when the fluid comes first (as
/// `Simulation::snapshot` orders it), so a sample of a large run copies no positions.
fn fluid_positions(snap: &Snapshot, fluid: impl Iterator<Item = usize>) -> Cow<'_, [DVec2]> {
    let kind = &snap.kind[..snap.len()];
    let lead = kind.iter().take_while(|&&k| k == Kind::Fluid).count();
    if kind[lead..].iter().all(|&k| k != Kind::Fluid) {
        return Cow::Borrowed(&snap.position[..lead]);
    }
    Cow::Owned(fluid.map(|i| snap.position[i]).collect())
}

/// For each point, whether another point lies within `radius`.
fn connected_mask(pos: &[DVec2], radius: f64) -> Vec<bool> {
    let mut grid = CellGrid::default();
    let mut order = Vec::new();
    if grid.build(pos, radius, &mut order).is_err() {
        return vec![false; pos.len()];
    }
    let sorted: Vec<DVec2> = order.iter().map(|&i| pos[i as usize]).collect();
    let mut out = vec![false; pos.len()];
    for (slot, &orig) in order.iter().enumerate() {
        let p = sorted[slot];
        out[orig as usize] = grid
            .candidates(p)
            .into_iter()
            .flatten()
            .any(|b| b != slot && (sorted[b] - p).length_squared() < radius * radius);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(points: &[(f64, f64)]) -> Snapshot {
        let n = points.len();
        Snapshot {
            position: points.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
            velocity: vec![DVec2::new(1.0, 0.0); n],
            density: vec![1000.0; n],
            pressure: vec![0.0; n],
            mass: vec![0.1; n],
            kind: vec![Kind::Fluid; n],
            free_surface: vec![false; n],
            ..Default::default()
        }
    }

    #[test]
    fn lone_spray_is_not_the_front() {
        let l0 = 0.01;
        let s = sample(
            &snap(&[(0.005, 0.005), (0.015, 0.005), (0.025, 0.005), (0.3, 0.005)]),
            l0,
            StartCell::square(l0),
            9.81,
        );
        assert!((s.front - 0.03).abs() < 1e-12, "front {}", s.front);
        assert!((s.column_height - 0.01).abs() < 1e-12);
        assert!((s.e_kin - 4.0 * 0.05).abs() < 1e-12);
        assert_eq!(s.max_speed, 1.0);
    }

    #[test]
    fn energies_weigh_each_particle_by_its_own_mass() {
        let mut s = snap(&[(0.005, 0.01), (0.015, 0.02)]);
        s.mass = vec![0.1, 0.3];
        let m = sample(&s, 0.01, StartCell::square(0.01), 10.0);
        assert!((m.e_kin - 0.5 * (0.1 + 0.3)).abs() < 1e-12, "{}", m.e_kin);
        assert!(
            (m.e_pot - 10.0 * (0.1 * 0.01 + 0.3 * 0.02)).abs() < 1e-12,
            "{}",
            m.e_pot
        );
    }

    #[test]
    fn walls_among_the_fluid_change_nothing() {
        // Fluid first borrows the positions; walls in between take the copying path.
        let l0 = 0.01;
        let pts = [(0.005, 0.005), (0.015, 0.005), (0.3, 0.005), (0.005, 0.015)];
        let fluid_first = snap(&pts);
        let mut mixed = snap(&[(0.1, 0.0), pts[0], pts[1], (0.0, 0.2), pts[2], pts[3]]);
        mixed.kind[0] = Kind::Wall;
        mixed.kind[3] = Kind::Ghost;
        // As `Simulation::snapshot` orders them: fluid, then a wall beside the lone particle
        // (which must not make it the front) and a ghost.
        let mut ordered = snap(&[pts[0], pts[1], pts[2], pts[3], (0.31, 0.005), (0.0, -0.01)]);
        ordered.kind[4] = Kind::Wall;
        ordered.kind[5] = Kind::Ghost;
        let (a, b) = (
            sample(&fluid_first, l0, StartCell::square(l0), 9.81),
            sample(&mixed, l0, StartCell::square(l0), 9.81),
        );
        assert_eq!(a, b);
        assert_eq!(a, sample(&ordered, l0, StartCell::square(l0), 9.81));
        assert!((a.front - 0.02).abs() < 1e-12, "front {}", a.front);
        assert!(
            (a.column_height - 0.02).abs() < 1e-12,
            "{}",
            a.column_height
        );
    }

    #[test]
    fn a_snapshot_without_fluid_has_no_front_and_zero_density_bounds() {
        let mut s = snap(&[(0.005, 0.005), (0.015, 0.005)]);
        s.kind = vec![Kind::Wall, Kind::Ghost];
        let m = sample(&s, 0.01, StartCell::square(0.01), 9.81);
        assert_eq!((m.front, m.column_height, m.e_kin), (0.0, 0.0, 0.0));
        assert_eq!((m.rho_min, m.rho_max), (0.0, 0.0));
    }
}
