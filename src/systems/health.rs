//! Health checks after each step: a run that goes wrong stops with a reason instead of
//! writing garbage.
//!
//! [`check_health`] runs after the integrator's stages, on the solver arrays, before the
//! writeback. On a stop it leaves the components at the last good state (the writeback is made
//! a no-op and the clock is rolled back one step), so the driver can write that state beside
//! the output; the failed state stays in the arrays for a second file.

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::components::*;
use crate::output::Snapshot;
use crate::resources::{SimClock, SimParams};
use crate::schedule::{Plan, STAGE_SETS, SphStage, SphStep, StepSystems};
use crate::setup::SetupInfo;
use crate::solver_arrays::{PAR_MIN_LEN, SolverArrays};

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

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The neighbour grid could not be built.
    Neighbours(String),
    /// A particle failed a check.
    Particle {
        /// Which check, with the offending value and the limit.
        check: String,
        /// Step number (the step whose result failed).
        step: u64,
        /// Time at the end of that step, s.
        time: f64,
        /// The particle.
        entity: Entity,
        /// Its kind.
        kind: Kind,
        /// Its position, m.
        pos: DVec2,
        /// Its velocity, m/s.
        vel: DVec2,
        /// Its density, kg/m³.
        rho: f64,
        /// How many other particles failed a check in the same step.
        others: usize,
    },
    /// A component became non-finite after the health check (found by the finite checks).
    NonFinite(String),
    /// Dropping failing particles would exceed the scene's limit.
    TooManyDropped {
        /// The limit, particles.
        limit: u64,
        /// Dropped before this step.
        dropped: u64,
        /// The first failure of this step.
        first: Box<Failure>,
    },
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Neighbours(m) => write!(f, "neighbour search failed: {m}"),
            Failure::NonFinite(m) => write!(f, "non-finite value {m}"),
            Failure::Particle {
                check,
                step,
                time,
                entity,
                kind,
                pos,
                vel,
                rho,
                others,
            } => {
                write!(
                    f,
                    "{check}: step {step}, t = {time:.6} s, {} particle {entity} at ({:.6}, {:.6}) m, velocity ({:.4}, {:.4}) m/s, density {rho:.3} kg/m³",
                    kind.name(),
                    pos.x,
                    pos.y,
                    vel.x,
                    vel.y
                )?;
                if *others > 0 {
                    write!(
                        f,
                        " ({others} other particle{} failed too)",
                        if *others == 1 { "" } else { "s" }
                    )?;
                }
                Ok(())
            }
            Failure::TooManyDropped {
                limit,
                dropped,
                first,
            } => write!(
                f,
                "too many particles dropped ({dropped} so far, at most {limit} allowed by health.action): {first}"
            ),
        }
    }
}

/// Health state of the run.
#[derive(Resource, Default, Debug)]
pub struct Health {
    /// Set once; the driver stops the run when it is.
    pub failure: Option<Failure>,
    /// Fluid particles dropped so far (`health.action: Drop`).
    pub dropped: u64,
    /// The particles dropped by the last step, for the driver to report.
    pub dropped_last_step: Vec<Failure>,
    /// The clock after the last step that passed the checks (a stop rolls back to it).
    pub last_good: SimClock,
    /// Where a non-finite value first appeared, when the finite checks are installed.
    pub first_non_finite: Option<String>,
}

impl Health {
    /// Records a failure (the first one wins).
    pub fn fail(&mut self, f: Failure) {
        self.failure.get_or_insert(f);
    }
}

/// The limits of one run, resolved from the scene's settings and parameters.
#[derive(Clone, Copy, Debug)]
struct Limits {
    lo: DVec2,
    hi: DVec2,
    rho_lo: f64,
    rho_hi: f64,
    speed2: f64,
    speed: f64,
    min_dist: f64,
}

impl Limits {
    fn new(c: &HealthConfig, p: &SimParams) -> Self {
        let speed = c.max_speed * p.sound_speed;
        Limits {
            lo: p.domain.0,
            hi: p.domain.1,
            rho_lo: c.density_band.0 * p.rho0,
            rho_hi: c.density_band.1 * p.rho0,
            speed2: speed * speed,
            speed,
            min_dist: c.min_distance * p.spacing,
        }
    }
}

