//! When the driver writes a checkpoint: every N steps or wall-clock interval, at the end, and on
//! Ctrl-C.

use std::path::PathBuf;
use std::time::Instant;

use crate::app::checkpoint::capture;
use crate::app::driver::options::RunError;
use crate::app::driver::outputs::{Outputs, write_gauges};
use crate::app::simulation::Simulation;
use crate::scene::Scene;
use crate::scene::health::CheckpointEvery;

/// The checkpoint policy of one run and what it has written.
pub struct CheckpointPolicy {
    every: Option<CheckpointEvery>,
    path: PathBuf,
    since: Instant,
    /// The last checkpoint written, if any.
    pub last: Option<PathBuf>,
}

impl CheckpointPolicy {
    /// Checkpoints `every` so often into `path` (never when `None`).
    pub fn new(every: Option<CheckpointEvery>, path: PathBuf) -> Self {
        CheckpointPolicy {
            every,
            path,
            since: Instant::now(),
            last: None,
        }
    }

    /// Whether the policy writes checkpoints at all.
    pub fn enabled(&self) -> bool {
        self.every.is_some()
    }

    /// The file it writes.
    pub fn path(&self) -> &PathBuf {
        &self.path
    }

    /// Whether one is due after step `k` (the run resumed at `k0`; `done` at its end).
    pub fn due(&self, k: u64, k0: u64, done: bool, resumed_here: bool) -> bool {
        match self.every {
            _ if resumed_here && !done => false,
            Some(CheckpointEvery::Steps(n)) => done || (k.is_multiple_of(n) && k != k0),
            Some(CheckpointEvery::WallSeconds(s)) => {
                done || self.since.elapsed().as_secs_f64() >= s
            }
            None => false,
        }
    }

    /// Writes the checkpoint (and the gauge rows it relies on). On Ctrl-C a failure to capture
    /// is reported through `say` and the run goes on to save what else it can.
    pub fn write(
        &mut self,
        sim: &mut Simulation,
        scene: &Scene,
        out: &Outputs,
        interrupted: bool,
        say: &dyn Fn(String),
    ) -> Result<(), RunError> {
        sim.sync_components();
        match capture(&mut sim.world, scene, out.driver_state()) {
            Ok(ck) => {
                ck.write(&self.path)?;
                // The gauge rows are not in the checkpoint: the file holds them for a resume.
                write_gauges(sim, &out.dir)?;
                self.last = Some(self.path.clone());
            }
            Err(e) if interrupted => say(format!("note: no checkpoint written: {e}")),
            Err(e) => return Err(e.into()),
        }
        self.since = Instant::now();
        Ok(())
    }
}
