//! The solver-owned copy of particle state: structure-of-arrays, sorted by cell.
//! Components stay the source of truth; the neighbour-rebuild system gathers them in here and
//! the writeback system scatters them back, so pair loops never look entities up.
//!
//! Neighbours are found through Verlet lists with a skin: at a rebuild the arrays are re-sorted by
//! cell of size support + skin and every non-ghost particle records, as one bit per candidate of
//! its 3×3 block, which candidates lie within support + skin. The lists (and the sort) are reused
//! while no particle has moved more than half the skin, so most steps neither sort nor search
//! cells, and the pair loops skip the ~60 % of block candidates that are out of range without a
//! mispredicted branch. Bits are visited in slot order, so every particle's sums run in a fixed
//! order whatever the thread count.

use bevy_ecs::prelude::*;
use glam::{DMat2, DVec2};
use rayon::prelude::*;

use crate::ecs::components::Kind;
use crate::numerics::cell_grid::{CellGrid, GridError};

/// How neighbours are searched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NeighbourMode {
    /// Re-sort every step into cells of the kernel support and test all 3×3 block candidates.
    Cells,
    /// Verlet lists with a skin of this fraction of the support, kept while valid.
    Lists {
        /// Skin / support.
        skin: f64,
    },
}

impl Default for NeighbourMode {
    fn default() -> Self {
        NeighbourMode::Lists { skin: DEFAULT_SKIN }
    }
}

/// How the pair pass visits the pairs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum PairSums {
    /// Each pair once, both particles' rates from it (Newton's third law), while the neighbour
    /// lists are valid; row by row otherwise (cells mode, or before the first build).
    #[default]
    Once,
    /// Every particle sums its own row: each pair is evaluated twice. The sums then run in the
    /// order of the separate density and momentum loops, bit for bit.
    PerRow,
}

/// The default skin as a fraction of the support; measured in docs/PERFORMANCE.md.
pub use crate::scene::DEFAULT_SKIN;

/// The neighbour lists: bit masks over the candidates of each particle's 3×3 cell block.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    /// The largest radius the lists answer exactly (the support they were built for, plus a
    /// rounding hair the skin margin covers), m; 0 when unbuilt.
    radius: f64,
    /// The support the lists were built for, m.
    support: f64,
    /// Largest query radius served by the cells while the lists are valid, m.
    cell_radius: f64,
    /// `words[word_start[a]..word_start[a + 1]]` are the bits of slot `a` (empty for ghosts).
    word_start: Vec<u32>,
    /// One bit per candidate, each block row starting on a new word.
    words: Vec<u64>,
    /// Positions at the build, by slot.
    pos_build: Vec<DVec2>,
    /// The largest b − a over every non-ghost particle a and candidate b of its list.
    span: usize,
    /// Rebuilds (sorts) so far.
    pub rebuilds: u64,
    /// Refreshes that kept the lists.
    pub reuses: u64,
}

/// Cell-sorted particle arrays; index `i` is the same particle in every array.
#[derive(Resource, Default, Debug, Clone)]
pub struct SolverArrays {
    /// Entity of each slot, for the writeback.
    pub entity: Vec<Entity>,
    /// Particle kind.
    pub kind: Vec<Kind>,
    /// Position, m.
    pub pos: Vec<DVec2>,
    /// Velocity, m/s.
    pub vel: Vec<DVec2>,
    /// Density, kg/m³.
    pub rho: Vec<f64>,
    /// Pressure, Pa.
    pub p: Vec<f64>,
    /// Mass, kg/m.
    pub mass: Vec<f64>,
    /// Free-surface flag.
    pub free_surface: Vec<bool>,
    /// (ghost slot, wall slot) pairs.
    pub ghosts: Vec<(u32, u32)>,
    /// Volume m/ρ, m², filled by the pair loops before they run so no pair divides by ρ_b.
    pub vol: Vec<f64>,
    /// p/ρ², m⁵/(kg·s²), filled like `vol`.
    pub p_rho2: Vec<f64>,
    /// dρ/dt from the continuity equation, kg/m³/s.
    pub drho: Vec<f64>,
    /// Acceleration, m/s².
    pub acc: Vec<DVec2>,
    /// Added to a wall particle's velocity in the viscous term only: the no-slip ghost velocity
    /// (Adami et al. 2012, u_ghost = 2 u_wall − ũ) minus u_wall; zero for fluid.
    pub visc_dv: Vec<DVec2>,
    /// Kernel-gradient correction matrix L of each particle (identity off the fluid), filled
    /// by the kernel-correction system before the pair pass; empty when the scene does not ask.
    pub kgc: Vec<DMat2>,
    /// δu = ũ − u of the transport-velocity formulation, m/s, filled once per step by its pass
    /// (zero off the fluid); empty when the scene does not use it.
    pub transport: Vec<DVec2>,
    /// Start-of-step position, kept by the integrator.
    pub pos0: Vec<DVec2>,
    /// Start-of-step velocity.
    pub vel0: Vec<DVec2>,
    /// Start-of-step density.
    pub rho0: Vec<f64>,
    /// The cell grid the arrays are sorted by.
    pub grid: CellGrid,
    /// Slot of each entity, indexed by `Entity::index_u32()`.
    pub slot_of: Vec<u32>,
    /// How neighbours are searched.
    pub mode: NeighbourMode,
    /// The neighbour lists of [`NeighbourMode::Lists`].
    pub lists: NeighbourLists,
    /// How the pair pass visits the pairs.
    pub pair_sums: PairSums,
    /// How far, m, a system may move particles between the neighbour refresh and the first
    /// stage (the particle shifting's limit), so the lists kept are still exact; 0 without one.
    pub move_allowance: f64,
    /// How many slots hold periodic images (sorted in with the particles, no entity): kept from
    /// step to step while the lists hold, dropped by the gather when they must be rebuilt.
    pub image_slots: usize,
    /// Set for periodic scenes: a gather that must re-sort leaves the sort to the periodic
    /// system, which sorts the particles and their new images at once.
    pub defer_sort: bool,
    /// The gather left the arrays unsorted and without lists for that system (`defer_sort`).
    pub sort_pending: bool,
}