/// The first check particle `i` fails, if any (cheap checks first).
fn particle_check(a: &SolverArrays, l: &Limits, i: usize) -> Option<String> {
    let (pos, vel, rho, p) = (a.pos[i], a.vel[i], a.rho[i], a.p[i]);
    if !(pos.is_finite() && vel.is_finite() && rho.is_finite() && p.is_finite()) {
        return Some("non-finite value".to_string());
    }
    if a.entity[i] == Entity::PLACEHOLDER {
        return None; // a periodic image: its source is checked
    }
    let kind = a.kind[i];
    if kind == Kind::Ghost {
        return None; // a ghost copies its wall particle, which is checked itself
    }
    // A free-surface particle has p = 0 whatever its density, so nothing pulls its density back
    // up: in the paper's scheme it drifts well below the band without harm. Only the upper bound
    // and positivity apply to it.
    let ok = if a.free_surface[i] {
        rho > 0.0 && rho <= l.rho_hi
    } else {
        rho >= l.rho_lo && rho <= l.rho_hi
    };
    if !ok {
        return Some(format!(
            "density {rho:.3} kg/m³ outside the band {:.1}..{:.1} kg/m³ (health.density_band)",
            l.rho_lo, l.rho_hi
        ));
    }
    if kind != Kind::Fluid {
        return None;
    }
    if pos.cmplt(l.lo).any() || pos.cmpgt(l.hi).any() {
        return Some(format!(
            "particle left the domain ({:.4}, {:.4})..({:.4}, {:.4}) m",
            l.lo.x, l.lo.y, l.hi.x, l.hi.y
        ));
    }
    if vel.length_squared() > l.speed2 {
        return Some(format!(
            "speed {:.4} m/s above {:.4} m/s (health.max_speed × C)",
            vel.length(),
            l.speed
        ));
    }
    if l.min_dist > 0.0 {
        // The grid was built at the start of the step; particles move far less than a cell per
        // step, so the 3 × 3 stencil around the current position still holds every close pair.
        let mut closest: Option<(usize, f64)> = None;
        a.for_each_neighbour(i, l.min_dist, |b, _, r| {
            if b != i && closest.is_none_or(|(_, d)| r < d) {
                closest = Some((b, r));
            }
        });
        if let Some((b, r)) = closest {
            return Some(format!(
                "two particles closer than {:.3e} m (health.min_distance × l0): {:.3e} m from {} particle {}",
                l.min_dist,
                r,
                a.kind[b].name(),
                a.entity[b]
            ));
        }
    }
    None
}

/// The slots that fail a check, with the check, in slot order (the same verdict on any thread
/// count): the per-particle part of [`check_health`], on the arrays alone.
pub fn failing_particles(
    a: &SolverArrays,
    config: &HealthConfig,
    params: &SimParams,
) -> Vec<(usize, String)> {
    let limits = Limits::new(config, params);
    (0..a.len())
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .filter_map(|i| particle_check(a, &limits, i).map(|c| (i, c)))
        .collect()
}

