//! Built-in systems, each run as a scheduled system on a tiny world.

use bevy_ecs::entity::Entity;
use glam::DVec2;
use sph_ecs::components::*;
use sph_ecs::eos::Tait;
use sph_ecs::kernels::{CubicSpline, Kernel};
use sph_ecs::resources::SimParams;
use sph_ecs::setup::SetupInfo;
use sph_ecs::systems::density::NoDiffusion;
use sph_ecs::systems::{density, free_surface, ghosts};
use sph_ecs::testing::TinyWorld;

#[test]
fn ghosts_copy_density_and_pressure_from_their_wall_particle() {
    let mut w = TinyWorld::empty(&TinyWorld::scene(&[]));
    let wall = w.spawn(Kind::Wall, DVec2::new(0.0, 0.0), DVec2::ZERO, 1012.0);
    let far_wall = w.spawn(Kind::Wall, DVec2::new(0.05, 0.0), DVec2::ZERO, 1003.0);
    let g1 = w.spawn_ghost(DVec2::new(0.0, -0.01), 1000.0, wall);
    let g2 = w.spawn_ghost(DVec2::new(0.05, -0.02), 1000.0, far_wall);
    w.gather();
    w.run(density::density::<CubicSpline, NoDiffusion>);
    w.run(ghosts::mirror_ghosts);
    w.writeback();
    let p_wall = w.get::<Pressure>(wall).0;
    assert!(p_wall > 0.0);
    assert_eq!(w.get::<Density>(g1).0, 1012.0);
    assert_eq!(w.get::<Pressure>(g1).0, p_wall);
    assert_eq!(w.get::<Density>(g2).0, 1003.0);
    assert_eq!(w.get::<Pressure>(g2).0, w.get::<Pressure>(far_wall).0);
}

#[test]
fn corner_ghosts_mirror_the_corner_particle() {
    let s = TinyWorld::scene(&[]);
    let w = TinyWorld::from_scene(&s);
    let mut world = w.world;
    let corner = world
        .query::<(Entity, &Kind, &Position)>()
        .iter(&world)
        .find(|(_, k, x)| **k == Kind::Wall && x.0 == DVec2::ZERO)
        .map(|(e, _, _)| e)
        .expect("corner wall particle");
    let mut corner_ghosts = 0;
    for (x, g) in world.query::<(&Position, &GhostOf)>().iter(&world) {
        if x.0.x < 0.0 && x.0.y < 0.0 {
            assert_eq!(g.0, corner, "ghost at {:?}", x.0);
            corner_ghosts += 1;
        }
    }
    assert_eq!(corner_ghosts, 16, "a 4 × 4 block below the corner");
}

#[test]
fn free_surface_is_density_below_beta_rho0_and_gets_zero_pressure() {
    let mut w = TinyWorld::empty(&TinyWorld::scene(&[]));
    let surface = w.spawn(Kind::Fluid, DVec2::new(0.0, 0.1), DVec2::ZERO, 985.0);
    let inside = w.spawn(Kind::Fluid, DVec2::new(0.0, 0.0), DVec2::ZERO, 995.0);
    let wall = w.spawn(Kind::Wall, DVec2::new(0.3, 0.0), DVec2::ZERO, 950.0);
    w.gather();
    w.run(density::density::<CubicSpline, NoDiffusion>);
    w.run(free_surface::detect_free_surface);
    w.writeback();
    assert!(w.get::<FreeSurface>(surface).0);
    assert_eq!(w.get::<Pressure>(surface).0, 0.0);
    assert!(!w.get::<FreeSurface>(inside).0);
    assert!(
        w.get::<Pressure>(inside).0 < 0.0,
        "inside keeps its (tensile) EOS pressure"
    );
    assert!(
        !w.get::<FreeSurface>(wall).0,
        "walls are never free surface"
    );
}

#[test]
fn hydrostatic_start_and_one_mass() {
    let s = TinyWorld::scene(&["viscosity=0.0"]);
    let mut w = TinyWorld::from_scene(&s);
    let params = w.world.resource::<SimParams>().clone();
    let info = *w.world.resource::<SetupInfo>();
    let eos = Tait {
        rho0: params.rho0,
        b: params.tait_b,
        gamma: params.gamma,
    };
    let mut q = w
        .world
        .query::<(&Kind, &Position, &Density, &Pressure, &Mass)>();
    let mut fluid = 0;
    for (k, x, rho, p, m) in q.iter(&w.world) {
        assert_eq!(m.0, info.mass, "one mass for all particles");
        if *k == Kind::Fluid {
            fluid += 1;
            let expect = params.rho0 * 9.81 * (s.column.height - x.0.y);
            assert!(
                (p.0 - expect).abs() < 1e-9 * expect.max(1.0),
                "p {} vs ρ0 g (H − y) {expect}",
                p.0
            );
            assert!((eos.pressure(rho.0) - p.0).abs() < 1e-9 * expect.max(1.0));
        }
    }
    assert_eq!(fluid, 16);
    // Eq. (17): the kernel sum at an interior lattice particle times M is exactly ρ0.
    let k = CubicSpline::new(params.h);
    let l0 = params.spacing;
    let mut sum = 0.0;
    for i in -3..=3 {
        for j in -3..=3 {
            sum += k.w(DVec2::new(i as f64 * l0, j as f64 * l0).length());
        }
    }
    assert!(
        (info.mass * sum - params.rho0).abs() < 1e-9,
        "M Σ W = {}",
        info.mass * sum
    );
}

#[test]
fn continuity_is_zero_at_rest_and_positive_under_compression() {
    let mut w = TinyWorld::empty(&TinyWorld::scene(&[]));
    let a = w.spawn(
        Kind::Fluid,
        DVec2::new(0.0, 0.0),
        DVec2::new(0.1, 0.0),
        1000.0,
    );
    let b = w.spawn(
        Kind::Fluid,
        DVec2::new(0.01, 0.0),
        DVec2::new(-0.1, 0.0),
        1000.0,
    );
    let c = w.spawn(Kind::Fluid, DVec2::new(0.5, 0.5), DVec2::ZERO, 1000.0);
    w.gather();
    w.run(density::density::<CubicSpline, NoDiffusion>);
    let arrays = w.world.resource::<sph_ecs::solver_arrays::SolverArrays>();
    let rate = |e| arrays.drho[arrays.slot_of[Entity::index_u32(e) as usize] as usize];
    assert!(
        rate(a) > 0.0 && rate(b) > 0.0,
        "approaching particles compress"
    );
    assert!((rate(a) - rate(b)).abs() < 1e-9 * rate(a));
    assert_eq!(rate(c), 0.0);
}
