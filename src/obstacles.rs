//! Obstacles: shapes inside the tank made of wall particles (an outline of wall particles and
//! layers inside it, ghosts for the paper's boundary), and the fluid's force and moment on them.

use bevy_ecs::prelude::*;
use glam::DVec2;
use serde::Deserialize;

use crate::components::*;
use crate::kernels::Kernel;
use crate::solver_arrays::SolverArrays;

/// An obstacle's shape, in metres.
#[derive(Deserialize, Debug, Clone, PartialEq)]
pub enum Shape {
    /// Axis-aligned rectangle with lower-left corner (x, y).
    Rectangle {
        /// Left edge, m.
        x: f64,
        /// Bottom edge, m.
        y: f64,
        /// Width, m.
        width: f64,
        /// Height, m.
        height: f64,
    },
    /// Circle with centre (x, y).
    Circle {
        /// Centre x, m.
        x: f64,
        /// Centre y, m.
        y: f64,
        /// Radius, m.
        radius: f64,
    },
    /// Simple polygon through these vertices (either orientation).
    Polygon(Vec<(f64, f64)>),
}

impl Shape {
    /// The polygon's vertices (a rectangle's four corners); empty for a circle.
    fn vertices(&self) -> Vec<DVec2> {
        match self {
            Shape::Rectangle {
                x,
                y,
                width,
                height,
            } => vec![
                DVec2::new(*x, *y),
                DVec2::new(x + width, *y),
                DVec2::new(x + width, y + height),
                DVec2::new(*x, y + height),
            ],
            Shape::Circle { .. } => Vec::new(),
            Shape::Polygon(v) => v.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
        }
    }

    /// Whether `p` lies inside the shape.
    pub fn contains(&self, p: DVec2) -> bool {
        if let Shape::Circle { x, y, radius } = self {
            return (p - DVec2::new(*x, *y)).length() < *radius;
        }
        // Crossing number: a ray to +x crosses the outline an odd number of times from inside.
        let v = self.vertices();
        let mut inside = false;
        for i in 0..v.len() {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                inside = !inside;
            }
        }
        inside
    }

    /// Distance from `p` to the outline, m.
    pub fn outline_distance(&self, p: DVec2) -> f64 {
        if let Shape::Circle { x, y, radius } = self {
            return ((p - DVec2::new(*x, *y)).length() - radius).abs();
        }
        let v = self.vertices();
        (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                (p - (a + (b - a) * t)).length()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Points on the outline about `l0` apart (every vertex included).
    pub fn outline(&self, l0: f64) -> Vec<DVec2> {
        if let Shape::Circle { x, y, radius } = self {
            let n = ((2.0 * std::f64::consts::PI * radius / l0).round() as usize).max(3);
            return (0..n)
                .map(|k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    DVec2::new(x + radius * a.cos(), y + radius * a.sin())
                })
                .collect();
        }
        let v = self.vertices();
        let mut out = Vec::new();
        for i in 0..v.len() {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            let n = (((b - a).length() / l0).round() as usize).max(1);
            out.extend((0..n).map(|k| a + (b - a) * (k as f64 / n as f64)));
        }
        out
    }

    /// Bounding box (lower-left, upper-right), m.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        if let Shape::Circle { x, y, radius } = self {
            return (
                DVec2::new(x - radius, y - radius),
                DVec2::new(x + radius, y + radius),
            );
        }
        let v = self.vertices();
        let lo = v.iter().fold(DVec2::splat(f64::INFINITY), |m, p| m.min(*p));
        let hi = v
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |m, p| m.max(*p));
        (lo, hi)
    }

    /// The point moments are taken about: the centre of the bounding box, m.
    pub fn centre(&self) -> DVec2 {
        let (lo, hi) = self.bounds();
        0.5 * (lo + hi)
    }

    /// Whether a fluid particle at `p` would overlap the obstacle.
    pub fn blocks(&self, p: DVec2, l0: f64) -> bool {
        // The tolerance keeps a particle exactly l0/2 away on either side alike.
        self.contains(p) || self.outline_distance(p) < (0.5 - 1e-6) * l0
    }

    /// Checks the shape's values; returns what is wrong.
    pub fn check(&self, l0: f64) -> Result<(), String> {
        let finite = |v: f64| v.is_finite();
        match self {
            Shape::Rectangle {
                x,
                y,
                width,
                height,
            } => {
                if ![*x, *y, *width, *height].into_iter().all(finite) || *width < l0 || *height < l0
                {
                    return Err(format!(
                        "a Rectangle needs finite values and width, height ≥ the spacing {l0} m"
                    ));
                }
            }
            Shape::Circle { x, y, radius } => {
                if ![*x, *y, *radius].into_iter().all(finite) || *radius < l0 {
                    return Err(format!(
                        "a Circle needs finite values and radius ≥ the spacing {l0} m"
                    ));
                }
            }
            Shape::Polygon(v) => {
                if v.len() < 3 || !v.iter().all(|(x, y)| x.is_finite() && y.is_finite()) {
                    return Err("a Polygon needs at least 3 finite vertices".to_string());
                }
                let lens: Vec<f64> = (0..v.len())
                    .map(|i| {
                        let (a, b) = (v[i], v[(i + 1) % v.len()]);
                        DVec2::new(a.0 - b.0, a.1 - b.1).length()
                    })
                    .collect();
                if lens.iter().any(|l| *l < 1e-12) {
                    return Err("a Polygon has two equal consecutive vertices".to_string());
                }
                if lens.iter().sum::<f64>() / l0 > 1e6 {
                    return Err("a Polygon outline is too long for the spacing".to_string());
                }
            }
        }
        let (lo, hi) = self.bounds();
        if (hi.x - lo.x) / l0 * (hi.y - lo.y) / l0 > 1e7 {
            return Err("the obstacle is too large for the spacing".to_string());
        }
        Ok(())
    }
}

