//! Each physics option on a tiny world, and the presets' still tank and short dam break.

use bevy_ecs::entity::Entity;
use glam::DVec2;
use sph_ecs::ecs::components::*;
use sph_ecs::ecs::resources::SimParams;
use sph_ecs::numerics::diffusion::{Fourtakas, MolteniColagrossi, NoDiffusion};
use sph_ecs::numerics::eos::Tait;
use sph_ecs::numerics::kernels::{CubicSpline, WendlandC2};
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::numerics::viscosity::{Artificial, Morris, PaperLaminar};
use sph_ecs::systems::density;
use sph_ecs::systems::momentum;
use sph_ecs::testing::TinyWorld;
use sph_ecs::validate::{Preset, dambreak, presets, still_tank};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn slot(arrays: &SolverArrays, e: Entity) -> usize {
    arrays.slot_of[e.index_u32() as usize] as usize
}

/// The still tank (0.1 m of water filling a 0.1 m tank, H/l0 = 10) with `preset` and walls
/// `boundary`: the mean over 0.025 s … 0.5 s of the bottom row's p / ρ0 g (H − y). Averaging over
/// 20 instants removes most of the acoustic sloshing a weakly compressible start rings with.
fn bottom_pressure_ratio(preset: &Preset, boundary: &str) -> f64 {
    let v = preset.variant(preset.name.as_str(), &[&format!("boundary={boundary}")]);
    let times: Vec<f64> = (1..=20).map(|i| i as f64 * 0.025).collect();
    // Without the settling phase: the start itself must be near hydrostatic.
    let r = still_tank::run_with(&root(), &v, 10, &times, false).unwrap();
    assert!(
        r.record.failure.is_none(),
        "{boundary}: {:?}",
        r.record.failure
    );
    assert_eq!(r.at.len(), times.len());
    r.at.iter().map(|a| a.p_bottom_ratio).sum::<f64>() / r.at.len() as f64
}

#[test]
fn every_boundary_holds_a_resting_column_near_hydrostatic() {
    let [paper, modern] = [presets()[0].clone(), presets()[1].clone()];
    // Dynamic and Adami walls under the modern physics: within ±10 % of ρ0 g (H − y).
    for boundary in ["Dynamic(3)", "Adami(3)"] {
        let r = bottom_pressure_ratio(&modern, boundary);
        assert!(
            (0.9..=1.1).contains(&r),
            "modern with {boundary}: bottom p / ρ0 g (H − y) = {r:.3}"
        );
    }
    // The paper's wall + ghost rows carry the column with the bottom row about 25 % low (measured
    // in docs/VALIDATION.md); the band still fails a wall that leaks (→ 0) or pushes (> 1).
    let r = bottom_pressure_ratio(&paper, "GhostRows(4)");
    assert!(
        (0.6..=1.0).contains(&r),
        "paper with GhostRows(4): bottom p / ρ0 g (H − y) = {r:.3}"
    );
}

#[test]
fn without_walls_the_column_falls_freely() {
    let s = TinyWorld::scene(&["boundary=NoWalls", "free_surface=Off"]);
    let mut w = TinyWorld::from_scene(&s);
    for _ in 0..100 {
        w.step();
    }
    // Pressure and viscosity are pair forces, equal and opposite between equal masses, so the
    // mean velocity is gravity's alone: −g t after t = 0.01 s (the blob also spreads as its
    // hydrostatic compression is released, so single particles differ).
    let mut q = w.world.query::<(&Kind, &Velocity)>();
    let (mut sum, mut n) = (DVec2::ZERO, 0);
    for (k, u) in q.iter(&w.world) {
        assert_eq!(*k, Kind::Fluid);
        sum += u.0;
        n += 1;
    }
    let mean = sum / n as f64;
    assert!(mean.x.abs() < 1e-9, "mean u = {mean:?}");
    assert!((mean.y + 9.81 * 0.01).abs() < 1e-6, "mean u = {mean:?}");
}

