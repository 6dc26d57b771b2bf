//! The analytic cases on periodic boxes: the Taylor–Green vortex (velocity decay against
//! exp(−8π²t/Re)) here, Poiseuille flow (steady profile against the parabola) in
//! [`super::poiseuille`], re-exported so callers name both through this module.

use std::path::Path;
use std::time::Instant;

use crate::app::simulation::Simulation;
use crate::ecs::components::{Kind, Mass, Velocity};

pub use super::poiseuille::poiseuille;

/// One analytic run: resolution, wall time, error.
#[derive(Clone, Debug)]
pub struct AnalyticResult {
    /// Case name.
    pub case: &'static str,
    /// Particles across the box (or channel).
    pub cells: u32,
    /// Wall time of the stepping loop, s.
    pub wall: f64,
    /// The case's error figure (see the report's text).
    pub error: f64,
    /// A second figure: the kinetic-energy error for Taylor–Green, the centre-speed ratio for
    /// Poiseuille.
    pub other: f64,
}

/// The scene `file` of `root`/scenes with `--set`-style overrides.
pub(super) fn load(
    root: &Path,
    file: &str,
    sets: &[String],
) -> Result<crate::scene::Scene, String> {
    crate::scene::load(&root.join("scenes").join(file), sets)
        .map(|l| l.scene)
        .map_err(|e| e.to_string())
}

/// Steps `sim` `steps` times; returns the wall time, s.
pub(super) fn run_to_end(sim: &mut Simulation, steps: u64) -> Result<f64, String> {
    let t = Instant::now();
    for _ in 0..steps {
        sim.step().map_err(|f| f.to_string())?;
    }
    Ok(t.elapsed().as_secs_f64())
}

/// Taylor–Green at `cells` particles across the unit box, to t = 1 s: relative error of max |u|
/// and of the kinetic energy against the exact decay.
pub fn taylor_green(root: &Path, cells: u32) -> Result<AnalyticResult, String> {
    let l0 = 1.0 / cells as f64;
    // Δt scales with l0 from the scene's 6e-4 s at l0 = 0.02 m.
    let sets = [
        format!("spacing={l0:e}"),
        format!("time_step={:e}", 6e-4 * l0 / 0.02),
        "snapshots=[]".into(),
    ];
    let scene = load(root, "taylor_green.ron", &sets)?;
    let mut sim = Simulation::new(&scene);
    let ek = |sim: &mut Simulation| -> (f64, f64) {
        let mut q = sim.world.query::<(&Kind, &Velocity, &Mass)>();
        q.iter(&sim.world)
            .filter(|r| *r.0 == Kind::Fluid)
            .fold((0.0, 0.0f64), |(e, u), (_, v, m)| {
                (e + 0.5 * m.0 * v.0.length_squared(), u.max(v.0.length()))
            })
    };
    let (e0, u0) = ek(&mut sim);
    eprintln!("  [taylor-green] {cells} × {cells}");
    let wall = run_to_end(&mut sim, scene.step_count())?;
    let (e1, u1) = ek(&mut sim);
    let t = sim.clock().time;
    let re = 1.0 * 1.0 / (scene.viscosity / scene.rho0);
    let decay = (-8.0 * std::f64::consts::PI.powi(2) * t / re).exp();
    Ok(AnalyticResult {
        case: "Taylor–Green",
        cells,
        wall,
        error: (u1 / u0 - decay).abs() / decay,
        other: (e1 / e0 - decay * decay).abs() / (decay * decay),
    })
}
