//! The pair pass that visits each pair once (the default, `PairSums::Once`) against the one that
//! sums every particle's row (`PairSums::PerRow`): the same rates to rounding for the built-in
//! terms and for a term that keeps the default `add_pair`, and bit-identical on 1, 2 and 3 threads.

use glam::DVec2;
use sph_ecs::ecs::components::Kind;
use sph_ecs::ecs::resources::SimParams;
use sph_ecs::numerics::corrected::CorrectedGradient;
use sph_ecs::numerics::diffusion::{DiffusionTerm, Fourtakas, MolteniColagrossi, NoDiffusion};
use sph_ecs::numerics::kernel_correction::{Lattice, Plain, Renormalised};
use sph_ecs::numerics::kernels::{CubicSpline, Kernel, WendlandC2};
use sph_ecs::numerics::lattice_gradient::LatticeGradient;
use sph_ecs::numerics::pair_term::{Pair, PairTerm};
use sph_ecs::numerics::riemann::Riemann;
use sph_ecs::numerics::solver_arrays::{NeighbourMode, PairSums, SolverArrays};
use sph_ecs::numerics::transport::TransportStress;
use sph_ecs::numerics::viscosity::{Artificial, Morris, PaperLaminar, ViscousTerm};
use sph_ecs::numerics::wall_viscosity::MorrisWalls;
use sph_ecs::systems::interactions::interactions_stage;
use sph_ecs::systems::kernel_correction::kernel_correction_stage;
use sph_ecs::systems::{density, free_surface, ghosts};
use sph_ecs::testing::TinyWorld;

/// A splashing dam break with walls and ghosts after `steps` steps, the scene changed by `sets`.
fn moving_state(sets: &[&str], steps: usize) -> (SolverArrays, SimParams) {
    let mut sim = TinyWorld::from_scene(&TinyWorld::scene(sets)).into_simulation();
    for _ in 0..steps {
        sim.step().expect("healthy");
    }
    let mut p = sim.world.resource::<SimParams>().clone();
    (p.delta, p.alpha, p.viscosity) = (0.1, 0.02, 1e-3);
    let a = sim.world.resource::<SolverArrays>().clone();
    assert!(
        a.vel.iter().any(|u| u.length() > 0.01),
        "the column must move"
    );
    (a, p)
}

/// The rates of the pass in `mode`.
fn rates<K: Kernel, T: PairTerm>(
    a: &SolverArrays,
    p: &SimParams,
    terms: &T,
    mode: PairSums,
) -> SolverArrays {
    let mut s = a.clone();
    s.pair_sums = mode;
    density::eos_stage(&mut s, p);
    ghosts::mirror_ghosts_stage(&mut s);
    free_surface::free_surface_stage(&mut s, p);
    interactions_stage::<K, T>(&mut s, p, terms);
    s
}

/// Once and per row agree to rounding, relative to the largest rate of the state.
fn agree<K: Kernel, T: PairTerm>(a: &SolverArrays, p: &SimParams, terms: &T, name: &str) {
    assert!(
        a.half_pair_span(K::new(p.h).support()).is_some(),
        "{name}: the lists must be valid, or the pass falls back to rows"
    );
    let once = rates::<K, T>(a, p, terms, PairSums::Once);
    let rows = rates::<K, T>(a, p, terms, PairSums::PerRow);
    let dmax = rows.drho.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let umax = rows.acc.iter().fold(0.0f64, |m, u| m.max(u.length()));
    assert!(dmax > 0.0 && umax > 0.0, "{name}: nothing to compare");
    let mut differ = 0;
    for i in 0..a.len() {
        let (dd, du) = (
            (once.drho[i] - rows.drho[i]).abs(),
            (once.acc[i] - rows.acc[i]).length(),
        );
        assert!(
            dd <= 1e-11 * dmax,
            "{name}: dρ/dt of {i}: {} vs {}",
            once.drho[i],
            rows.drho[i]
        );
        assert!(
            du <= 1e-11 * umax,
            "{name}: du/dt of {i}: {:?} vs {:?}",
            once.acc[i],
            rows.acc[i]
        );
        differ += (dd > 0.0 || du > 0.0) as usize;
    }
    // Different summation orders round differently somewhere: proof that both paths ran.
    assert!(differ > 0, "{name}: once and per row gave the same bits");
}

/// A term that is not antisymmetric (it reads a's own density), so only the default
/// `add_pair` (two calls of `add`) gets b's half right; and not zero for a particle with
/// itself (the m_b push), which the row loop visits.
#[derive(Clone)]
struct Lopsided;

