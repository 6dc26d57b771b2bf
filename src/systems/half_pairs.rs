//! The pair pass with each pair visited once (Newton's third law): the walk, |r_ab|, ∇W, the
//! continuity and pressure terms and every [`PairTerm::add_pair`] serve both particles, so the
//! pass does about half the pair work of the row-by-row loop in `interactions.rs`.
//!
//! Determinism: particle a's row visits the pairs (a, b) with b above a (and every ghost, which
//! has no row). Writes to b land at most `span` slots above a (the lists' largest reach, the
//! arrays being cell-sorted), so the slots are cut into blocks of at least `span + 1`: blocks
//! 0, 2, 4, … run in parallel (each writes only itself and the next block), then blocks 1, 3, ….
//! Blocks depend on the particles only, never on the thread count, and within a block rows run in
//! slot order, so every sum is added in one fixed order: bit-identical on any number of threads.
//! The order differs from the row-by-row loop's, so the two agree to rounding, not bit for bit.

use glam::DVec2;
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::numerics::kernels::Kernel;
use crate::numerics::pair_term::{PairSource, PairTerm};
use crate::numerics::solver_arrays::{PAR_MIN_LEN, SolverArrays, par_fill};

/// The smallest block, in slots, on large runs: smaller blocks would only add tasks.
const MIN_BLOCK: usize = 1024;

/// Runs with fewer slots than this sum on one thread: the pass then costs less than handing out
/// the tasks. Above it, small runs get blocks of n/8 (when the span allows), so even the paper's
/// 1,545-particle dam break has blocks for both threads.
const PAR_MIN_SLOTS: usize = 512;

/// The block length, in slots, of a pass over `n` slots whose writes reach `span` slots ahead:
/// at least `span + 1` (a block writes only itself and the next), and fixed by the particles
/// alone, so the sums come out the same on any thread count.
pub(crate) fn half_block_len(n: usize, span: usize) -> usize {
    (span + 1).max(MIN_BLOCK.min(n.div_ceil(8)))
}

/// Runs `row(i, lo, block)` for every slot i, where `block` is `data[lo..]` up to the end of the
/// next block: blocks 0, 2, 4, … in parallel, then 1, 3, 5, … (the scheme of the module docs).
pub(crate) fn in_half_blocks<S: Send>(
    data: &mut [S],
    span: usize,
    row: impl Fn(usize, usize, &mut [S]) + Sync,
) {
    let n = data.len();
    let block = half_block_len(n, span);
    for phase in 0..2 {
        let start = (phase * block).min(n);
        let work = |(k, chunk): (usize, &mut [S])| {
            let lo = start + 2 * block * k;
            for i in lo..(lo + block).min(n) {
                row(i, lo, chunk);
            }
        };
        let d = &mut data[start..];
        if n >= PAR_MIN_SLOTS && d.len() > 2 * block {
            d.par_chunks_mut(2 * block).enumerate().for_each(work);
        } else {
            d.chunks_mut(2 * block).enumerate().for_each(work);
        }
    }
}

/// Fills `drho` and `acc` (one entry per slot) as the row-by-row loop does, visiting each pair
/// once; `span` is [`SolverArrays::half_pair_span`].
pub(crate) fn half_rates<K: Kernel, T: PairTerm, const NO_SLIP: bool>(
    a: &SolverArrays,
    kernel: &K,
    terms: &T,
    gravity: DVec2,
    span: usize,
    drho: &mut [f64],
    acc: &mut [DVec2],
) {
    let n = a.len();
    par_fill(drho, 0.0);
    par_fill(acc, DVec2::ZERO);
    let block = half_block_len(n, span);
    for phase in 0..2 {
        let start = (phase * block).min(n);
        let work = |(k, (d, u)): (usize, (&mut [f64], &mut [DVec2]))| {
            let lo = start + 2 * block * k;
            for i in lo..(lo + block).min(n) {
                half_row::<K, T, NO_SLIP>(a, kernel, terms, i, lo, d, u);
            }
        };
        let (d, u) = (&mut drho[start..], &mut acc[start..]);
        if n >= PAR_MIN_SLOTS && d.len() > 2 * block {
            let chunks = d.par_chunks_mut(2 * block).zip(u.par_chunks_mut(2 * block));
            chunks.enumerate().for_each(work);
        } else {
            let chunks = d.chunks_mut(2 * block).zip(u.chunks_mut(2 * block));
            chunks.enumerate().for_each(work);
        }
    }
    // Gravity last, after every pair (the row loop's order), on all threads for large runs.
    let add_gravity = |(u, k): (&mut DVec2, &Kind)| {
        if *k == Kind::Fluid {
            *u += gravity;
        }
    };
    if n < PAR_MIN_LEN {
        acc.iter_mut().zip(&a.kind).for_each(add_gravity);
    } else {
        let slots = acc.par_iter_mut().zip(&a.kind[..]);
        slots.with_min_len(PAR_MIN_LEN).for_each(add_gravity);
    }
}

