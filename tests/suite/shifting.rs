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

#[test]
fn each_pair_once_gives_the_row_by_row_shift_at_walls_ghosts_and_a_surface() {
    use bevy_ecs::entity::Entity;
    use sph_ecs::ecs::components::Velocity;
    use sph_ecs::numerics::solver_arrays::NeighbourMode;
    // A 24 × 8 block on its ghost-row floor (over 512 slots, so the blocks run in parallel),
    // jostled and stirred, so every sum is uneven; with the lists the shift visits each pair
    // once, in cells mode row by row. Returns (entity, δr, δu) of each slot, the surface count
    // and whether the lists were used.
    let shifted = |mode: NeighbourMode| {
        let mut w = TinyWorld::from_scene(&TinyWorld::scene(&[
            "spacing=0.005",
            "time_step=5e-5",
            "tank=(length: 0.15, height: 0.08)",
            "column=(width: 0.12, height: 0.04)",
            "h_ratio=1.3",
            "kernel=WendlandC2",
            "boundary=GhostRows(4)",
            "surface_detection=Geometric",
            "shifting=DeltaPlus((coefficient: Some(0.5), velocity_correction: true))",
        ]));
        let mut q = w.world.query::<(&Kind, &mut Position, &mut Velocity)>();
        for (k, (kind, mut x, mut u)) in q.iter_mut(&mut w.world).enumerate() {
            if *kind == Kind::Fluid {
                let s = (k as f64 * 0.7548776662).fract() - 0.5;
                let t = (k as f64 * 0.5698402910).fract() - 0.5;
                x.0 += DVec2::new(s, t) * 4e-4;
                u.0 = DVec2::new(t, -s) * 0.2;
            }
        }
        w.world.resource_mut::<SolverArrays>().mode = mode;
        w.gather();
        w.run(detect_surface_geometry::<WendlandC2>);
        let surface = w.world.resource::<SurfaceGeometry>().surface.iter();
        let surface = surface.filter(|s| **s).count();
        let a = w.world.resource::<SolverArrays>();
        assert!(a.len() > 512, "{} slots", a.len());
        let listed = a.half_pair_span(0.0065 * 2.0).is_some();
        let before: Vec<(Entity, DVec2, DVec2)> = (0..a.len())
            .map(|i| (a.entity[i], a.pos[i], a.vel[i]))
            .collect();
        w.run(shift_particles::<WendlandC2>);
        let a = w.world.resource::<SolverArrays>();
        let mut moves: Vec<(Entity, DVec2, DVec2)> = before
            .iter()
            .enumerate()
            .map(|(i, (e, x, u))| (*e, a.pos[i] - *x, a.vel[i] - *u))
            .collect();
        moves.sort_by_key(|m| m.0);
        (moves, surface, listed)
    };
    let (once, surface, listed) = shifted(NeighbourMode::default());
    let (rows, _, cells_listed) = shifted(NeighbourMode::Cells);
    assert!(listed && !cells_listed, "the two modes took the same path");
    assert!(surface > 20, "only {surface} surface particles");
    assert_eq!(once.len(), rows.len());
    let largest = rows.iter().map(|m| m.1.length()).fold(0.0, f64::max);
    let largest_du = rows.iter().map(|m| m.2.length()).fold(0.0, f64::max);
    assert!(
        largest > 1e-6 && largest_du > 1e-6,
        "too small to compare: {largest} m, {largest_du} m/s"
    );
    // Most shifts below the limit (0.05 h), so their length is compared, not the limit's.
    let limit = 0.05 * 1.3 * 0.005;
    let moved = rows.iter().filter(|m| m.1.length() > 0.0).count();
    let free = rows
        .iter()
        .filter(|m| (1e-300..0.99 * limit).contains(&m.1.length()));
    let free = free.count();
    assert!(
        moved >= 192 && 2 * free > moved,
        "{free} of {moved} shifts below the limit"
    );
    for (a, b) in once.iter().zip(&rows) {
        assert_eq!(a.0, b.0);
        let (dr, du) = ((a.1 - b.1).length(), (a.2 - b.2).length());
        assert!(
            dr <= 1e-12 * largest,
            "{:?}: shift {:?} against {:?}",
            a.0,
            a.1,
            b.1
        );
        assert!(
            du <= 1e-12 * largest_du,
            "{:?}: δu {:?} against {:?}",
            a.0,
            a.2,
            b.2
        );
    }
}
