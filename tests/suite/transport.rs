//! The transport-velocity formulation and summation density on tiny periodic worlds.

use glam::DVec2;
use sph_ecs::ecs::components::{Kind, Mass, Position, Velocity};
use sph_ecs::numerics::kernels::WendlandC2;
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::numerics::transport::TransportStress;
use sph_ecs::systems::pair_pass::pair_pass_stage;
use sph_ecs::systems::periodic::add_periodic_images;
use sph_ecs::systems::summation::summation_density;
use sph_ecs::systems::transport::transport_velocity;
use sph_ecs::testing::TinyWorld;

/// A 0.2 m doubly periodic box filled with a 20 × 20 lattice at rest, with `extra` settings.
fn periodic_world(extra: &[&str]) -> TinyWorld {
    TinyWorld::from_scene(&TinyWorld::periodic_box_scene(extra))
}

const TVF: &str = "shifting=TransportVelocity(())";

/// Moves the particle at `site` by `by` (before the gather).
fn displace(w: &mut TinyWorld, site: DVec2, by: DVec2) {
    let mut q = w.world.query::<&mut Position>();
    for mut x in q.iter_mut(&mut w.world) {
        if (x.0 - site).length() < 1e-9 {
            x.0 += by;
        }
    }
}

#[test]
fn the_transport_velocity_vanishes_on_a_perfect_periodic_lattice() {
    let mut w = periodic_world(&[TVF]);
    w.gather();
    w.run(add_periodic_images);
    let before = w.world.resource::<SolverArrays>().pos.clone();
    w.run(transport_velocity::<WendlandC2>);
    let a = w.world.resource::<SolverArrays>();
    let worst = a.transport.iter().map(|d| d.length()).fold(0.0, f64::max);
    // Σ ∇W over a symmetric stencil cancels up to rounding: δu is rounding of p_b Δt Σ/m.
    assert!(worst < 1e-9, "largest δu {worst} m/s");
    let moved = before
        .iter()
        .zip(&a.pos)
        .map(|(x, y)| (*x - *y).length())
        .fold(0.0, f64::max);
    assert!(moved < 1e-13, "largest move {moved} m");
}

#[test]
fn a_displaced_particle_is_transported_back_towards_its_lattice_site() {
    let mut w = periodic_world(&[TVF]);
    let (site, by) = (DVec2::new(0.105, 0.105), DVec2::new(0.002, 0.001));
    displace(&mut w, site, by);
    w.gather();
    w.run(add_periodic_images);
    let a = w.world.resource::<SolverArrays>();
    let slot = a
        .pos
        .iter()
        .position(|x| (*x - site - by).length() < 1e-9)
        .expect("the displaced particle");
    w.run(transport_velocity::<WendlandC2>);
    let a = w.world.resource::<SolverArrays>();
    let du = a.transport[slot];
    assert!(du.dot(by) < 0.0, "δu {du} should point back against {by}");
    // It moved by Δt δu, and no further than the law's limit (0.05 h).
    let moved = a.pos[slot] - (site + by);
    let dt = 2e-4;
    assert!((moved - du * dt).length() < 1e-15, "{moved} vs {}", du * dt);
    assert!(moved.length() <= 0.05 * 0.013 * (1.0 + 1e-12));
}

/// Σ_a m_a du_a/dt of the stress term alone, and the largest |m_a du_a/dt|, on a disordered
/// periodic lattice with a swirling velocity and made-up δu.
fn stress_momentum(w: &mut TinyWorld) -> (DVec2, f64) {
    let mut q = w.world.query::<(&mut Position, &mut Velocity)>();
    for (mut x, mut u) in q.iter_mut(&mut w.world) {
        let p = x.0;
        x.0 += DVec2::new((37.0 * p.y).sin(), (53.0 * p.x).cos()) * 1e-3;
        u.0 = DVec2::new((31.4 * p.x).sin(), (31.4 * p.y).cos());
    }
    w.gather();
    w.run(add_periodic_images);
    let mut a = w.world.resource_mut::<SolverArrays>();
    let n = a.len();
    // Periodic in the 0.2 m box, so images carry their source's δu.
    let k = std::f64::consts::TAU / 0.2;
    a.transport = (0..n)
        .map(|i| DVec2::new((k * a.pos[i].x).cos(), (2.0 * k * a.pos[i].y).sin()) * 0.01)
        .collect();
    a.acc = vec![DVec2::ZERO; n];
    a.drho = vec![0.0; n];
    pair_pass_stage::<WendlandC2, _>(&mut a, 0.013, &TransportStress);
    let real =
        |i: usize| a.kind[i] == Kind::Fluid && a.entity[i] != bevy_ecs::entity::Entity::PLACEHOLDER;
    let (mut sum, mut big) = (DVec2::ZERO, 0.0f64);
    for i in (0..n).filter(|&i| real(i)) {
        sum += a.acc[i] * a.mass[i];
        big = big.max((a.acc[i] * a.mass[i]).length());
    }
    (sum, big)
}

