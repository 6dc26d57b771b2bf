//! The driver: steps a simulation to the scene's end and writes every output on the way. Its
//! parts, one job each: the output folder ([`out_dir`]), the files ([`outputs`]), when
//! snapshots are due ([`snapshots`]), when checkpoints are due ([`checkpoints`]), and the
//! options, summary and errors ([`options`]).

pub mod checkpoints;
pub mod options;
pub mod out_dir;
pub mod outputs;
pub mod snapshots;

use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

use crate::app::checkpoint::{Checkpoint, CheckpointError, capture, restore};
use crate::app::simulation::Simulation;
use crate::app::sph_app::WorldFactory;
use crate::ecs::health::{Failure, Health};
use crate::numerics::solver_arrays::SolverArrays;
use crate::output::diagnostics::{elastic_energy, sample};
use crate::output::vtk;
use crate::scene::{LoadedScene, Scene};
use checkpoints::CheckpointPolicy;
pub use options::{CHECKPOINT_FILE, RunError, RunOptions, RunSummary};
use outputs::{Outputs, arrays_snapshot, restore_gauge_rows, write_gauges};
use snapshots::SnapshotSchedule;

/// Runs a loaded scene to its end with an app's physics.
pub fn run(
    app: &dyn WorldFactory,
    loaded: &LoadedScene,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let say = |m: String| {
        if !opts.quiet {
            eprintln!("{m}");
        }
    };
    let reference = match &opts.reference {
        Some(p) => Some(crate::scene::reference::read_xy(p).map_err(RunError::Input)?),
        None => None,
    };
    let resume = read_resume(opts)?;
    prepare(opts, &say)?;
    let scene = &loaded.scene;
    let mut sim = match &resume {
        Some(ck) => {
            let mut sim = Simulation {
                world: restore(app, scene, ck)?,
            };
            restore_gauge_rows(&mut sim, &opts.out.join("gauges.csv"));
            sim
        }
        None => Simulation::from_app(app, scene).map_err(|e| RunError::Input(e.to_string()))?,
    };
    // Outputs and checkpoints sync the components; nothing else reads them unless a plugin's
    // system does (then the writeback stays in every step).
    sim.set_lazy_components(true);
    announce(&sim, scene, opts, resume.is_some(), &say);
    let mut out = Outputs::new(loaded, opts);
    if let Some(ck) = &resume {
        out.samples = ck.driver.samples.clone();
        out.series = ck.driver.series.clone();
        out.bounds = ck.driver.bounds;
    }
    let every = opts.checkpoint_every.or(scene.health.checkpoint_every);
    let mut ckpt = CheckpointPolicy::new(every, opts.out.join(CHECKPOINT_FILE));
    // A scene checkpoints cannot save is refused now, not after the run has computed.
    if ckpt.enabled() {
        capture(&mut sim.world, scene, out.driver_state())
            .map_err(|e| RunError::Input(e.to_string()))?;
    }
    let started = Instant::now();
    let mut stepper = Stepper::new(sim, scene, opts, resume.is_some());
    let k = stepper.run(&mut out, &mut ckpt, reference.as_deref(), &say)?;
    let sim = &stepper.sim;
    out.finish(reference.as_deref())?;
    write_gauges(sim, &opts.out)?;
    let summary = RunSummary {
        particles: sim.info().total(),
        steps: k.saturating_sub(stepper.k0),
        resumed_from: resume.as_ref().map(|_| stepper.k0),
        dropped: sim.world.resource::<Health>().dropped,
        checkpoint: ckpt.last.clone(),
        wall_seconds: started.elapsed().as_secs_f64(),
        samples: out.samples.clone(),
        files: out.files.clone(),
    };
    report(&summary, opts, &say);
    Ok(summary)
}

/// Reads the checkpoint to resume from, if any.
fn read_resume(opts: &RunOptions) -> Result<Option<Checkpoint>, RunError> {
    match &opts.resume {
        Some(p) => Checkpoint::read(p).map(Some).map_err(|e| match e {
            CheckpointError::Io(e) => RunError::Input(e.to_string()),
            other => RunError::Input(other.to_string()),
        }),
        None => Ok(None),
    }
}

