//! The driver: steps a simulation to the scene's end and writes every output on the way.

use glam::DVec2;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::app::checkpoint::{Checkpoint, CheckpointError, DriverState, capture, restore};
use crate::app::simulation::Simulation;
use crate::app::sph_app::WorldFactory;
use crate::ecs::components::Kind;
use crate::ecs::health::{Failure, Health};
use crate::ecs::resources::SimParams;
use crate::numerics::solver_arrays::SolverArrays;
use crate::output::diagnostics::{Sample, sample};
use crate::output::plot::{Series, SeriesStyle, plot_snapshot, plot_xy};
use crate::output::{Snapshot, csv, vtk};
use crate::scene::LoadedScene;
use crate::scene::health::CheckpointEvery;
use crate::scene::reference;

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
    /// Write a checkpoint this often (overrides the scene's `health.checkpoint_every`).
    pub checkpoint_every: Option<CheckpointEvery>,
    /// Continue from this checkpoint instead of starting at t = 0.
    pub resume: Option<PathBuf>,
    /// Set (by a Ctrl-C handler) to stop after the current step with a snapshot and checkpoint.
    pub interrupt: Option<Arc<AtomicBool>>,
}

impl RunOptions {
    /// Options for a quiet run into `out` with nothing else set.
    pub fn quiet(out: impl Into<PathBuf>) -> Self {
        RunOptions {
            out: out.into(),
            quiet: true,
            progress: false,
            reference: None,
            force: false,
            checkpoint_every: None,
            resume: None,
            interrupt: None,
        }
    }
}

/// The checkpoint file a run writes in its output folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.sphck";

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Particles in the run.
    pub particles: usize,
    /// Steps taken by this run (after the resumed step, if any).
    pub steps: u64,
    /// The step the run resumed from, if it did.
    pub resumed_from: Option<u64>,
    /// Fluid particles dropped by health checks (`health.action: Drop`), resumed ones included.
    pub dropped: u64,
    /// The last checkpoint written, if any.
    pub checkpoint: Option<PathBuf>,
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
    #[error(
        "the run stopped at a health check: {failure}\n  the failed state is in {}\n  the last good state (t = {last_good_time:.6} s) is in {}",
        .snapshot.display(),
        .last_good.display()
    )]
    Unstable {
        /// What failed.
        failure: Failure,
        /// The snapshot written of the failed state.
        snapshot: PathBuf,
        /// The snapshot written of the state after the last step that passed the checks.
        last_good: PathBuf,
        /// The time of that state, s.
        last_good_time: f64,
    },
    /// Ctrl-C stopped the run after a snapshot and a checkpoint.
    #[error(
        "interrupted at step {step} (t = {time:.6} s): the state is in {} and the checkpoint in {}; continue with --resume {}",
        .snapshot.display(),
        .checkpoint.display(),
        .checkpoint.display()
    )]
    Interrupted {
        /// The step reached.
        step: u64,
        /// Its time, s.
        time: f64,
        /// The snapshot written.
        snapshot: PathBuf,
        /// The checkpoint written.
        checkpoint: PathBuf,
    },
}

impl From<CheckpointError> for RunError {
    fn from(e: CheckpointError) -> Self {
        match e {
            CheckpointError::Io(e) => RunError::Io(e),
            other => RunError::Input(other.to_string()),
        }
    }
}

/// Files a previous run leaves; their presence means results would be overwritten.
const RESULT_FILES: [&str; 2] = ["timeseries.csv", "particles.pvd"];

