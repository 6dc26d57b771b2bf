//! The driver: steps a simulation to the scene's end and writes every output on the way.

use glam::DVec2;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::components::Kind;
use crate::diagnostics::{Sample, sample};
use crate::output::plot::{Series, SeriesStyle, plot_snapshot, plot_xy};
use crate::output::{Snapshot, csv, vtk};
use crate::reference;
use crate::scene::LoadedScene;
use crate::simulation::Simulation;
use crate::systems::health::Failure;

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Print nothing but errors.
    pub quiet: bool,
    /// Draw a progress bar (only on a terminal).
    pub progress: bool,
    /// Martin & Moyce front data for the front figure, if any.
    pub reference: Option<PathBuf>,
    /// Overwrite results already in the output folder.
    pub force: bool,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Particles in the run.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the stepping loop with its output, s.
    pub wall_seconds: f64,
    /// The time series.
    pub samples: Vec<Sample>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Why a run did not finish.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad input: a reference file, the output folder's state.
    #[error("{0}")]
    Input(String),
    /// Writing output failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// A plot failed.
    #[error("{0}")]
    Plot(#[from] crate::output::plot::PlotError),
    /// A health check stopped the run.
    #[error("the run stopped: {failure}\n  the state at the failure is in {}", .snapshot.display())]
    Unstable {
        /// What failed.
        failure: Failure,
        /// The snapshot written of the failed state.
        snapshot: PathBuf,
    },
}

/// Files a previous run leaves; their presence means results would be overwritten.
const RESULT_FILES: [&str; 2] = ["timeseries.csv", "particles.pvd"];

/// Runs a loaded scene to its end.
pub fn run(loaded: &LoadedScene, opts: &RunOptions) -> Result<RunSummary, RunError> {
    let scene = &loaded.scene;
    let reference = match &opts.reference {
        Some(p) => Some(reference::read_xy(p).map_err(RunError::Input)?),
        None => None,
    };
    prepare_out_dir(&opts.out, opts.force)?;
    let say = |m: String| {
        if !opts.quiet {
            eprintln!("{m}");
        }
    };

    let mut sim = Simulation::new(scene);
    let info = sim.info();
    let dt = scene.time_step;
    let steps = scene.step_count();
    say(format!(
        "{}: {} particles ({} fluid, {} wall, {} ghost), l0 = {} m, h = {} m, C = {:.3} m/s, Δt = {:e} s, {} steps to t = {:.4} s (tn = {:.3})",
        scene.name,
        info.total(),
        info.fluid,
        info.wall,
        info.ghost,
        scene.spacing,
        scene.h(),
        scene.sound_speed_mps(),
        dt,
        steps,
        scene.end_seconds(),
        scene.end_seconds() * scene.time_rate()
    ));

    let rate = scene.time_rate();
    let mut snap_steps: Vec<u64> = Vec::new();
    for t in &scene.snapshots {
        let k = (t.seconds(rate) / dt).round() as u64;
        if k > steps {
            say(format!(
                "note: snapshot at {t:?} is after the end of the run; skipped"
            ));
        } else {
            snap_steps.push(k);
        }
    }
    snap_steps.sort_unstable();
    snap_steps.dedup();

    let mut out = Outputs::new(loaded, opts, sim.info().mass);
    let bar =
        if opts.progress && !opts.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            let b = ProgressBar::new(steps);
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} steps, {msg} [{elapsed_precise} < {eta}]",
                )
                .expect("static template"),
            );
            b
        } else {
            ProgressBar::hidden()
        };
    let started = Instant::now();
    let every = scene.output_every as u64;
    let mut next_snap = 0;
    for k in 0..=steps {
        let want_sample = k % every == 0 || k == steps;
        let want_snap = next_snap < snap_steps.len() && snap_steps[next_snap] == k;
        if want_sample || want_snap {
            let snap = sim.snapshot();
            out.samples
                .push(sample(&snap, out.mass, scene.spacing, scene.gravity));
            if want_snap {
                out.write_snapshot(&snap)?;
                write_gauges(&sim, &opts.out)?;
                next_snap += 1;
            }
        }
        if k == steps {
            break;
        }
        if let Err(failure) = sim.step() {
            bar.abandon();
            let snap = sim.snapshot();
            let path = opts.out.join("failure.vtu");
            vtk::write_vtu(&path, &snap)?;
            out.finish(reference.as_deref())?;
            write_gauges(&sim, &opts.out)?;
            return Err(RunError::Unstable {
                failure,
                snapshot: path,
            });
        }
        if k % 50 == 0 {
            bar.set_position(k + 1);
            bar.set_message(format!("tn = {:.3}", sim.params().tn(sim.clock().time)));
        }
    }
    bar.finish_and_clear();
    out.finish(reference.as_deref())?;
    write_gauges(&sim, &opts.out)?;
    let wall = started.elapsed().as_secs_f64();
    let summary = RunSummary {
        particles: info.total(),
        steps,
        wall_seconds: wall,
        samples: out.samples.clone(),
        files: out.files.clone(),
    };
    say(format!(
        "done: {} particles × {} steps in {:.2} s wall = {:.3e} particle-steps/s; results in {}",
        summary.particles,
        steps,
        wall,
        summary.particles as f64 * steps as f64 / wall.max(1e-9),
        opts.out.display()
    ));
    Ok(summary)
}

