//! Support for the benchmarks and the scaling table: the benchmark dam breaks, the bare stage
//! sequence without the ECS around it, a storage shuffle that imitates a mixed flow, peak RSS.
//!
//! Kept in the library so `benches/step.rs` and `src/bin/sph-scaling.rs` measure exactly the same
//! cases.

pub mod yardstick;

use glam::DVec2;
use std::path::Path;

use crate::app::simulation::Simulation;
use crate::ecs::components::*;
use crate::ecs::resources::{SimParams, Stage};
use crate::numerics::diffusion::{DiffusionTerm as _, Fourtakas, NoDiffusion};
use crate::numerics::kernels::CubicSpline;
use crate::numerics::solver_arrays::SolverArrays;
use crate::numerics::viscosity::{Artificial, PaperLaminar, ViscousTerm as _};
use crate::scene::{self, Scene};
use crate::systems::{density, free_surface, ghosts, integrate, interactions, momentum};

/// h/l0 of the benchmark cases (the h = 1.4 l0).
pub const BENCH_H_RATIO: f64 = 1.4;

/// The paper's dam break (scenes/dambreak.ron), compiled in so benches run from any folder.
pub const PAPER_SCENE: &str = include_str!("../../scenes/dambreak.ron");

/// The modern preset's dam break (scenes/dambreak_modern.ron), compiled in.
pub const MODERN_SCENE: &str = include_str!("../../scenes/dambreak_modern.ron");

/// The paper's dam break at its own resolution (about 1545 particles), no snapshots.
pub fn paper_scene() -> Scene {
    scene::parse(PAPER_SCENE, Path::new("scenes/dambreak.ron"), &[])
        .expect("the paper scene is valid")
}

/// The paper's dam break with `per_side` × `per_side` fluid particles, cubic spline at
/// h = 1.4 l0, artificial viscosity α = 0.02 and Fourtakas δ-SPH δ = 0.1 (the physics),
/// Δt at 0.96 of the CFL bound 0.25 h/C, no snapshots.
pub fn dam_break_scene(per_side: u32) -> Scene {
    let l0 = 0.1 / per_side as f64;
    let c = (200.0f64 * 9.81 * 0.1).sqrt();
    let dt = 0.96 * 0.25 * BENCH_H_RATIO * l0 / c;
    let sets = [
        format!("spacing={l0:e}"),
        format!("h_ratio={BENCH_H_RATIO}"),
        format!("time_step={dt:e}"),
        "end=Seconds(1.0)".to_string(),
        "snapshots=[]".to_string(),
        "gauges=[]".to_string(),
        "viscous_model=Artificial(0.02)".to_string(),
        "density_diffusion=Fourtakas(0.1)".to_string(),
    ];
    scene::parse(PAPER_SCENE, Path::new("scenes/dambreak.ron"), &sets)
        .expect("the benchmark scene is valid")
}

/// The modern preset's dam break (scenes/dambreak_modern.ron: Wendland C2 at h = 1.3 l0, Fourtakas
/// δ-SPH, artificial viscosity, dynamic walls) with `per_side` × `per_side` fluid particles, Δt at
/// 0.96 of its CFL bound, no snapshots.
pub fn modern_dam_break_scene(per_side: u32) -> Scene {
    let l0 = 0.1 / per_side as f64;
    let c = (100.0f64 * 9.81 * 0.1).sqrt();
    let dt = 0.96 * 0.2 * 1.3 * l0 / c;
    let sets = [
        format!("spacing={l0:e}"),
        format!("time_step={dt:e}"),
        "end=Seconds(1.0)".to_string(),
        "snapshots=[]".to_string(),
        "gauges=[]".to_string(),
        "reference_data=None".to_string(),
    ];
    scene::parse(MODERN_SCENE, Path::new("scenes/dambreak_modern.ron"), &sets)
        .expect("the modern benchmark scene is valid")
}

/// Fluid particles per side of the column for about `fluid` fluid particles.
pub fn per_side_for(fluid: u64) -> u32 {
    (fluid as f64).sqrt().round().max(2.0) as u32
}

/// Permutes the state of the fluid entities among themselves with a fixed seed, so storage order
/// no longer follows space, as after a flow has mixed (the solver sees the same particles).
pub fn shuffle_fluid_storage(sim: &mut Simulation, seed: u64) {
    let world = &mut sim.world;
    let mut q = world.query::<(
        &Kind,
        &mut Position,
        &mut Velocity,
        &mut Density,
        &mut Pressure,
    )>();
    let mut state: Vec<(DVec2, DVec2, f64, f64)> = q
        .iter(world)
        .filter(|r| *r.0 == Kind::Fluid)
        .map(|r| (r.1.0, r.2.0, r.3.0, r.4.0))
        .collect();
    // Fisher–Yates with a small LCG: deterministic, no dependency.
    let mut s = seed;
    for i in (1..state.len()).rev() {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let j = ((s >> 33) % (i as u64 + 1)) as usize;
        state.swap(i, j);
    }
    let mut it = state.into_iter();
    for (k, mut x, mut v, mut rho, mut p) in q.iter_mut(world) {
        if *k == Kind::Fluid {
            let (x1, v1, r1, p1) = it.next().expect("same count");
            x.0 = x1;
            v.0 = v1;
            rho.0 = r1;
            p.0 = p1;
        }
    }
}