/// Creates and clears the output folder; resuming into the folder that holds the checkpoint
/// continues those results.
fn prepare(opts: &RunOptions, say: &dyn Fn(String)) -> Result<(), RunError> {
    let continuing = opts
        .resume
        .as_deref()
        .is_some_and(|p| out_dir::same_dir(p, &opts.out));
    out_dir::prepare_out_dir(&opts.out, opts.force || continuing)?;
    if opts.force && !continuing {
        // Old snapshots would otherwise sit beside the new ones and join the series.
        let removed = out_dir::remove_previous_results(&opts.out);
        if !removed.is_empty() {
            say(format!(
                "note: removed {} files of an earlier run from {}",
                removed.len(),
                opts.out.display()
            ));
        }
    }
    for f in out_dir::remove_stale_temporaries(&opts.out) {
        say(format!(
            "note: removed {}, left by an interrupted run",
            f.display()
        ));
    }
    Ok(())
}

/// Prints what the run is and, on a resume, where it starts.
fn announce(
    sim: &Simulation,
    scene: &Scene,
    opts: &RunOptions,
    resumed: bool,
    say: &dyn Fn(String),
) {
    let info = sim.info();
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
        scene.time_step,
        steps,
        scene.end_seconds(),
        scene.end_seconds() * scene.time_rate()
    ));
    if resumed {
        let k0 = sim.clock().step;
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
}

/// Prints the throughput and what was dropped.
fn report(summary: &RunSummary, opts: &RunOptions, say: &dyn Fn(String)) {
    say(format!(
        "done: {} particles × {} steps in {:.2} s wall = {:.3e} particle-steps/s; results in {}",
        summary.particles,
        summary.steps,
        summary.wall_seconds,
        summary.particles as f64 * summary.steps as f64 / summary.wall_seconds.max(1e-9),
        opts.out.display()
    ));
    if summary.dropped > 0 {
        say(format!(
            "note: {} fluid particles were dropped by health checks",
            summary.dropped
        ));
    }
}

/// The stepping loop's state.
struct Stepper<'a> {
    sim: Simulation,
    scene: &'a Scene,
    opts: &'a RunOptions,
    snaps: SnapshotSchedule,
    bar: ProgressBar,
    k0: u64,
    resumed: bool,
}

impl<'a> Stepper<'a> {
    fn new(sim: Simulation, scene: &'a Scene, opts: &'a RunOptions, resumed: bool) -> Self {
        let (mut snaps, notes) = SnapshotSchedule::new(scene);
        for n in notes {
            if !opts.quiet {
                eprintln!("{n}");
            }
        }
        let k0 = sim.clock().step;
        if resumed {
            // Snapshots up to the resumed step were written before the checkpoint.
            snaps.resume_at(k0, sim.clock().time);
        }
        let bar = progress_bar(opts, scene.step_count(), k0);
        Stepper {
            sim,
            scene,
            opts,
            snaps,
            bar,
            k0,
            resumed,
        }
    }

    /// Whether the run has reached its end at step `k`: with an adaptive step by time, with a
    /// fixed step by step count, exactly.
    fn done(&self, k: u64) -> bool {
        if self.scene.time_stepping != crate::scene::TimeStepping::Fixed {
            self.sim.clock().time >= self.scene.end_seconds() * (1.0 - 1e-12)
        } else {
            k >= self.scene.step_count()
        }
    }

