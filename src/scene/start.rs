//! How the fluid starts: the lattice its particles are placed on, and an optional damped
//! settling phase (for a tank that should come to rest, not for a dam break).

use serde::Deserialize;

use super::Time;

/// The lattice the fluid particles start on.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Lattice {
    /// The paper's square lattice, particles at ((i + ½) l0, (j + ½) l0).
    #[default]
    Square,
    /// Rows offset by half a spacing (a near-hexagonal lattice), each particle's area within a
    /// few per cent of l0² (whole rows must fit the column), its mass scaled to match. At
    /// h < 2 l0 a square lattice under pressure is unstable and rearranges after about a second
    /// (docs/VALIDATION.md); this one is close to the arrangement it rearranges to.
    Hexagonal,
}

/// The near-hexagonal lattice of a `width` × `height` column at spacing `l0`: columns and rows,
/// and their spacings (ax, ay), chosen so that whole rows fit and ax·ay ≈ l0² (every row has
/// the same count; odd rows are shifted by ax/2).
pub fn hexagonal_cells(width: f64, height: f64, l0: f64) -> (u64, u64, f64, f64) {
    // The regular lattice of area l0² per particle has spacing l0·sqrt(2/√3) along its rows.
    let ideal = l0 * (2.0 / 3f64.sqrt()).sqrt();
    let nx = ((width / ideal).round() as u64).max(1);
    let ax = width / nx as f64;
    let ny = ((height * ax / (l0 * l0)).round() as u64).max(1);
    (nx, ny, ax, height / ny as f64)
}

/// The shift of the hexagonal lattice's odd rows against its even rows, as a fraction of ax.
pub const HEXAGONAL_ROW_SHIFT: f64 = 0.5;

/// The start lattice's cell: spacings along and across rows, and the shift of odd rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartCell {
    /// Spacing along a row, m.
    pub ax: f64,
    /// Spacing between rows, m.
    pub ay: f64,
    /// Shift of odd rows against even rows, as a fraction of `ax` (0 square, ½ hexagonal).
    pub row_shift: f64,
}

impl StartCell {
    /// The square lattice of spacing `l0`.
    pub fn square(l0: f64) -> Self {
        StartCell {
            ax: l0,
            ay: l0,
            row_shift: 0.0,
        }
    }

    /// Gaps between a column's right and top edges and the centres of its outermost particles
    /// (x, y), m: ½ l0 on the square lattice; on the hexagonal one the odd rows end ax/4 from the
    /// edge. Adding them to a particle's centre makes a column's front and height read exactly
    /// its size at t = 0 on either lattice. On the hexagonal lattice this needs an odd row, i.e.
    /// at least two rows, which the scene check demands.
    pub fn edge_gaps(&self) -> (f64, f64) {
        ((0.5 - 0.5 * self.row_shift) * self.ax, 0.5 * self.ay)
    }

    /// The centre of particle (i, j), m: even rows start ½(1 − shift)·ax from the column's left
    /// side, odd rows ½(1 + shift)·ax, so both keep the same mean gap to the walls.
    pub fn site(&self, i: u64, j: u64) -> (f64, f64) {
        let half_shift = 0.5 * self.row_shift;
        let offset = if j.is_multiple_of(2) {
            0.5 - half_shift
        } else {
            0.5 + half_shift
        };
        ((i as f64 + offset) * self.ax, (j as f64 + 0.5) * self.ay)
    }
}

impl super::Scene {
    /// The cell of the lattice this scene's fluid column starts on.
    pub fn start_cell(&self) -> StartCell {
        self.start_lattice().2
    }

    /// The fluid column's start lattice: its columns and rows of particles, and its cell.
    pub fn start_lattice(&self) -> (u64, u64, StartCell) {
        match self.lattice {
            Lattice::Square => {
                let (nx, ny) = self.column_cells();
                (nx, ny, StartCell::square(self.spacing))
            }
            Lattice::Hexagonal => {
                let (nx, ny, ax, ay) =
                    hexagonal_cells(self.column.width, self.column.height, self.spacing);
                let row_shift = HEXAGONAL_ROW_SHIFT;
                (nx, ny, StartCell { ax, ay, row_shift })
            }
        }
    }
}

/// A phase at the start in which the fluid's velocities are damped.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Default)]
pub enum Settling {
    /// No damping: the run starts at t = 0 as set up.
    #[default]
    Off,
    /// After every step until `until`, each fluid velocity is divided by 1 + `rate`·Δt (rate in
    /// 1/s): the start's transients (the hydrostatic start is not the discrete equilibrium) decay
    /// at `rate` instead of at the laminar rate of seconds. For still water only: a dam break
    /// must not be damped.
    Damped {
        /// Damping rate ζ, 1/s.
        rate: f64,
        /// The end of the phase.
        until: Time,
    },
}

/// The start's checks: a hexagonal lattice needs still water in a box that does not wrap (its
/// rows would not join up), continuity density (the summed density's mass is calibrated on the
/// square lattice) and a column wide and tall enough for near-regular rows; a settling phase
/// needs still water, a rate > 0 and an end it can convert to seconds.
pub(super) fn check(s: &super::Scene) -> Result<(), (&'static str, String)> {
    let still = s.initial_flow == super::InitialFlow::Still;
    if s.lattice == Lattice::Hexagonal {
        let fail = |why: &str| Err(("lattice", format!("lattice: Hexagonal {why}")));
        if s.periodic.x || s.periodic.y || !still {
            return fail("needs still water in a box that is not periodic");
        }
        if s.density_scheme != super::DensityScheme::Continuity {
            return fail(
                "needs density_scheme: Continuity (eq. 17's mass is the square lattice's)",
            );
        }
        let (nx, ny, ax, ay) = hexagonal_cells(s.column.width, s.column.height, s.spacing);
        let regular = ay / ax / (3f64.sqrt() / 2.0);
        if nx < 2 || ny < 2 || !(0.85..=1.15).contains(&regular) {
            return fail(&format!(
                "needs a column of at least a few spacings each way: {nx} × {ny} rows, spaced {:.3} × {:.3} l0",
                ax / s.spacing,
                ay / s.spacing
            ));
        }
    }
    if let Settling::Damped { rate, until } = s.settling {
        let (end, needs_rate) = match until {
            Time::Seconds(t) => (t, false),
            Time::Tn(t) => (t, true),
        };
        let fail = |why: String| Err(("settling", why));
        if !(rate.is_finite() && rate > 0.0 && end.is_finite() && end >= 0.0) {
            return fail(format!(
                "Damped needs a rate > 0 (1/s) and an end ≥ 0, got {rate} and {until:?}"
            ));
        }
        if !still {
            return fail("a settling phase is for still water: initial_flow must be Still".into());
        }
        if needs_rate && s.time_rate() <= 0.0 {
            return fail("with gravity 0 there is no t·sqrt(g/H): give the end in Seconds".into());
        }
    }
    Ok(())
}