/// Runs a loaded scene to its end with an app's physics.
pub fn run(
    app: &dyn WorldFactory,
    loaded: &LoadedScene,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let scene = &loaded.scene;
    let reference = match &opts.reference {
        Some(p) => Some(reference::read_xy(p).map_err(RunError::Input)?),
        None => None,
    };
    let say = |m: String| {
        if !opts.quiet {
            eprintln!("{m}");
        }
    };

    let resume = match &opts.resume {
        Some(p) => Some(Checkpoint::read(p).map_err(|e| match e {
            CheckpointError::Io(e) => RunError::Input(e.to_string()),
            other => RunError::Input(other.to_string()),
        })?),
        None => None,
    };
    // Resuming into the folder that holds the checkpoint continues those results.
    let continuing = opts
        .resume
        .as_deref()
        .is_some_and(|p| same_dir(p, &opts.out));
    prepare_out_dir(&opts.out, opts.force || continuing)?;
    if opts.force && !continuing {
        // Old snapshots would otherwise sit beside the new ones and join the series.
        for f in remove_previous_results(&opts.out) {
            say(format!("note: removed {} from an earlier run", f.display()));
        }
    }
    for f in remove_stale_temporaries(&opts.out) {
        say(format!(
            "note: removed {}, left by an interrupted run",
            f.display()
        ));
    }

    let mut sim = match &resume {
        Some(ck) => Simulation {
            world: restore(app, scene, ck)?,
        },
        None => Simulation::from_app(app, scene).map_err(|e| RunError::Input(e.to_string()))?,
    };
    if resume.is_some() {
        restore_gauge_rows(&mut sim, &opts.out.join("gauges.csv"));
    }
    let info = sim.info();
    let dt = scene.time_step;
    let steps = scene.step_count();
    let k0 = sim.clock().step;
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
    if resume.is_some() {
        say(format!(
            "resuming at step {k0} (t = {:.6} s) from {}",
            sim.clock().time,
            opts.resume.as_deref().unwrap_or(Path::new("")).display()
        ));
        if k0 > steps {
            say(format!(
                "note: the checkpoint is past the end of the run (step {k0} > {steps}): nothing to step"
            ));
        }
    }

    let rate = scene.time_rate();
    let mut snap_steps: Vec<u64> = Vec::new();
    // With an adaptive step the snapshots are taken at their times in seconds.
    let mut snap_times: Vec<f64> = Vec::new();
    for t in &scene.snapshots {
        let k = (t.seconds(rate) / dt).round() as u64;
        if t.seconds(rate) > scene.end_seconds() * (1.0 + 1e-12) || k > steps {
            say(format!(
                "note: snapshot at {t:?} is after the end of the run; skipped"
            ));
        } else {
            snap_steps.push(k);
            snap_times.push(t.seconds(rate));
        }
    }
    snap_steps.sort_unstable();
    snap_steps.dedup();
    snap_times.sort_by(f64::total_cmp);
    snap_times.dedup();

    let mut out = Outputs::new(loaded, opts, sim.info().mass);
    if let Some(ck) = &resume {
        out.samples = ck.driver.samples.clone();
        out.series = ck.driver.series.clone();
        out.bounds = ck.driver.bounds;
    }
    let bar =
        if opts.progress && !opts.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            let b = ProgressBar::new(steps);
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} steps, {msg} [{elapsed_precise} < {eta}]",
                )
                .expect("static template"),
            );
            b.set_position(k0.min(steps));
            b
        } else {
            ProgressBar::hidden()
        };
    let checkpoint_every = opts.checkpoint_every.or(scene.health.checkpoint_every);
    // A scene checkpoints cannot save yet is refused now, not after the run has computed.
    if checkpoint_every.is_some() {
        capture(&mut sim.world, scene, out.driver_state())
            .map_err(|e| RunError::Input(e.to_string()))?;
    }
    let checkpoint_path = opts.out.join(CHECKPOINT_FILE);
    let mut last_checkpoint: Option<PathBuf> = None;
    let mut checkpoint_clock = Instant::now();
    let started = Instant::now();
    let every = scene.output_every as u64;
    // Snapshots up to the resumed step were written before the checkpoint.
    let mut next_snap = match resume {
        Some(_) => snap_steps.partition_point(|&k| k <= k0),
        None => 0,
    };
    // With an adaptive step the run ends by time and snapshots fall on the first step at or past
    // their time; with a fixed step both are step counts, exactly.
    let adaptive = scene.time_stepping != crate::scene::TimeStepping::Fixed;
    let end_time = scene.end_seconds();
    let mut k = k0;
    loop {
        let resumed_here = resume.is_some() && k == k0;
        let now = sim.clock().time;
        let done = if adaptive {
            now >= end_time * (1.0 - 1e-12)
        } else {
            k >= steps
        };
        if !resumed_here && (adaptive || k <= steps) {
            let want_sample = k % every == 0 || done;
            let want_snap = next_snap < snap_steps.len()
                && if adaptive {
                    next_snap < snap_times.len() && now >= snap_times[next_snap] * (1.0 - 1e-12)
                } else {
                    snap_steps[next_snap] == k
                };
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
        }
        let interrupted = opts
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst));
        let due = match checkpoint_every {
            _ if resumed_here && !done => false,
            Some(CheckpointEvery::Steps(n)) => done || (k % n == 0 && k != k0),
            Some(CheckpointEvery::WallSeconds(s)) => {
                done || checkpoint_clock.elapsed().as_secs_f64() >= s
            }
            None => false,
        };
        if due || interrupted {
            match capture(&mut sim.world, scene, out.driver_state()) {
                Ok(ck) => {
                    ck.write(&checkpoint_path)?;
                    // The gauge rows are not in the checkpoint: the file holds them for a resume.
                    write_gauges(&sim, &opts.out)?;
                    last_checkpoint = Some(checkpoint_path.clone());
                }
                // On Ctrl-C the snapshot and the CSVs below still matter more than the checkpoint.
                Err(e) if interrupted => say(format!("note: no checkpoint written: {e}")),
                Err(e) => return Err(e.into()),
            }
            checkpoint_clock = Instant::now();
        }
        if interrupted && !done {
            bar.abandon();
            let snap = sim.snapshot();
            let path = opts.out.join("interrupted.vtu");
            vtk::write_vtu(&path, &snap)?;
            out.finish(reference.as_deref())?;
            write_gauges(&sim, &opts.out)?;
            return Err(RunError::Interrupted {
                step: k,
                time: sim.clock().time,
                snapshot: path,
                checkpoint: checkpoint_path,
            });
        }
        if done {
            break;
        }
        if let Err(failure) = sim.step() {
            bar.abandon();
            let failed_time = match &failure {
                Failure::Particle { time, .. } => *time,
                _ => sim.clock().time,
            };
            let failed = arrays_snapshot(
                sim.world.resource::<SolverArrays>(),
                sim.params(),
                failed_time,
            );
            let path = opts.out.join("failure.vtu");
            vtk::write_vtu(&path, &failed)?;
            let good = sim.snapshot();
            let last_good = opts.out.join("last_good.vtu");
            vtk::write_vtu(&last_good, &good)?;
            out.finish(reference.as_deref())?;
            write_gauges(&sim, &opts.out)?;
            return Err(RunError::Unstable {
                failure,
                snapshot: path,
                last_good,
                last_good_time: good.time,
            });
        }
        for d in &sim.world.resource::<Health>().dropped_last_step {
            say(format!("note: dropped a particle: {d}"));
        }
        k += 1;
        if k % 50 == 0 {
            bar.set_position(k);
            bar.set_message(format!("tn = {:.3}", sim.params().tn(sim.clock().time)));
        }
    }
    bar.finish_and_clear();
    out.finish(reference.as_deref())?;
    write_gauges(&sim, &opts.out)?;
    let wall = started.elapsed().as_secs_f64();
    let taken = k.saturating_sub(k0);
    let summary = RunSummary {
        particles: info.total(),
        steps: taken,
        resumed_from: resume.as_ref().map(|_| k0),
        dropped: sim.world.resource::<Health>().dropped,
        checkpoint: last_checkpoint,
        wall_seconds: wall,
        samples: out.samples.clone(),
        files: out.files.clone(),
    };
    say(format!(
        "done: {} particles × {} steps in {:.2} s wall = {:.3e} particle-steps/s; results in {}",
        summary.particles,
        taken,
        wall,
        summary.particles as f64 * taken as f64 / wall.max(1e-9),
        opts.out.display()
    ));
    if summary.dropped > 0 {
        say(format!(
            "note: {} fluid particles were dropped by health checks",
            summary.dropped
        ));
    }
    Ok(summary)
}

