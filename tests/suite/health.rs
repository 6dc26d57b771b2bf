//! Health checks: a failing run stops with a located reason and its last good state; the Drop
//! action goes on up to its limit; the finite checks name the set that produced a NaN.

use bevy_ecs::prelude::*;
use sph_ecs::app::checkpoint::state_hash;
use sph_ecs::app::simulation::Simulation;
use sph_ecs::ecs::components::Kind;
use sph_ecs::ecs::sets::{SphStage, StageSystems};
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::systems::free_surface::detect_free_surface;
use sph_ecs::systems::health::{Failure, Health, install_finite_checks};
use std::process::Command;

use crate::common::{scene, scene_path, sim_of};

/// Steps until a failure; returns it with the state hash and clock from before the failed step.
fn run_to_failure(
    sim: &mut Simulation,
    max: u64,
) -> (Failure, u64, sph_ecs::ecs::resources::SimClock) {
    for _ in 0..max {
        let before = state_hash(&mut sim.world);
        let clock = sim.clock();
        if let Err(f) = sim.step() {
            return (f, before, clock);
        }
    }
    panic!("no failure in {max} steps");
}

#[test]
fn a_stop_keeps_the_last_good_state_and_names_the_particle() {
    let s = scene(&["health.max_speed=0.01"]);
    let mut sim = sim_of(&s);
    let (f, before, clock) = run_to_failure(&mut sim, 2000);
    let Failure::Particle {
        ref check,
        step,
        time,
        kind,
        vel,
        ..
    } = f
    else {
        panic!("{f}");
    };
    assert!(check.starts_with("speed "), "{check}");
    let limit = 0.01 * s.sound_speed_mps();
    assert!(vel.length() > limit && kind == Kind::Fluid);
    assert_eq!(step, clock.step + 1, "names the step that failed");
    assert!((time - (clock.time + s.time_step)).abs() < 1e-12);
    // The world is left as it was before the failed step: components and clock.
    assert_eq!(state_hash(&mut sim.world), before);
    assert_eq!(sim.clock(), clock);
    // Stepping again does nothing.
    assert!(sim.step().is_err());
    assert_eq!(state_hash(&mut sim.world), before);
}

#[test]
fn each_check_fires_on_its_own_limit() {
    for (set, starts) in [
        ("health.density_band=(0.7, 1.0005)", "density "),
        ("health.min_distance=0.99", "two particles closer than"),
    ] {
        let mut sim = sim_of(&scene(&[set]));
        let (f, _, _) = run_to_failure(&mut sim, 2000);
        let Failure::Particle { check, .. } = &f else {
            panic!("{f}")
        };
        assert!(check.starts_with(starts), "{set}: {check}");
    }
}

#[test]
fn drop_goes_on_until_its_limit() {
    // 1 % of 400 fluid particles: at most 4 may go.
    let s = scene(&["health=(max_speed: 0.02, action: Drop(0.01))"]);
    let mut sim = sim_of(&s);
    let (f, _, _) = run_to_failure(&mut sim, 4000);
    match f {
        Failure::TooManyDropped { limit, dropped, .. } => {
            assert_eq!(limit, 4);
            assert!(dropped <= 4);
            let fluid = sim
                .world
                .query::<&Kind>()
                .iter(&sim.world)
                .filter(|k| **k == Kind::Fluid)
                .count();
            assert_eq!(fluid as u64, 400 - dropped, "dropped particles are gone");
        }
        other => panic!("expected the drop limit, got {other}"),
    }
}

#[test]
fn finite_checks_name_the_set_that_made_a_nan() {
    let s = scene(&[]);
    let mut sim = sim_of(&s);
    install_finite_checks(&mut sim.world);
    // A user system in the FreeSurface set that breaks one fluid particle's pressure.
    fn poison(mut a: ResMut<SolverArrays>) {
        if let Some(i) = a.kind.iter().position(|k| *k == Kind::Fluid) {
            a.p[i] = f64::NAN;
        }
    }
    sim.world.schedule_scope(SphStage, |_, sched| {
        sched.add_systems(
            poison
                .in_set(StageSystems::FreeSurface)
                .after(detect_free_surface),
        );
    });
    let err = sim.step().unwrap_err().to_string();
    assert!(
        err.starts_with(
            "non-finite value (first seen after the FreeSurface set (detect_free_surface"
        ),
        "{err}"
    );
    assert!(err.contains("in the pressure of fluid particle"), "{err}");
    assert!(sim.world.resource::<Health>().first_non_finite.is_some());
}

// ---- the command line -------------------------------------------------------------------------

fn sph() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sph-ecs"))
}

#[test]
fn a_stopped_run_exits_3_with_the_failure_and_both_states() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let r = sph()
        .arg(scene_path())
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .args(["--set", "health.max_speed=0.01", "--set", "end=Tn(1.0)"])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(3));
    let err = String::from_utf8_lossy(&r.stderr);
    for part in [
        "the run stopped at a health check: speed ",
        "(health.max_speed × C): step ",
        ", t = ",
        " s, fluid particle ",
        " m, velocity (",
        " m/s, density ",
        "failure.vtu",
        "the last good state (t = ",
        "last_good.vtu",
    ] {
        assert!(err.contains(part), "missing {part:?} in {err}");
    }
    for f in ["failure.vtu", "last_good.vtu", "timeseries.csv"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn output_folder_and_argument_problems_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let r = sph()
        .arg(scene_path())
        .args(["--quiet", "--out", file.join("sub").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("cannot create the output folder"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");

    for bad in ["0", "ten", "0s", "3x"] {
        let r = sph()
            .arg(scene_path())
            .args(["--quiet", "--checkpoint-every", bad])
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(2), "{bad}");
        assert!(
            String::from_utf8_lossy(&r.stderr).contains("checkpoint interval"),
            "{bad}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    }
}

#[test]
fn checkpoint_intervals_parse() {
    use sph_ecs::systems::health::CheckpointEvery::*;
    assert_eq!("500".parse(), Ok(Steps(500)));
    assert_eq!("20steps".parse(), Ok(Steps(20)));
    assert_eq!("30s".parse(), Ok(WallSeconds(30.0)));
    assert_eq!("1.5m".parse(), Ok(WallSeconds(90.0)));
    assert_eq!("2h".parse(), Ok(WallSeconds(7200.0)));
}
