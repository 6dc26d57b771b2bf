//! Periodic boundaries and the analytic cases that need them.

use glam::DVec2;
use sph_ecs::app::simulation::Simulation;
use sph_ecs::ecs::components::*;
use sph_ecs::testing::TinyWorld;
use std::path::Path;

fn load(scene: &str, sets: &[&str]) -> sph_ecs::scene::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    sph_ecs::scene::load(&path, &sets)
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

#[test]
fn a_uniform_stream_through_a_periodic_box_stays_exactly_uniform() {
    let s = TinyWorld::periodic_box_scene(&[]);
    let mut sim = TinyWorld::from_scene(&s).into_simulation();
    let u = DVec2::new(1.0, 0.3);
    for mut v in sim.world.query::<&mut Velocity>().iter_mut(&mut sim.world) {
        v.0 = u;
    }
    // 200 steps carry every particle 0.04 m across: many leave and re-enter through the edges.
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let mut q = sim.world.query::<(&Position, &Velocity, &Density)>();
    let mut n = 0;
    for (x, v, rho) in q.iter(&sim.world) {
        n += 1;
        assert_eq!(
            v.0, u,
            "an image or a missing neighbour would push particle at {:?}",
            x.0
        );
        assert_eq!(rho.0, 1000.0);
        assert!(
            x.0.cmpge(DVec2::ZERO).all() && x.0.cmplt(DVec2::splat(0.2)).all(),
            "wrapped into the box: {:?}",
            x.0
        );
    }
    assert_eq!(n, 400);
}

#[test]
fn poiseuille_flow_at_d_over_10_reaches_the_parabola() {
    // The validation case itself (scenes/poiseuille.ron, Morris–Fox–Zhu walls), at d/10.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let r = sph_ecs::validate::analytic::poiseuille(root, 10).unwrap();
    eprintln!(
        "Poiseuille at d/10: relative L2 error {:.4}, centre speed {:.4} of exact",
        r.error, r.other
    );
    // Measured 0.0173 and 1.0028 (0.070 and 1.055 with the Morris term and Adami velocities).
    assert!(r.error < 0.02, "relative L2 error {}", r.error);
    assert!(
        (r.other - 1.0).abs() < 0.005,
        "centre speed ratio {}",
        r.other
    );
}

#[test]
fn poiseuille_flow_converges_with_resolution() {
    // d/20 against d/10: the error must fall (measured 0.0173 → 0.0042, second order).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let coarse = sph_ecs::validate::analytic::poiseuille(root, 10).unwrap();
    let r = sph_ecs::validate::analytic::poiseuille(root, 20).unwrap();
    eprintln!(
        "Poiseuille at d/20: relative L2 error {:.4}, centre speed {:.4} of exact",
        r.error, r.other
    );
    // Measured 0.0042 and 1.0006 (0.055 and 1.052 before).
    assert!(r.error < 0.005, "relative L2 error {}", r.error);
    assert!(
        r.error < 0.5 * coarse.error,
        "{} at d/20, {} at d/10",
        r.error,
        coarse.error
    );
    assert!(
        (r.other - 1.0).abs() < 0.002,
        "centre speed ratio {}",
        r.other
    );
}

#[test]
fn taylor_green_runs_periodically_and_loses_energy() {
    // What must hold whatever the accuracy: finite, inside the box, no particle lost, energy
    // lost (being weakly compressible, it may rise by a few percent while it rings).
    let scene = load("taylor_green.ron", &["end=Seconds(0.2)", "snapshots=[]"]);
    let mut sim = Simulation::new(&scene);
    let ek = |sim: &mut Simulation| -> f64 {
        let mut q = sim.world.query::<(&Kind, &Velocity, &Mass)>();
        q.iter(&sim.world)
            .filter(|r| *r.0 == Kind::Fluid)
            .map(|(_, v, m)| 0.5 * m.0 * v.0.length_squared())
            .sum()
    };
    let e0 = ek(&mut sim);
    for _ in 0..scene.step_count() {
        sim.step().unwrap();
    }
    let e1 = ek(&mut sim);
    assert!(e1.is_finite() && e1 < e0, "kinetic energy {e0} → {e1}");
    let mut q = sim.world.query::<(&Kind, &Position)>();
    let inside = q
        .iter(&sim.world)
        .filter(|(_, x)| x.0.cmpge(DVec2::ZERO).all() && x.0.cmplt(DVec2::ONE).all())
        .count();
    assert_eq!(inside, 2500, "every particle wrapped into the unit box");
    let plan = sim.plan();
    assert!(
        plan.contains("runs     add_periodic_images") && plan.contains("runs     wrap_positions"),
        "{plan}"
    );
}

