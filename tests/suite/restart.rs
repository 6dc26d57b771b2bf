//! Checkpoint and restart: a resumed run is bit-identical to an uninterrupted one, damaged
//! checkpoints are refused without panicking, and a checkpoint is written atomically.

use bevy_ecs::prelude::*;
use sph_ecs::app::checkpoint::{
    Checkpoint, CheckpointError, DriverState, capture, restore, state_hash,
};
use sph_ecs::app::simulation::Simulation;
use sph_ecs::app::sph_app::SphApp;
use sph_ecs::ecs::components::*;
use sph_ecs::scene::{Scene, load};
use sph_ecs::systems::health::Health;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::common::{scene, scene_path, sim_of};

fn steps(sim: &mut Simulation, n: u64) {
    for _ in 0..n {
        sim.step().expect("healthy step");
    }
}

/// Runs `total` steps straight, and `split` steps + checkpoint through bytes + restore + the
/// rest; returns both final hashes and both final checkpoints' bytes.
fn straight_and_resumed(s: &Scene, split: u64, total: u64) -> ((u64, Vec<u8>), (u64, Vec<u8>)) {
    let mut a = sim_of(s);
    steps(&mut a, total);
    let ha = state_hash(&mut a.world);
    let ba = capture(&mut a.world, s, DriverState::default())
        .unwrap()
        .to_bytes();

    let mut b = sim_of(s);
    steps(&mut b, split);
    let bytes = capture(&mut b.world, s, DriverState::default())
        .unwrap()
        .to_bytes();
    drop(b);
    let ck = Checkpoint::from_bytes(&bytes, "mem").unwrap();
    let mut c = Simulation {
        world: restore(&SphApp::new(), s, &ck).unwrap(),
    };
    c.world.insert_resource(s.health.clone());
    assert_eq!(c.clock().step, split);
    steps(&mut c, total - split);
    let hc = state_hash(&mut c.world);
    let bc = capture(&mut c.world, s, DriverState::default())
        .unwrap()
        .to_bytes();
    ((ha, ba), (hc, bc))
}

#[test]
fn a_resumed_run_is_bit_identical_to_an_uninterrupted_one() {
    let s = scene(&[]);
    let ((ha, ba), (hc, bc)) = straight_and_resumed(&s, 237, 600);
    assert_eq!(ha, hc, "state hash after resume");
    assert_eq!(ba, bc, "every saved bit, links and clock included");
}

#[test]
fn periodic_runs_resume_bit_identically_with_their_images() {
    // The images are kept between rebuilds: the resumed run must rebuild the slots and lists
    // the interrupted run kept. Taylor–Green with δ+ shifting; Poiseuille with no-slip walls.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for (file, sets, split) in [
        ("taylor_green.ron", ["spacing=0.05", "snapshots=[]"], 41),
        ("poiseuille.ron", ["spacing=1e-4", "snapshots=[]"], 57),
    ] {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let s = sph_ecs::scene::load(&root.join(file), &sets).unwrap().scene;
        let ((ha, ba), (hc, bc)) = straight_and_resumed(&s, split, 150);
        assert_eq!(ha, hc, "{file}: state hash after resume");
        assert_eq!(ba, bc, "{file}: every saved bit");
    }
}

#[test]
fn verlet_and_adaptive_step_runs_resume_bit_identically() {
    // A split between two of Verlet's Euler steps: the history of the step before is needed.
    for sets in [
        &["integrator=Verlet(50)"][..],
        &["time_stepping=Adaptive(0.2)"][..],
        &["integrator=Verlet(7)", "time_stepping=Adaptive(0.3)"][..],
    ] {
        let s = scene(sets);
        let ((ha, ba), (hc, bc)) = straight_and_resumed(&s, 237, 500);
        assert_eq!(ha, hc, "{sets:?}: state hash after resume");
        assert_eq!(ba, bc, "{sets:?}: every saved bit");
    }
}

#[test]
fn an_obstacle_scene_resumes_bit_identically_with_the_same_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak_obstacle.ron");
    // The obstacle right of the column, so the water loads it within the test's steps.
    let sets = [
        "end=Seconds(0.05)",
        "obstacles=[Rectangle(x: 0.16, y: 0.0, width: 0.024, height: 0.048)]",
    ];
    let s = load(&path, &sets.map(String::from)).unwrap().scene;
    let ((ha, ba), (hc, bc)) = straight_and_resumed(&s, 150, 400);
    assert_eq!(ha, hc, "state hash after resume");
    assert_eq!(ba, bc, "every saved bit, the obstacles' members included");
    // The loads sum over the members in their saved order.
    let loads = |split: Option<u64>| {
        let mut a = sim_of(&s);
        let ck = split.map(|k| {
            steps(&mut a, k);
            capture(&mut a.world, &s, DriverState::default()).unwrap()
        });
        let mut a = match ck {
            Some(ck) => Simulation {
                world: restore(&SphApp::new(), &s, &ck).unwrap(),
            },
            None => a,
        };
        let done = a.clock().step;
        steps(&mut a, 400 - done);
        a.world
            .resource::<sph_ecs::systems::obstacles::ObstacleLoads>()
            .clone()
    };
    let (straight, resumed) = (loads(None), loads(Some(150)));
    assert!(straight.force.iter().any(|f| f.length() > 0.0), "no load");
    assert_eq!(straight, resumed);
}

