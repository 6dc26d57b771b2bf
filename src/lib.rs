//! sph-ecs: free-surface Smoothed Particle Hydrodynamics on bevy_ecs.
//!
//! Where things live: particle state in [`components`], run parameters in [`resources`], the
//! case file in [`scene`], the world's construction in [`setup`], the ordered systems in
//! [`schedule`] and [`systems`] (one file per stage: density, ghosts, free surface, momentum,
//! integrate), kernels in [`kernels`], the equation of state in [`eos`], neighbour search in
//! [`neighbours`], measurements in [`diagnostics`], files in [`output`].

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
