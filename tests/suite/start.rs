//! How the fluid starts: the hexagonal lattice and the damped settling phase (scenes'
//! `lattice` and `settling`).

use glam::DVec2;
use sph_ecs::ecs::components::{Kind, Mass, Position, Velocity};
use sph_ecs::ecs::resources::TimeStep;
use sph_ecs::scene::start::{HEXAGONAL_ROW_SHIFT, StartCell, hexagonal_cells};
use sph_ecs::testing::TinyWorld;

/// Positions and masses of a world's fluid.
fn fluid(w: &mut TinyWorld) -> Vec<(DVec2, f64)> {
    let mut q = w.world.query::<(&Kind, &Position, &Mass)>();
    q.iter(&w.world)
        .filter(|(k, _, _)| **k == Kind::Fluid)
        .map(|(_, x, m)| (x.0, m.0))
        .collect()
}

#[test]
fn the_hexagonal_lattice_is_near_regular_with_six_neighbours_and_particles_of_area_l0_squared() {
    for (w, h, l0) in [(0.1, 0.1, 0.005), (0.1, 0.1, 0.0025), (0.2, 0.05, 0.001)] {
        let (nx, ny, ax, ay) = hexagonal_cells(w, h, l0);
        assert!(
            (ax * ay / (l0 * l0) - 1.0).abs() < 0.02,
            "area {} l0²",
            ax * ay / (l0 * l0)
        );
        let row_shift = HEXAGONAL_ROW_SHIFT;
        let cell = StartCell { ax, ay, row_shift };
        let sites: Vec<DVec2> = (0..ny.min(8))
            .flat_map(|j| (0..nx.min(8)).map(move |i| cell.site(i, j).into()))
            .collect();
        // The regular lattice of area l0² has its six neighbours at 1.075 l0; a square lattice
        // has four at l0 and four at 1.41 l0.
        for (k, a) in sites.iter().enumerate() {
            let near: Vec<f64> = sites
                .iter()
                .enumerate()
                .filter(|&(m, _)| m != k)
                .map(|(_, b)| (*a - *b).length() / l0)
                .filter(|&d| d < 1.3)
                .collect();
            assert!(near.iter().all(|&d| d > 1.0), "too close: {near:?}");
            let (i, j) = (k as u64 % nx.min(8), k as u64 / nx.min(8));
            if (1..nx.min(8) - 1).contains(&i) && (1..ny.min(8) - 1).contains(&j) {
                assert_eq!(near.len(), 6, "interior site {i}, {j}: {near:?}");
            }
        }
    }
}

#[test]
fn a_hexagonal_start_holds_the_square_starts_mass_and_the_square_start_is_the_default() {
    // At l0 = 5 mm the hexagonal particle's area is 0.992 l0²: the masses must make up for it.
    let sets = ["spacing=0.005", "column.width=0.06", "column.height=0.05"];
    let square = TinyWorld::scene(&sets);
    assert_eq!(square.lattice, sph_ecs::scene::start::Lattice::Square);
    let mut sq = TinyWorld::from_scene(&square);
    let hex_scene = TinyWorld::scene(&[sets[0], sets[1], sets[2], "lattice=Hexagonal"]);
    let mut hex = TinyWorld::from_scene(&hex_scene);
    let (a, b) = (fluid(&mut sq), fluid(&mut hex));
    let l0 = square.spacing;
    // The square start is the paper's lattice, (i + ½, j + ½) l0.
    for (x, _) in &a {
        let (i, j) = (x.x / l0 - 0.5, x.y / l0 - 0.5);
        assert!(
            (i - i.round()).abs() < 1e-9 && (j - j.round()).abs() < 1e-9,
            "{x}"
        );
    }
    let total = |v: &[(DVec2, f64)]| v.iter().map(|p| p.1).sum::<f64>();
    assert_ne!(a.len(), b.len(), "another lattice");
    assert!(
        (b[0].1 / a[0].1 - 1.0).abs() > 1e-3,
        "the masses are scaled"
    );
    assert!(
        (total(&a) / total(&b) - 1.0).abs() < 1e-12,
        "{} vs {}",
        total(&a),
        total(&b)
    );
    // Odd rows are shifted: the hexagonal start has two distinct x offsets.
    let mut firsts: Vec<f64> = b.iter().map(|p| p.0.x).filter(|x| *x < l0).collect();
    firsts.sort_by(f64::total_cmp);
    firsts.dedup_by(|p, q| (*p - *q).abs() < 1e-12);
    assert_eq!(firsts.len(), 2, "{firsts:?}");
}

