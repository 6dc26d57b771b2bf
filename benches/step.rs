//! Step throughput of the 2D dam break (cubic spline, h = 1.4 l0, artificial viscosity, δ-SPH), the ECS
//! overhead (full step against the bare stage functions on the same arrays) and the per-step fixed
//! cost of the paper's small case. Throughput is in particle-evaluations (all particles × 2 per
//! symplectic step).
//!
//! `cargo bench --bench step` runs all; `cargo bench --bench step -- ecs/40k` one case. The 640k
//! and 1M cases are too slow for criterion's sampling: `cargo run --release --bin sph-scaling`
//! measures them (see docs/PERFORMANCE.md).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::time::{Duration, Instant};

use sph_ecs::app::simulation::Simulation;
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::perf::{bare_step, dam_break_scene, paper_scene, shuffle_fluid_storage};

/// Steps run before timing, so the flow has started and the arrays are warm.
const WARMUP_STEPS: usize = 10;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

fn warmed(per_side: u32, shuffled: bool) -> Simulation {
    let mut sim = Simulation::new(&dam_break_scene(per_side));
    if shuffled {
        shuffle_fluid_storage(&mut sim, 7);
    }
    for _ in 0..WARMUP_STEPS {
        sim.step().expect("healthy warm-up");
    }
    sim
}

/// Times `iters` calls of `step` inside the pool, so rayon runs from a worker as in the CLI.
fn timed(pool: &rayon::ThreadPool, iters: u64, mut step: impl FnMut() + Send) -> Duration {
    pool.install(|| {
        let t = Instant::now();
        for _ in 0..iters {
            step();
        }
        t.elapsed()
    })
}

fn throughput(c: &mut Criterion) {
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let pool = pool(threads);
    let mut g = c.benchmark_group("step");
    g.sample_size(10).warm_up_time(Duration::from_secs(1));
    for (label, per_side) in [("10k", 100), ("40k", 200), ("160k", 400)] {
        let mut sim = warmed(per_side, false);
        let evals = 2 * sim.info().total() as u64;
        g.throughput(Throughput::Elements(evals));
        g.measurement_time(Duration::from_secs(if per_side >= 400 { 20 } else { 6 }));
        g.bench_function(BenchmarkId::new("ecs", label), |b| {
            b.iter_custom(|n| {
                let start = || warmed(per_side, false);
                timed_from_start(&pool, n, BIG_RESET_EVERY, start, |sim| {
                    sim.step().expect("healthy step");
                })
            })
        });
        // The same arrays, stepped by the bare stage functions: no gather, writeback, schedule.
        let params = sim.params().clone();
        let arrays = std::mem::take(&mut *sim.world.resource_mut::<SolverArrays>());
        g.bench_function(BenchmarkId::new("bare", label), |b| {
            b.iter_custom(|n| {
                let start = || arrays.clone();
                timed_from_start(&pool, n, BIG_RESET_EVERY, start, |a| bare_step(a, &params))
            })
        });
    }
    // Storage no longer in spatial order, as after mixing: the gather and scatter go random.
    let sim = warmed(200, true);
    g.throughput(Throughput::Elements(2 * sim.info().total() as u64));
    g.measurement_time(Duration::from_secs(6));
    g.bench_function(BenchmarkId::new("ecs-shuffled", "40k"), |b| {
        b.iter_custom(|n| {
            let start = || warmed(200, true);
            timed_from_start(&pool, n, BIG_RESET_EVERY, start, |sim| {
                sim.step().expect("healthy step");
            })
        })
    });
    g.finish();
}

/// Steps of the paper's case timed from one start: criterion asks for tens of thousands of
/// steps, far past the run's end (tn = 2), and the bare stage functions have no health checks.
const PAPER_RESET_EVERY: u64 = 2000;

/// The same for the throughput cases (10k fluid: 400 steps ≈ 0.01 s of flow): unreset, the bare
/// 10k case ran into the far wall and a splash left the grid.
const BIG_RESET_EVERY: u64 = 400;

/// Times `n` steps in runs of at most `every`, each from a fresh `start()` (untimed).
fn timed_from_start<S: Send>(
    pool: &rayon::ThreadPool,
    n: u64,
    every: u64,
    mut start: impl FnMut() -> S,
    mut step: impl FnMut(&mut S) + Send,
) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = n;
    while left > 0 {
        let k = left.min(every);
        let mut state = start();
        total += timed(pool, k, || step(&mut state));
        left -= k;
    }
    total
}

/// The paper's 1545-particle case: the per-step cost where fixed overheads dominate.
fn small(c: &mut Criterion) {
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let pool = pool(threads);
    let mut g = c.benchmark_group("paper");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    let sim = Simulation::new(&paper_scene());
    g.throughput(Throughput::Elements(2 * sim.info().total() as u64));
    g.bench_function("ecs-step", |b| {
        b.iter_custom(|n| {
            // After one step, like the bare case: the first step sorts and builds the lists.
            let start = || {
                let mut sim = Simulation::new(&paper_scene());
                sim.step().expect("healthy step");
                sim
            };
            timed_from_start(&pool, n, PAPER_RESET_EVERY, start, |sim| {
                sim.step().expect("healthy step");
            })
        })
    });
    // The bare step starts from the gathered arrays of the first step.
    let mut first = Simulation::new(&paper_scene());
    first.step().expect("healthy step");
    let params = first.params().clone();
    let arrays = std::mem::take(&mut *first.world.resource_mut::<SolverArrays>());
    g.bench_function("bare-step", |b| {
        b.iter_custom(|n| {
            let start = || arrays.clone();
            timed_from_start(&pool, n, PAPER_RESET_EVERY, start, |a| {
                bare_step(a, &params)
            })
        })
    });
    g.finish();
}

criterion_group!(benches, throughput, small);
criterion_main!(benches);