/// A 9 × 9 fluid lattice at rest with densities `rho(y)` and a bump of `bump` at the centre;
/// returns (centre entity, its 4 nearest neighbours, every entity).
fn lattice(
    w: &mut TinyWorld,
    rho: impl Fn(f64) -> f64,
    bump: f64,
) -> (Entity, Vec<Entity>, Vec<Entity>) {
    let l0 = 0.01;
    let mut all = Vec::new();
    let mut centre = None;
    let mut near = Vec::new();
    for j in 0..9 {
        for i in 0..9 {
            let x = DVec2::new(i as f64 * l0, j as f64 * l0);
            let extra = if (i, j) == (4, 4) { bump } else { 0.0 };
            let e = w.spawn(Kind::Fluid, x, DVec2::ZERO, rho(x.y) + extra);
            if (i, j) == (4, 4) {
                centre = Some(e);
            }
            if matches!((i, j), (3, 4) | (5, 4) | (4, 3) | (4, 5)) {
                near.push(e);
            }
            all.push(e);
        }
    }
    (centre.unwrap(), near, all)
}

/// Σ_a V_a dρ_a/dt and Σ_a V_a |dρ_a/dt| over `all`.
fn volume_sums(w: &TinyWorld, all: &[Entity]) -> (f64, f64) {
    let a = w.world.resource::<SolverArrays>();
    let (mut s, mut abs) = (0.0, 0.0);
    for &e in all {
        let i = slot(a, e);
        let v = a.mass[i] / a.rho[i] * a.drho[i];
        s += v;
        abs += v.abs();
    }
    (s, abs)
}

#[test]
fn density_diffusion_smooths_a_bump_and_conserves_mass() {
    for (name, which) in [("Molteni-Colagrossi", 0), ("Fourtakas", 1)] {
        let diffusion = if which == 0 {
            "density_diffusion=MolteniColagrossi(0.1)"
        } else {
            "density_diffusion=Fourtakas(0.1)"
        };
        let s = TinyWorld::scene(&[diffusion, "free_surface=Off"]);
        let params = sph_ecs::app::setup::params_from_scene::<CubicSpline>(&s);
        let eos = Tait::new(params.rho0, params.sound_speed, params.gamma);
        // A bump on hydrostatic water under a surface at y = 0.1 m.
        let hydro = |y: f64| eos.hydrostatic_density(0.1 - y, 9.81);
        let mut w = TinyWorld::empty(&s);
        let (c, near, all) = lattice(&mut w, hydro, 5.0);
        w.gather();
        if which == 0 {
            w.run(density::density::<CubicSpline, MolteniColagrossi>);
        } else {
            w.run(density::density::<CubicSpline, Fourtakas>);
        }
        let a = w.world.resource::<SolverArrays>();
        assert!(a.drho[slot(a, c)] < 0.0, "{name}: the peak decreases");
        for &e in &near {
            assert!(a.drho[slot(a, e)] > 0.0, "{name}: the neighbours increase");
        }
        let (sum, abs) = volume_sums(&w, &all);
        // Molteni-Colagrossi is antisymmetric in the pair, so Σ V dρ/dt = 0 to rounding.
        // Fourtakas' hydrostatic difference ρ0((1 + k Δy)^(1/γ) − 1) is not odd in Δy, which
        // leaves a residue of order (k Δy)/γ ≈ 1 % of the term here.
        let tol = if which == 0 { 1e-9 } else { 2e-2 };
        assert!(
            sum.abs() < tol * abs,
            "{name}: Σ V dρ/dt = {sum:e} of {abs:e}"
        );
    }
}

