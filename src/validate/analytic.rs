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
    /// Taylor–Green only: the decay rate of max |u| fitted over t ≤ 2 s, 1/s, and its relative
    /// error against 8π²/Re.
    pub decay_rate: Option<(f64, f64)>,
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

/// Kinetic energy and max |u| of the fluid.
fn energy_and_max_speed(sim: &mut Simulation) -> (f64, f64) {
    let mut q = sim.world.query::<(&Kind, &Velocity, &Mass)>();
    q.iter(&sim.world)
        .filter(|r| *r.0 == Kind::Fluid)
        .fold((0.0, 0.0f64), |(e, u), (_, v, m)| {
            (e + 0.5 * m.0 * v.0.length_squared(), u.max(v.0.length()))
        })
}

/// The slope of the least-squares line through (t, ln y): minus the exponential decay rate.
pub fn log_slope(samples: &[(f64, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = samples.iter().map(|&(t, y)| (t, y.ln())).collect();
    super::metrics::slope(&logs).unwrap_or(f64::NAN)
}

/// Taylor–Green at `cells` particles across the unit box, to t = 2 s: relative errors of max |u|
/// and of the kinetic energy at t = 1 s against the exact decay, and the decay rate of max |u|
/// fitted to samples every ~0.02 s over t ≤ 2 s against 8π²/Re.
pub fn taylor_green(root: &Path, cells: u32) -> Result<AnalyticResult, String> {
    taylor_green_with(root, cells, &[])
}

/// [`taylor_green`] with further `--set` edits of the scene (to compare options).
pub fn taylor_green_with(
    root: &Path,
    cells: u32,
    edits: &[String],
) -> Result<AnalyticResult, String> {
    let l0 = 1.0 / cells as f64;
    let mut sets = vec![
        format!("spacing={l0:e}"),
        "end=Seconds(2.0)".into(),
        "snapshots=[]".into(),
    ];
    sets.extend_from_slice(edits);
    // Δt is 12/13 of the acoustic bound cfl·h/C (the scene's 7.4e-4 s of 8e-4 s, near enough), so
    // an edit of h (the paper's h = 0.8 l0) stays stable.
    let mut probe = sets.clone();
    probe.push("time_step=1e-8".into());
    let bound = load(root, "taylor_green.ron", &probe)?.max_time_step();
    let dt = bound * 12.0 / 13.0;
    sets.push(format!("time_step={dt:e}"));
    let scene = load(root, "taylor_green.ron", &sets)?;
    let mut sim = Simulation::new(&scene);
    let (e0, u0) = energy_and_max_speed(&mut sim);
    eprintln!("  [taylor-green] {cells} × {cells}");
    let every = ((0.02 / dt).round() as u64).max(1);
    let at_one = (1.0 / dt - 1e-9).ceil() as u64;
    let (mut samples, mut at1, mut wall) = (vec![(0.0, u0)], (e0, u0, 0.0), 0.0);
    let mut done = 0;
    while done < scene.step_count() {
        let next = (done + every).min(scene.step_count());
        let next = if done < at_one && next > at_one {
            at_one
        } else {
            next
        };
        wall += run_to_end(&mut sim, next - done)?;
        done = next;
        let (e, u) = energy_and_max_speed(&mut sim);
        let t = sim.clock().time;
        if done == at_one {
            at1 = (e, u, t);
        }
        if done % every == 0 || done == scene.step_count() {
            samples.push((t, u));
        }
    }
    // max |u| ∝ exp(−2νk²t), k = 2π/L: 8π²/Re for U = 1 m/s, L = 1 m.
    let k = 2.0 * std::f64::consts::PI / scene.tank.length;
    let rate_exact = 2.0 * (scene.viscosity / scene.rho0) * k * k;
    let decay = (-rate_exact * at1.2).exp();
    let rate = -log_slope(&samples);
    Ok(AnalyticResult {
        case: "Taylor–Green",
        cells,
        wall,
        error: (at1.1 / u0 - decay).abs() / decay,
        other: (at1.0 / e0 - decay * decay).abs() / (decay * decay),
        decay_rate: Some((rate, (rate - rate_exact).abs() / rate_exact)),
    })
}
