//! Still tank: water H = 0.1 m deep at rest filling a 0.1 m tank, started hydrostatic. The exact
//! answer is p = ρ0 g (H − y) and u = 0 forever.

use std::path::Path;

use super::{Preset, RunRecord, run_scene, scene_at};
use crate::ecs::components::Kind;
use crate::output::Snapshot;
use crate::scene::start::StartCell;

/// Water depth H, m.
pub const DEPTH: f64 = 0.1;
/// Tank length (the water fills it), m.
pub const LENGTH: f64 = 0.1;
/// The settling phase every preset's tank gets: velocities damped at this rate, 1/s, ...
pub const SETTLING_RATE: f64 = 20.0;
/// ... until this time, s. The hydrostatic start is not the discrete equilibrium; the question
/// after it is whether the settled tank stays at rest.
pub const SETTLING_END: f64 = 1.0;

/// Errors of one snapshot against hydrostatics.
#[derive(Clone, Copy, Debug, Default)]
pub struct TankErrors {
    /// Time, s.
    pub t: f64,
    /// sqrt(Σ (p − p_exact)²) / sqrt(Σ p_exact²) over fluid with y < H − 2h.
    pub p_l2: f64,
    /// Mean p / p_exact over the bottom row of fluid (1 = exact; below 1 = drifted low).
    pub p_bottom_ratio: f64,
    /// max |u| / sqrt(g H).
    pub max_speed: f64,
    /// Free-surface height minus H, m (median over columns of the top particle's upper edge).
    pub surface_drift: f64,
}

/// Compares a snapshot with hydrostatics; `cell` is the start lattice (the top edge of a
/// particle is its centre plus the lattice's gap below the column's top).
pub fn errors(
    snap: &Snapshot,
    rho0: f64,
    g: f64,
    (l0, h): (f64, f64),
    cell: StartCell,
) -> TankErrors {
    let gap_y = cell.edge_gaps().1;
    let (mut num, mut den, mut umax) = (0.0f64, 0.0f64, 0.0f64);
    let (mut bottom, mut nb) = (0.0, 0);
    let ncol = (LENGTH / l0).round() as usize;
    let mut top = vec![f64::NEG_INFINITY; ncol.max(1)];
    for i in 0..snap.len() {
        if snap.kind[i] != Kind::Fluid {
            continue;
        }
        let (x, u, p) = (snap.position[i], snap.velocity[i], snap.pressure[i]);
        umax = umax.max(u.length());
        let col = ((x.x / l0).floor().max(0.0) as usize).min(top.len() - 1);
        top[col] = top[col].max(x.y + gap_y);
        let exact = rho0 * g * (DEPTH - x.y);
        if x.y < DEPTH - 2.0 * h {
            num += (p - exact).powi(2);
            den += exact * exact;
        }
        if x.y < l0 {
            bottom += p / exact;
            nb += 1;
        }
    }
    let mut tops: Vec<f64> = top.into_iter().filter(|v| v.is_finite()).collect();
    tops.sort_by(f64::total_cmp);
    let surface = tops.get(tops.len() / 2).copied().unwrap_or(f64::NAN);
    TankErrors {
        t: snap.time,
        p_l2: (num / den.max(f64::MIN_POSITIVE)).sqrt(),
        p_bottom_ratio: bottom / nb.max(1) as f64,
        max_speed: umax / (g * DEPTH).sqrt(),
        surface_drift: surface - DEPTH,
    }
}

/// One still-tank run and its errors at the requested times.
#[derive(Clone, Debug)]
pub struct TankResult {
    /// Preset (or variant) name.
    pub preset: String,
    /// Particles across the depth (H / l0).
    pub cells: u32,
    /// The run (its samples give max speed against time).
    pub record: RunRecord,
    /// Errors at each requested time.
    pub at: Vec<TankErrors>,
}

/// Runs the still tank with `preset` at H / l0 = `cells`, measuring at `times` (s; the last ends
/// the run), with the case's settling phase.
pub fn run(root: &Path, preset: &Preset, cells: u32, times: &[f64]) -> Result<TankResult, String> {
    run_with(root, preset, cells, times, true)
}

/// [`run`], with the settling phase (`settle`) or without it (the start as it is).
pub fn run_with(
    root: &Path,
    preset: &Preset,
    cells: u32,
    times: &[f64],
    settle: bool,
) -> Result<TankResult, String> {
    let end = times.iter().copied().fold(0.0, f64::max);
    let mut sets = vec![
        format!("tank.length={LENGTH}"),
        "tank.height=0.15".to_string(),
        // The water fills the tank: no dam, nothing to break.
        format!("column.width={LENGTH}"),
        format!("column.height={DEPTH}"),
        format!("end=Seconds({end:e})"),
        "snapshots=[]".to_string(),
    ];
    if settle {
        sets.push(format!(
            "settling=Damped(rate:{SETTLING_RATE:?},until:Seconds({SETTLING_END:?}))"
        ));
    }
    let scene = scene_at(root, preset, &sets, Some(DEPTH / cells as f64))?;
    let label = format!("{} still tank H/l0={cells}", preset.name);
    let record = run_scene(&scene, &label, 0.01, times);
    let at = record
        .snapshots
        .iter()
        .map(|s| {
            errors(
                s,
                scene.rho0,
                scene.gravity,
                (scene.spacing, scene.h()),
                scene.start_cell(),
            )
        })
        .collect();
    Ok(TankResult {
        preset: preset.name.clone(),
        cells,
        record,
        at,
    })
}

impl TankResult {
    /// The largest max |u| / sqrt(g H) over the samples at t ≥ `after` s (after settling).
    pub fn max_speed_after(&self, after: f64) -> f64 {
        let scale = (9.81 * DEPTH).sqrt();
        self.record
            .samples
            .iter()
            .filter(|s| s.t >= after - 1e-12)
            .map(|s| s.max_speed / scale)
            .fold(0.0, f64::max)
    }

    /// The errors of the last snapshot (the end of the run), if the run got there.
    pub fn last(&self) -> Option<&TankErrors> {
        self.at.last()
    }
}

/// Observed orders between successive resolutions: log(e_i / e_{i+1}) / log(n_{i+1} / n_i) for
/// pairs (n = H / l0, e = error); one fewer than the points.
pub fn observed_orders(points: &[(u32, f64)]) -> Vec<f64> {
    points
        .windows(2)
        .map(|w| (w[0].1 / w[1].1).ln() / (w[1].0 as f64 / w[0].0 as f64).ln())
        .collect()
}

/// A still-tank convergence study: one run per resolution and the observed orders of p L2.
#[derive(Clone, Debug)]
pub struct TankConvergence {
    /// The runs, coarsest first.
    pub runs: Vec<TankResult>,
    /// Observed order of the p L2 error at the last time between successive runs.
    pub p_l2_orders: Vec<f64>,
}

/// Runs the still tank with `preset` at each H / l0 in `cells` (coarsest first), measuring at
/// `times` (s; the last ends each run), and computes the observed order of p L2 at the end.
pub fn convergence(
    root: &Path,
    preset: &Preset,
    cells: &[u32],
    times: &[f64],
) -> Result<TankConvergence, String> {
    let runs = cells
        .iter()
        .map(|&c| run(root, preset, c, times))
        .collect::<Result<Vec<_>, _>>()?;
    let points: Vec<(u32, f64)> = runs
        .iter()
        .map(|r| (r.cells, r.last().map_or(f64::NAN, |e| e.p_l2)))
        .collect();
    Ok(TankConvergence {
        p_l2_orders: observed_orders(&points),
        runs,
    })
}
