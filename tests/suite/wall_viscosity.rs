//! The Morris–Fox–Zhu no-slip walls (`viscous_model: MorrisWalls(β_max)`) on a small periodic
//! channel: what the wall shear must be for flows whose answer is known exactly.

use glam::DVec2;
use sph_ecs::ecs::components::Kind;
use sph_ecs::ecs::resources::SimParams;
use sph_ecs::numerics::kernels::WendlandC2;
use sph_ecs::numerics::pair_term::PairTerm;
use sph_ecs::numerics::solver_arrays::SolverArrays;
use sph_ecs::numerics::viscosity::{Morris, ViscousTerm as _};
use sph_ecs::numerics::wall_viscosity::MorrisWalls;
use sph_ecs::scene::Scene;
use sph_ecs::systems::interactions::interactions_stage;
use sph_ecs::systems::periodic::add_periodic_images;
use sph_ecs::systems::wall_pressure::no_slip_stage;
use sph_ecs::testing::TinyWorld;

const L: f64 = 0.1;
const MU: f64 = 1e-3;

/// A 0.1 m channel, periodic in x, 10 × 10 fluid particles on 3 layers of no-slip wall below
/// (and above with `ceiling`), still water (p = 0, no gravity).
fn channel(ceiling: bool) -> Scene {
    let ceiling = format!("ceiling={ceiling}");
    TinyWorld::scene(&[
        "gravity=0.0",
        "kernel=WendlandC2",
        "h_ratio=1.3",
        "viscosity=1e-3",
        "viscous_model=MorrisWalls(6.0)",
        "no_slip=true",
        "boundary=Dynamic(3)",
        "periodic=(x: true)",
        "free_surface=Off",
        "sound_speed=Fixed(1.0)",
        "tank=(length: 0.1, height: 0.1)",
        "column=(width: 0.1, height: 0.1)",
        &ceiling,
    ])
}

/// The pair pass of `term` with every particle (images included) at velocity `u(kind, x)`,
/// after the Adami no-slip velocities when `adami`: (position, du/dt) of each fluid particle.
fn fluid_rates<T: PairTerm>(
    s: &Scene,
    term: &T,
    adami: bool,
    u: impl Fn(Kind, DVec2) -> DVec2,
) -> Vec<(DVec2, DVec2)> {
    let mut w = TinyWorld::from_scene(s);
    w.gather();
    w.run(add_periodic_images);
    let params = w.world.resource::<SimParams>().clone();
    let mut arrays = w.world.resource_mut::<SolverArrays>();
    for i in 0..arrays.len() {
        arrays.vel[i] = u(arrays.kind[i], arrays.pos[i]);
    }
    if adami {
        no_slip_stage::<WendlandC2>(&mut arrays, &params);
    }
    interactions_stage::<WendlandC2, T>(&mut arrays, &params, term);
    // Images lie outside [0, L) in x; their rates are not the particles'.
    (0..arrays.len())
        .filter(|&i| arrays.kind[i] == Kind::Fluid && (0.0..L).contains(&arrays.pos[i].x))
        .map(|i| (arrays.pos[i], arrays.acc[i]))
        .collect()
}

fn walls_term(s: &Scene) -> MorrisWalls {
    let w = TinyWorld::from_scene(s);
    MorrisWalls::new::<WendlandC2>(w.world.resource::<SimParams>(), 6.0)
}

#[test]
fn a_stream_moving_with_its_walls_feels_no_shear() {
    // Walls and fluid all at 0.01 m/s along the walls: the wall velocity is taken relative to
    // the wall's own motion, so nothing may push, not even the first row.
    let s = channel(true);
    let u = DVec2::new(0.01, 0.0);
    let rates = fluid_rates(&s, &walls_term(&s), false, |_, _| u);
    assert_eq!(rates.len(), 100);
    for (x, a) in rates {
        assert_eq!(a, DVec2::ZERO, "fluid at {x:?}");
    }
}

#[test]
fn couette_flow_is_steady_and_the_adami_walls_are_not() {
    // u = γ y between a floor at rest and a ceiling at γ H: ∇²u = 0, so every particle, the
    // rows next to the walls included, must feel no net viscous force.
    let s = channel(true);
    let gamma = 0.1;
    let couette = |k: Kind, x: DVec2| match k {
        Kind::Wall if x.y > L => DVec2::new(gamma * L, 0.0),
        Kind::Wall => DVec2::ZERO,
        _ => DVec2::new(gamma * x.y, 0.0),
    };
    // The scale of one row's wall force: ν γ / l0.
    let scale = MU / 1000.0 * gamma / 0.01;
    let worst = |rates: &[(DVec2, DVec2)]| rates.iter().map(|r| r.1.length()).fold(0.0, f64::max);
    let morris_walls = worst(&fluid_rates(&s, &walls_term(&s), false, couette));
    assert!(
        morris_walls < 1e-9 * scale,
        "|du/dt| {morris_walls:e} m/s², scale {scale:e}"
    );
    // The same flow with the Adami velocities (measured 1.6e-7 m/s², 1.6 % of the scale):
    // the Shepard average does not continue the profile through every layer.
    let params = TinyWorld::from_scene(&s)
        .world
        .resource::<SimParams>()
        .clone();
    let adami = worst(&fluid_rates(&s, &Morris::new(&params), true, couette));
    assert!(adami > 1e-3 * scale, "Adami walls: |du/dt| {adami:e} m/s²");
}

#[test]
fn the_floor_exerts_the_exact_shear_stress_on_a_linear_profile() {
    // u = γ y over a floor at rest, nothing above: the fluid pairs cancel in the total (they
    // are antisymmetric), so Σ m du/dt over the fluid is the floor's force, −μ γ L per metre
    // of depth. The particles' mass per area is m/l0² = ρ0 V/l0², not ρ0, so the stress on
    // the fluid is Σ m du/dt scaled by ρ0 l0²/m (each particle's du/dt is exact). The rows
    // next to the floor feel nothing (∇²u = 0); the force shows in the top rows, whose
    // neighbours above are missing.
    let s = channel(false);
    let gamma = 0.1;
    let rates = fluid_rates(&s, &walls_term(&s), false, |k, x| match k {
        Kind::Wall => DVec2::ZERO,
        _ => DVec2::new(gamma * x.y, 0.0),
    });
    let l0: f64 = 0.01;
    let force_per_mass_area: f64 = rates.iter().map(|r| r.1.x).sum::<f64>() * l0 * l0;
    let tau = -1000.0 * force_per_mass_area / L;
    assert!(
        (tau / (MU * gamma) - 1.0).abs() < 1e-9,
        "wall shear stress {tau:e} Pa, exact {:e}",
        MU * gamma
    );
}

#[test]
fn a_wall_factor_below_one_is_refused() {
    // β < 1 would let the wall pull less than a fluid neighbour at the same place.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/poiseuille.ron");
    let err = sph_ecs::scene::load(&path, &["viscous_model=MorrisWalls(0.5)".to_string()])
        .expect_err("refused");
    assert!(err.to_string().contains("β_max"), "{err}");
}
