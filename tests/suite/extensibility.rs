//! Obstacles, their loads, gauges and the plan on real scenes.

use glam::DVec2;
use sph_ecs::app::simulation::Simulation;
use sph_ecs::ecs::components::*;
use sph_ecs::systems::gauges::GaugeLog;
use sph_ecs::systems::obstacles::ObstacleLoads;
use sph_ecs::testing::TinyWorld;

/// Still water 0.1 m deep over a 0.04 m × 0.03 m block on the floor, at l0 = 5 mm, with the
/// paper's physics and `extra` settings.
fn tank_with_block_and(extra: &[&str]) -> Simulation {
    let mut sets = vec![
        "spacing=0.005",
        "time_step=5e-5",
        "tank=(length: 0.2, height: 0.15)",
        "column=(width: 0.2, height: 0.1)",
        "obstacles=[Rectangle(x: 0.08, y: 0.0, width: 0.04, height: 0.03)]",
        "gauges=[Pressure(name: \"p\", x: 0.04, y: 0.05), Elevation(name: \"eta\", x: 0.04)]",
        "output_every=1",
    ];
    sets.extend_from_slice(extra);
    TinyWorld::from_scene(&TinyWorld::scene(&sets)).into_simulation()
}

fn tank_with_block() -> Simulation {
    tank_with_block_and(&[])
}

/// Modern physics: smooth pressure, so gauges can be checked against hydrostatics.
const MODERN: [&str; 8] = [
    "kernel=WendlandC2",
    "h_ratio=1.3",
    "viscous_model=Artificial(0.02)",
    "density_diffusion=Fourtakas(0.1)",
    "boundary=Dynamic(3)",
    "free_surface=Off",
    "sound_speed=FromDepth(100.0)",
    "time_step=8e-5",
];

#[test]
fn obstacles_displace_fluid_and_mirror_their_ghosts() {
    let mut sim = tank_with_block();
    let mut q = sim
        .world
        .query::<(&Kind, &Position, Option<&Obstacle>, Option<&GhostOf>)>();
    let (mut wall, mut ghost) = (0, 0);
    for (k, x, o, g) in q.iter(&sim.world) {
        let inside = x.0.x > 0.08 && x.0.x < 0.12 && x.0.y < 0.03;
        if *k == Kind::Fluid {
            assert!(!inside, "fluid inside the obstacle at {:?}", x.0);
        } else if o.is_some() {
            match k {
                Kind::Wall => wall += 1,
                Kind::Ghost => {
                    ghost += 1;
                    assert!(g.is_some(), "obstacle ghosts mirror a wall particle");
                }
                Kind::Fluid => unreachable!(),
            }
        }
    }
    assert_eq!(
        wall, 19,
        "the outline's 28 points but the 9 on the tank floor"
    );
    assert!(ghost > 0);
}

#[test]
fn loads_and_gauges_on_still_water_are_hydrostatic() {
    let mut sim = tank_with_block_and(&MODERN);
    for _ in 0..400 {
        sim.step().unwrap();
    }
    assert_eq!(sim.world.resource::<ObstacleLoads>().force.len(), 1);
    // The water above the block pushes it down with ρ0 g (H − 0.03) × 0.04 = 27.5 N/m; the side
    // forces cancel. The paper's scheme rings after the start, so average the last 200 steps.
    let expect = 1000.0 * 9.81 * (0.1 - 0.03) * 0.04;
    let rows = &sim.world.resource::<GaugeLog>().rows;
    let tail = &rows[rows.len() - 200..];
    let mean = |c: usize| tail.iter().map(|r| r[c]).sum::<f64>() / tail.len() as f64;
    let f = DVec2::new(mean(3), mean(4));
    eprintln!("mean force {f:?}, expect {expect}");
    assert!(f.y < 0.0);
    assert!(
        (f.y + expect).abs() < 0.25 * expect,
        "Fy = {} vs −{expect}",
        f.y
    );
    assert!(f.x.abs() < 0.1 * expect, "Fx = {}", f.x);
    let _: &ObstacleLoads = sim.world.resource::<ObstacleLoads>();
    let log = sim.world.resource::<GaugeLog>();
    assert_eq!(
        log.header(),
        "t_s,p_Pa,eta_m,obstacle0_Fx_N_per_m,obstacle0_Fy_N_per_m,obstacle0_M_N"
    );
    let p_expect = 1000.0 * 9.81 * 0.05;
    let (p, eta) = (mean(1), mean(2));
    eprintln!("mean gauges p {p} eta {eta}");
    assert!(
        (p - p_expect).abs() < 0.1 * p_expect,
        "gauge p = {p} vs {p_expect}"
    );
    assert!((eta - 0.1).abs() < 0.01, "elevation {eta}");
}

#[test]
fn plan_lists_obstacle_and_gauge_systems() {
    let text = tank_with_block().plan();
    assert!(text.contains("runs     obstacle_loads"), "{text}");
    assert!(text.contains("runs     sample_gauges"), "{text}");
    let plain = TinyWorld::from_scene(&TinyWorld::scene(&[]))
        .into_simulation()
        .plan();
    assert!(!plain.contains("obstacle_loads"), "{plain}");
    let _ = DVec2::ZERO;
}
