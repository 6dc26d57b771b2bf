//! What a run is told (options) and what it tells back (summary, errors).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::app::checkpoint::CheckpointError;
use crate::ecs::health::Failure;
use crate::scene::health::CheckpointEvery;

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
    pub samples: Vec<crate::output::diagnostics::Sample>,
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
        failure: Box<Failure>,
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
