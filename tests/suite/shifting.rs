//! Particle shifting and the geometric free-surface detection on tiny worlds.

use glam::DVec2;
use sph_ecs::ecs::components::{Kind, Position};
use sph_ecs::numerics::kernels::WendlandC2;
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::systems::periodic::add_periodic_images;
use sph_ecs::systems::shifting::shift_particles;
use sph_ecs::systems::surface_geometry::{SurfaceGeometry, detect_surface_geometry};
use sph_ecs::testing::TinyWorld;

/// A 0.2 m doubly periodic box filled with a 20 × 20 lattice at rest, shifting on.
fn periodic_world(extra: &[&str]) -> TinyWorld {
    let mut sets = vec!["shifting=DeltaPlus((coefficient: Some(0.5)))"];
    sets.extend_from_slice(extra);
    TinyWorld::from_scene(&TinyWorld::periodic_box_scene(&sets))
}

/// A 12 × 8 block (l0 = 5 mm) in a tank with ghost-row walls (on its floor against its left
/// wall) or without walls (free all round), surface detection and shifting on.
fn block_world(walls: bool) -> TinyWorld {
    let boundary = if walls {
        "boundary=GhostRows(4)"
    } else {
        "boundary=NoWalls"
    };
    TinyWorld::from_scene(&TinyWorld::scene(&[
        "spacing=0.005",
        "time_step=5e-5",
        "column=(width: 0.06, height: 0.04)",
        "h_ratio=1.3",
        "kernel=WendlandC2",
        boundary,
        "surface_detection=Geometric",
        "shifting=DeltaPlus((coefficient: Some(0.5)))",
    ]))
}

/// Positions of the real particles by slot.
fn positions(w: &TinyWorld) -> Vec<DVec2> {
    w.world.resource::<SolverArrays>().pos.clone()
}

#[test]
fn the_shift_vanishes_on_a_perfect_periodic_lattice() {
    let mut w = periodic_world(&[]);
    w.gather();
    w.run(add_periodic_images);
    let before = positions(&w);
    w.run(shift_particles::<WendlandC2>);
    let after = positions(&w);
    let worst = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    // Σ ∇W over a symmetric stencil cancels up to rounding.
    assert!(worst < 1e-12 * 0.01, "largest shift {worst} m");
}

#[test]
fn a_displaced_particle_is_shifted_back_towards_its_lattice_site() {
    let mut w = periodic_world(&[]);
    let site = DVec2::new(0.105, 0.105);
    let mut q = w.world.query::<&mut Position>();
    for mut x in q.iter_mut(&mut w.world) {
        if (x.0 - site).length() < 1e-9 {
            x.0 += DVec2::new(0.002, 0.001);
        }
    }
    w.gather();
    w.run(add_periodic_images);
    let before = positions(&w);
    let slot = before
        .iter()
        .position(|x| (*x - site - DVec2::new(0.002, 0.001)).length() < 1e-9)
        .expect("the displaced particle");
    w.run(shift_particles::<WendlandC2>);
    let after = positions(&w)[slot];
    assert!(
        (after - site).length() < (before[slot] - site).length() - 1e-5,
        "moved from {:?} to {:?}, site {site:?}",
        before[slot],
        after
    );
}

#[test]
fn the_geometric_detection_marks_the_top_row_of_a_block_and_not_its_interior() {
    let mut w = block_world(false);
    w.gather();
    w.run(detect_surface_geometry::<WendlandC2>);
    let a = w.world.resource::<SolverArrays>();
    let g = w.world.resource::<SurfaceGeometry>();
    let (mut top, mut inner) = (0, 0);
    for i in 0..a.len() {
        if a.kind[i] != Kind::Fluid {
            continue;
        }
        let x = a.pos[i];
        if (x.y - 0.0375).abs() < 1e-9 {
            top += 1;
            assert!(
                g.surface[i],
                "top-row particle at {x:?}, λ = {}",
                g.lambda[i]
            );
            // The corners' normals are diagonal.
            let corner = x.x < 0.005 || x.x > 0.055;
            assert!(
                corner || g.normal[i].y > 0.99,
                "top normal {:?}",
                g.normal[i]
            );
        }
        // Three rows (more than the support 2.6 l0) from every edge of the block.
        if (0.015..0.045).contains(&x.x) && (0.015..0.025).contains(&x.y) {
            inner += 1;
            assert!(
                !g.surface[i],
                "interior particle at {x:?}, λ = {}",
                g.lambda[i]
            );
        }
    }
    assert_eq!((top, inner), (12, 12));
}

#[test]
fn the_normal_component_is_removed_at_a_surface_particle() {
    // Without the detection the top row is pushed out of the water; with it, only along it.
    let top_shift = |project: bool| -> (DVec2, Option<DVec2>) {
        let mut w = block_world(true);
        w.gather();
        w.run(detect_surface_geometry::<WendlandC2>);
        if !project {
            // No marks: the shift applies whole (a scene cannot ask for this; a test can).
            w.world.remove_resource::<SurfaceGeometry>();
        }
        let before = positions(&w);
        let slot = before
            .iter()
            .position(|x| (*x - DVec2::new(0.0125, 0.0375)).length() < 1e-9)
            .unwrap();
        w.run(shift_particles::<WendlandC2>);
        let n = w
            .world
            .get_resource::<SurfaceGeometry>()
            .map(|g| g.normal[slot]);
        (positions(&w)[slot] - before[slot], n)
    };
    let (free, _) = top_shift(false);
    assert!(
        free.y > 1e-6,
        "an unprojected shift pushes outwards: {free:?}"
    );
    let (dr, n) = top_shift(true);
    let n = n.unwrap();
    // Up to the rounding of positions near 0.04 m (about 1e-17 m).
    assert!(n.dot(dr).abs() < 1e-15, "δr {dr:?}, n {n:?}");
    assert!(
        dr.length() > 1e-9,
        "a shift along the surface remains: {dr:?}"
    );
}

#[test]
fn a_free_surface_without_detection_is_refused_and_the_plan_names_the_systems() {
    let path = std::path::Path::new("tiny.ron");
    let base = r#"Scene(name: "t", spacing: 0.01, viscosity: 1e-3, time_step: 1e-4,
        end: Seconds(0.01), tank: (length: 0.1, height: 0.1), column: (width: 0.04, height: 0.04),
        shifting: DeltaPlus(()))"#;
    let e = sph_ecs::scene::parse(base, path, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("surface_detection: Geometric"), "{e}");
    let plan = block_world(true).into_simulation().plan();
    assert!(
        plan.contains("runs     detect_surface_geometry<WendlandC2>"),
        "{plan}"
    );
    assert!(
        plan.contains("runs     shift_particles<WendlandC2>"),
        "{plan}"
    );
    let off = TinyWorld::from_scene(&TinyWorld::scene(&[]))
        .into_simulation()
        .plan();
    assert!(
        off.contains("skipped  shift_particles<CubicSpline>: shifting is not DeltaPlus"),
        "{off}"
    );
}
