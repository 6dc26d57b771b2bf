//! The scene's health settings: the checks each step must pass, what to do on a failure, and
//! how often to checkpoint. Plain data; the checks themselves are `systems::health`.

use bevy_ecs::prelude::Resource;

/// What to do when a particle fails a check.
#[derive(serde::Deserialize, Debug, Clone, Copy, PartialEq)]
pub enum HealthAction {
    /// Stop the run (exit code 3) with the failure and the last good state.
    Stop,
    /// Drop the failing fluid particle and go on, until more than this fraction of the initial
    /// fluid particles has been dropped; then stop. Failures of wall or ghost particles stop.
    Drop(f64),
}

/// How often the driver writes a checkpoint.
#[derive(serde::Deserialize, Debug, Clone, Copy, PartialEq)]
pub enum CheckpointEvery {
    /// Every this many steps.
    Steps(u64),
    /// Every this many seconds of wall-clock time.
    WallSeconds(f64),
}

impl std::str::FromStr for CheckpointEvery {
    type Err = String;
    /// `500` (steps), `500steps`, or a wall-clock interval `30s`, `10m`, `2h`.
    fn from_str(s: &str) -> Result<Self, String> {
        let t = s.trim();
        let bad = || {
            format!(
                "`{s}` is not a checkpoint interval: give steps (500) or wall-clock time (30s, 10m, 2h)"
            )
        };
        let steps = t.strip_suffix("steps").unwrap_or(t);
        if let Ok(n) = steps.trim().parse::<u64>() {
            return if n == 0 {
                Err(format!(
                    "`{s}`: the checkpoint interval must be at least 1 step"
                ))
            } else {
                Ok(CheckpointEvery::Steps(n))
            };
        }
        let (num, scale) = match t.chars().last() {
            Some('s') => (&t[..t.len() - 1], 1.0),
            Some('m') => (&t[..t.len() - 1], 60.0),
            Some('h') => (&t[..t.len() - 1], 3600.0),
            _ => return Err(bad()),
        };
        let v: f64 = num.trim().parse().map_err(|_| bad())?;
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "`{s}`: the checkpoint interval must be a positive time"
            ));
        }
        Ok(CheckpointEvery::WallSeconds(v * scale))
    }
}

/// Health-check settings of a scene (the `health` field).
#[derive(serde::Deserialize, Debug, Clone, PartialEq, Resource)]
#[serde(deny_unknown_fields, default)]
pub struct HealthConfig {
    /// Allowed density of fluid and wall particles, as fractions of ρ0 [(0.7, 1.3), as
    /// DualSPHysics's 700–1300 kg/m³]; free-surface particles (p = 0) need only ρ > 0 below it.
    pub density_band: (f64, f64),
    /// Largest allowed fluid speed, as a fraction of the sound speed C [0.5]. Weakly
    /// compressible SPH assumes |u| ≲ 0.1 C; a particle at half of C has blown up.
    pub max_speed: f64,
    /// Smallest allowed distance from a fluid particle to any other particle, as a fraction of
    /// the spacing l0 [0: off]. Opt-in: the shipped dam breaks pair particles in ordinary flow
    /// (0.097 l0 in the paper preset's splashes, 0.02 l0 near the wall in the modern preset at
    /// a/l0 = 40), so any default would stop them.
    pub min_distance: f64,
    /// What to do on a failure \[Stop\].
    pub action: HealthAction,
    /// Write a checkpoint this often [None]; `--checkpoint-every` overrides it.
    pub checkpoint_every: Option<CheckpointEvery>,
}

impl Default for HealthConfig {
    fn default() -> Self {
        HealthConfig {
            density_band: (0.7, 1.3),
            max_speed: 0.5,
            min_distance: 0.0,
            action: HealthAction::Stop,
            checkpoint_every: None,
        }
    }
}

impl HealthConfig {
    /// Checks the values; returns the offending field path (as in the scene) and the message.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let (lo, hi) = self.density_band;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < 1.0 && hi > 1.0) {
            return Err((
                "health.density_band",
                format!(
                    "`health.density_band` (fractions of rho0) must be (low, high) with 0 < low < 1 < high, got ({lo}, {hi})"
                ),
            ));
        }
        if !(self.max_speed.is_finite() && self.max_speed > 0.0) {
            return Err((
                "health.max_speed",
                format!(
                    "`health.max_speed` (a fraction of the sound speed) must be positive, got {}",
                    self.max_speed
                ),
            ));
        }
        if !(self.min_distance.is_finite() && (0.0..1.0).contains(&self.min_distance)) {
            return Err((
                "health.min_distance",
                format!(
                    "`health.min_distance` (a fraction of l0) must be in [0, 1), got {}",
                    self.min_distance
                ),
            ));
        }
        if let HealthAction::Drop(f) = self.action
            && !(f.is_finite() && f > 0.0 && f <= 1.0)
        {
            return Err((
                "health.action",
                format!(
                    "`Drop({f})`: the fraction of fluid particles that may be dropped must be in (0, 1]"
                ),
            ));
        }
        match self.checkpoint_every {
            Some(CheckpointEvery::Steps(0)) => Err((
                "health.checkpoint_every",
                "`health.checkpoint_every` must be at least 1 step".to_string(),
            )),
            Some(CheckpointEvery::WallSeconds(s)) if !(s.is_finite() && s > 0.0) => Err((
                "health.checkpoint_every",
                format!("`health.checkpoint_every` must be a positive time, got {s} s"),
            )),
            _ => Ok(()),
        }
    }
}