/// True when `file` lies in the folder `dir` (both resolved; false if either does not exist).
fn same_dir(file: &Path, dir: &Path) -> bool {
    match (
        file.parent().map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        }),
        dir.canonicalize(),
    ) {
        (Some(p), Ok(d)) => p.canonicalize().is_ok_and(|p| p == d),
        _ => false,
    }
}

/// Removes the hidden temporaries (`.NAME.PID.tmp`) of writers that no longer run, which a
/// kill -9 during an atomic write leaves; returns what it removed. Only where `/proc` tells
/// which processes are alive.
fn remove_stale_temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut removed = Vec::new();
    if !Path::new("/proc/self").exists() {
        return removed;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return removed;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) else {
            continue;
        };
        let Some(pid) = stem.rsplit('.').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
            && std::fs::remove_file(e.path()).is_ok()
        {
            removed.push(e.path());
        }
    }
    removed
}

/// Removes what an earlier run wrote into `dir` (snapshots, figures, CSVs, failure states);
/// returns what it removed. Checkpoints stay: they are inputs of `--resume`.
fn remove_previous_results(dir: &Path) -> Vec<PathBuf> {
    let ours = |n: &str| {
        (n.starts_with("particles_") && (n.ends_with(".vtu") || n.ends_with(".png")))
            || [
                "particles.pvd",
                "timeseries.csv",
                "gauges.csv",
                "front.png",
                "failure.vtu",
                "last_good.vtu",
                "interrupted.vtu",
            ]
            .contains(&n)
    };
    let mut removed = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if ours(&e.file_name().to_string_lossy()) && std::fs::remove_file(e.path()).is_ok() {
            removed.push(e.path());
        }
    }
    removed.sort();
    removed
}

