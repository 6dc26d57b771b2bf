//! Shapes a scene places: obstacles and gauges, as plain data. The systems that build and sample
//! them are `systems::obstacles` and `systems::gauges`.

use glam::DVec2;
use serde::Deserialize;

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
    pub fn vertices(&self) -> Vec<DVec2> {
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

/// One gauge.
#[derive(Deserialize, Debug, Clone, PartialEq)]
pub enum Gauge {
    /// Pressure at a point, Pa.
    Pressure {
        /// Column name in the CSV.
        name: String,
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
    },
    /// Free-surface height above the floor at a given x, m.
    Elevation {
        /// Column name in the CSV.
        name: String,
        /// x, m.
        x: f64,
    },
    /// Velocity at a point, m/s (two columns, `_ux` and `_uy`).
    Velocity {
        /// Column name prefix in the CSV.
        name: String,
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
    },
}

impl Gauge {
    /// The gauge's CSV column names.
    pub fn columns(&self) -> Vec<String> {
        match self {
            Gauge::Pressure { name, .. } => vec![format!("{name}_Pa")],
            Gauge::Elevation { name, .. } => vec![format!("{name}_m")],
            Gauge::Velocity { name, .. } => vec![format!("{name}_ux"), format!("{name}_uy")],
        }
    }

    /// The gauge's name.
    pub fn name(&self) -> &str {
        match self {
            Gauge::Pressure { name, .. }
            | Gauge::Elevation { name, .. }
            | Gauge::Velocity { name, .. } => name,
        }
    }
}
