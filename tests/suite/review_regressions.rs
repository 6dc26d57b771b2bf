//! Second-reader checks of the layered refactor: each test settles one suspicion.

use bevy_ecs::prelude::*;
use glam::DVec2;
use sph_ecs::app::checkpoint::{Checkpoint, DriverState, capture, restore, state_hash};
use sph_ecs::app::simulation::Simulation;
use sph_ecs::app::sph_app::SphApp;
use sph_ecs::app::state::{StateField, load_f64, save_f64};
use sph_ecs::ecs::components::*;
use sph_ecs::testing::TinyWorld;

/// A per-particle label nothing in the solver changes.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
struct Tag(f64);

impl StateField for Tag {
    const NAME: &'static str = "tag";
    fn save(&self, out: &mut Vec<u8>) {
        save_f64(self.0, out);
    }
    fn load(input: &mut &[u8]) -> Result<Self, String> {
        Ok(Tag(load_f64(input)?))
    }
}

fn tag_all(sim: &mut Simulation) -> Vec<(Entity, f64)> {
    let es: Vec<Entity> = sim
        .world
        .query_filtered::<Entity, With<Kind>>()
        .iter(&sim.world)
        .collect();
    es.iter()
        .enumerate()
        .map(|(i, e)| {
            sim.world.entity_mut(*e).insert(Tag(i as f64 + 1.0));
            (*e, i as f64 + 1.0)
        })
        .collect()
}

/// `Column<C>` is gathered right after `rebuild_neighbours`; with periodic images the arrays are
/// appended to and re-sorted after that, so the column must be gathered after the images.
#[test]
fn a_user_column_survives_steps_with_periodic_images() {
    let s = TinyWorld::periodic_box_scene(&[]);
    let app = SphApp::new().add_particle_state::<Tag>();
    let mut sim = Simulation::from_app(&app, &s).unwrap();
    let tags = tag_all(&mut sim);
    for _ in 0..3 {
        sim.step().unwrap();
    }
    let wrong = tags
        .iter()
        .filter(|(e, t)| sim.world.get::<Tag>(*e).unwrap().0 != *t)
        .count();
    assert_eq!(
        wrong,
        0,
        "{wrong} of {} particles lost their own Tag",
        tags.len()
    );
}

fn sim_with_health(s: &sph_ecs::scene::Scene) -> Simulation {
    let mut sim = Simulation::new(s);
    sim.world.insert_resource(s.health.clone());
    sim
}

/// Shuffles storage, warms up, makes the particle in the first or last slot too fast so the
/// next step drops it, checkpoints right after that step, and compares 20 more steps straight and resumed.
fn drop_then_resume(pick_last: bool, seed: u64, warm: usize) -> (u64, u64, u64) {
    let s = TinyWorld::scene(&[
        "gravity=0.0",
        "sound_speed=Fixed(10.0)",
        "boundary=NoWalls",
        "health=(max_speed: 0.05, action: Drop(1.0))",
    ]);
    let mut a = sim_with_health(&s);
    // Storage order no longer follows space, as after a mixed flow: a despawn then moves a
    // particle from elsewhere into the hole.
    sph_ecs::perf::shuffle_fluid_storage(&mut a, seed);
    for _ in 0..warm {
        a.step().unwrap();
    }
    let victim = {
        let arr = a
            .world
            .resource::<sph_ecs::numerics::solver_arrays::SolverArrays>();
        let s = if pick_last { arr.len() - 1 } else { 0 };
        assert_eq!(arr.kind[s], Kind::Fluid);
        arr.entity[s]
    };
    let c = a.params().sound_speed;
    a.world.get_mut::<Velocity>(victim).unwrap().0 = DVec2::new(0.2 * c, 0.0);
    a.step().unwrap();
    let dropped = a
        .world
        .resource::<sph_ecs::systems::health::Health>()
        .dropped;
    assert_eq!(dropped, 1, "the victim was dropped");
    assert!(a.world.get_entity(victim).is_err());
    let ck = capture(&mut a.world, &s, DriverState::default()).unwrap();
    let ck = Checkpoint::from_bytes(&ck.to_bytes(), "mem").unwrap();
    let mut b = Simulation {
        world: restore(&SphApp::new(), &s, &ck).unwrap(),
    };
    b.world.insert_resource(s.health.clone());
    for _ in 0..20 {
        a.step().unwrap();
        b.step().unwrap();
    }
    (state_hash(&mut a.world), state_hash(&mut b.world), dropped)
}