#[test]
fn the_settling_phase_divides_the_fluid_velocity_by_one_plus_rate_dt_each_step_until_its_end() {
    for integrator in ["Symplectic", "Verlet(40)"] {
        let integ = format!("integrator={integrator}");
        let s = TinyWorld::scene(&[
            "boundary=NoWalls",
            "gravity=0.0",
            "sound_speed=Fixed(10.0)",
            "viscosity=0.0",
            "settling=Damped(rate:500.0,until:Seconds(5e-4))",
            &integ,
        ]);
        let mut w = TinyWorld::empty(&s);
        // One fluid particle alone: no pair, no force, only the damping changes its velocity
        // (Verlet's leapfrog steps from the step before's velocity, which must be damped too).
        let u0 = DVec2::new(0.3, -0.1);
        let e = w.spawn(Kind::Fluid, DVec2::new(0.05, 0.05), u0, 1000.0);
        let dt = w.world.resource::<TimeStep>().dt;
        let factor = 1.0 / (1.0 + 500.0 * dt);
        let mut want = u0;
        for step in 1..=8 {
            w.step();
            // Steps that end at or before 5e-4 s (five of 1e-4 s) are damped.
            if step as f64 * dt <= 5e-4 + 1e-12 {
                want *= factor;
            }
            w.writeback();
            let u = w.get::<Velocity>(e).0;
            assert!(
                (u - want).length() < 1e-15,
                "{integrator} step {step}: {u} against {want}"
            );
        }
    }
}

#[test]
fn a_scene_without_settling_skips_the_damping_and_bad_starts_are_refused() {
    let plan = TinyWorld::from_scene(&TinyWorld::scene(&[]))
        .into_simulation()
        .plan();
    assert!(
        plan.contains("skipped  damp_settling: settling: Off"),
        "{plan}"
    );
    let text = "Scene(name: \"x\", spacing: 0.01, viscosity: 0.0, time_step: 1e-4, end: \
                Seconds(0.01), tank: (length: 0.1, height: 0.1), column: (width: 0.04, height: \
                0.04))";
    let path = std::path::Path::new("x.ron");
    for (sets, field) in [
        (
            &["settling=Damped(rate:-1.0,until:Seconds(1.0))"][..],
            "settling",
        ),
        (
            &["settling=Damped(rate:0.0,until:Seconds(1.0))"],
            "settling",
        ),
        (
            &["settling=Damped(rate:1.0,until:Seconds(-1.0))"],
            "settling",
        ),
        (
            &[
                "gravity=0.0",
                "sound_speed=Fixed(10.0)",
                "settling=Damped(rate:1.0,until:Tn(1.0))",
            ],
            "settling",
        ),
        (
            &[
                "lattice=Hexagonal",
                "density_scheme=Summation",
                "free_surface=Off",
            ],
            "lattice",
        ),
        (
            &["lattice=Hexagonal", "column=(width: 0.015, height: 0.04)"],
            "lattice",
        ),
    ] {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let e = sph_ecs::scene::parse(text, path, &sets).expect_err(&sets.join(" "));
        assert!(e.to_string().contains(field), "{sets:?}: {e}");
    }
    // Each refused start is accepted with the one setting that makes it valid.
    for sets in [
        &["settling=Damped(rate:1.0,until:Tn(1.0))"][..],
        &["lattice=Hexagonal", "column=(width: 0.1, height: 0.04)"],
    ] {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let ok = sph_ecs::scene::parse(text, path, &sets);
        assert!(ok.is_ok(), "{sets:?}: {:?}", ok.err());
    }
    let mut periodic: Vec<String> = sph_ecs::testing::PERIODIC_BOX.map(String::from).to_vec();
    // The same box on the square lattice is a valid scene: the lattice is what is refused.
    let square = sph_ecs::scene::parse(text, path, &periodic);
    assert!(square.is_ok(), "{:?}", square.err());
    periodic.push("lattice=Hexagonal".to_string());
    let e = sph_ecs::scene::parse(text, path, &periodic).expect_err("periodic hexagonal");
    assert!(e.to_string().contains("lattice"), "{e}");
}

