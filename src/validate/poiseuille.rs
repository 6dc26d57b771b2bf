//! Poiseuille flow between plates d = 1 mm apart (Morris, Fox & Zhu 1997), periodic in x: the
//! steady profile against the parabola u(y) = F y (d − y)/(2ν).

use std::path::Path;

use super::analytic::{AnalyticResult, load, run_to_end};
use crate::app::simulation::Simulation;
use crate::ecs::components::{Kind, Position, Velocity};

/// Poiseuille at `cells` particles across the channel, to its steady state: relative L2 error
/// of u(y) against F y (d − y) / (2ν), and the fastest particle over the exact centre speed.
pub fn poiseuille(root: &Path, cells: u32) -> Result<AnalyticResult, String> {
    poiseuille_with(root, cells, &[])
}

/// [`poiseuille`] with further `--set` edits of the scene (another preset's physics).
pub fn poiseuille_with(
    root: &Path,
    cells: u32,
    edits: &[String],
) -> Result<AnalyticResult, String> {
    let d = 1e-3;
    let l0 = d / cells as f64;
    let mut sets = vec![
        format!("spacing={l0:e}"),
        format!("tank.length={:e}", 10.0 * l0),
        format!("column.width={:e}", 10.0 * l0),
        "snapshots=[]".into(),
    ];
    sets.extend_from_slice(edits);
    let mut probe = sets.clone();
    probe.push("time_step=1e-8".into());
    let h = load(root, "poiseuille.ron", &probe)?.h();
    // The viscous limit h²/(8ν) falls with l0²; keep 0.75 of it.
    sets.push(format!("time_step={:e}", 0.75 * h * h / (8.0 * 1e-6)));
    let scene = load(root, "poiseuille.ron", &sets)?;
    let mut sim = Simulation::new(&scene);
    eprintln!("  [poiseuille] {cells} across");
    let wall = run_to_end(&mut sim, scene.step_count())?;
    let (nu, f) = (scene.viscosity / scene.rho0, scene.body_force.0);
    let (error, umax) = profile_error(&mut sim, d, f / (2.0 * nu));
    Ok(AnalyticResult {
        case: "Poiseuille",
        cells,
        wall,
        error,
        other: umax / (f * d * d / (8.0 * nu)),
        decay_rate: None,
    })
}

/// (relative L2 error of the fluid's u_x against k y (d − y), largest u_x), m/s.
fn profile_error(sim: &mut Simulation, d: f64, k: f64) -> (f64, f64) {
    let (mut num, mut den, mut umax) = (0.0, 0.0, 0.0f64);
    let mut q = sim.world.query::<(&Kind, &Position, &Velocity)>();
    for (kind, x, v) in q.iter(&sim.world) {
        if *kind == Kind::Fluid {
            let exact = k * x.0.y * (d - x.0.y);
            num += (v.0.x - exact).powi(2);
            den += exact * exact;
            umax = umax.max(v.0.x);
        }
    }
    ((num / den).sqrt(), umax)
}