#[test]
fn resume_is_exact_after_particles_were_dropped() {
    // A tight speed limit with the Drop action removes fast front particles as they appear, which
    // reorders the particle table (a despawn moves the last row into the hole).
    let s = scene(&["health=(max_speed: 0.02, action: Drop(1.0))"]);
    let mut probe = sim_of(&s);
    steps(&mut probe, 500);
    let dropped = probe.world.resource::<Health>().dropped;
    assert!(dropped > 0, "the test needs drops before the split");
    let ((ha, _), (hc, _)) = straight_and_resumed(&s, 500, 800);
    assert_eq!(ha, hc);
}

#[test]
fn a_restored_world_has_the_same_particles_links_and_clock() {
    let s = scene(&[]);
    let mut a = sim_of(&s);
    steps(&mut a, 10);
    let ck = capture(&mut a.world, &s, DriverState::default()).unwrap();
    let mut w = restore(&SphApp::new(), &s, &ck).unwrap();
    let again = capture(&mut w, &s, DriverState::default()).unwrap();
    assert_eq!(ck, again);
    // Every ghost links to a wall particle of the restored world.
    let walls: Vec<Entity> = w
        .query::<(Entity, &Kind)>()
        .iter(&w)
        .filter(|(_, k)| **k == Kind::Wall)
        .map(|(e, _)| e)
        .collect();
    let mut ghosts = 0;
    for g in w.query::<&GhostOf>().iter(&w) {
        assert!(walls.contains(&g.0));
        ghosts += 1;
    }
    assert_eq!(ghosts, a.info().ghost);
}

#[test]
fn damaged_checkpoints_are_refused_without_panicking() {
    let s = scene(&[]);
    let mut a = sim_of(&s);
    steps(&mut a, 3);
    let good = capture(&mut a.world, &s, DriverState::default())
        .unwrap()
        .to_bytes();
    // Every truncation.
    for n in 0..good.len() {
        assert!(
            Checkpoint::from_bytes(&good[..n], "x").is_err(),
            "cut at {n}"
        );
    }
    // A flipped bit anywhere (a sample of positions, all of the header).
    let mut positions: Vec<usize> = (0..200.min(good.len())).collect();
    positions.extend((200..good.len()).step_by(97));
    for i in positions {
        let mut bad = good.clone();
        bad[i] ^= 0x10;
        assert!(Checkpoint::from_bytes(&bad, "x").is_err(), "flip at {i}");
    }
    let e = Checkpoint::from_bytes(b"hello", "x.sphck").unwrap_err();
    assert!(
        e.to_string().contains("x.sphck: not a usable checkpoint"),
        "{e}"
    );
}

#[test]
fn a_checkpoint_of_other_physics_is_refused_and_other_ends_are_allowed() {
    let s = scene(&[]);
    let mut a = sim_of(&s);
    steps(&mut a, 2);
    let ck = capture(&mut a.world, &s, DriverState::default()).unwrap();
    let other = scene(&["viscosity=2e-3"]);
    match restore(&SphApp::new(), &other, &ck) {
        Err(CheckpointError::WrongScene(m)) => assert!(m.contains("viscosity"), "{m}"),
        other => panic!("expected a scene error, got {:?}", other.err()),
    }
    let longer = scene(&["end=Tn(9.0)", "snapshots=[]", "name=\"other\""]);
    assert!(restore(&SphApp::new(), &longer, &ck).is_ok());
}