/// On a resume, takes back the gauge rows up to the checkpoint's time from the `gauges.csv` the
/// interrupted run wrote (checkpoints do not carry them), so rewriting the file loses nothing.
fn restore_gauge_rows(sim: &mut Simulation, path: &Path) {
    let now = sim.clock().time;
    let Some(mut log) = sim
        .world
        .get_resource_mut::<crate::systems::gauges::GaugeLog>()
    else {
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
fn write_gauges(sim: &Simulation, dir: &Path) -> Result<(), RunError> {
    if let Some(log) = sim.world.get_resource::<crate::systems::gauges::GaugeLog>() {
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
        // Without gravity there is no dimensionless time: name snapshots by seconds.
        let stem = if scene.gravity > 0.0 {
            format!("particles_tn{:06.3}", snap.tn)
        } else {
            format!("particles_t{:09.6}s", snap.time)
        };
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
        csv::write_series(&self.dir.join("timeseries.csv"), &self.samples)?;
        Ok(())
    }

    /// What a checkpoint keeps of the outputs so a resumed run writes the same files.
    fn driver_state(&self) -> DriverState {
        DriverState {
            samples: self.samples.clone(),
            series: self.series.clone(),
            bounds: self.bounds,
        }
    }

    /// Writes the final CSV and the front figure.
    fn finish(&mut self, reference: Option<&[(f64, f64)]>) -> Result<(), RunError> {
        let scene = &self.loaded.scene;
        let path = self.dir.join("timeseries.csv");
        csv::write_series(&path, &self.samples)?;
        self.files.push(path);
        // A surge front needs gravity and a column that can spread: not a periodic box.
        if scene.gravity == 0.0 || scene.periodic.x {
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
        snap.free_surface.push(arrays.free_surface[i]);
    }
    snap
}
