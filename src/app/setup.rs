//! Builds the particle world from a scene: the fluid lattice with its hydrostatic start (18),
//! wall particles and their ghost rows, one mass for all (17), and the resources.

use bevy_ecs::prelude::*;
use glam::DVec2;
use std::collections::HashMap;
use std::sync::Arc;

use crate::ecs::components::*;
use crate::ecs::resources::{
    Features, ForceEval, Integrator, PhysicsChoice, SceneFeatures, SetupInfo, SimClock, SimParams,
    Stage, WallPlanes,
};
use crate::numerics::eos::Tait;
use crate::numerics::kernels::{ActiveKernel, Kernel};
use crate::numerics::solver_arrays::SolverArrays;
use crate::scene::start::Lattice;
use crate::scene::{
    Boundary, Diffusion, FreeSurfaceChoice, IntegratorChoice, KernelGradient, Scene, ViscousModel,
};
use crate::systems::health::Health;
use crate::systems::neighbours::GatherScratch;

/// The parameters a scene resolves to.
pub fn params_from_scene<K: Kernel>(s: &Scene) -> SimParams {
    let support = K::new(s.h()).support();
    let c = s.sound_speed_mps();
    let eos = Tait::new(s.rho0, c, s.gamma);
    let l0 = s.spacing;
    let margin = match s.boundary {
        Boundary::NoWalls => 1e3 * s.tank.length.max(s.tank.height),
        b => b.layers() as f64 * l0,
    };
    let mut domain = (
        DVec2::new(-margin, -margin),
        DVec2::new(
            s.tank.length + margin,
            10.0 * s.tank.height.max(s.column.height) + margin,
        ),
    );
    // Periodic images lie up to a kernel support (and skin) outside the box.
    let reach = 2.0 * support;
    if s.periodic.x {
        domain.0.x = -reach;
        domain.1.x = s.tank.length + reach;
    }
    if s.periodic.y {
        domain.0.y = -reach;
        domain.1.y = s.tank.height + reach;
    }
    SimParams {
        rho0: s.rho0,
        gravity: DVec2::new(s.body_force.0, s.body_force.1 - s.gravity),
        spacing: l0,
        h: s.h(),
        sound_speed: c,
        gamma: s.gamma,
        tait_b: eos.b,
        viscosity: s.viscosity,
        beta: match s.free_surface {
            FreeSurfaceChoice::DensityThreshold(b) => b,
            FreeSurfaceChoice::Off => 0.0,
        },
        delta: match s.density_diffusion {
            Diffusion::Off => 0.0,
            Diffusion::MolteniColagrossi(d) | Diffusion::Fourtakas(d) => d,
        },
        alpha: match s.viscous_model {
            ViscousModel::Artificial(a) => a,
            _ => 0.0,
        },
        dt: s.time_step,
        depth: s.column.height,
        domain,
        no_slip: if s.no_slip { 1.0 } else { 0.0 },
        background_pressure: s.background_pressure,
        kernel_support: support,
        walls: match s.boundary {
            Boundary::NoWalls => WallPlanes::default(),
            _ => WallPlanes::of_tank(
                s.tank.length,
                s.tank.height,
                s.ceiling,
                (s.periodic.x, s.periodic.y),
            ),
        },
    }
}

/// M = ρ0 / Σ_b W_ab at a particle of the initial square lattice (eq. 17).
pub fn lattice_mass<K: Kernel>(rho0: f64, l0: f64, h: f64) -> f64 {
    let k = K::new(h);
    let n = (k.support() / l0).ceil() as i32 + 1;
    let mut sum = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            sum += k.w(DVec2::new(i as f64 * l0, j as f64 * l0).length());
        }
    }
    rho0 / sum
}

/// Spawns all particles and inserts every resource a run needs, for kernel `K`; the schedules
/// and systems come from the plugins (`SphApp`).
pub fn build_base<K: Kernel>(s: &Scene) -> World {
    let mut world = World::new();
    let params = params_from_scene::<K>(s);
    let info = spawn_particles(&mut world, s, &params, scene_mass::<K>(s));
    let features = scene_features(s, info.ghost > 0);
    world.insert_resource(ActiveKernel(Arc::new(K::new(params.h))));
    insert_resources(&mut world, s, params, features, info);
    world
}