    /// Steps to the end; returns the last step reached.
    fn run(
        &mut self,
        out: &mut Outputs,
        ckpt: &mut CheckpointPolicy,
        reference: Option<&[(f64, f64)]>,
        say: &dyn Fn(String),
    ) -> Result<u64, RunError> {
        let mut k = self.k0;
        loop {
            let resumed_here = self.resumed && k == self.k0;
            let done = self.done(k);
            if !resumed_here {
                self.record(out, k, done)?;
            }
            let interrupted = self
                .opts
                .interrupt
                .as_ref()
                .is_some_and(|f| f.load(Ordering::SeqCst));
            if ckpt.due(k, self.k0, done, resumed_here) || interrupted {
                ckpt.write(&mut self.sim, self.scene, out, interrupted, say)?;
            }
            if interrupted && !done {
                return Err(self.interrupted(out, ckpt, k, reference));
            }
            if done {
                break;
            }
            if let Err(failure) = self.sim.step() {
                return Err(self.failed(out, failure, reference));
            }
            for d in &self.sim.world.resource::<Health>().dropped_last_step {
                say(format!("note: dropped a particle: {d}"));
            }
            k += 1;
            if k.is_multiple_of(50) {
                self.bar.set_position(k);
                let tn = self.sim.params().tn(self.sim.clock().time);
                self.bar.set_message(format!("tn = {tn:.3}"));
            }
        }
        self.bar.finish_and_clear();
        Ok(k)
    }

    /// Takes the time-series row and the snapshots due at step `k`.
    fn record(&mut self, out: &mut Outputs, k: u64, done: bool) -> Result<(), RunError> {
        let fixed = self.scene.time_stepping == crate::scene::TimeStepping::Fixed;
        if fixed && k > self.scene.step_count() {
            return Ok(());
        }
        let want_sample = k.is_multiple_of(self.scene.output_every as u64) || done;
        let want_snap = self.snaps.take_due(k, self.sim.clock().time);
        if want_sample || want_snap {
            let snap = self.sim.snapshot();
            let s = self.scene;
            let mut row = sample(&snap, s.spacing, s.start_cell(), s.gravity);
            row.e_elastic = elastic_energy(&snap, self.sim.params());
            out.samples.push(row);
            if want_snap {
                out.write_snapshot(&snap)?;
                write_gauges(&self.sim, &self.opts.out)?;
            }
        }
        Ok(())
    }

    /// Ctrl-C: the state, the series and the gauges are written; the run stops.
    fn interrupted(
        &mut self,
        out: &mut Outputs,
        ckpt: &CheckpointPolicy,
        k: u64,
        reference: Option<&[(f64, f64)]>,
    ) -> RunError {
        self.bar.abandon();
        let path = self.opts.out.join("interrupted.vtu");
        let written = vtk::write_vtu(&path, &self.sim.snapshot(), self.scene.vtk_format)
            .map_err(RunError::from)
            .and_then(|_| out.finish(reference))
            .and_then(|_| write_gauges(&self.sim, &self.opts.out));
        match written {
            Ok(()) => RunError::Interrupted {
                step: k,
                time: self.sim.clock().time,
                snapshot: path,
                checkpoint: ckpt.path().clone(),
            },
            Err(e) => e,
        }
    }

    /// A failed health check: the failed state and the last good one are written.
    fn failed(
        &mut self,
        out: &mut Outputs,
        failure: Failure,
        reference: Option<&[(f64, f64)]>,
    ) -> RunError {
        self.bar.abandon();
        let sim = &mut self.sim;
        let failed_time = failure.time().unwrap_or(sim.clock().time);
        let arrays = sim.world.resource::<SolverArrays>();
        let failed = arrays_snapshot(arrays, sim.params(), failed_time);
        let path = self.opts.out.join("failure.vtu");
        let good = sim.snapshot();
        let last_good = self.opts.out.join("last_good.vtu");
        let format = self.scene.vtk_format;
        let written = vtk::write_vtu(&path, &failed, format)
            .and_then(|_| vtk::write_vtu(&last_good, &good, format))
            .map_err(RunError::from)
            .and_then(|_| out.finish(reference))
            .and_then(|_| write_gauges(sim, &self.opts.out));
        match written {
            Ok(()) => RunError::Unstable {
                failure: Box::new(failure),
                snapshot: path,
                last_good,
                last_good_time: good.time,
            },
            Err(e) => e,
        }
    }
}

/// A progress bar on a terminal, hidden otherwise.
fn progress_bar(opts: &RunOptions, steps: u64, k0: u64) -> ProgressBar {
    if !(opts.progress && !opts.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())) {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(steps);
    b.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} steps, {msg} [{elapsed_precise} < {eta}]",
        )
        .expect("static template"),
    );
    b.set_position(k0.min(steps));
    b
}
