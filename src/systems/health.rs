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

use crate::ecs::components::*;
pub use crate::ecs::health::{Failure, Health};
use crate::ecs::plan::Plan;
use crate::ecs::resources::{ComponentSync, SetupInfo, SimClock, SimParams};
use crate::ecs::sets::{STAGE_SETS, Slot, SphStage, SphStep, StepSystems};
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays};
pub use crate::scene::health::{CheckpointEvery, HealthAction, HealthConfig};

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
    if !a.is_real(i) {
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

/// Whether every slot passes [`particle_check`] without its spacing check (the usual verdict),
/// in one pass over the slices with no message and no call per particle: on the paper's
/// 1,545-particle run the per-particle calls cost 8 % of the run's instructions. The conditions
/// are `particle_check`'s, in branch-free form; a test holds the two together.
fn all_pass(a: &SolverArrays, l: &Limits) -> bool {
    let n = a.len();
    if n < PAR_MIN_LEN {
        (0..n).all(|i| slot_passes(a, l, i))
    } else {
        let pass = |i| slot_passes(a, l, i);
        (0..n).into_par_iter().with_min_len(PAR_MIN_LEN).all(pass)
    }
}

/// [`particle_check`]'s verdict on slot `i` without its spacing check (see [`all_pass`]).
#[inline(always)]
fn slot_passes(a: &SolverArrays, l: &Limits, i: usize) -> bool {
    let (x, u, r, p) = (a.pos[i], a.vel[i], a.rho[i], a.p[i]);
    let finite = |v: f64| v.abs() < f64::INFINITY;
    if !(finite(x.x) & finite(x.y) & finite(u.x) & finite(u.y) & finite(r) & finite(p)) {
        return false;
    }
    let k = a.kind[i];
    if k == Kind::Ghost || (a.image_slots > 0 && a.entity[i] == Entity::PLACEHOLDER) {
        return true;
    }
    let lo = if a.free_surface[i] {
        r > 0.0
    } else {
        r >= l.rho_lo
    };
    let band = lo & (r <= l.rho_hi);
    let inside = (x.x >= l.lo.x) & (x.y >= l.lo.y) & (x.x <= l.hi.x) & (x.y <= l.hi.y);
    let fluid_ok = inside & (u.x * u.x + u.y * u.y <= l.speed2);
    band & (k != Kind::Fluid || fluid_ok)
}

/// The slots that fail a check, with the check, in slot order (the same verdict on any thread
/// count): the per-particle part of [`check_health`], on the arrays alone.
pub fn failing_particles(
    a: &SolverArrays,
    config: &HealthConfig,
    params: &SimParams,
) -> Vec<(usize, String)> {
    let limits = Limits::new(config, params);
    if limits.min_dist == 0.0 && all_pass(a, &limits) {
        return Vec::new();
    }
    (0..a.len())
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .filter_map(|i| particle_check(a, &limits, i).map(|c| (i, c)))
        .collect()
}

/// Checks every particle after the step: finite values, density band, domain, speed, spacing.
///
/// On a failure with `Stop` (or past the `Drop` limit) the components keep the last good state
/// (under [`ComponentSync::lazy`], the state of their last sync): the slot map is cleared so the
/// writeback that follows copies nothing, and the clock goes back to that state. With `Drop`,
/// failing fluid particles are despawned and the step is kept.
pub fn check_health(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
    config: Option<Res<HealthConfig>>,
    (info, sync): (Option<Res<SetupInfo>>, Option<Res<ComponentSync>>),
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
        // A lazy run's components hold the state of their last sync: a stop rolls back to that.
        if !sync.is_some_and(|s| s.lazy) {
            health.last_good = *clock;
        }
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
fn systems_of(plan: Option<&Plan>, slot: Slot) -> String {
    let names: Vec<&str> = plan
        .map(|p| p.in_slot(slot).map(|e| e.system.as_str()).collect())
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
                        systems_of(plan.as_deref(), Slot::Stage(set))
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
                    let culprit = systems_of(plan.as_deref(), Slot::Step(set));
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

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits {
            lo: DVec2::ZERO,
            hi: DVec2::new(1.0, 1.0),
            rho_lo: 900.0,
            rho_hi: 1100.0,
            speed2: 4.0,
            speed: 2.0,
            min_dist: 0.0,
        }
    }

    /// `n` particles that pass, cycling fluid, wall, ghost; every fourth is a free-surface one.
    fn passing(n: usize, images: bool) -> SolverArrays {
        let kinds = [Kind::Fluid, Kind::Wall, Kind::Ghost];
        let mut a = SolverArrays {
            entity: (0..n as u32)
                .map(Entity::from_raw_u32)
                .map(Option::unwrap)
                .collect(),
            kind: (0..n).map(|i| kinds[i % 3]).collect(),
            pos: (0..n)
                .map(|i| DVec2::splat(0.5 + 1e-6 * i as f64))
                .collect(),
            vel: vec![DVec2::new(1.0, -1.0); n],
            rho: vec![1000.0; n],
            p: vec![10.0; n],
            free_surface: (0..n).map(|i| i % 4 == 0).collect(),
            ..SolverArrays::default()
        };
        if images {
            a.entity[n - 1] = Entity::PLACEHOLDER;
            a.image_slots = 1;
        }
        a
    }

    /// A way to break one particle's state, aimed at one of the checks (or at none).
    type Breakage = fn(&mut SolverArrays, usize);

    /// The breakages the test applies, one slot at a time.
    const BREAKAGES: [Breakage; 14] = [
        |a, i| a.pos[i].x = f64::NAN,
        |a, i| a.vel[i].y = f64::INFINITY,
        |a, i| a.rho[i] = f64::NAN,
        |a, i| a.p[i] = f64::NEG_INFINITY,
        |a, i| a.rho[i] = 850.0,
        |a, i| a.rho[i] = 1100.5,
        |a, i| a.rho[i] = 1100.0,
        |a, i| a.rho[i] = 900.0,
        |a, i| a.rho[i] = 0.0,
        |a, i| a.pos[i].y = -1e-9,
        |a, i| a.pos[i].x = 1.0 + 1e-9,
        |a, i| a.pos[i] = DVec2::ONE,
        |a, i| a.vel[i] = DVec2::new(2.0, 0.0),
        |a, i| a.vel[i] = DVec2::new(2.0, 1e-6),
    ];

    #[test]
    fn the_fast_verdict_is_the_per_particle_checks_verdict() {
        let l = limits();
        let mut failures = 0;
        for (n, images) in [(12, false), (12, true), (PAR_MIN_LEN + 7, true)] {
            assert!(all_pass(&passing(n, images), &l));
            for i in [0, 1, 2, 4, 5, 8, n - 1] {
                for (k, brk) in BREAKAGES.iter().enumerate() {
                    let mut a = passing(n, images);
                    brk(&mut a, i);
                    let slow = (0..n).all(|j| particle_check(&a, &l, j).is_none());
                    assert_eq!(all_pass(&a, &l), slow, "n {n}, slot {i}, breakage {k}");
                    failures += usize::from(!slow);
                }
            }
        }
        // The breakages do reach the checks (each kind, image and free-surface case fails some).
        assert!(failures > 60, "{failures}");
    }
}
