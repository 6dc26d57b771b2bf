//! The real schedule, built on tiny worlds: order, skipped systems, ambiguity detection.

use bevy_ecs::prelude::*;
use sph_ecs::app::install::system_order;
use sph_ecs::ecs::plan::Plan;
use sph_ecs::ecs::resources::Features;
use sph_ecs::ecs::sets::{STAGE_SETS, STEP_SETS, Slot, SphStage, SphStep, StageSystems};
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::testing::TinyWorld;

fn position(order: &[String], name: &str) -> usize {
    order
        .iter()
        .position(|s| s.starts_with(name))
        .unwrap_or_else(|| panic!("{name} not in {order:?}"))
}

#[test]
fn step_and_stage_run_in_the_required_order() {
    let mut w = TinyWorld::from_scene(&TinyWorld::scene(&[]));
    let step = system_order(&mut w.world, SphStep).unwrap();
    let stage = system_order(&mut w.world, SphStage).unwrap();
    let s: Vec<usize> = [
        "rebuild_neighbours",
        "run_stages",
        "check_health",
        "writeback",
    ]
    .iter()
    .map(|n| position(&step, n))
    .collect();
    assert!(s.windows(2).all(|p| p[0] < p[1]), "step order {step:?}");
    let names = [
        "equation_of_state",
        "mirror_ghosts",
        "detect_free_surface",
        "interactions",
        "symplectic",
    ];
    let g: Vec<usize> = names.iter().map(|n| position(&stage, n)).collect();
    assert!(g.windows(2).all(|p| p[0] < p[1]), "stage order {stage:?}");

    // The printed plan is the list of registered systems, in the order bevy runs them.
    let plan = w.world.resource::<Plan>().clone();
    let listed = |slots: Vec<Slot>| -> Vec<String> {
        slots
            .into_iter()
            .flat_map(|s| {
                plan.in_slot(s)
                    .map(|e| e.system.clone())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    // Debug builds add unregistered finiteness checks (closures) between the sets; bevy adds
    // sync points after systems with commands.
    let registered = |order: &[String]| -> Vec<String> {
        order
            .iter()
            .filter(|s| !s.contains("closure") && *s != "apply_deferred")
            .map(|s| sph_ecs::plugins::api::short_name(s))
            .collect()
    };
    assert_eq!(
        listed(STEP_SETS.map(Slot::Step).into()),
        registered(&step),
        "step plan vs schedule"
    );
    assert_eq!(
        listed(STAGE_SETS.map(Slot::Stage).into()),
        registered(&stage),
        "stage plan vs schedule"
    );
}

#[test]
fn a_step_runs_every_stage_twice_and_advances_the_clock() {
    let mut w = TinyWorld::from_scene(&TinyWorld::scene(&[]));
    w.step();
    let clock = *w.world.resource::<sph_ecs::ecs::resources::SimClock>();
    assert_eq!(clock.step, 1);
    assert!((clock.time - 1e-4).abs() < 1e-15);
    assert_eq!(
        *w.world.resource::<sph_ecs::ecs::resources::Stage>(),
        sph_ecs::ecs::resources::Stage::Corrector
    );
}

#[test]
fn plan_says_why_systems_are_skipped() {
    let dry = TinyWorld::from_scene(&TinyWorld::scene(&[
        "boundary=NoWalls",
        "viscosity=0.0",
        "free_surface=Off",
    ]));
    let f = *dry.world.resource::<Features>();
    assert_eq!(
        f,
        Features {
            ghosts: false,
            viscosity: false,
            diffusion: false,
            adami_walls: false,
            adaptive_dt: false,
            no_slip: false,
            free_surface: false,
            kernel_correction: false,
            shifting: false,
            transport_velocity: false,
            summation: false,
            surface_geometry: false,
            settling: false,
        }
    );
    let text = dry.into_simulation().plan();
    assert!(
        text.contains("skipped  mirror_ghosts: the scene has no ghost particles"),
        "{text}"
    );
    assert!(text.contains("skipped  detect_free_surface"), "{text}");
    assert!(
        text.contains(
            "runs     interactions<CubicSpline> (cubic spline kernel; continuity + pressure + no extra terms)"
        ),
        "{text}"
    );
    assert!(
        !text.contains("laminar"),
        "no viscous term in the pass: {text}"
    );

    let wet = TinyWorld::from_scene(&TinyWorld::scene(&[]))
        .into_simulation()
        .plan();
    assert!(wet.contains("runs     mirror_ghosts"), "{wet}");
    // One pair pass, monomorphised for the scene's terms, and no other.
    assert!(
        wet.contains("runs     interactions<CubicSpline, PaperLaminar> (cubic spline kernel; continuity + pressure + laminar (paper eq. 11))"),
        "{wet}"
    );
    assert_eq!(wet.matches("interactions<").count(), 1, "{wet}");
}

#[test]
fn skipped_systems_do_not_run() {
    // With no walls the mirror must not run: a ghost spawned by hand keeps its own density.
    let s = TinyWorld::scene(&["boundary=NoWalls"]);
    let mut w = TinyWorld::empty(&s);
    w.world.insert_resource(Features {
        ghosts: false,
        viscosity: true,
        diffusion: false,
        adami_walls: false,
        adaptive_dt: false,
        no_slip: false,
        free_surface: true,
        ..Features::default()
    });
    let wall = w.spawn(
        sph_ecs::ecs::components::Kind::Wall,
        glam::DVec2::new(0.0, 0.0),
        glam::DVec2::ZERO,
        1010.0,
    );
    let ghost = w.spawn_ghost(glam::DVec2::new(0.0, -0.01), 1000.0, wall);
    w.step();
    assert_eq!(w.get::<sph_ecs::ecs::components::Density>(ghost).0, 1000.0);
    w.world.insert_resource(Features {
        ghosts: true,
        viscosity: true,
        diffusion: false,
        adami_walls: false,
        adaptive_dt: false,
        no_slip: false,
        free_surface: true,
        ..Features::default()
    });
    w.step();
    assert_eq!(
        w.get::<sph_ecs::ecs::components::Density>(ghost).0,
        w.get::<sph_ecs::ecs::components::Density>(wall).0
    );
}

fn touch_a(mut a: ResMut<SolverArrays>) {
    a.drho.clear();
}
fn touch_b(mut a: ResMut<SolverArrays>) {
    a.acc.clear();
}

#[test]
fn two_unordered_systems_on_the_same_data_fail_loudly() {
    let mut w = TinyWorld::from_scene(&TinyWorld::scene(&[]));
    w.world.schedule_scope(SphStage, |_, s| {
        s.add_systems((touch_a, touch_b).in_set(StageSystems::Momentum));
    });
    let err = system_order(&mut w.world, SphStage).unwrap_err();
    assert!(err.contains("touch_a") && err.contains("touch_b"), "{err}");
}

/// Exactly one pair pass runs whatever `Features` says: a scene without a diffusion term whose
/// features claim one (a plugin's or a caller's mistake) still gets its accelerations.
#[test]
fn a_pair_pass_runs_even_when_features_disagree_with_the_scene() {
    let mut w = TinyWorld::from_scene(&TinyWorld::scene(&[]));
    w.world.resource_mut::<Features>().diffusion = true;
    let mut sim = w.into_simulation();
    sim.step().expect("healthy step");
    let a = sim.world.resource::<SolverArrays>();
    assert!(
        a.acc.iter().any(|u| *u != glam::DVec2::ZERO),
        "no pair pass ran"
    );
}
