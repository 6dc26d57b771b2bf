//! Dam-break cases: the square column (n² = 1) and the 2:1 column (n² = 2) against Martin &
//! Moyce (1952), at a given resolution of the column width.

use std::path::Path;

use super::far_wall;
use super::metrics::{best_shift, rms_shifted};
use super::{Preset, RunRecord, run_scene, scene_at};
use crate::scene::reference::read_xy;

/// Column width a, m (both columns; the 2:1 one is 2a tall).
pub const WIDTH: f64 = 0.1;
/// Experimental front points are compared up to this Z = x/a (the figure of merit).
pub const Z_MAX: f64 = 3.7;
/// The runs end at tau = t·sqrt(g/a) = this (covers the front to Z_MAX and the height to tau 3.08).
pub const TAU_END: f64 = 3.2;

/// Martin & Moyce's data for one column, on the axes of the files' headers.
#[derive(Clone, Debug)]
pub struct Reference {
    /// n² = height / width.
    pub n2: u32,
    /// Front points (T, Z) with Z ≤ [`Z_MAX`]; T = t·sqrt(n² g/a).
    pub front: Vec<(f64, f64)>,
    /// Height points (tau, H) with tau ≤ [`TAU_END`]; tau = t·sqrt(g/a), H = eta/(n² a).
    pub height: Vec<(f64, f64)>,
}

impl Reference {
    /// Reads the data files for n² = 1 or 2 from `root/data`.
    pub fn load(root: &Path, n2: u32) -> Result<Self, String> {
        let data = root.join("data");
        let front = read_xy(&data.join(format!("martin_moyce_1952_n2_{n2}_a2.25in_front.csv")))?;
        let height = read_xy(&data.join(format!("martin_moyce_1952_n2_{n2}_a2.25in_height.csv")))?;
        Ok(Reference {
            n2,
            front: front.into_iter().filter(|p| p.1 <= Z_MAX + 1e-9).collect(),
            // The first row of the n² = 1 file is the initial state (tau = 0), which any run
            // matches exactly: leave it out so it does not dilute the RMS.
            height: height
                .into_iter()
                .filter(|p| p.0 > 0.0 && p.0 <= TAU_END)
                .collect(),
        })
    }
}

/// One dam-break run and its figures of merit.
#[derive(Clone, Debug)]
pub struct DamResult {
    /// Preset name.
    pub preset: String,
    /// n² of the column.
    pub n2: u32,
    /// Particles across the column width (a / l0).
    pub cells: u32,
    /// The run.
    pub record: RunRecord,
    /// Front (T, Z) on the experiment's axes.
    pub front: Vec<(f64, f64)>,
    /// Column height (tau, H) on the experiment's axes.
    pub height: Vec<(f64, f64)>,
    /// Total energy, kinetic + potential + elastic (tau, E / E(0)).
    pub energy: Vec<(f64, f64)>,
    /// Far-wall gauge pressure (T, p/(ρ0 g a)) of the square column; empty for the 2:1.
    pub far_wall: Vec<(f64, f64)>,
    /// Its plateau mean and noise, when the run reached the plateau.
    pub far_wall_plateau: Option<far_wall::Plateau>,
    /// Front RMS in Z against the experiment, raw.
    pub front_raw: Option<f64>,
    /// (shift in T, RMS) after the best time shift.
    pub front_shift: Option<(f64, f64)>,
    /// Height RMS in H, raw.
    pub height_raw: Option<f64>,
    /// (shift in tau, RMS) after the best time shift.
    pub height_shift: Option<(f64, f64)>,
}

impl DamResult {
    /// Largest rise of the total energy above its start, relative to the start.
    pub fn energy_growth(&self) -> f64 {
        self.energy
            .iter()
            .map(|p| p.1 - 1.0)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// E / E(0) at the end of the run.
    pub fn energy_end(&self) -> f64 {
        self.energy.last().map_or(f64::NAN, |p| p.1)
    }
}

/// τ at which a run of the n² column ends: the square column runs on to its far-wall plateau.
fn end_tau(n2: u32) -> f64 {
    if n2 == 1 {
        far_wall::T_END.max(TAU_END)
    } else {
        TAU_END
    }
}

/// Runs `preset` on the n² column at a / l0 = `cells` and compares it with `reference`.
pub fn run(
    root: &Path,
    preset: &Preset,
    reference: &Reference,
    cells: u32,
) -> Result<DamResult, String> {
    let a = WIDTH;
    let n2 = reference.n2;
    let g = 9.81;
    let t_unit = (a / g).sqrt();
    let mut sets = vec![
        format!("column.height={}", n2 as f64 * a),
        format!("column.width={a}"),
        format!("tank.height={}", if n2 == 1 { 0.3 } else { 0.4 }),
        "tank.length=0.5".to_string(),
        format!("end=Seconds({:e})", end_tau(n2) * t_unit),
        "snapshots=[]".to_string(),
    ];
    if n2 == 1 {
        let (x, y) = far_wall::GAUGE;
        sets.push(format!(
            "gauges=[Pressure(name: \"far_wall\", x: {x}, y: {y})]"
        ));
    }
    let mut scene = scene_at(root, preset, &sets, Some(a / cells as f64))?;
    // Gauge rows at the sampling rate below.
    scene.output_every = ((0.01 * t_unit / scene.time_step).round() as u32).max(1);
    let label = format!("{} n²={n2} a/l0={cells}", preset.name);
    let record = run_scene(&scene, &label, 0.01 * t_unit, &[]);
    let front_rate = (n2 as f64 * g / a).sqrt();
    let tau_rate = (g / a).sqrt();
    let front: Vec<(f64, f64)> = record
        .samples
        .iter()
        .map(|s| (s.t * front_rate, s.front / a))
        .collect();
    let height: Vec<(f64, f64)> = record
        .samples
        .iter()
        .map(|s| (s.t * tau_rate, s.column_height / (n2 as f64 * a)))
        .collect();
    let total = |s: &crate::output::diagnostics::Sample| s.e_kin + s.e_pot + s.e_elastic;
    let e0 = record.samples.first().map_or(1.0, total);
    let energy = record
        .samples
        .iter()
        .map(|s| (s.t * tau_rate, total(s) / e0))
        .collect();
    let p_unit = scene.rho0 * g * a;
    let far_wall: Vec<(f64, f64)> = record
        .gauges
        .iter()
        .map(|row| (row[0] * tau_rate, row[1] / p_unit))
        .collect();
    Ok(DamResult {
        preset: preset.name.clone(),
        n2,
        cells,
        front_raw: rms_shifted(&front, &reference.front, 0.0).map(|r| r.0),
        front_shift: best_shift(&front, &reference.front),
        height_raw: rms_shifted(&height, &reference.height, 0.0).map(|r| r.0),
        height_shift: best_shift(&height, &reference.height),
        far_wall_plateau: far_wall::plateau(&far_wall),
        record,
        front,
        height,
        energy,
        far_wall,
    })
}