#[test]
fn a_column_reads_its_own_width_and_height_at_the_start_on_either_lattice() {
    use sph_ecs::app::simulation::Simulation;
    use sph_ecs::output::diagnostics::sample;
    use sph_ecs::validate::still_tank;
    // At l0 = 5 mm the hexagonal column of height 0.1 m has 21 rows, that of 0.095 m 20.
    for lattice in ["Square", "Hexagonal"] {
        for (l0, height) in [("0.005", 0.1), ("0.005", 0.095), ("0.0025", 0.1)] {
            let lat = format!("lattice={lattice}");
            let sp = format!("spacing={l0}");
            let ch = format!("column.height={height}");
            let scene = TinyWorld::scene(&[&sp, "column.width=0.1", &ch, "time_step=1e-5", &lat]);
            let mut sim = Simulation::new(&scene);
            let s = sample(
                &sim.snapshot(),
                scene.spacing,
                scene.start_cell(),
                scene.gravity,
            );
            // The hexagonal column's odd rows end ax/4 from its side: with a half-spacing edge
            // the front would read 0.1 + ax/4.
            assert!((s.front - 0.1).abs() < 1e-12, "{lattice} {l0}: {}", s.front);
            assert!(
                (s.column_height - height).abs() < 1e-12,
                "{lattice} {l0}: {}",
                s.column_height
            );
            if height == still_tank::DEPTH {
                let e = still_tank::errors(
                    &sim.snapshot(),
                    scene.rho0,
                    scene.gravity,
                    (scene.spacing, scene.h()),
                    scene.start_cell(),
                );
                assert!(e.surface_drift.abs() < 1e-12, "{lattice} {l0}: {e:?}");
            }
        }
    }
}

#[test]
fn the_settling_phase_is_its_own_plugin_and_outlives_a_replaced_integrator() {
    use sph_ecs::app::simulation::Simulation;
    use sph_ecs::app::sph_app::SphApp;
    use sph_ecs::plugins::api::SphPlugin;
    /// An integrator that adds nothing: what a user's own integrator plugin replaces.
    struct NoIntegrator;
    impl SphPlugin for NoIntegrator {
        fn name(&self) -> &'static str {
            "integrator"
        }
        fn build(&self, _: &mut bevy_ecs::world::World) {}
    }
    let s = TinyWorld::scene(&["settling=Damped(rate:20.0,until:Seconds(1.0))"]);
    let plan = Simulation::from_app(&SphApp::new(), &s).unwrap().plan();
    let (integrate, damp) = (plan.find("symplectic"), plan.find("runs     damp_settling"));
    assert!(
        integrate.is_some() && damp.is_some() && integrate < damp,
        "the damping runs after the integrator:\n{plan}"
    );
    let app = SphApp::new().replace_plugin("integrator", NoIntegrator);
    let plan = Simulation::from_app(&app, &s).unwrap().plan();
    assert!(plan.contains("runs     damp_settling"), "{plan}");
    assert!(!plan.contains("symplectic"), "{plan}");
    let app = SphApp::new().disable_plugin("settling");
    let plan = Simulation::from_app(&app, &s).unwrap().plan();
    assert!(!plan.contains("damp_settling"), "{plan}");
}

/// The budget check's estimate counts every particle setup builds: for layered walls exactly
/// as setup lays them (with a ceiling, periodic in x, a hexagonal start), so a scene at the limit
/// cannot slip past it.
#[test]
fn the_particle_estimate_covers_the_ceiling_and_the_hexagonal_start() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (file, sets) in [
        ("scenes/poiseuille.ron", &[][..]),
        ("scenes/poiseuille.ron", &["boundary=Dynamic(4)"][..]),
        ("scenes/dambreak_accurate.ron", &[][..]),
        ("scenes/dambreak_modern.ron", &["ceiling=true"][..]),
    ] {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let scene = sph_ecs::scene::load(&root.join(file), &sets).unwrap().scene;
        let info = sph_ecs::app::simulation::Simulation::new(&scene).info();
        let estimate = scene.particle_estimate();
        assert_eq!(
            estimate,
            (info.fluid + info.wall + info.ghost) as u64,
            "{file} {sets:?}: {info:?}"
        );
    }
}
