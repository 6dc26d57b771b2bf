//! Momentum, eq. (11): pressure gradient, the viscous terms, gravity. The built-in schedule sums
//! these pair terms in the one-pass [`crate::systems::interactions`].

use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

use crate::components::Kind;
use crate::kernels::Kernel;
use crate::resources::SimParams;
use crate::solver_arrays::{PAR_MIN_LEN, SolverArrays};

/// A viscous pair term, resolved per scene into the momentum loop at compile time.
pub trait ViscousTerm: Copy + Send + Sync + 'static {
    /// Name shown in the plan.
    const NAME: &'static str;
    /// Builds the term from the run's parameters.
    fn new(params: &SimParams) -> Self;
    /// Contribution of b to du_a/dt; `fluid_b` is 1 for a fluid neighbour, 0 for a wall or ghost.
    fn pair(
        &self,
        m_b: f64,
        rho_a: f64,
        rho_b: f64,
        uab: DVec2,
        rab: DVec2,
        r: f64,
        grad: DVec2,
        fluid_b: f64,
    ) -> DVec2;
}

/// No viscous term (μ = 0).
#[derive(Clone, Copy, Debug)]
pub struct Inviscid;

impl ViscousTerm for Inviscid {
    const NAME: &'static str = "inviscid";
    fn new(_: &SimParams) -> Self {
        Inviscid
    }
    #[inline(always)]
    fn pair(&self, _: f64, _: f64, _: f64, _: DVec2, _: DVec2, _: f64, _: DVec2, _: f64) -> DVec2 {
        DVec2::ZERO
    }
}

/// The shared part of the laminar terms: m_b 2μ/D · u_ab (r_ab·∇W)/(|r_ab|² + 0.01h²), D the
/// density factor that distinguishes them. The 0.01h² guard keeps r → 0 finite. Fluid neighbours
/// only: the walls are slip walls, so they exert no shear.
#[derive(Clone, Copy, Debug)]
pub struct Laminar {
    two_mu: f64,
    eta2: f64,
}

impl Laminar {
    fn new(p: &SimParams) -> Self {
        Laminar {
            two_mu: 2.0 * p.viscosity,
            eta2: 0.01 * p.h * p.h,
        }
    }

    #[inline(always)]
    fn term(
        &self,
        m_b: f64,
        density_factor: f64,
        uab: DVec2,
        rab: DVec2,
        r: f64,
        grad: DVec2,
        fluid_b: f64,
    ) -> DVec2 {
        uab * (fluid_b * m_b * self.two_mu / density_factor * rab.dot(grad) / (r * r + self.eta2))
    }
}

/// The paper's laminar term, eq. (11): density factor (ρ_a+ρ_b)² (the paper has no r → 0 guard).
#[derive(Clone, Copy, Debug)]
pub struct PaperLaminar(Laminar);

impl ViscousTerm for PaperLaminar {
    const NAME: &'static str = "laminar (paper eq. 11)";
    fn new(p: &SimParams) -> Self {
        PaperLaminar(Laminar::new(p))
    }
    #[inline(always)]
    fn pair(
        &self,
        m_b: f64,
        rho_a: f64,
        rho_b: f64,
        uab: DVec2,
        rab: DVec2,
        r: f64,
        grad: DVec2,
        fluid_b: f64,
    ) -> DVec2 {
        let s = rho_a + rho_b;
        self.0.term(m_b, s * s, uab, rab, r, grad, fluid_b)
    }
}

/// Morris et al. (1997): density factor ρ_a ρ_b.
#[derive(Clone, Copy, Debug)]
pub struct Morris(Laminar);

impl ViscousTerm for Morris {
    const NAME: &'static str = "Morris laminar";
    fn new(p: &SimParams) -> Self {
        Morris(Laminar::new(p))
    }
    #[inline(always)]
    fn pair(
        &self,
        m_b: f64,
        rho_a: f64,
        rho_b: f64,
        uab: DVec2,
        rab: DVec2,
        r: f64,
        grad: DVec2,
        fluid_b: f64,
    ) -> DVec2 {
        self.0.term(m_b, rho_a * rho_b, uab, rab, r, grad, fluid_b)
    }
}

/// Monaghan (1992) artificial viscosity: −m_b Π_ab ∇W with Π_ab = −α C h (u_ab·r_ab)/(ρ̄ (r² + η²))
/// for approaching pairs, walls included (as DualSPHysics does).
#[derive(Clone, Copy, Debug)]
pub struct Artificial {
    alpha_c_h: f64,
    eta2: f64,
}

