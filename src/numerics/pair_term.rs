//! Per-pair terms: contributions of neighbour b to dρ_a/dt and du_a/dt, summed in the one-pass
//! interaction loop. A term is a type; the loop is generic over a tuple of them, so every term
//! is inlined into the loop (no dynamic dispatch per pair) and a user's new force or density
//! diffusion is one type implementing [`PairTerm`].
//!
//! The loop itself adds the continuity term m_b u_ab·∇W to dρ/dt and the pressure term
//! −m_b (p_a/ρ_a² + p_b/ρ_b²) ∇W to du/dt, then each term in order; a term whose
//! [`PairTerm::BASE`] is false (a Riemann solver, a corrected gradient) replaces those two.
//! Terms act on fluid particles a; b is any neighbour (fluid, wall or ghost: `fluid_b` tells).

use glam::DVec2;

use crate::ecs::components::Kind;
use crate::ecs::resources::SimParams;
use crate::numerics::solver_arrays::{SolverArrays, fluid_weight};

/// One neighbour pair (a, b) as the interaction loop sees it.
#[derive(Clone, Copy)]
pub struct Pair<'a> {
    /// All particle arrays (by slot), for terms that need more than the fields below.
    pub arrays: &'a SolverArrays,
    /// Slot of the particle whose rates are summed (always fluid).
    pub a: usize,
    /// Slot of the neighbour.
    pub b: usize,
    /// r_a − r_b, m.
    pub rab: DVec2,
    /// |r_ab|, m.
    pub r: f64,
    /// ∇_a W_ab, 1/m³.
    pub grad: DVec2,
    /// ρ_a, kg/m³.
    pub rho_a: f64,
    /// ρ_b, kg/m³.
    pub rho_b: f64,
    /// m_a, kg/m: b's half of a symmetric term is weighted by it.
    pub m_a: f64,
    /// m_b, kg/m.
    pub m_b: f64,
    /// V_a = m_a/ρ_a, m².
    pub vol_a: f64,
    /// V_b = m_b/ρ_b, m².
    pub vol_b: f64,
    /// y of a, m.
    pub y_a: f64,
    /// y of b, m.
    pub y_b: f64,
    /// u_a, m/s.
    pub u_a: DVec2,
    /// u_b, m/s (a wall particle's own, without the no-slip correction of `uab`).
    pub u_b: DVec2,
    /// p_a, Pa.
    pub p_a: f64,
    /// p_b, Pa.
    pub p_b: f64,
    /// u_a − u_b for viscous terms, m/s: a no-slip wall's extrapolated ghost velocity included.
    pub uab: DVec2,
    /// 1 where b exerts shear on a (a fluid neighbour, or any neighbour at no-slip walls), else 0.
    pub shear: f64,
    /// 1 for a fluid neighbour, 0 for a wall or ghost particle.
    pub fluid_b: f64,
}

/// The arrays a [`Pair`] is read from, each sliced once to the arrays' length: a loop that builds
/// its pairs from one source has a neighbour's slot checked against one length, not once per
/// array and pair (the pair pass re-sliced five arrays for every pair). `NO_SLIP` when the walls
/// are no-slip and `visc_dv` is filled.
#[derive(Clone, Copy)]
pub struct PairSource<'a, const NO_SLIP: bool> {
    arrays: &'a SolverArrays,
    pos: &'a [DVec2],
    vel: &'a [DVec2],
    rho: &'a [f64],
    p: &'a [f64],
    mass: &'a [f64],
    vol: &'a [f64],
    kind: &'a [Kind],
    visc_dv: &'a [DVec2],
}

impl<'a, const NO_SLIP: bool> PairSource<'a, NO_SLIP> {
    /// The source over `arrays`, whose `vol` is filled (and `visc_dv`, with `NO_SLIP`).
    #[inline(always)]
    pub fn new(arrays: &'a SolverArrays) -> Self {
        let n = arrays.len();
        PairSource {
            arrays,
            pos: &arrays.pos[..n],
            vel: &arrays.vel[..n],
            rho: &arrays.rho[..n],
            p: &arrays.p[..n],
            mass: &arrays.mass[..n],
            vol: &arrays.vol[..n],
            kind: &arrays.kind[..n],
            visc_dv: if NO_SLIP { &arrays.visc_dv[..n] } else { &[] },
        }
    }

    /// The pair of slots `(a, b)`, a fluid, from its geometry and u_a − u_b.
    #[inline(always)]
    pub fn pair(
        &self,
        (a, b): (usize, usize),
        rab: DVec2,
        r: f64,
        grad: DVec2,
        uab: DVec2,
    ) -> Pair<'a> {
        // From the kind, not a stored mask: where the loop has matched on the kinds it folds.
        let fluid_b = fluid_weight(self.kind[b]);
        Pair {
            arrays: self.arrays,
            a,
            b,
            rab,
            r,
            grad,
            rho_a: self.rho[a],
            rho_b: self.rho[b],
            m_a: self.mass[a],
            m_b: self.mass[b],
            vol_a: self.vol[a],
            vol_b: self.vol[b],
            y_a: self.pos[a].y,
            y_b: self.pos[b].y,
            u_a: self.vel[a],
            u_b: self.vel[b],
            p_a: self.p[a],
            p_b: self.p[b],
            // Slip walls exert no shear; no-slip walls add their ghost velocity to u_ab.
            uab: if NO_SLIP { uab - self.visc_dv[b] } else { uab },
            shear: if NO_SLIP { 1.0 } else { fluid_b },
            fluid_b,
        }
    }
}