/// Reorders `v` so that `new[slot] = old[order[slot]]`; arrays of another length are left alone
/// (the integrator's start-of-step copies are empty before its first stage).
fn permute<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
    if v.len() == order.len() {
        let old = std::mem::take(v);
        v.extend(order.iter().map(|&i| old[i as usize]));
    }
}

/// How far each particle of a pair may move while lists with `skin` (m) for `support` (m) hold:
/// half the skin, less a hair for rounding.
fn half_skin(support: f64, skin: f64) -> f64 {
    0.5 * skin - 1e-9 * support
}

/// Block rows of at most 64 candidates take one mask word; longer rows take more.
#[inline(always)]
fn words_for(len: usize) -> usize {
    len.div_ceil(64)
}

/// 1.0 for [`Kind::Fluid`], 0.0 for the others.
#[inline(always)]
pub fn fluid_weight(k: Kind) -> f64 {
    if k == Kind::Fluid { 1.0 } else { 0.0 }
}

/// Particles per parallel task of the list build.
const LIST_CHUNK: usize = 1024;

impl SolverArrays {
    /// Whether slot `i` is a particle of its own, not a periodic image (images have no entity).
    pub fn is_real(&self, i: usize) -> bool {
        self.entity[i] != Entity::PLACEHOLDER
    }

    /// 1.0 for a fluid slot, 0.0 otherwise: multiplies fluid-only terms without a branch.
    /// Derived from `kind` rather than stored (8 B per particle less to hold and to load per
    /// pair, and a pair loop that has matched on the kinds folds it to a constant).
    #[inline(always)]
    pub fn fluid(&self, i: usize) -> f64 {
        fluid_weight(self.kind[i])
    }

