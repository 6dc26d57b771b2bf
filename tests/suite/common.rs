//! Helpers shared by the test modules.

use sph_ecs::app::simulation::Simulation;
use sph_ecs::scene::{Scene, load};
use std::path::{Path, PathBuf};

/// The paper's dam break, `scenes/dambreak.ron`.
pub fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak.ron")
}

/// The paper's dam break with `sets` applied as on the command line.
pub fn scene(sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load(&scene_path(), &sets).unwrap().scene
}

/// A simulation with the scene's health settings in force, as the driver runs it.
pub fn sim_of(s: &Scene) -> Simulation {
    let mut sim = Simulation::new(s);
    sim.world.insert_resource(s.health.clone());
    sim
}
