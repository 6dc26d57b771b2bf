//! sph-ecs: free-surface Smoothed Particle Hydrodynamics on bevy_ecs.
//!
//! Where things live: particle state in [`components`], run parameters in [`resources`], the
//! case file in [`scene`], the world's construction in [`setup`], the ordered systems in
//! [`schedule`] and [`systems`] (one file per stage: density, ghosts, free surface, momentum,
//! integrate), kernels in [`kernels`], the equation of state in [`eos`], neighbour search in
//! [`neighbours`], measurements in [`diagnostics`], files in [`output`].

pub mod checkpoint;
pub mod cli;
pub mod components;
pub mod diagnostics;
pub mod eos;
pub mod gauges;
pub mod kernels;
pub mod neighbours;
pub mod obstacles;
pub mod output;
pub mod perf;
pub mod plugin;
pub mod reference;
pub mod resources;
pub mod run;
pub mod scene;
pub mod scene_text;
pub mod schedule;
pub mod setup;
pub mod simulation;
pub mod solver_arrays;
pub mod systems;
pub mod testing;
pub mod validate;