/// Which particles form each obstacle, and the point moments are taken about.
#[derive(Resource, Clone, Debug, Default)]
pub struct ObstacleSet {
    /// Particles of each obstacle.
    pub members: Vec<Vec<Entity>>,
    /// Moment reference point of each obstacle, m.
    pub centre: Vec<DVec2>,
}

/// Force (N per metre of depth) and moment (N·m/m, counter-clockwise) of the fluid on each
/// obstacle, from the pressure term of the last evaluated stage.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct ObstacleLoads {
    /// Force on each obstacle.
    pub force: Vec<DVec2>,
    /// Moment about each obstacle's centre.
    pub moment: Vec<f64>,
}

/// Sums the reaction of the momentum equation's pressure term on each obstacle's particles:
/// F_b = Σ_a m_a m_b (p_a/ρ_a² + p_b/ρ_b²) ∇_a W_ab over fluid neighbours a. Viscous forces are
/// left out.
pub fn obstacle_loads<K: Kernel>(
    arrays: Res<SolverArrays>,
    set: Res<ObstacleSet>,
    params: Res<crate::resources::SimParams>,
    mut loads: ResMut<ObstacleLoads>,
) {
    let kernel = K::new(params.h);
    let a = &*arrays;
    loads.force.clear();
    loads.moment.clear();
    for (members, centre) in set.members.iter().zip(&set.centre) {
        let (mut f, mut m) = (DVec2::ZERO, 0.0);
        for e in members {
            let Some(&slot) = a.slot_of.get(e.index_u32() as usize) else {
                continue;
            };
            let b = slot as usize;
            if slot == u32::MAX || a.entity[b] != *e {
                continue;
            }
            let pb = a.p[b] / (a.rho[b] * a.rho[b]);
            let mut fb = DVec2::ZERO;
            a.for_each_neighbour(b, kernel.support(), |i, r_bi, r| {
                // ∇_a W_ab = −∇_b W_ba: r_ab = −r_bi.
                let grad_a = kernel.grad(-r_bi, r);
                let pa = a.p[i] / (a.rho[i] * a.rho[i]);
                fb += grad_a * (a.fluid_mask[i] * a.mass[i] * a.mass[b] * (pa + pb));
            });
            f += fb;
            m += (a.pos[b] - *centre).perp_dot(fb);
        }
        loads.force.push(f);
        loads.moment.push(m);
    }
}