#[test]
fn particles_with_unsaved_components_cannot_be_checkpointed() {
    #[derive(Component)]
    struct Temperature(#[allow(dead_code)] f64);
    let s = scene(&[]);
    let mut a = sim_of(&s);
    let e = a
        .world
        .query_filtered::<Entity, With<Kind>>()
        .iter(&a.world)
        .next()
        .unwrap();
    a.world.entity_mut(e).insert(Temperature(300.0));
    match capture(&mut a.world, &s, DriverState::default()) {
        Err(CheckpointError::UnknownComponent(name)) => assert!(name.contains("Temperature")),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

// ---- the command line -------------------------------------------------------------------------

fn sph() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sph-ecs"))
}

fn cli_run(out: &Path, extra: &[&str]) -> std::process::Output {
    sph()
        .arg(scene_path())
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap()
}

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const SNAPS: &str = "snapshots=[Tn(0.2), Tn(0.4)]";

#[test]
fn the_cli_resumes_to_the_same_files() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let full = cli_run(&a, &["--set", "end=Tn(0.4)", "--set", SNAPS]);
    assert!(full.status.success(), "{full:?}");
    // First leg: exactly 400 steps, a checkpoint at the end.
    let leg1 = cli_run(
        &b,
        &[
            "--set",
            "end=Seconds(0.02)",
            "--set",
            SNAPS,
            "--checkpoint-every",
            "150",
        ],
    );
    assert!(leg1.status.success(), "{leg1:?}");
    let ck = b.join("checkpoint.sphck");
    assert_eq!(Checkpoint::read(&ck).unwrap().clock.step, 400);
    // Second leg into the same folder: no --force needed to continue its own results.
    let leg2 = cli_run(
        &b,
        &[
            "--set",
            "end=Tn(0.4)",
            "--set",
            SNAPS,
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    assert!(leg2.status.success(), "{leg2:?}");
    for f in [
        "timeseries.csv",
        "gauges.csv",
        "particles.pvd",
        "particles_tn00.200.vtu",
        "particles_tn00.400.vtu",
    ] {
        assert!(
            read(a.join(f)) == read(b.join(f)),
            "{f} differs after resume"
        );
    }
    // Resuming with other physics is bad input.
    let wrong = cli_run(
        &dir.path().join("c"),
        &["--set", "gamma=7.5", "--resume", ck.to_str().unwrap()],
    );
    assert_eq!(wrong.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("gamma"));
    let missing = cli_run(&dir.path().join("d"), &["--resume", "no/such.sphck"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("cannot read the checkpoint"));
}

/// Polls (without a deadline: the test harness's own timeout applies) until `p` exists.
fn wait_for(p: &Path, child: &mut std::process::Child) {
    while !p.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before {} appeared", p.display());
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

#[test]
fn ctrl_c_writes_a_snapshot_and_a_checkpoint_and_the_resume_matches() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let end = "end=Tn(3.0)";
    let mut child = sph()
        .arg(scene_path())
        .args(["--quiet", "--out", b.to_str().unwrap(), "--set", end])
        .args(["--set", "snapshots=[]", "--checkpoint-every", "100"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let ck = b.join("checkpoint.sphck");
    wait_for(&ck, &mut child);
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted at step") && err.contains("--resume"),
        "{err}"
    );
    assert!(b.join("interrupted.vtu").is_file());
    assert!(temporaries(&b).is_empty(), "{:?}", temporaries(&b));
    let at = Checkpoint::read(&ck).unwrap().clock.step;
    assert!(at > 0);

    let resumed = cli_run(
        &b,
        &[
            "--set",
            end,
            "--set",
            "snapshots=[]",
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    assert!(resumed.status.success(), "{resumed:?}");
    let full = cli_run(&a, &["--set", end, "--set", "snapshots=[]"]);
    assert!(full.status.success());
    assert!(
        read(a.join("timeseries.csv")) == read(b.join("timeseries.csv")),
        "interrupted at step {at} and resumed: the time series differs"
    );
}

#[test]
fn kill_9_at_any_moment_leaves_a_complete_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("k");
    let ck = out.join("checkpoint.sphck");
    let end = "end=Tn(1.0)";
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut resume: Vec<String> = Vec::new();
    for round in 0..6 {
        let mut child = sph()
            .arg(scene_path())
            .args(["--quiet", "--out", out.to_str().unwrap(), "--set", end])
            .args([
                "--set",
                "snapshots=[Tn(0.5), Tn(1.0)]",
                "--checkpoint-every",
                "1",
            ])
            .args(&resume)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        wait_for(&ck, &mut child);
        // Checkpoints are written every step: kill at a pseudo-random moment among them.
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        std::thread::sleep(std::time::Duration::from_micros(rng % 20_000));
        child.kill().unwrap();
        let status = child.wait().unwrap();
        assert!(
            !status.success() || round > 0,
            "round {round} finished before the kill"
        );
        let c = Checkpoint::read(&ck).unwrap_or_else(|e| panic!("round {round}: {e}"));
        assert!(c.clock.step > 0);
        resume = vec!["--resume".into(), ck.display().to_string()];
    }
    let done = cli_run(
        &out,
        &[
            "--set",
            end,
            "--set",
            "snapshots=[Tn(0.5), Tn(1.0)]",
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    assert!(done.status.success(), "{done:?}");
    assert!(temporaries(&out).is_empty(), "{:?}", temporaries(&out));
    let full_dir = dir.path().join("full");
    let full = cli_run(
        &full_dir,
        &["--set", end, "--set", "snapshots=[Tn(0.5), Tn(1.0)]"],
    );
    assert!(full.status.success());
    for f in ["timeseries.csv", "particles.pvd", "particles_tn01.000.vtu"] {
        assert!(
            read(full_dir.join(f)) == read(out.join(f)),
            "{f} differs after kills"
        );
    }
}
