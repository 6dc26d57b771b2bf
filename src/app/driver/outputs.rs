//! The files of a run: snapshots (VTU, PNG, PVD), the time series, the front figure, gauges.

use glam::DVec2;
use std::path::{Path, PathBuf};

use crate::app::checkpoint::DriverState;
use crate::app::driver::options::{RunError, RunOptions};
use crate::app::simulation::Simulation;
use crate::ecs::components::Kind;
use crate::ecs::resources::SimParams;
use crate::numerics::solver_arrays::SolverArrays;
use crate::output::diagnostics::Sample;
use crate::output::plot::{Series, SeriesStyle, plot_snapshot, plot_xy};
use crate::output::{Snapshot, csv, vtk};
use crate::scene::LoadedScene;
use crate::systems::gauges::GaugeLog;

/// On a resume, takes back the gauge rows up to the checkpoint's time from the `gauges.csv` the
/// interrupted run wrote (checkpoints do not carry them), so rewriting the file loses nothing.
pub fn restore_gauge_rows(sim: &mut Simulation, path: &Path) {
    let now = sim.clock().time;
    let Some(mut log) = sim.world.get_resource_mut::<GaugeLog>() else {
        return;
    };
    let Ok(text) = std::fs::read_to_string(path) else {
        return;
    };
    let mut lines = text.lines();
    if lines.next() != Some(log.header().as_str()) {
        return; // another scene's gauges: start afresh
    }
    log.rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse::<f64>())
                .collect::<Result<Vec<f64>, _>>()
        })
        .take_while(|r| r.is_ok())
        .flatten()
        .filter(|r| r.first().is_some_and(|t| *t <= now * (1.0 + 1e-12)))
        .collect();
}

/// Writes `gauges.csv` when the scene has gauges or obstacles.
pub fn write_gauges(sim: &Simulation, dir: &Path) -> Result<(), RunError> {
    if let Some(log) = sim.world.get_resource::<GaugeLog>() {
        log.write_csv(&dir.join("gauges.csv"))?;
    }
    Ok(())
}

/// The files of one run and the state needed to write them.
pub struct Outputs<'a> {
    loaded: &'a LoadedScene,
    /// The output folder.
    pub dir: PathBuf,
    /// Time-series rows so far.
    pub samples: Vec<Sample>,
    /// Snapshots written so far: (time, file name).
    pub series: Vec<(f64, String)>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// The box of the snapshot figures, once fixed.
    pub bounds: Option<(DVec2, DVec2)>,
}

impl<'a> Outputs<'a> {
    pub fn new(loaded: &'a LoadedScene, opts: &RunOptions) -> Self {
        Outputs {
            loaded,
            dir: opts.out.clone(),
            samples: Vec::new(),
            series: Vec::new(),
            files: Vec::new(),
            bounds: None,
        }
    }

    /// Writes the VTK file, the PNG and the refreshed series and CSV files.
    pub fn write_snapshot(&mut self, snap: &Snapshot) -> Result<(), RunError> {
        let scene = &self.loaded.scene;
        // Without gravity there is no dimensionless time: name snapshots by seconds.
        let stem = if scene.gravity > 0.0 {
            format!("particles_tn{:06.3}", snap.tn)
        } else {
            format!("particles_t{:09.6}s", snap.time)
        };
        let vtu = format!("{stem}.vtu");
        vtk::write_vtu(&self.dir.join(&vtu), snap, scene.vtk_format)?;
        self.series.push((snap.time, vtu.clone()));
        self.files.push(self.dir.join(&vtu));
        let pvd = self.dir.join("particles.pvd");
        vtk::write_pvd(&pvd, &self.series)?;
        let bounds = *self
            .bounds
            .get_or_insert_with(|| plot_bounds(snap, scene.spacing));
        let png = self.dir.join(format!("{stem}.png"));
        let title = if scene.gravity > 0.0 {
            format!(
                "{}, t·sqrt(g/H) = {:.2} (t = {:.4} s)",
                scene.name, snap.tn, snap.time
            )
        } else {
            format!("{}, t = {:.4} s", scene.name, snap.time)
        };
        plot_snapshot(&png, snap, bounds.0, bounds.1, scene.spacing, &title)?;
        self.files.push(png);
        let front = scene.has_surge_front();
        csv::write_series(&self.dir.join("timeseries.csv"), &self.samples, front)?;
        Ok(())
    }

    /// What a checkpoint keeps of the outputs so a resumed run writes the same files.
    pub fn driver_state(&self) -> DriverState {
        DriverState {
            samples: self.samples.clone(),
            series: self.series.clone(),
            bounds: self.bounds,
        }
    }

    /// Writes the final CSV and the front figure.
    pub fn finish(&mut self, reference: Option<&[(f64, f64)]>) -> Result<(), RunError> {
        let scene = &self.loaded.scene;
        let path = self.dir.join("timeseries.csv");
        csv::write_series(&path, &self.samples, scene.has_surge_front())?;
        self.files.push(path);
        if !scene.has_surge_front() {
            return Ok(());
        }
        // Martin & Moyce's axes: T = t·sqrt(g/a), Z = x/a with a the column width.
        let a = scene.column.width;
        let rate = (scene.gravity / a).sqrt();
        let front: Vec<(f64, f64)> = self
            .samples
            .iter()
            .map(|s| (s.t * rate, s.front / a))
            .collect();
        let mut series = vec![Series {
            label: "sph-ecs",
            points: &front,
            style: SeriesStyle::Line,
        }];
        if let Some(r) = reference {
            series.push(Series {
                label: "Martin & Moyce (1952)",
                points: r,
                style: SeriesStyle::Markers,
            });
        }
        let png = self.dir.join("front.png");
        let title = format!(
            "{}: surge front, Z = x/L against T = t·sqrt(g/L)",
            scene.name
        );
        plot_xy(
            &png,
            &title,
            "T = t·sqrt(g/L)",
            "Z = x/L",
            &series,
            false,
            false,
        )?;
        self.files.push(png);
        Ok(())
    }
}

/// The box a snapshot figure shows: walls and ghosts if there are any, else the fluid.
fn plot_bounds(snap: &Snapshot, l0: f64) -> (DVec2, DVec2) {
    let boundary = snap.kind.iter().any(|k| *k != Kind::Fluid);
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for (x, k) in snap.position.iter().zip(&snap.kind) {
        if !boundary || *k != Kind::Fluid {
            lo = lo.min(*x);
            hi = hi.max(*x);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (DVec2::ZERO, DVec2::ONE);
    }
    (lo - DVec2::splat(l0), hi + DVec2::splat(l0))
}

/// The state held in the solver arrays (after a failed step: the failed state), for a file.
pub fn arrays_snapshot(arrays: &SolverArrays, params: &SimParams, time: f64) -> Snapshot {
    let mut snap = Snapshot {
        time,
        tn: params.tn(time),
        ..Default::default()
    };
    let mut slots: Vec<usize> = (0..arrays.len()).collect();
    slots.sort_by_key(|&i| arrays.kind[i].code());
    for i in slots {
        snap.kind.push(arrays.kind[i]);
        snap.position.push(arrays.pos[i]);
        snap.velocity.push(arrays.vel[i]);
        snap.density.push(arrays.rho[i]);
        snap.pressure.push(arrays.p[i]);
        snap.mass.push(arrays.mass[i]);
        snap.free_surface.push(arrays.free_surface[i]);
    }
    snap
}