/// The separate density and momentum loops the scene's parameters call for (δ-SPH when δ > 0,
/// artificial viscosity when α > 0): the reference the one-pass interactions are compared with.
fn separate_loops(a: &mut SolverArrays, params: &SimParams) {
    match (params.delta > 0.0, params.alpha > 0.0) {
        (true, true) => {
            density::density_stage::<CubicSpline, Fourtakas>(a, params);
            momentum::momentum_stage::<CubicSpline, Artificial>(a, params);
        }
        (true, false) => {
            density::density_stage::<CubicSpline, Fourtakas>(a, params);
            momentum::momentum_stage::<CubicSpline, PaperLaminar>(a, params);
        }
        (false, true) => {
            density::density_stage::<CubicSpline, NoDiffusion>(a, params);
            momentum::momentum_stage::<CubicSpline, Artificial>(a, params);
        }
        (false, false) => {
            density::density_stage::<CubicSpline, NoDiffusion>(a, params);
            momentum::momentum_stage::<CubicSpline, PaperLaminar>(a, params);
        }
    }
}

/// The one-pass interactions the scene's parameters call for, as the schedule runs them.
fn interactions_of(a: &mut SolverArrays, params: &SimParams) {
    use interactions::interactions_stage as pass;
    let (d, v) = (Fourtakas::new(params), PaperLaminar::new(params));
    let art = Artificial::new(params);
    match (params.delta > 0.0, params.alpha > 0.0) {
        (true, true) => pass::<CubicSpline, _>(a, params, &((d, art), ())),
        (true, false) => pass::<CubicSpline, _>(a, params, &((d, v), ())),
        (false, true) => pass::<CubicSpline, _>(a, params, &(((), art), ())),
        (false, false) => pass::<CubicSpline, _>(a, params, &(((), v), ())),
    }
}

/// One symplectic step of the benchmark physics (cubic spline, the scene's viscosity and δ-SPH,
/// ghosts, free surface) as plain calls of the stage functions on the arrays: what the schedule
/// runs, without the schedule, the gather or the writeback. The neighbour structure is refreshed
/// on the arrays.
pub fn bare_step(arrays: &mut SolverArrays, params: &SimParams) {
    arrays
        .refresh_neighbours(params.support(), params.dt, false)
        .expect("finite positions inside the grid");
    for stage in [Stage::Predictor, Stage::Corrector] {
        density::eos_stage(arrays, params);
        ghosts::mirror_ghosts_stage(arrays);
        free_surface::free_surface_stage(arrays, params);
        interactions_of(arrays, params);
        integrate::symplectic_stage(arrays, params.dt, params.rho0, stage);
    }
}

/// The best (minimum) time in seconds of each part of a step over `reps` repetitions on the
/// arrays of `sim`, after gathering: `(name, seconds)`. The minimum is kept because on a shared
/// machine interference only ever adds time.
pub fn stage_times(sim: &mut Simulation, reps: usize) -> Vec<(&'static str, f64)> {
    use std::time::Instant;
    let params = sim.params().clone();
    let mut best = vec![f64::INFINITY; 10];
    let names = [
        "step (ECS, whole)",
        "refresh_neighbours",
        "density (EOS)",
        "mirror_ghosts",
        "free_surface",
        "interactions (dρ/dt + du/dt, one pass)",
        "symplectic",
        "gather+writeback+schedule (rest)",
        "reference: separate density + momentum loops",
        "check_health (part of rest)",
    ];
    for _ in 0..reps {
        let t = Instant::now();
        sim.step().expect("healthy step");
        let whole = t.elapsed().as_secs_f64();
        best[0] = best[0].min(whole);
        let mut arrays = std::mem::take(&mut *sim.world.resource_mut::<SolverArrays>());
        let a = &mut arrays;
        fn time(best: &mut f64, a: &mut SolverArrays, f: impl FnOnce(&mut SolverArrays)) {
            let t = Instant::now();
            f(a);
            *best = best.min(t.elapsed().as_secs_f64());
        }
        time(&mut best[1], a, |a| {
            a.refresh_neighbours(params.support(), params.dt, false)
                .expect("finite");
        });
        time(&mut best[2], a, |a| density::eos_stage(a, &params));
        time(&mut best[3], a, ghosts::mirror_ghosts_stage);
        time(&mut best[4], a, |a| {
            free_surface::free_surface_stage(a, &params)
        });
        time(&mut best[5], a, |a| interactions_of(a, &params));
        time(&mut best[8], a, |a| separate_loops(a, &params));
        let health = sim
            .world
            .get_resource::<crate::systems::health::HealthConfig>()
            .cloned()
            .unwrap_or_default();
        time(&mut best[9], a, |a| {
            std::hint::black_box(crate::systems::health::failing_particles(
                a, &health, &params,
            ));
        });
        // Stepping the copy would desynchronise it from the components: time the predictor,
        // then restore what it wrote.
        let (pos, vel, rho) = (a.pos.clone(), a.vel.clone(), a.rho.clone());
        time(&mut best[6], a, |a| {
            integrate::symplectic_stage(a, params.dt, params.rho0, Stage::Predictor)
        });
        (a.pos, a.vel, a.rho) = (pos, vel, rho);
        *sim.world.resource_mut::<SolverArrays>() = arrays;
    }
    // Two evaluations per step for the stage functions; the refresh runs once.
    let stages = best[1] + 2.0 * (best[2] + best[3] + best[4] + best[5] + best[6]);
    best[7] = (best[0] - stages).max(0.0);
    names.into_iter().zip(best).collect()
}

/// Peak resident set size of this process, bytes (VmHWM of /proc/self/status), if readable.
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// CPU time used so far by all threads of this process, s (sum of /proc/self/task/*/schedstat),
/// if readable. On a shared machine the CPU time of a one-thread run is a steadier measure of
/// the work than wall time.
pub fn cpu_seconds() -> Option<f64> {
    let mut ns = 0u64;
    for t in std::fs::read_dir("/proc/self/task").ok()? {
        let s = std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok()?;
        ns += s.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// Particles (fluid + boundary) of a simulation.
pub fn particle_count(sim: &Simulation) -> usize {
    sim.info().total()
}