#[test]
fn fourtakas_leaves_hydrostatic_density_alone_and_molteni_does_not() {
    let s = TinyWorld::scene(&["density_diffusion=Fourtakas(0.1)", "free_surface=Off"]);
    let p = s.clone();
    let params = sph_ecs::app::setup::params_from_scene::<CubicSpline>(&p);
    let eos = Tait::new(params.rho0, params.sound_speed, params.gamma);
    // Hydrostatic density under a free surface at y = 0.1 m.
    let hydro = |y: f64| eos.hydrostatic_density(0.1 - y, 9.81);
    let mut w = TinyWorld::empty(&s);
    let (c, _, all) = lattice(&mut w, hydro, 0.0);
    w.gather();
    w.run(density::density::<WendlandC2, Fourtakas>);
    let fourtakas: Vec<f64> = {
        let a = w.world.resource::<SolverArrays>();
        all.iter().map(|&e| a.drho[slot(a, e)]).collect()
    };
    w.run(density::density::<WendlandC2, MolteniColagrossi>);
    let a = w.world.resource::<SolverArrays>();
    let molteni = a.drho[slot(a, c)];
    let worst = fourtakas.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Molteni-Colagrossi diffuses the hydrostatic gradient; it is zero at the centre only for a
    // linear profile, so compare at the lattice's top and bottom rows, where it is one-sided.
    let top_bottom: f64 = {
        let i_bottom = slot(a, all[4]);
        let i_top = slot(a, all[76]);
        a.drho[i_bottom].abs() + a.drho[i_top].abs()
    };
    // Not zero: the published term linearises the hydrostatic profile about ρ0, so it still
    // diffuses a few % of the gradient at depth (slope ratio (1 + k(H − y))^(1/γ − 1)).
    assert!(
        worst < 0.1 * top_bottom,
        "Fourtakas on a hydrostatic lattice: {worst:e}; Molteni at the edges {top_bottom:e} (centre {molteni:e})"
    );
    // A bump on top of hydrostatics still diffuses away under Fourtakas, and mass is kept to
    // within the hydrostatic term's small asymmetry (its (1 + k Δy)^(1/γ) is not odd in Δy).
    let mut w = TinyWorld::empty(&s);
    let (c, near, all) = lattice(&mut w, hydro, 5.0);
    w.gather();
    w.run(density::density::<WendlandC2, Fourtakas>);
    let a = w.world.resource::<SolverArrays>();
    assert!(a.drho[slot(a, c)] < 0.0);
    assert!(near.iter().all(|&e| a.drho[slot(a, e)] > 0.0));
    let (sum, abs) = volume_sums(&w, &all);
    // Wendland's wider support (2h = 2.6 l0 here) makes Δy, and so the residue, larger: ~2 %.
    assert!(sum.abs() < 3e-2 * abs, "Σ V dρ/dt = {sum:e} of {abs:e}");
}

/// Accelerations of two fluid particles 0.01 m apart along x at density ρ0 (p = 0), a moving
/// with velocity `ua`, b at rest, under the momentum system `run`.
fn pair_accelerations(sets: &[&str], ua: DVec2, run: impl Fn(&mut TinyWorld)) -> (DVec2, DVec2) {
    let s = TinyWorld::scene(sets);
    let mut w = TinyWorld::empty(&s);
    let a = w.spawn(Kind::Fluid, DVec2::ZERO, ua, 1000.0);
    let b = w.spawn(Kind::Fluid, DVec2::new(0.01, 0.0), DVec2::ZERO, 1000.0);
    w.gather();
    run(&mut w);
    let g = w.world.resource::<SimParams>().gravity;
    let arr = w.world.resource::<SolverArrays>();
    (arr.acc[slot(arr, a)] - g, arr.acc[slot(arr, b)] - g)
}

#[test]
fn every_viscous_model_brakes_relative_motion_and_conserves_momentum() {
    let shear = DVec2::new(0.0, 0.5);
    let approach = DVec2::new(0.5, 0.0);
    let cases: [(&str, Vec<&str>, DVec2); 3] = [
        ("paper laminar", vec!["viscous_model=Laminar"], shear),
        ("Morris", vec!["viscous_model=Morris"], shear),
        (
            "artificial",
            vec!["viscous_model=Artificial(0.1)"],
            approach,
        ),
    ];
    for (name, sets, ua) in cases {
        let run = |w: &mut TinyWorld| {
            w.run(density::density::<CubicSpline, NoDiffusion>);
            match name {
                "paper laminar" => w.run(momentum::momentum::<CubicSpline, PaperLaminar>),
                "Morris" => w.run(momentum::momentum::<CubicSpline, Morris>),
                _ => w.run(momentum::momentum::<CubicSpline, Artificial>),
            }
        };
        let (aa, ab) = pair_accelerations(&sets, ua, run);
        assert!(aa.dot(ua) < 0.0, "{name}: a is braked, acc {aa:?}");
        assert!(ab.dot(ua) > 0.0, "{name}: b is dragged along, acc {ab:?}");
        assert!(
            (aa + ab).length() < 1e-9 * aa.length(),
            "{name}: equal and opposite"
        );
    }
    // Artificial viscosity acts on approaching pairs only.
    let (aa, _) = pair_accelerations(
        &["viscous_model=Artificial(0.1)"],
        DVec2::new(-0.5, 0.0),
        |w| {
            w.run(density::density::<CubicSpline, NoDiffusion>);
            w.run(momentum::momentum::<CubicSpline, Artificial>);
        },
    );
    assert_eq!(aa, DVec2::ZERO, "separating pairs are left alone");
}

