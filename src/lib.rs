//! sph-ecs: free-surface Smoothed Particle Hydrodynamics on bevy_ecs.
//!
//! The modules are layers, each importing only those below it (tests/suite/layers.rs checks it):
//!
//! | layer | module | what lives there |
//! |---|---|---|
//! | 1 scene data | [`scene`] | the RON case file, its checks, health settings, shapes |
//! | 2 ECS vocabulary | [`ecs`] | components, resources, set labels, run conditions, the plan |
//! | 3 numerics, output | [`numerics`], [`output`] | kernels, EOS, pair terms, cell grid, solver arrays; VTU, CSV, PNG, diagnostics |
//! | 4 systems | [`systems`] | one file per stage: density, ghosts, free surface, interactions, integrate, … |
//! | 5 plugins | [`plugins`] | the plugin API and one built-in plugin per concern |
//! | 6 app | [`app`] | `SphApp`, world building, the driver, checkpoints |
//! | 7 CLI | [`cli`] | the command line (`SphApp::run_cli`) |
//!
//! Tools on top: [`validate`] (known-answer flows), [`perf`] (benchmark scenes), [`testing`]
//! (tiny worlds for unit tests). docs/ARCHITECTURE.md walks through one step and the extension
//! points.

pub mod app;
pub mod cli;
pub mod ecs;
pub mod numerics;
pub mod output;
pub mod perf;
pub mod plugins;
pub mod scene;
pub mod systems;
pub mod testing;
pub mod validate;