#[test]
fn resume_right_after_a_drop_of_a_particle_in_another_slot_is_exact() {
    for seed in 1..6 {
        let (a, b, _) = drop_then_resume(false, seed, 30);
        assert_eq!(a, b, "seed {seed}");
    }
}

/// The dropped particle held the last slot: the survivors' slots are then 0..n-1, which
/// `restore_layout` takes for a saved layout, while the uninterrupted run re-sorts from storage
/// order (its arrays still hold n+1 rows).
#[test]
fn resume_right_after_a_drop_of_the_particle_in_the_last_slot_is_exact() {
    let mut bad = Vec::new();
    for seed in 1..13 {
        for warm in [1, 30, 120] {
            let (a, b, _) = drop_then_resume(true, seed, warm);
            if a != b {
                bad.push((seed, warm));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "resumed state differs for (seed, warm-up) {bad:?}"
    );
}

/// A damaged checkpoint whose checksum was recomputed (a writer's bug, or a deliberate edit)
/// must be refused with an error by `from_bytes` or `restore`, never by a panic.
#[test]
fn damaged_checkpoints_with_a_valid_checksum_never_panic() {
    use sph_ecs::app::checkpoint::fnv1a;
    let s = TinyWorld::scene(&[
        "integrator=Verlet(7)",
        "time_stepping=Adaptive(0.3)",
        "obstacles=[Rectangle(x: 0.06, y: 0.0, width: 0.02, height: 0.03)]",
    ]);
    let mut sim = sim_with_health(&s);
    for _ in 0..5 {
        sim.step().unwrap();
    }
    let good = capture(&mut sim.world, &s, DriverState::default())
        .unwrap()
        .to_bytes();
    let reseal = |mut b: Vec<u8>| {
        let n = b.len() - 8;
        let sum = fnv1a(&b[..n]);
        b[n..].copy_from_slice(&sum.to_le_bytes());
        b
    };
    let app = SphApp::new();
    let mut panics = Vec::new();
    let mut accepted = 0;
    let body = good.len() - 8;
    let mut positions: Vec<usize> = (8..body).step_by(5).collect();
    positions.extend(8..200.min(body));
    for &i in &positions {
        for x in [0x01u8, 0x80, 0xff] {
            let mut bad = good.clone();
            bad[i] ^= x;
            let bad = reseal(bad);
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                match Checkpoint::from_bytes(&bad, "x") {
                    Ok(ck) => restore(&app, &s, &ck)
                        .map(|mut w| {
                            // A step on the restored world must not panic either.
                            w.run_schedule(sph_ecs::ecs::sets::SphStep);
                        })
                        .is_ok(),
                    Err(_) => false,
                }
            }));
            match r {
                Ok(true) => accepted += 1,
                Ok(false) => {}
                Err(e) => {
                    let m = e
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    panics.push(format!("byte {i} ^ {x:#x}: {m}"));
                }
            }
        }
    }
    println!("{accepted} damaged files accepted (restored without error)");
    panics.truncate(20);
    assert!(panics.is_empty(), "panics:\n{}", panics.join("\n"));
}

/// Not a pass/fail check of physics: which built-in plugins can be left out without a panic in
/// build or in a step (a panic names a hidden dependency between plugins).
#[test]
fn disabling_any_builtin_plugin_does_not_panic() {
    let names = [
        "neighbours",
        "density",
        "summation",
        "ghosts",
        "free surface",
        "momentum",
        "kernel correction",
        "integrator",
        "settling",
        "health",
        "writeback",
        "periodic",
        "obstacles",
        "gauges",
        "shifting",
    ];
    let s =
        TinyWorld::scene(&["obstacles=[Rectangle(x: 0.06, y: 0.0, width: 0.02, height: 0.03)]"]);
    let mut panics = Vec::new();
    for n in names {
        let r = std::panic::catch_unwind(|| {
            let app = SphApp::new().disable_plugin(n);
            let mut sim = Simulation::from_app(&app, &s).unwrap();
            for _ in 0..3 {
                let _ = sim.step();
            }
            let _ = capture(&mut sim.world, &s, DriverState::default());
        });
        if let Err(e) = r {
            let m = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panics.push(format!("{n}: {m}"));
        }
    }
    assert!(panics.is_empty(), "{}", panics.join("\n"));
}
