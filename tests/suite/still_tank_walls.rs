//! Why the still tank is not hydrostatic: the kernel's first moment on the initial lattice, the
//! paper walls' push, and the lattice-normalised gradient that removes the first (issue 11,
//! items 4 and 8; docs/still-tank-paper.md). The `#[ignore]`d test runs the 10 s convergence
//! study and prints its table.

use glam::DVec2;
use sph_ecs::ecs::components::{Kind, Position};
use sph_ecs::ecs::resources::SimParams;
use sph_ecs::numerics::kernels::{CubicSpline, WendlandC2};
use sph_ecs::numerics::lattice_gradient::LatticeGradient;
use sph_ecs::numerics::moments::{lattice_first_moment, rows_push};
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::systems::density::equation_of_state;
use sph_ecs::systems::interactions::interactions_stage;
use sph_ecs::testing::TinyWorld;
use sph_ecs::validate::Preset;
use sph_ecs::validate::still_tank::{convergence, observed_orders};

#[test]
fn the_lattice_first_moment_is_short_of_the_identity_at_fixed_h_over_l0() {
    // Measured: Wendland C2 0.96383 at h = 1.3 l0 (the modern preset), cubic spline 0.83498
    // at 0.8 l0 (the paper's), 1.01060 at 1.3 l0. It does not depend on l0.
    for (l0, h, want) in [
        (0.005, 1.3, 0.96383),
        (0.0025, 1.3, 0.96383),
        (0.001, 1.4, 0.98400),
    ] {
        let m = lattice_first_moment::<WendlandC2>(l0, h * l0);
        assert!((m.y_axis.y - want).abs() < 2e-5, "Wendland h/l0 {h}: {m}");
        assert!((m.x_axis.x - m.y_axis.y).abs() < 1e-12, "isotropic: {m}");
        assert!(m.x_axis.y.abs() < 1e-12 && m.y_axis.x.abs() < 1e-12, "{m}");
    }
    let paper = lattice_first_moment::<CubicSpline>(0.005, 0.004);
    assert!((paper.y_axis.y - 0.83498).abs() < 2e-5, "{paper}");
    let wide = lattice_first_moment::<CubicSpline>(0.005, 1.3 * 0.005);
    assert!((wide.y_axis.y - 1.01060).abs() < 2e-5, "{wide}");
}

#[test]
fn the_paper_wall_row_pushes_2_6_times_a_lattice_row_and_its_ghosts_almost_nothing() {
    let (l0, h) = (0.005, 0.004);
    // A fluid particle of the bottom row (y = l0/2, x = (i + ½) l0); the wall row on y = 0 and
    // the ghost rows at y = −l0 … −4 l0 sit on x = i·l0: half a spacing across.
    let wall = rows_push::<CubicSpline>(l0, h, &[-0.5 * l0], 0.5 * l0);
    let ghosts = rows_push::<CubicSpline>(
        l0,
        h,
        &[-1.5 * l0, -2.5 * l0, -3.5 * l0, -4.5 * l0],
        0.5 * l0,
    );
    // The fluid lattice continued below: what the particle's own rows would push.
    let lattice = rows_push::<CubicSpline>(l0, h, &[-l0, -2.0 * l0, -3.0 * l0], 0.0);
    assert!((wall - 1.10180).abs() < 1e-4, "wall row {wall}");
    assert!((lattice - 0.41749).abs() < 1e-4, "lattice rows {lattice}");
    assert!(ghosts < 1e-3, "4 ghost rows {ghosts}");
    assert!((wall / lattice - 2.64).abs() < 0.01);
}

