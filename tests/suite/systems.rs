//! Built-in systems, each run as a scheduled system on a tiny world.

use bevy_ecs::entity::Entity;
use glam::DVec2;
use sph_ecs::ecs::components::*;
use sph_ecs::ecs::resources::SetupInfo;
use sph_ecs::ecs::resources::SimParams;
use sph_ecs::numerics::diffusion::NoDiffusion;
use sph_ecs::numerics::eos::Tait;
use sph_ecs::numerics::kernels::{CubicSpline, Kernel};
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
    let arrays = w
        .world
        .resource::<sph_ecs::numerics::solver_arrays::SolverArrays>();
    let rate = |e| arrays.drho[arrays.slot_of[Entity::index_u32(e) as usize] as usize];
    assert!(
        rate(a) > 0.0 && rate(b) > 0.0,
        "approaching particles compress"
    );
    assert!((rate(a) - rate(b)).abs() < 1e-9 * rate(a));
    assert_eq!(rate(c), 0.0);
}

/// Two fluid particles with the given densities and velocities, at spacing l0 on the x axis.
fn pair(
    rho: f64,
    ua: DVec2,
    ub: DVec2,
) -> (
    TinyWorld,
    bevy_ecs::entity::Entity,
    bevy_ecs::entity::Entity,
) {
    let mut w = TinyWorld::empty(&TinyWorld::scene(&[]));
    let a = w.spawn(Kind::Fluid, DVec2::new(0.0, 0.05), ua, rho);
    let b = w.spawn(Kind::Fluid, DVec2::new(0.01, 0.05), ub, rho);
    w.gather();
    w.run(density::density::<CubicSpline, NoDiffusion>);
    (w, a, b)
}

fn acc_of(w: &TinyWorld, e: bevy_ecs::entity::Entity) -> DVec2 {
    let a = w
        .world
        .resource::<sph_ecs::numerics::solver_arrays::SolverArrays>();
    a.acc[a.slot_of[e.index_u32() as usize] as usize]
}

#[test]
fn momentum_pushes_compressed_pairs_apart_and_adds_gravity() {
    use sph_ecs::numerics::viscosity::Inviscid;
    use sph_ecs::systems::momentum::momentum;
    let (mut w, a, b) = pair(1010.0, DVec2::ZERO, DVec2::ZERO);
    w.run(momentum::<CubicSpline, Inviscid>);
    let (aa, ab) = (acc_of(&w, a), acc_of(&w, b));
    assert!(aa.x < 0.0 && ab.x > 0.0, "repulsion: {aa:?} {ab:?}");
    assert!(
        (aa.x + ab.x).abs() < 1e-9 * aa.x.abs(),
        "equal and opposite"
    );
    assert!((aa.y + 9.81).abs() < 1e-12, "gravity only in y");
}

#[test]
fn viscous_terms_damp_relative_motion() {
    use sph_ecs::numerics::viscosity::{Artificial, Inviscid, Morris, PaperLaminar};
    use sph_ecs::systems::momentum::momentum;
    let closing = (DVec2::new(0.1, 0.0), DVec2::new(-0.1, 0.0));
    let shear = (DVec2::new(0.0, 0.1), DVec2::new(0.0, -0.1));
    for (ua, ub) in [closing, shear] {
        let (mut w, a, _) = pair(1000.0, ua, ub);
        w.run(momentum::<CubicSpline, Inviscid>);
        let base = acc_of(&w, a);
        for (name, acc) in [
            ("laminar", {
                w.run(momentum::<CubicSpline, PaperLaminar>);
                acc_of(&w, a)
            }),
            ("morris", {
                w.run(momentum::<CubicSpline, Morris>);
                acc_of(&w, a)
            }),
        ] {
            let extra = acc - base;
            assert!(
                extra.dot(ua) < 0.0,
                "{name} opposes a's relative velocity: {extra:?}"
            );
        }
    }
    // Artificial viscosity acts on approaching pairs only (the tiny scene's μ does not matter).
    let artificial_extra = |ua: DVec2| {
        let mut w = TinyWorld::empty(&TinyWorld::scene(&["viscous_model=Artificial(0.1)"]));
        let a = w.spawn(Kind::Fluid, DVec2::new(0.0, 0.05), ua, 1000.0);
        w.spawn(Kind::Fluid, DVec2::new(0.01, 0.05), -ua, 1000.0);
        w.gather();
        w.run(density::density::<CubicSpline, NoDiffusion>);
        w.run(momentum::<CubicSpline, Inviscid>);
        let base = acc_of(&w, a);
        w.run(momentum::<CubicSpline, Artificial>);
        acc_of(&w, a) - base
    };
    assert!(
        artificial_extra(DVec2::new(0.1, 0.0)).x < 0.0,
        "approaching pair is slowed"
    );
    assert_eq!(
        artificial_extra(DVec2::new(-0.1, 0.0)),
        DVec2::ZERO,
        "separating pair is left alone"
    );
}

