//! Layer 3: the numerics. Kernels, the equation of state, the cell grid and the solver-owned
//! arrays, as plain Rust with no schedule in sight.

pub mod cell_grid;
pub mod diffusion;
pub mod eos;
pub mod kernels;
pub mod pair_term;
pub mod shifting;
pub mod solver_arrays;
pub mod surface_geometry;
pub mod viscosity;
