//! The neighbour lists against brute force and against the plain cell search, reuse across steps,
//! spawning mid-run, and bit-identical results on one and two threads.

use glam::DVec2;
use sph_ecs::app::simulation::Simulation;
use sph_ecs::ecs::components::*;
use sph_ecs::numerics::cell_grid::GridError;
use sph_ecs::numerics::solver_arrays::{NeighbourMode, SolverArrays};
use sph_ecs::perf::dam_break_scene;

fn sim_with(mode: NeighbourMode) -> Simulation {
    let mut sim = Simulation::new(&dam_break_scene(24));
    sim.world.resource_mut::<SolverArrays>().mode = mode;
    sim
}

/// Every particle's neighbours, in call order, against a brute-force search of all slots.
fn assert_neighbours_exact(a: &SolverArrays, radius: f64) {
    for i in 0..a.len() {
        let mut got = Vec::new();
        a.for_each_neighbour(i, radius, |b, rab, r| {
            assert_eq!(rab, a.pos[i] - a.pos[b]);
            assert_eq!(r, rab.length());
            got.push(b);
        });
        let brute: Vec<usize> = (0..a.len())
            .filter(|&b| (a.pos[i] - a.pos[b]).length_squared() < radius * radius)
            .collect();
        assert_eq!(got, brute, "slot {i} ({:?})", a.kind[i]);
    }
}

#[test]
fn lists_find_exactly_the_neighbours_while_reused() {
    let mut sim = sim_with(NeighbourMode::Lists { skin: 0.15 });
    let support = sim.params().support();
    for _ in 0..40 {
        sim.step().unwrap();
    }
    let a = sim.world.resource::<SolverArrays>();
    assert!(a.lists.reuses > a.lists.rebuilds, "{:?}", a.lists);
    assert_neighbours_exact(a, support);
    // A smaller radius (another kernel's support) is answered from the same lists.
    assert_neighbours_exact(a, 0.7 * support);
}

#[test]
fn moved_particles_within_half_the_skin_keep_exact_neighbours() {
    let mut sim = sim_with(NeighbourMode::Lists { skin: 0.2 });
    let support = sim.params().support();
    sim.step().unwrap();
    let mut a = std::mem::take(&mut *sim.world.resource_mut::<SolverArrays>());
    a.refresh_neighbours(support, 0.0, true).unwrap();
    // Move every fluid particle by just under half the skin in a pseudo-random direction.
    let d = 0.5 * 0.2 * support * 0.99;
    for i in 0..a.len() {
        if a.kind[i] == Kind::Fluid {
            let t = i as f64 * 2.399963;
            a.pos[i] += DVec2::new(t.cos(), t.sin()) * d;
        }
    }
    a.vel.iter_mut().for_each(|v| *v = DVec2::ZERO);
    assert_eq!(a.refresh_neighbours(support, 0.0, false), Ok(false));
    assert_neighbours_exact(&a, support);
    // One step further and the lists must be rebuilt.
    for i in 0..a.len() {
        if a.kind[i] == Kind::Fluid {
            a.pos[i].x += 0.02 * support;
        }
    }
    assert_eq!(a.refresh_neighbours(support, 0.0, false), Ok(true));
    assert_neighbours_exact(&a, support);
}

#[test]
fn lists_and_cells_give_the_same_flow() {
    let mut lists = sim_with(NeighbourMode::Lists { skin: 0.15 });
    let mut cells = sim_with(NeighbourMode::Cells);
    for _ in 0..30 {
        lists.step().unwrap();
        cells.step().unwrap();
    }
    let (sl, sc) = (lists.snapshot(), cells.snapshot());
    assert_eq!(sl.len(), sc.len());
    let mut moved = 0.0f64;
    for i in 0..sl.len() {
        // Only the order of the sums differs, so the flows agree to rounding.
        assert!(
            (sl.position[i] - sc.position[i]).length() < 1e-12,
            "particle {i}: {:?} vs {:?}",
            sl.position[i],
            sc.position[i]
        );
        assert!((sl.density[i] - sc.density[i]).abs() < 1e-8);
        moved = moved.max(sl.velocity[i].length());
    }
    assert!(moved > 0.0, "the flow started");
}

#[test]
fn one_and_two_threads_are_bit_identical() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            // Large enough that the pair loops and the list build split across threads.
            let mut sim = Simulation::new(&dam_break_scene(70));
            for _ in 0..8 {
                sim.step().unwrap();
            }
            sim.snapshot()
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.position, b.position);
    assert_eq!(a.velocity, b.velocity);
    assert_eq!(a.density, b.density);
    assert_eq!(a.pressure, b.pressure);
}

#[test]
fn a_particle_spawned_mid_run_joins_the_arrays_and_moves() {
    let mut sim = sim_with(NeighbourMode::default());
    for _ in 0..3 {
        sim.step().unwrap();
    }
    let n = sim.world.resource::<SolverArrays>().len();
    let e = sim
        .world
        .spawn((Kind::Fluid, Position(DVec2::new(0.3, 0.2)), Mass(1e-3)))
        .id();
    sim.step().unwrap();
    let a = sim.world.resource::<SolverArrays>();
    assert_eq!(a.len(), n + 1);
    let slot = a.slot_of[e.index_u32() as usize] as usize;
    assert_eq!(a.entity[slot], e);
    // In free fall for one step: it moved down.
    assert!(sim.world.get::<Position>(e).unwrap().0.y < 0.2);
    sim.world.despawn(e);
    sim.step().unwrap();
    assert_eq!(sim.world.resource::<SolverArrays>().len(), n);
}

#[test]
fn a_skin_too_small_for_one_step_s_moves_stops_the_run_with_the_reason() {
    // The largest shifting allowance a scene may set, 0.1 h, in a skin of 0.02 of the 2h
    // support (half skin 0.02 h): lists built at the step's start could miss pairs within it.
    let mut sim = sim_with(NeighbourMode::Lists { skin: 0.02 });
    let h = sim.params().h;
    sim.world.resource_mut::<SolverArrays>().move_allowance = 0.1 * h;
    let err = sim.step().unwrap_err().to_string();
    assert!(err.contains("half skin"), "{err}");
    // The same arrays refuse a forced rebuild directly, and accept it without the allowance.
    let mut a = std::mem::take(&mut *sim.world.resource_mut::<SolverArrays>());
    let (support, dt) = (sim.params().support(), sim.params().dt);
    assert!(matches!(
        a.refresh_neighbours(support, dt, true),
        Err(GridError::SkinTooSmall { .. })
    ));
    a.move_allowance = 0.0;
    assert_eq!(a.refresh_neighbours(support, dt, true), Ok(true));
    // The default skin (half skin 0.15 h) holds the allowance: the run goes on.
    let mut sim = sim_with(NeighbourMode::default());
    sim.world.resource_mut::<SolverArrays>().move_allowance = 0.1 * h;
    for _ in 0..3 {
        sim.step().unwrap();
    }
}