#[test]
fn integrators_are_exact_in_free_fall() {
    for integrator in ["integrator=Symplectic", "integrator=Verlet(50)"] {
        let s = TinyWorld::scene(&["boundary=NoWalls", integrator]);
        let mut w = TinyWorld::empty(&s);
        let e = w.spawn(
            Kind::Fluid,
            DVec2::new(0.0, 1.0),
            DVec2::new(0.5, 0.0),
            1000.0,
        );
        let n = 40;
        for _ in 0..n {
            w.step();
        }
        let t = n as f64 * s.time_step;
        let x = w.get::<Position>(e).0;
        let u = w.get::<Velocity>(e).0;
        assert!((u.y + 9.81 * t).abs() < 1e-12, "{integrator}: u = {u:?}");
        assert!((x.x - (0.5 * t)).abs() < 1e-12, "{integrator}: x = {x:?}");
        assert!(
            (x.y - (1.0 - 0.5 * 9.81 * t * t)).abs() < 1e-12,
            "{integrator}: y = {}",
            x.y
        );
        assert_eq!(
            w.get::<Density>(e).0,
            1000.0,
            "a lone particle keeps its density"
        );
    }
}

#[test]
fn adami_walls_take_the_hydrostatic_pressure_of_the_fluid_above() {
    use sph_ecs::systems::wall_pressure::wall_pressure;
    let mut w = TinyWorld::empty(&TinyWorld::scene(&["boundary=Adami(2)"]));
    let l0 = 0.01;
    let g = 9.81;
    let mut wall = None;
    for i in -3..=3 {
        for j in 0..3 {
            let y = (j as f64 + 0.5) * l0;
            // Fluid in hydrostatic state under a free surface at y = 0.2 m.
            let p = 1000.0 * g * (0.2 - y);
            let e = w.spawn(
                Kind::Fluid,
                DVec2::new(i as f64 * l0, y),
                DVec2::ZERO,
                1000.0,
            );
            w.world.entity_mut(e).insert(Pressure(p));
        }
        let e = w.spawn(
            Kind::Wall,
            DVec2::new(i as f64 * l0, -0.5 * l0),
            DVec2::ZERO,
            1000.0,
        );
        if i == 0 {
            wall = Some(e);
        }
    }
    w.gather();
    w.run(wall_pressure::<CubicSpline>);
    w.writeback();
    let p = w.get::<Pressure>(wall.unwrap()).0;
    let expect = 1000.0 * g * (0.2 + 0.5 * l0);
    assert!(
        (p - expect).abs() < 1e-6 * expect,
        "wall p {p} vs ρ0 g depth {expect}"
    );
    let rho = w.get::<Density>(wall.unwrap()).0;
    let eos = {
        let s = w.world.resource::<SimParams>();
        Tait {
            rho0: s.rho0,
            b: s.tait_b,
            gamma: s.gamma,
        }
    };
    assert!(
        (eos.pressure(rho) - p).abs() < 1e-6 * p,
        "density matches the EOS"
    );
}