/// The acceleration of an interior particle of a hydrostatic lattice (Wendland, h = 1.3 l0,
/// C = 10 sqrt(gH)), in units of g, from the pair pass with or without the normalisation.
fn interior_acceleration(normalised: bool) -> f64 {
    let s = TinyWorld::scene(&[
        "kernel=WendlandC2",
        "h_ratio=1.3",
        "viscosity=0.0",
        "sound_speed=FromDepth(100.0)",
        "free_surface=Off",
        "boundary=NoWalls",
        "tank=(length: 0.11, height: 0.1)",
        "column=(width: 0.11, height: 0.1)",
    ]);
    let mut w = TinyWorld::from_scene(&s);
    w.gather();
    w.run(equation_of_state);
    let params = w.world.resource::<SimParams>().clone();
    let mut arrays = w.world.resource_mut::<SolverArrays>();
    if normalised {
        let term = LatticeGradient::new::<WendlandC2>(&params);
        interactions_stage::<WendlandC2, _>(&mut arrays, &params, &term);
    } else {
        interactions_stage::<WendlandC2, ()>(&mut arrays, &params, &());
    }
    // The particle at (0.055, 0.045): 5.5 spacings from every edge but the top (5.5 too).
    let at = DVec2::new(0.055, 0.045);
    let i = (0..arrays.len())
        .min_by(|&a, &b| {
            (arrays.pos[a] - at)
                .length()
                .total_cmp(&(arrays.pos[b] - at).length())
        })
        .unwrap();
    assert!((arrays.pos[i] - at).length() < 1e-9);
    assert!(arrays.acc[i].x.abs() < 1e-9 * 9.81);
    arrays.acc[i].y / 9.81
}

#[test]
fn the_lattice_normalised_gradient_balances_a_hydrostatic_lattice() {
    let plain = interior_acceleration(false);
    let normalised = interior_acceleration(true);
    // Measured: plain −0.0566 g, normalised −0.0212 g at depth d = 0.055 m. The lattice
    // deficit, g (1 − M) (ρ0/ρ)² ≈ 0.035 g, is what the normalisation removes; what is left,
    // −4ε g with ε = g d / C² = 0.0055, comes from the start: its densities (18) are not its
    // uniform lattice's, and p/ρ² varies as p (1 − 2ε)/ρ0². A compressibility error, O(gH/C²),
    // the column settles out of it by compressing.
    assert!((plain + 0.0566).abs() < 0.001, "plain {plain} g");
    assert!(
        (normalised + 0.0212).abs() < 0.001,
        "normalised {normalised} g"
    );
    let deficit = plain - normalised;
    assert!(
        (deficit + 0.0354).abs() < 0.001,
        "the lattice deficit {deficit} g"
    );
}

#[test]
fn observed_orders_are_the_log_ratio_of_successive_errors() {
    let o = observed_orders(&[(10, 0.04), (20, 0.02), (40, 0.0025)]);
    assert_eq!(o.len(), 2);
    assert!(
        (o[0] - 1.0).abs() < 1e-12 && (o[1] - 3.0).abs() < 1e-12,
        "{o:?}"
    );
}