/// Checks every particle after the step: finite values, density band, domain, speed, spacing.
///
/// On a failure with `Stop` (or past the `Drop` limit) the components keep the last good state:
/// the slot map is cleared so the writeback that follows copies nothing, and the clock goes back
/// one step. With `Drop`, failing fluid particles are despawned and the step is kept.
pub fn check_health(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
    config: Option<Res<HealthConfig>>,
    info: Option<Res<SetupInfo>>,
    mut clock: ResMut<SimClock>,
    mut health: ResMut<Health>,
    mut commands: Commands,
) {
    let default = HealthConfig::default();
    let config = config.as_deref().unwrap_or(&default);
    let a = &*arrays;
    let failed = failing_particles(a, config, &params);
    health.dropped_last_step.clear();
    if failed.is_empty() {
        health.last_good = *clock;
        return;
    }
    let describe = |(i, check): &(usize, String), others: usize, first_nf: &Option<String>| {
        let mut check = check.clone();
        if let (true, Some(w)) = (check == "non-finite value", first_nf) {
            check = format!("non-finite value (first seen {w})");
        }
        Failure::Particle {
            check,
            step: clock.step,
            time: clock.time,
            entity: a.entity[*i],
            kind: a.kind[*i],
            pos: a.pos[*i],
            vel: a.vel[*i],
            rho: a.rho[*i],
            others,
        }
    };
    let first = describe(&failed[0], failed.len() - 1, &health.first_non_finite);
    let stop = match config.action {
        HealthAction::Stop => Some(first),
        HealthAction::Drop(fraction) => {
            let fluid = info.map_or(a.len(), |i| i.fluid) as f64;
            let limit = (fraction * fluid).floor() as u64;
            let all_fluid = failed.iter().all(|(i, _)| a.kind[*i] == Kind::Fluid);
            if !all_fluid {
                let wall = failed
                    .iter()
                    .find(|(i, _)| a.kind[*i] != Kind::Fluid)
                    .expect("a non-fluid failure");
                Some(describe(wall, failed.len() - 1, &health.first_non_finite))
            } else if health.dropped + failed.len() as u64 > limit {
                Some(Failure::TooManyDropped {
                    limit,
                    dropped: health.dropped,
                    first: Box::new(first),
                })
            } else {
                for f in &failed {
                    commands.entity(a.entity[f.0]).despawn();
                    let d = describe(f, 0, &None);
                    health.dropped_last_step.push(d);
                }
                health.dropped += failed.len() as u64;
                health.last_good = *clock;
                None
            }
        }
    };
    if let Some(f) = stop {
        health.fail(f);
        arrays.slot_of.clear();
        *clock = health.last_good;
    }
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

/// The first non-finite value in the solver arrays, described.
fn first_non_finite_slot(a: &SolverArrays) -> Option<String> {
    let bad_vec = |v: &[DVec2]| v.iter().position(|x| !x.is_finite());
    let bad_f = |v: &[f64]| v.iter().position(|x| !x.is_finite());
    let found = [
        ("position", bad_vec(&a.pos)),
        ("velocity", bad_vec(&a.vel)),
        ("acceleration", bad_vec(&a.acc)),
        ("density", bad_f(&a.rho)),
        ("dρ/dt", bad_f(&a.drho)),
        ("pressure", bad_f(&a.p)),
    ];
    found
        .into_iter()
        .filter_map(|(name, i)| i.map(|i| (name, i)))
        .min_by_key(|&(_, i)| i)
        .map(|(name, i)| {
            format!(
                "in the {name} of {} particle {}",
                a.kind[i].name(),
                a.entity[i]
            )
        })
}

/// The systems of a set, from the plan, for naming the culprit.
fn systems_of(plan: Option<&Plan>, schedule: &str, set: &str) -> String {
    let names: Vec<&str> = plan
        .map(|p| {
            p.entries
                .iter()
                .filter(|e| e.schedule == schedule && e.set == set)
                .map(|e| e.system.split(' ').next().unwrap_or(""))
                .collect()
        })
        .unwrap_or_default();
    if names.is_empty() {
        "a user system in that set".to_string()
    } else {
        format!("{}, or a user system in that set", names.join(" or "))
    }
}

/// Adds finiteness checks after every stage set and around the step, each recording in
/// [`Health::first_non_finite`] where a non-finite value first appeared, naming the set and its
/// systems; [`check_health`] then stops the run with that name. The driver installs them in
/// debug builds; they cost a pass over the arrays per set.
pub fn install_finite_checks(world: &mut World) {
    world.schedule_scope(SphStage, |_, schedule| {
        for (k, set) in STAGE_SETS.iter().copied().enumerate() {
            let check = move |arrays: Res<SolverArrays>,
                              plan: Option<Res<Plan>>,
                              mut health: ResMut<Health>| {
                if health.first_non_finite.is_some() {
                    return;
                }
                if let Some(w) = first_non_finite_slot(&arrays) {
                    let name = format!("{set:?}");
                    health.first_non_finite = Some(format!(
                        "after the {name} set ({}), {w}",
                        systems_of(plan.as_deref(), "stage", &name)
                    ));
                }
            };
            // A read-only diagnostic: it may run in any order with user systems between sets.
            match STAGE_SETS.get(k + 1) {
                Some(next) => {
                    schedule.add_systems(check.after(set).before(*next).ambiguous_with_all())
                }
                None => schedule.add_systems(check.after(set).ambiguous_with_all()),
            };
        }
    });
    world.schedule_scope(SphStep, |_, schedule| {
        for (set, next) in [
            (StepSystems::First, Some(StepSystems::Neighbours)),
            (StepSystems::Writeback, Some(StepSystems::Last)),
            (StepSystems::Last, None),
        ] {
            let check = move |q: Query<(
                Entity,
                &Kind,
                &Position,
                &Velocity,
                &Density,
                &Pressure,
            )>,
                              plan: Option<Res<Plan>>,
                              mut health: ResMut<Health>| {
                if health.first_non_finite.is_some() {
                    return;
                }
                let bad = q.iter().find(|(_, _, x, v, rho, p)| {
                    !(x.0.is_finite() && v.0.is_finite() && rho.0.is_finite() && p.0.is_finite())
                });
                if let Some((e, k, ..)) = bad {
                    let name = format!("{set:?}");
                    let culprit = systems_of(plan.as_deref(), "step", &name);
                    let msg = format!(
                        "after the {name} set ({culprit}), in the components of {} particle {e}",
                        k.name()
                    );
                    health.first_non_finite = Some(msg.clone());
                    // Past the health check nothing else would stop the run: fail here.
                    if set != StepSystems::First {
                        health.fail(Failure::NonFinite(msg));
                    }
                }
            };
            match next {
                Some(n) => schedule.add_systems(check.after(set).before(n).ambiguous_with_all()),
                None => schedule.add_systems(check.after(set).ambiguous_with_all()),
            };
        }
    });
}