    /// Whether slot `i` is a fluid particle of its own (not a periodic image).
    pub fn is_real_fluid(&self, i: usize) -> bool {
        self.kind[i] == Kind::Fluid && self.is_real(i)
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Heap bytes held by the arrays, the lists and the grid (capacities, not lengths), for the
    /// memory accounting of docs/PERFORMANCE.md.
    pub fn heap_bytes(&self) -> usize {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        let l = &self.lists;
        b(&self.entity)
            + b(&self.kind)
            + b(&self.pos)
            + b(&self.vel)
            + b(&self.rho)
            + b(&self.p)
            + b(&self.mass)
            + b(&self.free_surface)
            + b(&self.ghosts)
            + b(&self.vol)
            + b(&self.p_rho2)
            + b(&self.drho)
            + b(&self.acc)
            + b(&self.visc_dv)
            + b(&self.kgc)
            + b(&self.transport)
            + b(&self.pos0)
            + b(&self.vel0)
            + b(&self.rho0)
            + b(&self.slot_of)
            + b(&l.word_start)
            + b(&l.words)
            + b(&l.pos_build)
            + self.grid.heap_bytes()
    }

    /// Where slot `slot` was when the neighbour lists were last built, if they are built.
    pub fn build_position(&self, slot: usize) -> Option<DVec2> {
        self.lists.pos_build.get(slot).copied()
    }

    /// Rebuilds the grid and the lists as they were built from `pos_build` (by slot), keeping
    /// the slot order, which must already be sorted by those positions: a checkpoint's layout.
    pub fn restore_lists(&mut self, pos_build: &[DVec2], support: f64) -> Result<(), String> {
        let skin = match self.mode {
            NeighbourMode::Cells => return Ok(()),
            NeighbourMode::Lists { skin } => skin * support,
        };
        if pos_build.len() != self.len() {
            return Err("the saved build positions do not match the particles".into());
        }
        let now = std::mem::replace(&mut self.pos, pos_build.to_vec());
        self.resort(support, skin).map_err(|e| e.to_string())?;
        let identity = self
            .grid
            .slot_of_input()
            .iter()
            .enumerate()
            .all(|(i, &s)| s as usize == i);
        self.pos = now;
        if identity {
            Ok(())
        } else {
            Err("the saved slots are not in cell order of their build positions".into())
        }
    }

    /// Calls `f(b, r_ab, |r_ab|)` for every particle b within `radius` of slot `a` (a included),
    /// in increasing slot order.
    #[inline(always)]
    pub fn for_each_neighbour(&self, a: usize, radius: f64, f: impl FnMut(usize, DVec2, f64)) {
        self.walk::<false>(a, radius, f);
    }

    /// Like [`for_each_neighbour`](Self::for_each_neighbour), but only the neighbours whose pair
    /// with `a` is `a`'s to evaluate when each pair is visited once: b above a in slot order, and
    /// every ghost (ghosts have no list and are never `a`).
    #[inline(always)]
    pub fn for_each_half_neighbour(&self, a: usize, radius: f64, f: impl FnMut(usize, DVec2, f64)) {
        self.walk::<true>(a, radius, f);
    }

    /// The largest slot distance b − a of a pair its row visits, when the lists are valid for
    /// `radius` (then every non-ghost row reads its list); `None` otherwise.
    pub fn half_pair_span(&self, radius: f64) -> Option<usize> {
        let l = &self.lists;
        (radius <= l.radius && l.word_start.len() == self.len() + 1).then_some(l.span)
    }

    /// The neighbour walk of both visits.
    #[inline(always)]
    fn walk<const HALF: bool>(&self, a: usize, radius: f64, mut f: impl FnMut(usize, DVec2, f64)) {
        // Sliced to one length, so a candidate's slot is checked once for both arrays.
        let (pos, kind) = (&self.pos[..], &self.kind[..self.pos.len()]);
        let pa = pos[a];
        let r2max = radius * radius;
        let l = &self.lists;
        let listed = radius <= l.radius
            && a + 1 < l.word_start.len()
            && l.word_start[a + 1] > l.word_start[a];
        // One loop for both sources, so the closure has a single call site and is inlined: a
        // listed particle reads its bits; otherwise every block candidate is tested.
        let (block, mut w) = if listed {
            // The block the bits were recorded over: the cell of the build position.
            let c = self.grid.stencil_cell(l.pos_build[a]);
            (self.grid.block_ranges(c), l.word_start[a] as usize)
        } else {
            debug_assert!(
                radius <= l.cell_radius || l.radius == 0.0,
                "radius {radius} m is beyond what the cells cover ({} m)",
                l.cell_radius
            );
            (self.grid.candidates(pa), 0)
        };
        debug_assert!(listed || !HALF, "the half walk needs the lists");
        for range in block {
            let mut base = range.start;
            while base < range.end {
                let mut m = if listed {
                    l.words[w]
                } else {
                    let left = range.end - base;
                    if left >= 64 { !0 } else { (1u64 << left) - 1 }
                };
                w += 1;
                while m != 0 {
                    let b = base + m.trailing_zeros() as usize;
                    m &= m - 1;
                    // (Masking whole words by slot and a ghost bit set measured no faster.)
                    if HALF && b <= a && kind[b] != Kind::Ghost {
                        continue;
                    }
                    let rab = pa - pos[b];
                    let r2 = rab.length_squared();
                    if r2 < r2max {
                        f(b, rab, r2.sqrt());
                    }
                }
                base += 64;
            }
        }
    }

    /// Makes the neighbour structure valid for pair searches up to `support` during the next step
    /// of length `dt`: keeps it when every particle stays within half the skin of where it was at
    /// the last rebuild (counting the predictor's half step), else re-sorts the arrays by cell and
    /// rebuilds the lists. `force` always rebuilds. Returns whether the slots were reordered; then
    /// [`CellGrid::slot_of_input`] maps each old slot to its new one.
    pub fn refresh_neighbours(
        &mut self,
        support: f64,
        dt: f64,
        force: bool,
    ) -> Result<bool, GridError> {
        if !force && !self.rebuild_due(support, dt) {
            self.lists.reuses += 1;
            return Ok(false);
        }
        let skin = self.skin(support);
        self.resort(support, skin)?;
        if skin > 0.0 {
            self.check_skin(support, skin, dt)?;
        }
        Ok(true)
    }

    /// Fails when the lists just built would not hold for the coming step: `rebuild_due` keeps
    /// them while every move fits in the half skin, but right after a build only a skin wider
    /// than twice the step's largest move can (a skin set through the API below the shifting's
    /// allowance, or a very fast particle). A non-finite speed passes here: the health check
    /// reports it.
    fn check_skin(&self, support: f64, skin: f64, dt: f64) -> Result<(), GridError> {
        let half = half_skin(support, skin);
        let reach = 0.5 * dt * self.max_speed() + self.move_allowance;
        if reach > half {
            return Err(GridError::SkinTooSmall { reach, half });
        }
        Ok(())
    }

    /// The largest particle speed, m/s (NaN speeds are skipped by `f64::max`).
    fn max_speed(&self) -> f64 {
        let v2 = |u: &DVec2| u.length_squared();
        let max2 = if self.len() < PAR_MIN_LEN {
            self.vel.iter().map(v2).fold(0.0, f64::max)
        } else {
            self.vel.par_iter().map(v2).reduce(|| 0.0, f64::max)
        };
        max2.sqrt()
    }

    /// The lists' skin for `support`, m (0 in the cells mode).
    fn skin(&self, support: f64) -> f64 {
        match self.mode {
            NeighbourMode::Cells => 0.0,
            NeighbourMode::Lists { skin } => skin * support,
        }
    }

    /// Whether [`refresh_neighbours`](Self::refresh_neighbours) without `force` would re-sort:
    /// no valid lists for `support`, or a particle may have moved by half the skin before the
    /// end of the step (or a position or velocity is not finite).
    pub fn rebuild_due(&self, support: f64, dt: f64) -> bool {
        let skin = self.skin(support);
        let n = self.len();
        if skin <= 0.0 || self.lists.support != support || self.lists.pos_build.len() != n {
            return true;
        }
        let half = half_skin(support, skin);
        // Maxima are exact whatever the split, so the parallel check stays deterministic.
        // Periodic images move with their sources, and their state is stale until the periodic
        // system refreshes it: only particles of their own count.
        let images = self.image_slots > 0;
        type Moved<'a> = (usize, ((&'a DVec2, &'a DVec2), &'a DVec2));
        let visit = |(d, v, ok): (f64, f64, bool), (i, ((x, x0), u)): Moved| {
            if images && self.entity[i] == Entity::PLACEHOLDER {
                return (d, v, ok);
            }
            let (d2, v2) = ((*x - *x0).length_squared(), u.length_squared());
            (d.max(d2), v.max(v2), ok && d2.is_finite() && v2.is_finite())
        };
        let start = (0.0f64, 0.0f64, true);
        let moved = self.pos.iter().zip(&self.lists.pos_build).zip(&self.vel);
        let (d2max, v2max, finite) = if n < PAR_MIN_LEN {
            // A plain loop on small runs: rayon's zipped producers cost more than the check.
            moved.enumerate().fold(start, visit)
        } else {
            self.pos
                .par_iter()
                .zip(&self.lists.pos_build)
                .zip(&self.vel)
                .enumerate()
                .with_min_len(PAR_MIN_LEN)
                .fold(|| start, visit)
                .reduce(|| start, |a, b| (a.0.max(b.0), a.1.max(b.1), a.2 && b.2))
        };
        let reach = d2max.sqrt() + 0.5 * dt * v2max.sqrt() + self.move_allowance;
        !(finite && reach <= half)
    }

    /// Re-sorts the arrays by cell of size support + skin and rebuilds the lists.
    fn resort(&mut self, support: f64, skin: f64) -> Result<(), GridError> {
        let cell = support + skin;
        let mut order = Vec::new();
        self.grid.build(&self.pos, cell, &mut order)?;
        permute(&mut self.entity, &order);
        permute(&mut self.kind, &order);
        permute(&mut self.pos, &order);
        permute(&mut self.vel, &order);
        permute(&mut self.rho, &order);
        permute(&mut self.p, &order);
        permute(&mut self.mass, &order);
        permute(&mut self.free_surface, &order);
        permute(&mut self.drho, &order);
        permute(&mut self.acc, &order);
        permute(&mut self.pos0, &order);
        permute(&mut self.vel0, &order);
        permute(&mut self.rho0, &order);
        let new_slot = self.grid.slot_of_input();
        for g in &mut self.ghosts {
            *g = (new_slot[g.0 as usize], new_slot[g.1 as usize]);
        }
        // Periodic images carry the placeholder entity: they have no slot to look up.
        let real = |e: &&Entity| **e != Entity::PLACEHOLDER;
        let max_index = self
            .entity
            .iter()
            .filter(real)
            .map(|e| e.index_u32() as usize + 1)
            .max()
            .unwrap_or(0);
        if self.slot_of.len() < max_index {
            self.slot_of.resize(max_index, u32::MAX);
        }
        for (slot, e) in self.entity.iter().enumerate() {
            if *e != Entity::PLACEHOLDER {
                self.slot_of[e.index_u32() as usize] = slot as u32;
            }
        }
        self.lists.rebuilds += 1;
        if skin > 0.0 {
            self.build_lists(support, skin);
        } else {
            self.lists.radius = 0.0;
            self.lists.support = 0.0;
            self.lists.cell_radius = cell;
            self.lists.word_start.clear();
            self.lists.words.clear();
            self.lists.pos_build.clear();
        }
        Ok(())
    }

    /// Records, for every non-ghost particle, which of its block candidates lie within
    /// support + skin. Ghosts get no list (no pair loop runs over them; they fall back to cells).
    fn build_lists(&mut self, support: f64, skin: f64) {
        let n = self.len();
        let l = &mut self.lists;
        l.pos_build.clear();
        l.pos_build.extend_from_slice(&self.pos);
        l.word_start.clear();
        l.word_start.reserve(n + 1);
        let mut total = 0usize;
        l.span = 0;
        l.word_start.push(0);
        for a in 0..n {
            if self.kind[a] != Kind::Ghost {
                let block = self.grid.block_ranges(self.grid.stencil_cell(self.pos[a]));
                for r in block.iter() {
                    l.span = l.span.max(r.end.saturating_sub(a + 1));
                }
                total += block.into_iter().map(|r| words_for(r.len())).sum::<usize>();
            }
            l.word_start.push(total as u32);
        }
        l.words.clear();
        l.words.resize(total, 0);
        // Disjoint word ranges per chunk of particles, so the chunks fill in parallel.
        let mut tasks = Vec::with_capacity(n.div_ceil(LIST_CHUNK));
        let mut rest: &mut [u64] = &mut l.words;
        for a0 in (0..n).step_by(LIST_CHUNK) {
            let a1 = (a0 + LIST_CHUNK).min(n);
            let len = (l.word_start[a1] - l.word_start[a0]) as usize;
            let (mine, tail) = rest.split_at_mut(len);
            rest = tail;
            tasks.push((a0, a1, mine));
        }
        let r2 = (support + skin) * (support + skin);
        let (grid, pos, kind, word_start) = (&self.grid, &self.pos, &self.kind, &l.word_start);
        tasks.into_par_iter().for_each(|(a0, a1, words)| {
            let first = word_start[a0] as usize;
            for a in a0..a1 {
                if kind[a] == Kind::Ghost {
                    continue;
                }
                let pa = pos[a];
                let mut w = word_start[a] as usize - first;
                for range in grid.block_ranges(grid.stencil_cell(pa)) {
                    let len = range.len();
                    for (j, b) in range.enumerate() {
                        let hit = (pa - pos[b]).length_squared() < r2;
                        words[w + j / 64] |= (hit as u64) << (j % 64);
                    }
                    w += words_for(len);
                }
            }
        });
        l.support = support;
        // Kernels compute their support as 2/(1/h), which can differ from 2h in the last bit.
        l.radius = support * (1.0 + 1e-10);
        l.cell_radius = support + 0.5 * skin;
    }
}

/// Below this many particles a loop runs on one thread: waking the pool costs more than it saves.
pub const PAR_MIN_LEN: usize = 2048;

/// Elements per rayon task in [`par_fill`]: 64 Ki values, large enough that tasks cost nothing.
const FILL_CHUNK: usize = 1 << 16;

/// Sets every element of `v` to `x`, on all threads for long slices: the per-evaluation zeroing
/// of the rates at 1M particles is 24 MB, which one thread writes while the other waits.
pub fn par_fill<T: Copy + Send + Sync>(v: &mut [T], x: T) {
    if v.len() < 2 * FILL_CHUNK {
        v.fill(x);
    } else {
        v.par_chunks_mut(FILL_CHUNK).for_each(|c| c.fill(x));
    }
}