/// Entity indices below the particles' that stay free for the resources inserted after them.
///
/// bevy 0.20 keeps each resource on an entity of its own, in a sparse set whose index array is as
/// long as that entity's index: a resource spawned behind a million particles cost 4 MB (about
/// 75 B per particle over the built-in resources, docs/PERFORMANCE.md). Past this many, later
/// resources take fresh indices again: dearer, never wrong.
pub const LOW_INDICES: usize = 256;

/// bevy hands out the last 128 freed indices only after more are freed; holding this many more
/// leaves [`LOW_INDICES`] ready at once.
const ALLOCATOR_LOCAL_FREE: usize = 128;

/// Spawns the empty entities whose indices [`release_low_indices`] frees after the particles.
fn hold_low_indices(world: &mut World) -> Vec<Entity> {
    (0..LOW_INDICES + ALLOCATOR_LOCAL_FREE)
        .map(|_| world.spawn_empty().id())
        .collect()
}

/// Despawns the held entities, so the resources inserted next reuse their low indices.
fn release_low_indices(world: &mut World, held: Vec<Entity>) {
    for e in held {
        world.despawn(e);
    }
}

/// The optional parts of the physics a scene switches on.
pub fn scene_features(s: &Scene, has_ghosts: bool) -> Features {
    Features {
        ghosts: has_ghosts,
        viscosity: match s.viscous_model {
            ViscousModel::Laminar | ViscousModel::Morris | ViscousModel::MorrisWalls(_) => {
                s.viscosity > 0.0
            }
            ViscousModel::Artificial(a) => a > 0.0,
        },
        diffusion: s.density_diffusion != Diffusion::Off,
        adami_walls: matches!(s.boundary, Boundary::Adami(_)),
        free_surface: matches!(s.free_surface, FreeSurfaceChoice::DensityThreshold(_)),
        adaptive_dt: matches!(s.time_stepping, crate::scene::TimeStepping::Adaptive(_)),
        no_slip: s.no_slip && s.boundary != Boundary::NoWalls,
        kernel_correction: s.kernel_gradient == KernelGradient::Renormalised,
        shifting: matches!(s.shifting, crate::scene::Shifting::DeltaPlus(_)),
        transport_velocity: matches!(s.shifting, crate::scene::Shifting::TransportVelocity(_)),
        summation: s.density_scheme == crate::scene::DensityScheme::Summation,
        surface_geometry: s.surface_detection != crate::scene::SurfaceDetection::Off,
        settling: s.settling != crate::scene::start::Settling::Off,
    }
}

/// Inserts the resources for a scene into a world whose particles are spawned separately (by
/// [`spawn_particles`], or by hand in a test).
pub fn insert_resources(
    world: &mut World,
    s: &Scene,
    params: SimParams,
    features: Features,
    info: SetupInfo,
) {
    world.insert_resource(features);
    world.insert_resource(info);
    world.insert_resource(params);
    world.insert_resource(SimClock::default());
    world.insert_resource(crate::ecs::resources::TimeStep {
        dt: s.time_step,
        adaptive: match s.time_stepping {
            crate::scene::TimeStepping::Fixed => None,
            crate::scene::TimeStepping::Adaptive(c) => Some(c),
        },
        max_acc: 0.0,
    });
    world.insert_resource(Stage::default());
    world.insert_resource(ForceEval::default());
    world.insert_resource(SolverArrays {
        defer_sort: s.periodic.x || s.periodic.y,
        ..SolverArrays::default()
    });
    world.insert_resource(GatherScratch::default());
    world.insert_resource(Health::default());
    world.insert_resource(crate::ecs::resources::ComponentSync::default());
    if s.periodic.x || s.periodic.y {
        world.insert_resource(crate::systems::periodic::PeriodicBox {
            lo: DVec2::ZERO,
            len: DVec2::new(s.tank.length, s.tank.height),
            wrap: (s.periodic.x, s.periodic.y),
            images: Vec::new(),
            lists_at: None,
        });
    }
    world.insert_resource(s.health.clone());
    let integrator = match s.integrator {
        IntegratorChoice::Symplectic => Integrator::Symplectic,
        IntegratorChoice::Verlet(n) => Integrator::Verlet { euler_every: n },
    };
    world.insert_resource(integrator);
    if let crate::scene::start::Settling::Damped { rate, until } = s.settling {
        let until = until.seconds(s.time_rate());
        world.insert_resource(crate::systems::settling::SettlingDamping { rate, until });
    }
    world.insert_resource(PhysicsChoice {
        diffusion: s.density_diffusion,
        viscous: s.viscous_model,
        pressure: s.pressure_term,
        gradient: s.kernel_gradient,
    });
    world.insert_resource(SceneFeatures(s.features.iter().cloned().collect()));
    world.insert_resource(crate::ecs::resources::RegularisationChoice {
        shifting: s.shifting,
        surface: s.surface_detection,
    });
}