/// The 10 s still-tank study (about 15 min on one core): `STILL_TANK_CELLS=10,20,40`,
/// `STILL_TANK_SETS="boundary=Adami(3);kernel_gradient=Plain"` (overrides on
/// scenes/still_tank.ron, which has `LatticeNormalised`), `STILL_TANK_END=10`,
/// `STILL_TANK_PRESET=scenes/dambreak.ron` (the paper's physics; default scenes/still_tank.ron).
#[test]
#[ignore]
fn still_tank_convergence_table() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let cells: Vec<u32> = std::env::var("STILL_TANK_CELLS")
        .unwrap_or_else(|_| "10,20,40".into())
        .split(',')
        .map(|c| c.trim().parse().unwrap())
        .collect();
    let sets = std::env::var("STILL_TANK_SETS").unwrap_or_default();
    let sets: Vec<&str> = sets.split(';').filter(|s| !s.is_empty()).collect();
    let end: f64 = std::env::var("STILL_TANK_END").map_or(10.0, |e| e.parse().unwrap());
    let file =
        std::env::var("STILL_TANK_PRESET").unwrap_or_else(|_| "scenes/still_tank.ron".into());
    let preset = Preset::file("still_tank", &file).variant("v", &sets);
    println!("sets {sets:?}, end {end} s");
    println!(
        "H/l0 | p L2 | bottom p ratio | max |u|/sqrt(gH) at end | max after {} s | drift m",
        end / 2.0
    );
    let mut points = Vec::new();
    for &n in &cells {
        // One run at a time, printed as it ends (`convergence` runs them all, for the report).
        let times: Vec<f64> = std::env::var("STILL_TANK_TIMES").map_or(vec![end], |t| {
            t.split(',').map(|v| v.trim().parse().unwrap()).collect()
        });
        let r = &convergence(root, &preset, &[n], &times).unwrap().runs[0];
        for e in &r.at {
            println!(
                "  t {:.1} s: p L2 {:.4e}, bottom {:.5}, max |u| {:.3e}",
                e.t, e.p_l2, e.p_bottom_ratio, e.max_speed
            );
        }
        let e = r.last().copied().unwrap_or_default();
        let after = r.max_speed_after(0.5 * end);
        println!(
            "{} | {:.4e} | {:.5} | {:.3e} | {:.3e} | {:.2e} | failure {:?}",
            r.cells,
            e.p_l2,
            e.p_bottom_ratio,
            e.max_speed,
            after,
            e.surface_drift,
            r.record.failure
        );
        points.push((n, e.p_l2));
    }
    println!("observed orders of p L2: {:?}", observed_orders(&points));
}

#[test]
fn adami_walls_extrapolate_the_hydrostatic_pressure_to_the_wall_particles() {
    let s = TinyWorld::scene(&[
        "kernel=WendlandC2",
        "h_ratio=1.3",
        "viscosity=0.0",
        "sound_speed=FromDepth(100.0)",
        "free_surface=Off",
        "boundary=Adami(3)",
        "tank=(length: 0.11, height: 0.1)",
        "column=(width: 0.11, height: 0.1)",
    ]);
    let mut w = TinyWorld::from_scene(&s);
    w.gather();
    w.run(equation_of_state);
    // Wipe the walls' start so the extrapolation alone sets them.
    {
        let mut a = w.world.resource_mut::<SolverArrays>();
        for i in 0..a.len() {
            if a.kind[i] == sph_ecs::ecs::components::Kind::Wall {
                a.p[i] = 0.0;
            }
        }
    }
    w.run(sph_ecs::systems::wall_pressure::wall_pressure::<WendlandC2>);
    let a = w.world.resource::<SolverArrays>();
    let (rho0, g, depth) = (1000.0, 9.81, 0.1);
    let mut worst: f64 = 0.0;
    for i in 0..a.len() {
        let x = a.pos[i];
        // Floor particles under the middle of the tank, the two layers within the kernel's
        // support (2.6 l0) of the fluid; the third has no fluid near and keeps p = 0.
        if a.kind[i] == sph_ecs::ecs::components::Kind::Wall
            && (-0.02..0.0).contains(&x.y)
            && (0.03..0.08).contains(&x.x)
        {
            let exact = rho0 * g * (depth - x.y);
            worst = worst.max((a.p[i] - exact).abs() / exact);
        }
    }
    // Measured 9.0e-4 (first layer) and 1.6e-3 (second), both high: the hydrostatic term
    // uses ρ_f, up to 1 % above ρ0 near the floor, over 1–2 l0 of extrapolation.
    assert!(
        worst > 0.0 && worst < 3e-3,
        "worst wall pressure error {worst}"
    );
}