impl PairTerm for Lopsided {
    fn add(&self, p: &Pair, drho: &mut f64, acc: &mut DVec2) {
        *drho += 1e-3 * p.fluid_b * p.vol_b * p.rho_a * p.grad.dot(p.rab);
        *acc += p.grad * (1e-9 * p.m_b * p.rho_a) + DVec2::X * (1e-3 * p.m_b);
    }
    fn names(&self, out: &mut Vec<&'static str>) {
        out.push("lopsided");
    }
}

#[test]
fn each_pair_once_gives_the_per_row_rates_for_every_term() {
    let (a, mut p) = moving_state(&[], 300);
    agree::<CubicSpline, _>(&a, &p, &((NoDiffusion, PaperLaminar::new(&p)), ()), "paper");
    let av = (Fourtakas::new(&p), Artificial::new(&p));
    agree::<CubicSpline, _>(&a, &p, &(av, ()), "Fourtakas / artificial");
    let mc = (MolteniColagrossi::new(&p), Morris::new(&p));
    agree::<WendlandC2, _>(&a, &p, &(mc, ()), "Molteni-Colagrossi / Morris");
    let riemann = Riemann::<Plain>::new::<WendlandC2>(&p);
    agree::<WendlandC2, _>(&a, &p, &(riemann, Lopsided), "Riemann + lopsided");
    let lg = (
        LatticeGradient::new::<WendlandC2>(&p),
        MorrisWalls::new::<WendlandC2>(&p, 6.0),
    );
    agree::<WendlandC2, _>(&a, &p, &(lg, ()), "lattice gradient / Morris walls");
    let mut corrected = a.clone();
    kernel_correction_stage::<WendlandC2>(&mut corrected, &p, None);
    let cg = (CorrectedGradient, Artificial::new(&p));
    agree::<WendlandC2, _>(&corrected, &p, &(cg, ()), "corrected gradient / artificial");
    // The accurate preset's terms, and the Riemann terms with each gradient correction (their
    // `add_pair` shares one star state between a's and b's halves).
    let rl = (
        Riemann::<Lattice>::new::<WendlandC2>(&p),
        MorrisWalls::new::<WendlandC2>(&p, 6.0),
    );
    agree::<WendlandC2, _>(&a, &p, &(rl, ()), "Riemann, lattice ∇W / Morris walls");
    let rr = Riemann::<Renormalised>::new::<WendlandC2>(&p);
    agree::<WendlandC2, _>(&corrected, &p, &(rr, ()), "Riemann, renormalised ∇W");
    // The transport-velocity stress with a made-up δu on the fluid (zero elsewhere, as its
    // pass leaves it).
    let mut shifted = a.clone();
    shifted.transport = (0..a.len())
        .map(|i| match a.kind[i] {
            Kind::Fluid => DVec2::new((30.0 * a.pos[i].y).sin(), (20.0 * a.pos[i].x).cos()) * 1e-3,
            _ => DVec2::ZERO,
        })
        .collect();
    agree::<WendlandC2, _>(&shifted, &p, &(TransportStress, ()), "transport stress");
    // No-slip walls: each wall particle's extra viscous velocity (as `no_slip_stage` fills it)
    // enters the fluid's u_ab; a made-up field, zero on the fluid as there.
    p.no_slip = 1.0;
    let mut ns_state = a.clone();
    ns_state.visc_dv = (0..a.len())
        .map(|i| match a.kind[i] {
            Kind::Wall => DVec2::new(0.3 * (40.0 * a.pos[i].y).sin(), 0.1),
            _ => DVec2::ZERO,
        })
        .collect();
    let ns = (Fourtakas::new(&p), Morris::new(&p));
    agree::<WendlandC2, _>(&ns_state, &p, &(ns, ()), "no-slip Fourtakas / Morris");
}