/// The particle mass of eq. (17) for a scene's kernel and spacing.
pub fn scene_mass<K: Kernel>(s: &Scene) -> f64 {
    lattice_mass::<K>(s.rho0, s.spacing, s.h())
}

/// Spawns fluid, wall and ghost particles; returns the counts.
/// `mass` is the particle mass of eq. (17) ([`scene_mass`]).
pub fn spawn_particles(world: &mut World, s: &Scene, params: &SimParams, mass: f64) -> SetupInfo {
    let l0 = s.spacing;
    let eos = Tait::of(params);
    let (g, depth) = (s.gravity, s.column.height);
    // Hydrostatic start (18) below the column; still water elsewhere.
    let state = |x: DVec2| {
        let under_column = x.x <= s.column.width + 1e-9 * l0 && x.y <= depth;
        let rho = if under_column {
            eos.hydrostatic_density(depth - x.y, g)
        } else {
            s.rho0
        };
        (Density(rho), Pressure(eos.pressure(rho)))
    };
    let held = hold_low_indices(world);
    let n_fluid = spawn_fluid(world, s, &eos, mass, &state);
    let nl = (s.tank.length / l0).round() as i64;
    let nh = (s.tank.height / l0).round() as i64;
    let (mut n_wall, mut n_ghost) = match s.boundary {
        Boundary::NoWalls => (0, 0),
        Boundary::GhostRows(rows) => {
            spawn_ghost_walls(world, nl, nh, rows as i64, l0, mass, &state)
        }
        Boundary::Dynamic(layers) | Boundary::Adami(layers) => {
            (spawn_layer_walls(world, s, layers, mass, &state), 0)
        }
    };
    let obstacles = (!s.obstacles.is_empty()).then(|| {
        let (w, g, set) = spawn_scene_obstacles(world, s, params.kernel_support, mass, &state);
        n_wall += w;
        n_ghost += g;
        set
    });
    if s.density_scheme == crate::scene::DensityScheme::Summation {
        masses_for_summation(world, s.rho0);
    }
    release_low_indices(world, held);
    if let Some(set) = obstacles {
        world.insert_resource(set);
        world.insert_resource(crate::systems::obstacles::ObstacleLoads::default());
    }
    if !s.gauges.is_empty() || !s.obstacles.is_empty() {
        world.insert_resource(crate::systems::gauges::GaugeLog {
            gauges: s.gauges.clone(),
            obstacles: s.obstacles.len(),
            every: s.output_every as u64,
            rows: Vec::new(),
        });
    }
    SetupInfo {
        fluid: n_fluid,
        wall: n_wall,
        ghost: n_ghost,
        mass,
    }
}

/// The density and pressure of the start at a point.
type StartState<'a> = dyn Fn(DVec2) -> (Density, Pressure) + 'a;