impl<'a> Pair<'a> {
    /// The same pair seen from b, for a pair of two fluid particles (their `visc_dv` is zero,
    /// so u_ba = −u_ab): what the loop would build with b as the particle whose rates are summed.
    #[inline(always)]
    pub fn swapped(&self) -> Self {
        Pair {
            arrays: self.arrays,
            a: self.b,
            b: self.a,
            rab: -self.rab,
            r: self.r,
            grad: -self.grad,
            rho_a: self.rho_b,
            rho_b: self.rho_a,
            m_a: self.m_b,
            m_b: self.m_a,
            vol_a: self.vol_b,
            vol_b: self.vol_a,
            y_a: self.y_b,
            y_b: self.y_a,
            u_a: self.u_b,
            u_b: self.u_a,
            p_a: self.p_b,
            p_b: self.p_a,
            uab: -self.uab,
            shear: self.shear,
            fluid_b: self.arrays.fluid(self.a),
        }
    }
}

/// A contribution of each neighbour pair to dρ_a/dt and du_a/dt.
pub trait PairTerm: Clone + Send + Sync + 'static {
    /// Whether the loop adds its own continuity and pressure terms; a term that brings its own
    /// (and so replaces them) sets this false. A constant, so the loop has no branch for it.
    const BASE: bool = true;
    /// Whether the term adds nothing for a particle paired with itself (r = 0, ∇W = 0), which
    /// the row-by-row loop visits; the loop that visits each pair once then leaves that pair
    /// out. False by default, and that loop calls `add` once for it.
    const ZERO_AT_SELF: bool = false;
    /// Resolves what depends on the scene (spacing, gravity, depth, …), once per world before
    /// the first step; the app calls it on its copy of the term. Nothing to do by default.
    fn init(&mut self, _params: &SimParams) {}
    /// Adds the term of pair `p` to `drho` (kg/m³/s) and `acc` (m/s²). The sums run in a fixed
    /// order (slot order row by row), so results are bit-identical across thread counts.
    fn add(&self, p: &Pair, drho: &mut f64, acc: &mut DVec2);
    /// Adds the term of a pair of two fluid particles to both: to a's rates as [`add`](Self::add)
    /// does, and to b's what `add` would give for the pair seen from b. The loop that visits each
    /// pair once calls it. By default `add` runs twice (correct for any term); a term whose two
    /// halves share work (an antisymmetric force, a symmetric diffusion) overrides it.
    #[inline(always)]
    fn add_pair(
        &self,
        p: &Pair,
        drho_a: &mut f64,
        acc_a: &mut DVec2,
        drho_b: &mut f64,
        acc_b: &mut DVec2,
    ) {
        self.add(p, drho_a, acc_a);
        self.add(&p.swapped(), drho_b, acc_b);
    }
    /// The names of the terms, for the plan.
    fn names(&self, out: &mut Vec<&'static str>);
}

/// No term.
impl PairTerm for () {
    const ZERO_AT_SELF: bool = true;
    #[inline(always)]
    fn add(&self, _: &Pair, _: &mut f64, _: &mut DVec2) {}
    #[inline(always)]
    fn add_pair(&self, _: &Pair, _: &mut f64, _: &mut DVec2, _: &mut f64, _: &mut DVec2) {}
    fn names(&self, _: &mut Vec<&'static str>) {}
}

/// Two terms, the first added first.
impl<A: PairTerm, B: PairTerm> PairTerm for (A, B) {
    const BASE: bool = A::BASE && B::BASE;
    const ZERO_AT_SELF: bool = A::ZERO_AT_SELF && B::ZERO_AT_SELF;
    fn init(&mut self, params: &SimParams) {
        self.0.init(params);
        self.1.init(params);
    }
    #[inline(always)]
    fn add(&self, p: &Pair, drho: &mut f64, acc: &mut DVec2) {
        self.0.add(p, drho, acc);
        self.1.add(p, drho, acc);
    }
    #[inline(always)]
    fn add_pair(
        &self,
        p: &Pair,
        drho_a: &mut f64,
        acc_a: &mut DVec2,
        drho_b: &mut f64,
        acc_b: &mut DVec2,
    ) {
        self.0.add_pair(p, drho_a, acc_a, drho_b, acc_b);
        self.1.add_pair(p, drho_a, acc_a, drho_b, acc_b);
    }
    fn names(&self, out: &mut Vec<&'static str>) {
        self.0.names(out);
        self.1.names(out);
    }
}

/// The continuity and pressure terms, m_b u_ab·g and −m_b (p_a/ρ_a² + p_b/ρ_b²) g, with gradient
/// `g` in place of ∇W, added to both particles of a fluid pair (b's half: m_a and −g), for terms
/// that replace or rescale the loop's own (a corrected or normalised gradient).
#[inline(always)]
pub fn base_pair_with(
    p: &Pair,
    g: DVec2,
    (drho_a, acc_a): (&mut f64, &mut DVec2),
    (drho_b, acc_b): (&mut f64, &mut DVec2),
) {
    let arr = p.arrays;
    let c = (p.u_a - p.u_b).dot(g);
    *drho_a += p.m_b * c;
    *drho_b += p.m_a * c;
    let f = g * (arr.p_rho2[p.a] + arr.p_rho2[p.b]);
    *acc_a -= f * p.m_b;
    *acc_b += f * p.m_a;
}

/// The names of a term list joined for the plan ("pressure only" when empty).
pub fn term_names<T: PairTerm>(t: &T) -> String {
    let mut n = Vec::new();
    t.names(&mut n);
    if n.is_empty() {
        "no extra terms".to_string()
    } else {
        n.join(" + ")
    }
}