/// Spawns the obstacles' particles; returns the (wall, ghost) counts. `ghosts` says whether the
/// scene uses the paper's boundary (ghost layers inside) or wall-particle layers; `state` gives
/// the initial density and pressure at a point (hydrostatic under the water).
pub fn spawn_obstacles(
    world: &mut World,
    shapes: &[Shape],
    l0: f64,
    layers: u32,
    ghosts: bool,
    mass: f64,
    state: &dyn Fn(DVec2) -> (Density, Pressure),
    keep: &dyn Fn(DVec2) -> bool,
) -> (usize, usize) {
    let (mut n_wall, mut n_ghost) = (0, 0);
    let mut set = ObstacleSet::default();
    for (k, shape) in shapes.iter().enumerate() {
        let tag = Obstacle(k as u32);
        // Points on the tank's own walls are already wall particles there.
        let outline: Vec<DVec2> = shape.outline(l0).into_iter().filter(|x| keep(*x)).collect();
        if outline.is_empty() {
            set.members.push(Vec::new());
            set.centre.push(shape.centre());
            continue;
        }
        let walls: Vec<Entity> = outline
            .iter()
            .map(|&x| {
                world
                    .spawn((Kind::Wall, Position(x), state(x), Mass(mass), tag))
                    .id()
            })
            .collect();
        let mut members = walls.clone();
        // Interior layers on a lattice aligned with the bounding box, down to `layers` l0 deep.
        let (lo, hi) = shape.bounds();
        let (nx, ny) = (
            ((hi.x - lo.x) / l0).ceil() as i64,
            ((hi.y - lo.y) / l0).ceil() as i64,
        );
        for j in 0..=ny {
            for i in 0..=nx {
                let x = lo + DVec2::new(i as f64, j as f64) * l0 + DVec2::splat(0.5 * l0);
                let d = shape.outline_distance(x);
                if !shape.contains(x) || d < 0.5 * l0 || d > layers as f64 * l0 || !keep(x) {
                    continue;
                }
                let e = if ghosts {
                    let near = (0..outline.len())
                        .min_by(|&a, &b| {
                            (outline[a] - x)
                                .length()
                                .total_cmp(&(outline[b] - x).length())
                        })
                        .expect("an outline has points");
                    n_ghost += 1;
                    world
                        .spawn((
                            Kind::Ghost,
                            Position(x),
                            state(outline[near]),
                            Mass(mass),
                            tag,
                            GhostOf(walls[near]),
                        ))
                        .id()
                } else {
                    n_wall += 1;
                    world
                        .spawn((Kind::Wall, Position(x), state(x), Mass(mass), tag))
                        .id()
                };
                members.push(e);
            }
        }
        n_wall += walls.len();
        set.members.push(members);
        set.centre.push(shape.centre());
    }
    world.insert_resource(set);
    world.insert_resource(ObstacleLoads::default());
    (n_wall, n_ghost)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_contain_and_measure() {
        let r = Shape::Rectangle {
            x: 0.0,
            y: 0.0,
            width: 0.2,
            height: 0.1,
        };
        assert!(r.contains(DVec2::new(0.1, 0.05)));
        assert!(!r.contains(DVec2::new(0.3, 0.05)));
        assert!((r.outline_distance(DVec2::new(0.1, 0.04)) - 0.04).abs() < 1e-12);
        assert_eq!(r.outline(0.01).len(), 60);
        let c = Shape::Circle {
            x: 0.0,
            y: 0.0,
            radius: 0.1,
        };
        assert!(c.contains(DVec2::new(0.05, 0.0)));
        assert!((c.outline_distance(DVec2::new(0.05, 0.0)) - 0.05).abs() < 1e-12);
        let tri = Shape::Polygon(vec![(0.0, 0.0), (0.1, 0.0), (0.0, 0.1)]);
        assert!(tri.contains(DVec2::new(0.02, 0.02)));
        assert!(!tri.contains(DVec2::new(0.08, 0.08)));
        assert!(
            Shape::Polygon(vec![(0.0, 0.0), (0.1, 0.0)])
                .check(0.01)
                .is_err()
        );
        assert!(
            Shape::Circle {
                x: 0.0,
                y: 0.0,
                radius: f64::NAN
            }
            .check(0.01)
            .is_err()
        );
    }
}