#[test]
fn taylor_green_with_shifting_decays_at_the_exact_rate() {
    // The scene at 25² (h = 1.6 l0, normalised Morris, shifting): KE error 0.034 at t = 1 s in
    // docs/VALIDATION.md; at h = 1.3 without shifting 0.98 and a rate error of 2.1 (the lattice
    // disorders and the vortex collapses).
    let r = sph_ecs::validate::analytic::taylor_green(Path::new(env!("CARGO_MANIFEST_DIR")), 25)
        .unwrap();
    let (rate, rate_error) = r.decay_rate.unwrap();
    eprintln!(
        "Taylor–Green 25²: KE error {:.4}, rate {rate:.4} 1/s (error {rate_error:.4}), max-speed error {:.4}",
        r.other, r.error
    );
    assert!(rate_error < 0.1, "decay rate {rate} 1/s");
    assert!(r.other < 0.15, "kinetic-energy error {}", r.other);
}

#[test]
fn images_are_not_health_checked_and_adami_walls_respect_the_background_pressure() {
    // Review findings: images' one-sided accelerations once stopped a healthy run, and the Adami
    // wall density was inverted with the background pressure in it (wall ρ 1346 kg/m³).
    let tg = load(
        "taylor_green.ron",
        &[
            "background_pressure=2e5",
            "end=Seconds(0.01)",
            "snapshots=[]",
        ],
    );
    let mut sim = Simulation::new(&tg);
    for _ in 0..tg.step_count() {
        sim.step().expect("a healthy periodic run");
    }
    let s = TinyWorld::scene(&[
        "gravity=0.0",
        "sound_speed=Fixed(10.0)",
        "boundary=Adami(3)",
        "ceiling=true",
        "free_surface=Off",
        "background_pressure=1e5",
        "tank=(length: 0.1, height: 0.1)",
        "column=(width: 0.1, height: 0.1)",
        "h_ratio=1.3",
        "kernel=WendlandC2",
        "time_step=2e-4",
    ]);
    let mut sim = TinyWorld::from_scene(&s).into_simulation();
    for _ in 0..5 {
        sim.step()
            .expect("water at rest in a closed box stays healthy");
    }
    let mut q = sim.world.query::<(&Kind, &Density)>();
    for (k, rho) in q.iter(&sim.world) {
        // Walls were 346 kg/m³ off before the fix; the fluid rings by about 0.1 % at the walls.
        let band = if *k == Kind::Wall { 1.0 } else { 5.0 };
        assert!((rho.0 - 1000.0).abs() < band, "{k:?} density {}", rho.0);
    }
}

/// The periodic images are kept while the lists hold (they are added anew at each rebuild
/// only): the flow agrees to rounding with the cells mode, which drops and adds them every step.
#[test]
fn periodic_images_kept_between_rebuilds_give_the_same_flow() {
    use sph_ecs::numerics::solver_arrays::{NeighbourMode, SolverArrays};
    // Taylor–Green with δ+ shifting (which reads the images before the stages), and the
    // Poiseuille case with its no-slip walls and their images.
    let cases = [
        ("taylor_green.ron", vec!["spacing=0.05", "snapshots=[]"]),
        ("poiseuille.ron", vec!["spacing=1e-4", "snapshots=[]"]),
    ];
    for (file, sets) in cases {
        let scene = load(file, &sets);
        let run = |mode: NeighbourMode| {
            let mut sim = Simulation::new(&scene);
            sim.world.resource_mut::<SolverArrays>().mode = mode;
            for _ in 0..60 {
                sim.step().unwrap();
            }
            let rebuilds = sim.world.resource::<SolverArrays>().lists.rebuilds;
            (sim.snapshot(), rebuilds)
        };
        let (kept, rebuilds) = run(NeighbourMode::default());
        let (cells, _) = run(NeighbourMode::Cells);
        // Two sorts per rebuild at most (the first step sorts before and after the images).
        assert!(
            rebuilds < 60,
            "{file}: {rebuilds} sorts in 60 steps: the images were not kept"
        );
        assert_eq!(kept.len(), cells.len());
        let (mut moved, l0) = (0.0f64, scene.spacing);
        for i in 0..kept.len() {
            let dx = kept.position[i] - cells.position[i];
            // Positions are wrapped into the box; a particle on an edge may sit a period apart.
            let dx = DVec2::new(
                dx.x - (dx.x / scene.tank.length).round() * scene.tank.length,
                dx.y - (dx.y / scene.tank.height).round() * scene.tank.height,
            );
            assert!(dx.length() < 1e-9 * l0, "{file}: particle {i} {dx:?} apart");
            let du = (kept.velocity[i] - cells.velocity[i]).length();
            assert!(
                du < 1e-9 * (1.0 + cells.velocity[i].length()),
                "{file}: particle {i} du {du}"
            );
            moved = moved.max(kept.velocity[i].length());
        }
        assert!(moved > 0.0, "{file}: the flow started");
    }
}