#[test]
fn the_stress_term_conserves_momentum_and_is_not_zero() {
    let mut w = periodic_world(&[TVF]);
    let (sum, big) = stress_momentum(&mut w);
    assert!(big > 0.0, "the term did nothing");
    // Pairs cancel: (V_a² + V_b²) ½ (A_a + A_b)·∇W_ab is odd in (a, b); images stand in for
    // their sources across the box edge, so the sum over real particles cancels too.
    assert!(
        sum.length() < 1e-9 * big * 400.0,
        "Σ m a = {sum}, largest {big}"
    );
}

#[test]
fn summation_gives_the_reference_density_on_the_lattice_and_follows_a_clump() {
    let mut w = periodic_world(&["density_scheme=Summation"]);
    let site = DVec2::new(0.105, 0.105);
    displace(&mut w, site, DVec2::new(0.004, 0.0));
    w.gather();
    w.run(add_periodic_images);
    w.run(summation_density::<WendlandC2>);
    let a = w.world.resource::<SolverArrays>();
    let far = a
        .pos
        .iter()
        .position(|x| (*x - DVec2::new(0.025, 0.025)).length() < 1e-9)
        .expect("a far particle");
    assert!(
        (a.rho[far] / 1000.0 - 1.0).abs() < 1e-12,
        "ρ {}",
        a.rho[far]
    );
    // The right neighbour of the moved particle now has it 0.6 l0 away: it gets denser.
    let right = a
        .pos
        .iter()
        .position(|x| (*x - site - DVec2::new(0.01, 0.0)).length() < 1e-9)
        .expect("the right neighbour");
    assert!(a.rho[right] > 1000.0 * 1.01, "ρ {}", a.rho[right]);
}

#[test]
fn summation_starts_from_the_initial_pressure_field() {
    // Each particle's mass carries its start density, so the summed field is the set one to
    // within the kernel's smoothing.
    let mut w = periodic_world(&[
        "density_scheme=Summation",
        "initial_flow=TaylorGreen(1.0)",
        "spacing=0.005",
        "time_step=1e-4",
    ]);
    let mut q = w.world.query::<&Mass>();
    let (lo, hi) = q
        .iter(&w.world)
        .fold((f64::MAX, 0.0f64), |(l, h), m| (l.min(m.0), h.max(m.0)));
    assert!(hi > lo * 1.005, "masses {lo} .. {hi} should follow ρ");
    w.gather();
    w.run(add_periodic_images);
    let set = w.world.resource::<SolverArrays>().rho.clone();
    w.run(summation_density::<WendlandC2>);
    let a = w.world.resource::<SolverArrays>();
    let worst = (0..set.len())
        .map(|i| (a.rho[i] - set[i]).abs())
        .fold(0.0, f64::max);
    let spread =
        set.iter().cloned().fold(0.0, f64::max) - set.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        worst < 0.1 * spread,
        "largest change {worst} of a spread {spread}"
    );
}

#[test]
fn the_options_are_refused_where_a_free_surface_may_be() {
    let base = sph_ecs::testing::TinyWorld::scene(&[]);
    assert!(base.free_surface != sph_ecs::scene::FreeSurfaceChoice::Off);
    for set in ["density_scheme=Summation", TVF] {
        let sets = ["boundary=NoWalls".to_string(), set.to_string()];
        let text = "Scene(name: \"t\", spacing: 0.01, viscosity: 0.0, time_step: 1e-4, end: Seconds(0.01), tank: (length: 0.1, height: 0.1), column: (width: 0.04, height: 0.04))";
        let e = sph_ecs::scene::parse(text, std::path::Path::new("t.ron"), &sets)
            .expect_err("a free-surface scene must refuse it");
        let msg = e.to_string();
        assert!(msg.contains("closed or periodic"), "{msg}");
    }
}