/// The fluid lattice of the column (cells an obstacle blocks left out), still or with the
/// Taylor–Green field; returns the count.
fn spawn_fluid(world: &mut World, s: &Scene, eos: &Tait, mass: f64, state: &StartState) -> usize {
    let l0 = s.spacing;
    let (sites, count, area) = fluid_sites(s);
    // Eq. (17)'s mass belongs to the square lattice's particle of area l0²; another lattice's
    // particle gets it scaled by its own area (the square lattice's left as it is, to the bit).
    let mass = match s.lattice {
        Lattice::Square => mass,
        Lattice::Hexagonal => mass * area / (l0 * l0),
    };
    let mut fluid = Vec::with_capacity(count);
    for x in sites {
        if s.obstacles.iter().any(|o| o.blocks(x, l0)) {
            continue;
        }
        let (rho, p, u) = match s.initial_flow {
            crate::scene::InitialFlow::Still => {
                let (rho, p) = state(x);
                (rho, p, DVec2::ZERO)
            }
            crate::scene::InitialFlow::TaylorGreen(u0) => {
                let k = 2.0 * std::f64::consts::PI / s.tank.length;
                let u = DVec2::new(
                    u0 * (k * x.x).sin() * (k * x.y).cos(),
                    -u0 * (k * x.x).cos() * (k * x.y).sin(),
                );
                let p = 0.25 * s.rho0 * u0 * u0 * ((2.0 * k * x.x).cos() + (2.0 * k * x.y).cos());
                (Density(eos.density(p)), Pressure(p), u)
            }
        };
        fluid.push((Kind::Fluid, Position(x), Velocity(u), rho, p, Mass(mass)));
    }
    let n = fluid.len();
    world.spawn_batch(fluid);
    n
}

/// The fluid's start positions on the scene's lattice (with their count), and the area each
/// particle stands for, m².
fn fluid_sites(s: &Scene) -> (impl Iterator<Item = DVec2>, usize, f64) {
    let (nx, ny, cell) = s.start_lattice();
    let sites = (0..ny).flat_map(move |j| (0..nx).map(move |i| cell.site(i, j).into()));
    (sites, (nx * ny) as usize, cell.ax * cell.ay)
}

/// Summed density sees only masses: each particle (fluid, wall or ghost) gets its share of its
/// start density, m ρ/ρ0, so the summed ρ (and the pressure, hydrostatic or Taylor–Green) starts
/// where the continuity form would.
fn masses_for_summation(world: &mut World, rho0: f64) {
    let mut q = world.query::<(&Density, &mut Mass)>();
    for (rho, mut m) in q.iter_mut(world) {
        m.0 *= rho.0 / rho0;
    }
}

/// Dynamic or Adami walls: `layers` layers of wall particles; returns the count.
fn spawn_layer_walls(
    world: &mut World,
    s: &Scene,
    layers: u32,
    mass: f64,
    state: &StartState,
) -> usize {
    let l0 = s.spacing;
    let nl = (s.tank.length / l0).round() as i64;
    let nh = (s.tank.height / l0).round() as i64;
    // Layer k sits at (k + ½) l0 outside the wall line, so the wall line lies halfway
    // between the fluid and the first layer, at x = 0, y = 0 and x = length (and
    // y = height with a ceiling). A periodic direction has no walls across it, and the
    // walls along it span exactly one period, so their images continue them.
    // Every floor (and ceiling) layer runs the full width of the side walls, so the corner
    // blocks are full: layer k (0 next to the fluid) used to stop at the (k+1)-th column beyond
    // each side wall, leaving L(L−1)/2 holes per corner for L layers (three for 3, one of them
    // within the support of the corner fluid particle).
    let (px, py) = (s.periodic.x, s.periodic.y);
    let n_layers = layers as i64;
    let (i0, i1) = if px {
        (0, nl - 1)
    } else {
        (-n_layers, nl + n_layers - 1)
    };
    let mut walls = Vec::new();
    for k in 0..n_layers {
        let off = (k as f64 + 0.5) * l0;
        if !py {
            for i in i0..=i1 {
                walls.push(DVec2::new((i as f64 + 0.5) * l0, -off));
                if s.ceiling {
                    walls.push(DVec2::new((i as f64 + 0.5) * l0, s.tank.height + off));
                }
            }
        }
        if !px {
            for j in 0..nh {
                let y = (j as f64 + 0.5) * l0;
                walls.push(DVec2::new(-off, y));
                walls.push(DVec2::new(s.tank.length + off, y));
            }
        }
    }
    let n = walls.len();
    world.spawn_batch(walls.into_iter().map(|x| {
        // The start state of the fluid across the wall line: a right wall beside a column that
        // fills the tank is hydrostatic like the left one (it was left at ρ0, which pushed the
        // still tank's last fluid column into it at 0.1 √(gH)).
        let (rho, p) = state(DVec2::new(x.x.clamp(0.0, s.tank.length), x.y));
        (Kind::Wall, Position(x), rho, p, Mass(mass))
    }));
    n
}

