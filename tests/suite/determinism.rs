//! Results do not depend on the thread count: pair sums are per-particle gathers in a fixed
//! order, and every reduction runs in a fixed order.

use sph_ecs::app::checkpoint::state_hash;
use sph_ecs::app::simulation::Simulation;
use sph_ecs::numerics::solver_arrays::PAR_MIN_LEN;
use sph_ecs::scene::load;
use std::path::Path;

/// The state hash after each of `checkpoints` steps of a dam break fine enough to run in parallel.
fn hashes_on(threads: usize, checkpoints: &[u64]) -> (usize, Vec<u64>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak.ron");
    let sets = ["spacing=0.002", "time_step=2e-5", "end=Tn(2.0)"].map(String::from);
    let scene = load(&path, &sets).unwrap().scene;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(&scene);
        let n = sim.info().total();
        let mut out = Vec::new();
        let mut k = 0;
        for &c in checkpoints {
            while k < c {
                sim.step().expect("healthy step");
                k += 1;
            }
            out.push(state_hash(&mut sim.world));
        }
        (n, out)
    })
}

#[test]
fn one_two_and_three_threads_give_bit_identical_states() {
    let at = [1, 50, 300];
    let (n, one) = hashes_on(1, &at);
    // Enough particles that rayon splits the loops (each half needs PAR_MIN_LEN).
    assert!(n >= 2 * PAR_MIN_LEN, "{n} particles do not exercise rayon");
    let (_, two) = hashes_on(2, &at);
    let (_, three) = hashes_on(3, &at);
    assert_eq!(one, two, "1 vs 2 threads");
    assert_eq!(one, three, "1 vs 3 threads");
    // The state does change, so equal hashes are not vacuous.
    assert_ne!(one[0], one[2]);
}

/// The state hash after `steps` steps of a 64 × 64 Taylor–Green box with shifting (and the
/// geometric detection, which finds no surface) on `threads` threads.
fn shifted_hash_on(threads: usize, steps: u64) -> (usize, u64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/taylor_green.ron");
    let sets = [
        "spacing=0.015625",
        "time_step=4e-4",
        "snapshots=[]",
        "surface_detection=Geometric",
        "shifting=DeltaPlus((velocity_correction: true))",
    ]
    .map(String::from);
    let scene = load(&path, &sets).unwrap().scene;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(&scene);
        let n = sim.info().total();
        for _ in 0..steps {
            sim.step().expect("healthy step");
        }
        (n, state_hash(&mut sim.world))
    })
}

#[test]
fn shifting_is_bit_identical_across_thread_counts() {
    let (n, one) = shifted_hash_on(1, 20);
    assert!(n >= 2 * PAR_MIN_LEN, "{n} particles do not exercise rayon");
    assert_eq!(one, shifted_hash_on(2, 20).1, "1 vs 2 threads");
    assert_eq!(one, shifted_hash_on(3, 20).1, "1 vs 3 threads");
}
