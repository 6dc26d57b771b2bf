//! The integration tests, one module per topic, built as one test binary: 28 separate crates
//! each linked the library and compiled its generic systems again, which was most of CI's time.

mod app;
mod cli;
mod common;
mod component_sync;
mod dambreak;
mod determinism;
mod energy;
mod extensibility;
mod fuzz_scene;
mod health;
mod layers;
mod neighbour_lists;
mod pair_sums;
mod periodic;
mod presets;
mod pressure_terms;
mod restart;
mod review_regressions;
mod scene_errors;
mod scene_rules;
mod schedule;
mod shifting;
mod start;
mod still_tank_walls;
mod stress;
mod systems;
mod transport;
mod vtk_meshio;
mod vtu_reader;
mod wall_viscosity;