/// Adds the pairs of row `i` to the rates of both particles; `d` and `u` start at slot `lo`.
#[inline(always)]
fn half_row<K: Kernel, T: PairTerm, const NO_SLIP: bool>(
    a: &SolverArrays,
    kernel: &K,
    terms: &T,
    i: usize,
    lo: usize,
    d: &mut [f64],
    u: &mut [DVec2],
) {
    let ki = a.kind[i];
    if ki == Kind::Ghost {
        return;
    }
    let n = a.len();
    let (vel, mass, kind, p_rho2) = (&a.vel[..n], &a.mass[..n], &a.kind[..n], &a.p_rho2[..n]);
    // The rates of one length too: a neighbour's offset is checked once for both.
    let u = &mut u[..d.len()];
    let (ui, m_i, p_i) = (vel[i], mass[i], p_rho2[i]);
    let (mut d_i, mut acc_i) = (0.0, DVec2::ZERO);
    // Sliced once per row: each neighbour's slot is then checked once, not once per array.
    let src = PairSource::<NO_SLIP>::new(a);
    if !T::ZERO_AT_SELF && ki == Kind::Fluid {
        // The row loop visits i itself; a term that is not zero there gets that pair too.
        let g0 = kernel.grad(DVec2::ZERO, 0.0);
        let p = src.pair((i, i), DVec2::ZERO, 0.0, g0, DVec2::ZERO);
        terms.add(&p, &mut d_i, &mut acc_i);
    }
    a.for_each_half_neighbour(i, kernel.support(), |j, rij, r| {
        let grad = kernel.grad(rij, r);
        let (kj, m_j, jl) = (kind[j], mass[j], j.wrapping_sub(lo));
        let uij = ui - vel[j];
        let cont = uij.dot(grad);
        // The pair as its fluid particle sees it: i, unless only j is fluid.
        let pair = |a_, b_, rab, grad, uab| src.pair((a_, b_), rab, r, grad, uab);
        match (ki, kj) {
            (Kind::Fluid, Kind::Fluid) => {
                // j's half is summed here and stored once: one read-modify-write per pair.
                let (mut d_j, mut acc_j) = (0.0, DVec2::ZERO);
                if T::BASE {
                    d_i += m_j * cont;
                    d_j += m_i * cont;
                    let pp = p_i + p_rho2[j];
                    acc_i -= grad * (m_j * pp);
                    acc_j += grad * (m_i * pp);
                }
                let p = pair(i, j, rij, grad, uij);
                terms.add_pair(&p, &mut d_i, &mut acc_i, &mut d_j, &mut acc_j);
                d[jl] += d_j;
                u[jl] += acc_j;
            }
            (Kind::Fluid, _) => {
                if T::BASE {
                    d_i += m_j * cont;
                    acc_i -= grad * (m_j * (p_i + p_rho2[j]));
                }
                terms.add(&pair(i, j, rij, grad, uij), &mut d_i, &mut acc_i);
                if kj == Kind::Wall {
                    d[jl] += m_i * cont;
                }
            }
            (_, Kind::Fluid) => {
                // A wall row meets a fluid particle: j's rates as its own row would sum them.
                let (mut d_j, mut acc_j) = (0.0, DVec2::ZERO);
                if T::BASE {
                    d_j += m_i * cont;
                    acc_j += grad * (m_i * (p_rho2[j] + p_i));
                }
                let p = pair(j, i, -rij, -grad, -uij);
                terms.add(&p, &mut d_j, &mut acc_j);
                d[jl] += d_j;
                u[jl] += acc_j;
                d_i += m_j * cont;
            }
            (_, kj) => {
                // Walls' continuity (diffusion is between fluid particles only); ghosts get none.
                d_i += m_j * cont;
                if kj == Kind::Wall {
                    d[jl] += m_i * cont;
                }
            }
        }
    });
    d[i - lo] += d_i;
    u[i - lo] += acc_i;
}