/// The Taylor–Green scene at 20² with the transport velocity and summation density.
fn tvf_taylor_green(extra: &[&str]) -> sph_ecs::scene::Scene {
    let mut sets: Vec<String> = [
        "spacing=0.05",
        "time_step=1.8e-3",
        "end=Seconds(0.09)",
        "snapshots=[]",
        TVF,
        "density_scheme=Summation",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    sets.extend(extra.iter().map(|s| s.to_string()));
    sph_ecs::scene::load(std::path::Path::new("scenes/taylor_green.ron"), &sets)
        .expect("the scene")
        .scene
}

#[test]
fn a_transport_velocity_run_steps_through_the_whole_schedule_in_order() {
    let scene = tvf_taylor_green(&[]);
    let mut sim = sph_ecs::app::simulation::Simulation::new(&scene);
    let plan = sim.plan();
    let at = |name: &str| {
        plan.find(name)
            .unwrap_or_else(|| panic!("{name} missing:\n{plan}"))
    };
    assert!(at("runs     refresh_periodic_images") < at("runs     summation_density"));
    assert!(at("runs     summation_density") < at("runs     equation_of_state"));
    assert!(at("runs     interactions") < at("runs     pair_pass<WendlandC2, TransportStress>"));
    let kinetic = |sim: &mut sph_ecs::app::simulation::Simulation| {
        let mut q = sim.world.query::<(&Kind, &Velocity, &Mass)>();
        q.iter(&sim.world)
            .filter(|r| *r.0 == Kind::Fluid)
            .map(|(_, v, m)| 0.5 * m.0 * v.0.length_squared())
            .sum::<f64>()
    };
    let e0 = kinetic(&mut sim);
    for _ in 0..scene.step_count() {
        sim.step().expect("a healthy run");
    }
    // Viscous decay over 0.09 s is e^(−4νk²t) = 0.868 of the energy; a coarse lattice is allowed
    // a wide band, a blown-up or frozen one is not.
    let ratio = kinetic(&mut sim) / e0;
    assert!(ratio > 0.7 && ratio < 0.95, "kinetic energy ratio {ratio}");
}

#[test]
fn without_the_stress_term_there_is_no_stress_pass() {
    let scene = tvf_taylor_green(&["shifting=TransportVelocity((stress: false))"]);
    let plan = sph_ecs::app::simulation::Simulation::new(&scene).plan();
    assert!(plan.contains("runs     transport_velocity"), "{plan}");
    assert!(!plan.contains("TransportStress"), "{plan}");
    let plain =
        sph_ecs::app::simulation::Simulation::new(&tvf_taylor_green(&["shifting=Off"])).plan();
    assert!(plain.contains("skipped  transport_velocity"), "{plain}");
    assert!(!plain.contains("TransportStress"), "{plain}");
}

#[test]
fn summation_refuses_density_diffusion_and_shifts_are_bounded_by_the_skin() {
    let load = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        sph_ecs::scene::load(std::path::Path::new("scenes/taylor_green.ron"), &sets)
    };
    let e = load(&[
        "density_scheme=Summation",
        "density_diffusion=Fourtakas(0.1)",
    ])
    .unwrap_err();
    assert!(e.to_string().contains("density_diffusion: Off"), "{e}");
    let e = load(&["shifting=TransportVelocity((max_shift: 0.2))"]).unwrap_err();
    assert!(e.to_string().contains("max_shift ≤ 0.1"), "{e}");
    let e = load(&[
        "shifting=DeltaPlus((coefficient: Some(0.5), max_shift: 0.08, velocity_correction: true))",
    ])
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("half that with the velocity correction"),
        "{e}"
    );
    assert!(load(&["shifting=DeltaPlus((coefficient: Some(0.5), max_shift: 0.08))"]).is_ok());
}