/// Writes `gauges.csv` when the scene has gauges or obstacles.
fn write_gauges(sim: &Simulation, dir: &Path) -> Result<(), RunError> {
    if let Some(log) = sim.world.get_resource::<crate::gauges::GaugeLog>() {
        log.write_csv(&dir.join("gauges.csv"))?;
    }
    Ok(())
}

/// Creates the output folder, refusing to overwrite earlier results unless forced.
fn prepare_out_dir(dir: &Path, force: bool) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        RunError::Input(format!(
            "cannot create the output folder {}: {e}",
            dir.display()
        ))
    })?;
    if !force {
        if let Some(f) = RESULT_FILES
            .iter()
            .map(|f| dir.join(f))
            .find(|p| p.exists())
        {
            return Err(RunError::Input(format!(
                "{} already holds results ({}): pass --force to overwrite them, or --out another folder",
                dir.display(),
                f.display()
            )));
        }
    }
    let probe = dir.join(".sph-ecs-write-test");
    std::fs::write(&probe, b"")
        .and_then(|_| std::fs::remove_file(&probe))
        .map_err(|e| {
            RunError::Input(format!(
                "the output folder {} is not writable: {e}",
                dir.display()
            ))
        })
}

/// The files of one run and the state needed to write them.
struct Outputs<'a> {
    loaded: &'a LoadedScene,
    dir: PathBuf,
    mass: f64,
    samples: Vec<Sample>,
    series: Vec<(f64, String)>,
    files: Vec<PathBuf>,
    bounds: Option<(DVec2, DVec2)>,
}

impl<'a> Outputs<'a> {
    fn new(loaded: &'a LoadedScene, opts: &RunOptions, mass: f64) -> Self {
        Outputs {
            loaded,
            dir: opts.out.clone(),
            mass,
            samples: Vec::new(),
            series: Vec::new(),
            files: Vec::new(),
            bounds: None,
        }
    }

    /// Writes the VTK file, the PNG and the refreshed series and CSV files.
    fn write_snapshot(&mut self, snap: &Snapshot) -> Result<(), RunError> {
        let scene = &self.loaded.scene;
        let stem = format!("particles_tn{:06.3}", snap.tn);
        let vtu = format!("{stem}.vtu");
        vtk::write_vtu(&self.dir.join(&vtu), snap)?;
        self.series.push((snap.time, vtu.clone()));
        self.files.push(self.dir.join(&vtu));
        let pvd = self.dir.join("particles.pvd");
        vtk::write_pvd(&pvd, &self.series)?;
        let bounds = *self
            .bounds
            .get_or_insert_with(|| plot_bounds(snap, scene.spacing));
        let png = self.dir.join(format!("{stem}.png"));
        let title = format!(
            "{}, t·sqrt(g/H) = {:.2} (t = {:.4} s)",
            scene.name, snap.tn, snap.time
        );
        plot_snapshot(&png, snap, bounds.0, bounds.1, scene.spacing, &title)?;
        self.files.push(png);
        csv::write_series(&self.dir.join("timeseries.csv"), &self.samples)?;
        Ok(())
    }

    /// Writes the final CSV and the front figure.
    fn finish(&mut self, reference: Option<&[(f64, f64)]>) -> Result<(), RunError> {
        let scene = &self.loaded.scene;
        let path = self.dir.join("timeseries.csv");
        csv::write_series(&path, &self.samples)?;
        self.files.push(path);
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
