//! Step throughput of the 2D dam break (cubic spline, h = 1.4 l0, laminar viscosity), the ECS
//! overhead (full step against the bare stage functions on the same arrays) and the per-step fixed
//! cost of the paper's small case. Throughput is in particle-evaluations (all particles × 2 per
//! symplectic step).
//!
//! `cargo bench --bench step` runs all; `cargo bench --bench step -- ecs/40k` one case. The 640k
//! and 1M cases are too slow for criterion's sampling: `cargo run --release --bin sph-scaling`
//! measures them (see docs/PERFORMANCE.md).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::time::{Duration, Instant};

use sph_ecs::perf::{bare_step, dam_break_scene, paper_scene, shuffle_fluid_storage};
use sph_ecs::simulation::Simulation;
use sph_ecs::solver_arrays::SolverArrays;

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
                timed(&pool, n, || {
                    sim.step().expect("healthy step");
                })
            })
        });
        // The same arrays, stepped by the bare stage functions: no gather, writeback, schedule.
        let params = sim.params().clone();
        let mut arrays = std::mem::take(&mut *sim.world.resource_mut::<SolverArrays>());
        g.bench_function(BenchmarkId::new("bare", label), |b| {
            b.iter_custom(|n| timed(&pool, n, || bare_step(&mut arrays, &params)))
        });
    }
    // Storage no longer in spatial order, as after mixing: the gather and scatter go random.
    let mut sim = warmed(200, true);
    g.throughput(Throughput::Elements(2 * sim.info().total() as u64));
    g.measurement_time(Duration::from_secs(6));
    g.bench_function(BenchmarkId::new("ecs-shuffled", "40k"), |b| {
        b.iter_custom(|n| {
            timed(&pool, n, || {
                sim.step().expect("healthy step");
            })
        })
    });
    g.finish();
}

/// The paper's 1545-particle case: the per-step cost where fixed overheads dominate.
fn small(c: &mut Criterion) {
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let pool = pool(threads);
    let mut g = c.benchmark_group("paper");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    let mut sim = Simulation::new(&paper_scene());
    g.throughput(Throughput::Elements(2 * sim.info().total() as u64));
    g.bench_function("ecs-step", |b| {
        b.iter_custom(|n| {
            timed(&pool, n, || {
                sim.step().expect("healthy step");
            })
        })
    });
    let params = sim.params().clone();
    let mut arrays = std::mem::take(&mut *sim.world.resource_mut::<SolverArrays>());
    g.bench_function("bare-step", |b| {
        b.iter_custom(|n| timed(&pool, n, || bare_step(&mut arrays, &params)))
    });
    g.finish();
}

criterion_group!(benches, throughput, small);
criterion_main!(benches);
