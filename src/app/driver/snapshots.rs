//! When snapshots are due: one list of the scene's snapshot times, each with the step it falls
//! on, so a fixed step takes them at exact step counts and an adaptive step at the first step
//! at or past their time; several times due at once give one snapshot, and none is lost.

use crate::scene::Scene;

/// The snapshots still to take, in time order.
#[derive(Clone, Debug)]
pub struct SnapshotSchedule {
    /// (step, time in s) of each snapshot, sorted by time.
    due: Vec<(u64, f64)>,
    /// The first one not yet taken.
    next: usize,
    /// Whether the step is adaptive (times decide) or fixed (steps decide).
    adaptive: bool,
}

impl SnapshotSchedule {
    /// The scene's snapshots within the run; returns the notes for those after its end.
    pub fn new(scene: &Scene) -> (Self, Vec<String>) {
        let (rate, dt, steps) = (scene.time_rate(), scene.time_step, scene.step_count());
        let mut notes = Vec::new();
        let mut due = Vec::new();
        for t in &scene.snapshots {
            let s = t.seconds(rate);
            let k = (s / dt).round() as u64;
            if s > scene.end_seconds() * (1.0 + 1e-12) || k > steps {
                notes.push(format!(
                    "note: snapshot at {t:?} is after the end of the run; skipped"
                ));
            } else {
                due.push((k, s));
            }
        }
        due.sort_by(|a, b| a.1.total_cmp(&b.1));
        let adaptive = scene.time_stepping != crate::scene::TimeStepping::Fixed;
        let schedule = SnapshotSchedule {
            due,
            next: 0,
            adaptive,
        };
        (schedule, notes)
    }

    /// Skips what a run resumed at step `k` and time `now` (s) has already written.
    pub fn resume_at(&mut self, k: u64, now: f64) {
        while self.next < self.due.len() && self.passed(self.next, k, now) {
            self.next += 1;
        }
    }

    /// Whether a snapshot is due at step `k`, time `now`; takes every snapshot due then.
    pub fn take_due(&mut self, k: u64, now: f64) -> bool {
        let start = self.next;
        while self.next < self.due.len() && self.passed(self.next, k, now) {
            self.next += 1;
        }
        self.next > start
    }

    /// Whether snapshot `i` is at or before step `k` (fixed step) or time `now` (adaptive).
    fn passed(&self, i: usize, k: u64, now: f64) -> bool {
        let (step, t) = self.due[i];
        if self.adaptive {
            now >= t * (1.0 - 1e-12)
        } else {
            step <= k
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule(due: &[(u64, f64)], adaptive: bool) -> SnapshotSchedule {
        SnapshotSchedule {
            due: due.to_vec(),
            next: 0,
            adaptive,
        }
    }

    #[test]
    fn two_times_within_one_adaptive_step_give_one_snapshot_and_lose_neither() {
        let mut s = schedule(&[(10, 0.010), (10, 0.0101), (20, 0.02)], true);
        assert!(!s.take_due(5, 0.005));
        assert!(s.take_due(9, 0.0102), "both first times are due");
        assert!(!s.take_due(10, 0.015), "nothing until the third");
        assert!(s.take_due(15, 0.021), "the third is not lost");
        assert!(!s.take_due(16, 0.03));
    }

    #[test]
    fn fixed_steps_take_snapshots_at_their_step_and_resume_skips_written_ones() {
        let mut s = schedule(&[(10, 0.01), (10, 0.01), (30, 0.03)], false);
        assert!(!s.take_due(9, 0.009));
        assert!(s.take_due(10, 0.01));
        assert!(!s.take_due(11, 0.011));
        let mut r = schedule(&[(10, 0.01), (30, 0.03)], false);
        r.resume_at(10, 0.01);
        assert!(!r.take_due(10, 0.01), "written before the checkpoint");
        assert!(r.take_due(30, 0.03));
    }
}
