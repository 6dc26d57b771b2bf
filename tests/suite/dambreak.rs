//! A short dam break through the real schedule: finite, mass exact, front moving right.

use sph_ecs::app::simulation::Simulation;
use sph_ecs::ecs::components::*;
use sph_ecs::output::diagnostics::sample;
use std::path::Path;

#[test]
fn short_paper_dam_break_stays_finite_and_the_front_advances() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak.ron");
    let loaded = sph_ecs::scene::load(&path, &["end=Tn(0.5)".to_string()]).unwrap();
    let scene = &loaded.scene;
    let mut sim = Simulation::new(scene);
    let info = sim.info();
    assert_eq!((info.fluid, info.wall, info.ghost), (400, 221, 924));
    let mass_of = |sim: &mut Simulation| -> f64 {
        let mut q = sim.world.query::<(&Kind, &Mass)>();
        q.iter(&sim.world)
            .filter(|(k, _)| **k == Kind::Fluid)
            .map(|(_, m)| m.0)
            .sum()
    };
    let m0 = mass_of(&mut sim);
    let s0 = sample(
        &sim.snapshot(),
        scene.spacing,
        scene.start_cell(),
        scene.gravity,
    );
    assert!((s0.front - 0.1).abs() < 1e-12, "initial front {}", s0.front);
    let steps = scene.step_count();
    assert!(steps >= 1000, "{steps}");
    for _ in 0..steps {
        sim.step().expect("healthy step");
    }
    let snap = sim.snapshot();
    for i in 0..snap.len() {
        assert!(
            snap.position[i].is_finite()
                && snap.velocity[i].is_finite()
                && snap.density[i].is_finite()
        );
        if snap.kind[i] != Kind::Fluid {
            assert_eq!(
                snap.velocity[i],
                glam::DVec2::ZERO,
                "walls and ghosts never move"
            );
        }
    }
    assert_eq!(mass_of(&mut sim), m0, "mass is exact");
    let s1 = sample(&snap, scene.spacing, scene.start_cell(), scene.gravity);
    assert!(
        s1.front > 1.1 * s0.front,
        "by tn = 0.5 the front passes Z = 1.1: moved from {} to {}",
        s0.front,
        s1.front
    );
    assert!(s1.column_height < s0.column_height, "the column falls");
    assert!(s1.e_kin > 0.0 && s1.e_pot < s0.e_pot);
    // Mechanical energy does not grow (the scheme dissipates, it must not create energy).
    assert!(
        s1.e_kin + s1.e_pot <= s0.e_kin + s0.e_pot,
        "{} > {}",
        s1.e_kin + s1.e_pot,
        s0.e_kin + s0.e_pot
    );
    assert!(
        s1.rho_max < 1100.0 && s1.rho_min > 500.0,
        "density {}..{}",
        s1.rho_min,
        s1.rho_max
    );
}
