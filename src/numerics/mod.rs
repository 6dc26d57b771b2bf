//! Layer 3: the numerics. Kernels, the equation of state, the cell grid and the solver-owned
//! arrays, as plain Rust with no schedule in sight.

pub mod cell_grid;
pub mod corrected;
pub mod diffusion;
pub mod eos;
pub mod kernel_correction;
pub mod kernels;
pub mod lattice_gradient;
pub mod moments;
pub mod pair_term;
pub mod riemann;
pub mod shifting;
pub mod solver_arrays;
pub mod surface_geometry;
pub mod transport;
pub mod viscosity;
pub mod wall_viscosity;