#[test]
fn a_still_tank_starts_mirror_symmetric_with_both_side_walls_hydrostatic() {
    // scenes/still_tank.ron: the column fills the tank, so the right wall's layers stand beside
    // water as the left wall's do. They used to start at ρ0 (p = 0), which pushed the last
    // fluid column into the right wall at 0.1 √(gH) within 0.002 s.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/still_tank.ron");
    let loaded = sph_ecs::scene::load(&path, &[]).unwrap();
    let s = &loaded.scene;
    let mut sim = sph_ecs::app::simulation::Simulation::new(s);
    let length = s.tank.length;
    let mirror_of = |snap: &sph_ecs::output::Snapshot, i: usize| -> usize {
        let want = DVec2::new(length - snap.position[i].x, snap.position[i].y);
        (0..snap.len())
            .min_by(|&a, &b| {
                let da = snap.position[a].distance_squared(want);
                da.total_cmp(&snap.position[b].distance_squared(want))
            })
            .unwrap()
    };
    let start = sim.snapshot();
    let scale = (s.gravity * s.column.height).sqrt();
    let mut worst_p: f64 = 0.0;
    for i in 0..start.len() {
        if start.kind[i] == Kind::Wall && start.position[i].y > 0.0 {
            let j = mirror_of(&start, i);
            assert!(
                start.position[j].distance(DVec2::new(
                    length - start.position[i].x,
                    start.position[i].y
                )) < 1e-9
            );
            worst_p = worst_p.max((start.pressure[i] - start.pressure[j]).abs());
        }
    }
    assert!(
        worst_p < 1e-9,
        "side walls' start pressures differ by {worst_p} Pa"
    );
    for _ in 0..20 {
        sim.step().expect("healthy step");
    }
    let snap = sim.snapshot();
    let (mut worst_u, mut fastest): (f64, f64) = (0.0, 0.0);
    for i in 0..snap.len() {
        if snap.kind[i] == Kind::Fluid {
            let j = mirror_of(&snap, i);
            worst_u = worst_u.max((snap.velocity[i].x + snap.velocity[j].x).abs() / scale);
            fastest = fastest.max(snap.velocity[i].length() / scale);
        }
    }
    // Measured with the ρ0 right wall: 0.1 √(gH) in the last column after 0.002 s.
    assert!(worst_u < 1e-6, "u_x is not mirrored: {worst_u} √(gH)");
    assert!(
        fastest < 1e-2,
        "fastest fluid particle {fastest} √(gH) after 20 steps"
    );
}

#[test]
fn layered_walls_fill_their_corner_blocks() {
    // Layer k of the floor used to stop at the k-th column of the side walls: three of the nine
    // places of a 3-layer corner block were empty, one of them within the support of the
    // corner fluid particle.
    for (boundary, layers) in [("Dynamic(3)", 3usize), ("Adami(2)", 2), ("Dynamic(4)", 4)] {
        let s = TinyWorld::scene(&[&format!("boundary={boundary}")]);
        let mut w = TinyWorld::from_scene(&s);
        let (l0, length) = (s.spacing, s.tank.length);
        let mut q = w.world.query::<(&Kind, &Position)>();
        let walls: Vec<DVec2> = q
            .iter(&w.world)
            .filter(|(k, _)| **k == Kind::Wall)
            .map(|(_, p)| p.0)
            .collect();
        let left = walls.iter().filter(|p| p.x < 0.0 && p.y < 0.0).count();
        let right = walls.iter().filter(|p| p.x > length && p.y < 0.0).count();
        assert_eq!(
            (left, right),
            (layers * layers, layers * layers),
            "{boundary}"
        );
        // Each place of the block once, on the half-spacing lattice.
        let mut seen = std::collections::BTreeSet::new();
        for p in walls.iter().filter(|p| p.x < 0.0 && p.y < 0.0) {
            let (i, j) = (
                (p.x / l0 - 0.5).round() as i64,
                (p.y / l0 - 0.5).round() as i64,
            );
            assert!((p.x - (i as f64 + 0.5) * l0).abs() < 1e-12, "{p}");
            assert!(seen.insert((i, j)), "two wall particles at {p}");
        }
    }
}