/// The scene's obstacles, with the walls' kind of layers; returns the (wall, ghost) counts and
/// the obstacles' particle sets.
fn spawn_scene_obstacles(
    world: &mut World,
    s: &Scene,
    support: f64,
    mass: f64,
    state: &StartState,
) -> (usize, usize, crate::systems::obstacles::ObstacleSet) {
    let l0 = s.spacing;
    let ghosts = matches!(s.boundary, Boundary::GhostRows(_));
    // Without walls, enough layers to cover the kernel's support.
    let layers = match s.boundary {
        Boundary::NoWalls => (support / l0 - 1e-9).ceil() as u32,
        b => b.layers(),
    };
    crate::systems::obstacles::spawn_obstacles(
        world,
        &s.obstacles,
        l0,
        layers,
        ghosts,
        mass,
        state,
        &|x: DVec2| {
            s.boundary == Boundary::NoWalls
                || (x.y >= 0.5 * l0 && x.x >= 0.5 * l0 && x.x <= s.tank.length - 0.5 * l0)
        },
    )
}

/// The paper's walls: particles on the wall lines and `rows` rows of ghosts behind them.
/// Returns the (wall, ghost) counts.
fn spawn_ghost_walls(
    world: &mut World,
    nl: i64,
    nh: i64,
    rows: i64,
    l0: f64,
    mass: f64,
    state: &dyn Fn(DVec2) -> (Density, Pressure),
) -> (usize, usize) {
    // Wall particles on the lattice i·l0, j·l0: floor j = 0, left wall i = 0, right wall i = nl.
    let mut wall_at: HashMap<(i64, i64), Entity> = HashMap::new();
    let mut wall_cells = Vec::new();
    wall_cells.extend((0..=nl).map(|i| (i, 0)));
    wall_cells.extend((1..=nh).flat_map(|j| [(0, j), (nl, j)]));
    for (i, j) in wall_cells {
        let x = DVec2::new(i as f64 * l0, j as f64 * l0);
        let (rho, p) = state(x);
        let e = world
            .spawn((Kind::Wall, Position(x), rho, p, Mass(mass)))
            .id();
        wall_at.insert((i, j), e);
    }
    // Ghost rows behind the walls. A ghost mirrors the wall particle at its position clamped onto
    // the tank outline: straight along the wall normal, and the corner particle for the blocks
    // below the corners (a diagonal normal).
    let mut ghost_cells = Vec::new();
    ghost_cells.extend((-rows..=nl + rows).flat_map(|i| (1..=rows).map(move |k| (i, -k))));
    ghost_cells.extend((0..=nh).flat_map(|j| (1..=rows).flat_map(move |k| [(-k, j), (nl + k, j)])));
    let mut ghosts = Vec::with_capacity(ghost_cells.len());
    for (i, j) in ghost_cells {
        let src = (i.clamp(0, nl), j.clamp(0, nh));
        let wall = wall_at[&src];
        let x = DVec2::new(i as f64 * l0, j as f64 * l0);
        let (rho, p) = state(DVec2::new(src.0 as f64 * l0, src.1 as f64 * l0));
        ghosts.push((Kind::Ghost, Position(x), rho, p, Mass(mass), GhostOf(wall)));
    }
    let n_ghost = ghosts.len();
    world.spawn_batch(ghosts);
    (wall_at.len(), n_ghost)
}