#[test]
fn each_pair_once_gives_the_per_row_rates_in_a_periodic_box() {
    // Periodic images are fluid slots without an entity: their pairs count for the real
    // particle beside them, whichever of the two rows visits the pair.
    let mut sim = TinyWorld::from_scene(&TinyWorld::periodic_box_scene(&[])).into_simulation();
    sim.step().expect("healthy");
    let mut p = sim.world.resource::<SimParams>().clone();
    (p.delta, p.alpha, p.viscosity) = (0.1, 0.02, 1e-3);
    let mut a = sim.world.resource::<SolverArrays>().clone();
    assert!(a.entity.contains(&bevy_ecs::entity::Entity::PLACEHOLDER));
    // A shear wave and a density ripple, periodic over the 0.2 m box, so images match sources.
    let k = std::f64::consts::TAU / 0.2;
    for i in 0..a.len() {
        let x = a.pos[i];
        a.vel[i] = DVec2::new(0.1 * (k * x.y).sin(), 0.05 * (k * x.x).cos());
        a.rho[i] = 1000.0 * (1.0 + 1e-3 * (k * (x.x + x.y)).sin());
    }
    let mc = (MolteniColagrossi::new(&p), Morris::new(&p));
    agree::<WendlandC2, _>(&a, &p, &(mc, ()), "periodic Molteni-Colagrossi / Morris");
    let riemann = Riemann::<Plain>::new::<WendlandC2>(&p);
    agree::<WendlandC2, _>(&a, &p, &(riemann, ()), "periodic Riemann");
}

#[test]
fn each_pair_once_is_bit_identical_on_one_two_and_three_threads() {
    // Fine enough for several blocks of slots, so both phases split across threads.
    let (a, p) = moving_state(&["spacing=0.0005", "time_step=1e-5"], 150);
    let span = a.half_pair_span(CubicSpline::new(p.h).support());
    let span = span.expect("valid lists");
    assert!(
        a.len() > 4 * span.max(1024),
        "{} slots, span {span}",
        a.len()
    );
    let terms = ((Fourtakas::new(&p), Artificial::new(&p)), ());
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| rates::<CubicSpline, _>(&a, &p, &terms, PairSums::Once))
    };
    let one = run(1);
    for threads in [2, 3] {
        let other = run(threads);
        let same = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits());
        assert!(same(&one.drho, &other.drho), "dρ/dt on {threads} threads");
        assert_eq!(one.acc, other.acc, "du/dt on {threads} threads");
    }
    agree::<CubicSpline, _>(&a, &p, &terms, "fine dam break");
}

#[test]
fn the_plan_says_how_the_pairs_are_summed() {
    let mut sim = TinyWorld::from_scene(&TinyWorld::scene(&[])).into_simulation();
    assert!(
        sim.plan().contains("pair sums: each pair once"),
        "{}",
        sim.plan()
    );
    sim.world.resource_mut::<SolverArrays>().mode = NeighbourMode::Cells;
    let cells = sim.plan();
    assert!(
        cells.contains("pair sums: row by row (the cells mode"),
        "{cells}"
    );
    sim.world.resource_mut::<SolverArrays>().pair_sums = PairSums::PerRow;
    assert!(
        sim.plan()
            .contains("pair sums: row by row (each pair twice")
    );
}

/// A particle whose `Kind` a user changes in place between ghost and non-ghost, with no spawn or
/// archetype move: the lists are rebuilt (a ghost has none, and the pass walks every ghost from
/// its partners), so the next steps run instead of stopping on a bounds check.
#[test]
fn kind_changed_in_place_rebuilds_the_lists() {
    let rebuilds = |sim: &sph_ecs::app::simulation::Simulation| {
        sim.world.resource::<SolverArrays>().lists.rebuilds
    };
    let mut control = TinyWorld::from_scene(&TinyWorld::scene(&[])).into_simulation();
    let mut sim = TinyWorld::from_scene(&TinyWorld::scene(&[])).into_simulation();
    for _ in 0..3 {
        sim.step().expect("healthy");
        control.step().expect("healthy");
    }
    let before = rebuilds(&sim);
    for _ in 0..3 {
        control.step().expect("healthy");
    }
    assert_eq!(rebuilds(&control), before, "unchanged, the lists are kept");
    let mut q = sim.world.query::<&mut Kind>();
    let mut kinds: Vec<_> = q.iter_mut(&mut sim.world).collect();
    let ghost = kinds
        .iter()
        .position(|k| **k == Kind::Ghost)
        .expect("a ghost");
    let wall = kinds
        .iter()
        .position(|k| **k == Kind::Wall)
        .expect("a wall");
    *kinds[ghost] = Kind::Wall;
    *kinds[wall] = Kind::Ghost;
    drop(kinds);
    for _ in 0..3 {
        sim.step().expect("healthy");
    }
    assert!(rebuilds(&sim) > before, "the lists must be rebuilt");
    let a = sim.world.resource::<SolverArrays>();
    assert!(a.half_pair_span(0.0).is_some(), "and valid again");
}