impl ViscousTerm for Artificial {
    const NAME: &'static str = "artificial (Monaghan α)";
    fn new(p: &SimParams) -> Self {
        Artificial {
            alpha_c_h: p.alpha * p.sound_speed * p.h,
            eta2: 0.01 * p.h * p.h,
        }
    }
    #[inline(always)]
    fn pair(
        &self,
        m_b: f64,
        rho_a: f64,
        rho_b: f64,
        uab: DVec2,
        rab: DVec2,
        r: f64,
        grad: DVec2,
        _: f64,
    ) -> DVec2 {
        // Only approaching pairs (u·r < 0) are damped; min() keeps the loop branch-free.
        let ur = uab.dot(rab).min(0.0);
        let pi = -self.alpha_c_h * ur / (0.5 * (rho_a + rho_b) * (r * r + self.eta2));
        -grad * (m_b * pi)
    }
}

/// du_a/dt for one fluid particle. Reads p/ρ² from `arrays.p_rho2` (see [`fill_pressure_factors`]);
/// `NO_SLIP` adds the walls' no-slip velocity `visc_dv` to the viscous term (a slip scene does
/// not load it).
#[inline(always)]
pub(crate) fn acceleration<K: Kernel, V: ViscousTerm, const NO_SLIP: bool>(
    a: &SolverArrays,
    kernel: &K,
    visc: &V,
    gravity: DVec2,
    i: usize,
) -> DVec2 {
    let (rho_a, ua, pa) = (a.rho[i], a.vel[i], a.p_rho2[i]);
    let mut acc = DVec2::ZERO;
    a.for_each_neighbour(i, kernel.support(), |b, rab, r| {
        let grad = kernel.grad(rab, r);
        let m_b = a.mass[b];
        acc -= grad * (m_b * (pa + a.p_rho2[b]));
        let (uab, shear) = if NO_SLIP {
            (ua - a.vel[b] - a.visc_dv[b], 1.0)
        } else {
            // Slip walls: fluid neighbours only.
            (ua - a.vel[b], a.fluid_mask[b])
        };
        acc += visc.pair(m_b, rho_a, a.rho[b], uab, rab, r, grad, shear);
    });
    acc + gravity
}

/// Fills `arrays.p_rho2` with each particle's p/ρ², for the pressure term.
pub fn fill_pressure_factors(arrays: &mut SolverArrays) {
    let mut f = std::mem::take(&mut arrays.p_rho2);
    f.resize(arrays.len(), 0.0);
    f.par_iter_mut()
        .zip(arrays.p.par_iter().zip(&arrays.rho))
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(f, (p, rho))| *f = p / (rho * rho));
    arrays.p_rho2 = f;
}

/// Sets the acceleration of every fluid particle (walls and ghosts do not move).
pub fn momentum_stage<K: Kernel, V: ViscousTerm>(arrays: &mut SolverArrays, params: &SimParams) {
    fill_pressure_factors(arrays);
    if no_slip_ready(arrays, params) {
        accelerations::<K, V, true>(arrays, params);
    } else {
        accelerations::<K, V, false>(arrays, params);
    }
}

/// Whether the walls are no-slip; if so, sizes `visc_dv` to the particles (zero where the
/// no-slip system did not fill it this stage), so the pair loops may read it for every slot.
pub fn no_slip_ready(arrays: &mut SolverArrays, params: &SimParams) -> bool {
    let no_slip = params.no_slip > 0.0;
    if no_slip {
        arrays.visc_dv.resize(arrays.len(), DVec2::ZERO);
    }
    no_slip
}

/// The momentum loop over the fluid, for one choice of wall shear.
fn accelerations<K: Kernel, V: ViscousTerm, const NO_SLIP: bool>(
    arrays: &mut SolverArrays,
    params: &SimParams,
) {
    let kernel = K::new(params.h);
    let visc = V::new(params);
    let mut acc = std::mem::take(&mut arrays.acc);
    let a = &*arrays;
    acc.par_iter_mut()
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(i, out)| {
            *out = if a.kind[i] == Kind::Fluid {
                acceleration::<K, V, NO_SLIP>(a, &kernel, &visc, params.gravity, i)
            } else {
                DVec2::ZERO
            };
        });
    arrays.acc = acc;
}

/// System: the momentum stage alone with kernel `K` and viscous term `V`, for schedules that sum
/// dρ/dt in the density stage (the reference for the one-pass [`crate::systems::interactions`]).
pub fn momentum<K: Kernel, V: ViscousTerm>(
    mut arrays: ResMut<SolverArrays>,
    params: Res<SimParams>,
) {
    momentum_stage::<K, V>(&mut arrays, &params);
}
