//! The energy budget's elastic part: Σ m e(ρ) of the EOS, written beside the kinetic and
//! potential energies.

use sph_ecs::app::simulation::Simulation;
use sph_ecs::output::diagnostics::elastic_energy;
use sph_ecs::scene::load;
use std::path::Path;

/// A hydrostatic start stores ρ0 g² L H³ / (6 c²) per metre of depth (p = ρ0 g (H − y),
/// e = p² / (2 ρ0² c²) per unit mass to second order).
#[test]
fn a_hydrostatic_tank_stores_the_elastic_energy_of_its_pressure() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/still_tank.ron");
    let s = load(&path, &[]).unwrap().scene;
    let mut sim = Simulation::new(&s);
    let snap = sim.snapshot();
    let e = elastic_energy(&snap, sim.params());
    let (c, g, h, l) = (
        s.sound_speed_mps(),
        s.gravity,
        s.column.height,
        s.column.width,
    );
    let exact = 1000.0 * g * g * l * h * h * h / (6.0 * c * c);
    assert!(
        (e - exact).abs() < 0.05 * exact,
        "elastic energy {e} J/m, continuum {exact} J/m"
    );
    // Each particle's own mass weighs its share (masses differ per particle under summation
    // density): doubling the lower half's masses adds that half's energy once more.
    let lower_half = |i: usize| snap.position[i].y < 0.5 * h;
    let (mut heavy, mut only_lower) = (snap.clone(), snap.clone());
    for i in 0..snap.len() {
        if lower_half(i) {
            heavy.mass[i] *= 2.0;
        } else {
            only_lower.mass[i] = 0.0;
        }
    }
    let lower = elastic_energy(&only_lower, sim.params());
    let e2 = elastic_energy(&heavy, sim.params());
    assert!(
        lower > 0.5 * e,
        "the lower half holds most of it: {lower} of {e}"
    );
    assert!(
        (e2 - (e + lower)).abs() < 1e-9 * e,
        "doubled lower masses: {e2} J/m, expected {e} + {lower}"
    );
}