/// The presets with each integrator, and each density diffusion with each integrator.
fn variants() -> Vec<Preset> {
    let mut v = Vec::new();
    for p in presets() {
        for integ in ["Symplectic", "Verlet(40)"] {
            // The scene check refuses the Riemann terms with Verlet (tests/suite/pressure_terms.rs).
            if p.name == "accurate" && integ != "Symplectic" {
                continue;
            }
            v.push(p.variant(
                &format!("{} {integ}", p.name),
                &[&format!("integrator={integ}")],
            ));
        }
    }
    let modern = presets()[1].clone();
    for diff in ["Off", "MolteniColagrossi(0.1)"] {
        for integ in ["Symplectic", "Verlet(40)"] {
            v.push(modern.variant(
                &format!("modern {diff} {integ}"),
                &[
                    &format!("integrator={integ}"),
                    &format!("density_diffusion={diff}"),
                ],
            ));
        }
    }
    v
}

#[test]
fn still_tank_stays_still_for_each_preset_and_integrator() {
    for p in variants() {
        // Undamped (the case's settling phase would hide a start that flows).
        let r = still_tank::run_with(&root(), &p, 10, &[0.5], false).unwrap();
        assert!(
            r.record.failure.is_none(),
            "{}: {:?}",
            p.name,
            r.record.failure
        );
        let e = r.at[0];
        assert!(e.p_l2.is_finite() && e.max_speed.is_finite(), "{}", p.name);
        // Started hydrostatic, the water must not start to flow. The bands are loose because the
        // paper preset is rough at 10 particles per depth (p about 40 % off, speeds near
        // 0.1 √(gH), measured); a blow-up or a leaking wall misses them by far.
        assert!(
            e.max_speed < 0.25,
            "{}: max |u|/√(gH) = {}",
            p.name,
            e.max_speed
        );
        assert!(e.p_l2 < 0.6, "{}: p L2 = {}", p.name, e.p_l2);
    }
}

#[test]
fn short_dam_break_stays_finite_for_each_preset_and_integrator() {
    let reference = dambreak::Reference::load(Path::new(env!("CARGO_MANIFEST_DIR")), 1).unwrap();
    for p in variants() {
        let sets = vec!["end=Tn(1.0)".to_string(), "snapshots=[]".to_string()];
        let scene = sph_ecs::validate::scene_at(&root(), &p, &sets, Some(0.01)).unwrap();
        let r = sph_ecs::validate::run_scene(&scene, &p.name, 0.005, &[]);
        assert!(r.failure.is_none(), "{}: {:?}", p.name, r.failure);
        assert_eq!(r.fluid, r.fluid_end, "{}: mass is exact", p.name);
        let last = r.samples.last().unwrap();
        let first = r.samples.first().unwrap();
        assert!(
            last.front > 1.3 * first.front,
            "{}: the front moves",
            p.name
        );
        assert!(
            last.e_kin + last.e_pot <= first.e_kin + first.e_pot,
            "{}: energy must not grow",
            p.name
        );
        assert!(
            last.max_speed < 2.0 * (2.0 * 9.81 * 0.1f64).sqrt(),
            "{}",
            p.name
        );
    }
    assert!(!reference.front.is_empty());
}