#[test]
fn gather_and_writeback_round_trip_every_component() {
    let mut w = TinyWorld::empty(&TinyWorld::scene(&[]));
    let mut ents = Vec::new();
    for k in 0..30 {
        let x = DVec2::new((k * 7 % 11) as f64 * 0.013, (k * 5 % 7) as f64 * 0.011);
        ents.push((
            w.spawn(
                Kind::Fluid,
                x,
                DVec2::new(k as f64, -(k as f64)),
                1000.0 + k as f64,
            ),
            x,
        ));
    }
    w.gather();
    w.writeback();
    for (k, (e, x)) in ents.iter().enumerate() {
        assert_eq!(w.get::<Position>(*e).0, *x);
        assert_eq!(w.get::<Velocity>(*e).0, DVec2::new(k as f64, -(k as f64)));
        assert_eq!(w.get::<Density>(*e).0, 1000.0 + k as f64);
    }
}

/// The built-in schedule sums dρ/dt together with du/dt in one pass; it must give exactly what
/// the density system followed by the momentum system gives, for every diffusion and viscous
/// term, on a moving, splashing state with walls and ghosts.
#[test]
fn one_pass_interactions_equal_the_separate_density_and_momentum_loops() {
    use sph_ecs::numerics::diffusion::{DiffusionTerm, Fourtakas, MolteniColagrossi};
    use sph_ecs::numerics::kernels::WendlandC2;
    use sph_ecs::numerics::pair_term::PairTerm;
    use sph_ecs::numerics::solver_arrays::SolverArrays;
    use sph_ecs::numerics::viscosity::{Artificial, Morris, PaperLaminar, ViscousTerm};
    use sph_ecs::systems::interactions::interactions_stage;
    use sph_ecs::systems::momentum::momentum_stage;

    fn compare<K: Kernel, D: DiffusionTerm + PairTerm, V: ViscousTerm + PairTerm>(
        a: &SolverArrays,
        p: &SimParams,
    ) {
        let mut separate = a.clone();
        density::density_stage::<K, D>(&mut separate, p);
        ghosts::mirror_ghosts_stage(&mut separate);
        free_surface::free_surface_stage(&mut separate, p);
        momentum_stage::<K, V>(&mut separate, p);
        let mut one = a.clone();
        // Row by row: the order of the separate loops (tests/suite/pair_sums.rs checks the default).
        one.pair_sums = sph_ecs::numerics::solver_arrays::PairSums::PerRow;
        density::eos_stage(&mut one, p);
        ghosts::mirror_ghosts_stage(&mut one);
        free_surface::free_surface_stage(&mut one, p);
        let terms = ((D::new(p), V::new(p)), ());
        interactions_stage::<K, _>(&mut one, p, &terms);
        let name = format!("{} / {} / {}", K::NAME, D::NAME, V::NAME);
        assert!(
            separate.drho.iter().any(|d| *d != 0.0),
            "{name}: nothing to compare"
        );
        for i in 0..a.len() {
            assert_eq!(
                separate.drho[i].to_bits(),
                one.drho[i].to_bits(),
                "{name}: dρ/dt of {i}"
            );
            assert_eq!(separate.acc[i], one.acc[i], "{name}: du/dt of {i}");
            assert_eq!(
                separate.p[i].to_bits(),
                one.p[i].to_bits(),
                "{name}: p of {i}"
            );
        }
    }

    let mut sim = TinyWorld::from_scene(&TinyWorld::scene(&[])).into_simulation();
    for _ in 0..300 {
        sim.step().expect("healthy");
    }
    let mut p = sim.world.resource::<SimParams>().clone();
    let a = sim.world.resource::<SolverArrays>().clone();
    assert!(
        a.vel.iter().any(|u| u.length() > 0.01),
        "the column must be moving"
    );
    (p.delta, p.alpha, p.viscosity) = (0.1, 0.02, 1e-3);
    compare::<CubicSpline, NoDiffusion, PaperLaminar>(&a, &p);
    compare::<CubicSpline, Fourtakas, Artificial>(&a, &p);
    compare::<WendlandC2, MolteniColagrossi, Morris>(&a, &p);
    p.no_slip = 1.0;
    compare::<WendlandC2, Fourtakas, Morris>(&a, &p);
}
