//! Cell-linked list: particles bucketed into square cells of the kernel support, stored
//! contiguously by cell, so the candidates of a particle are three contiguous index ranges
//! (the rows of its 3×3 block of cells).

use glam::DVec2;
use std::ops::Range;

/// Why the grid or the neighbour lists on it could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// A position was NaN or infinite.
    #[error("particle {0} has a non-finite position")]
    NonFinite(usize),
    /// The particles spread over more cells than memory allows.
    #[error("particles spread over {0} cells: a particle has escaped the domain")]
    TooManyCells(usize),
    /// Lists just built could go stale within the coming step: a particle may move further
    /// than half the skin (half a step at the top speed plus the shifting's allowance).
    #[error(
        "the neighbour lists' half skin ({half:.3e} m) is less than a particle's largest move in one step ({reach:.3e} m: half a step at the top speed plus the shifting's allowance), so the lists would miss pairs: use a larger skin (`NeighbourMode::Lists`), a smaller time step or a smaller max_shift"
    )]
    SkinTooSmall {
        /// Largest move before the lists are checked again, m.
        reach: f64,
        /// Half the skin, less a rounding hair, m.
        half: f64,
    },
}

/// A uniform grid over the particles' bounding box, rebuilt each step.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    origin: DVec2,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// `cell_start[c]..cell_start[c + 1]` are the sorted indices in cell `c` (row-major).
    cell_start: Vec<u32>,
    /// Scratch: the cell of each input point, then its sorted slot.
    cell_of: Vec<u32>,
}

/// More cells than this per particle means something flew away (a tank is dense).
const MAX_CELLS_PER_PARTICLE: usize = 64;

impl CellGrid {
    /// Heap bytes of the grid's vectors.
    pub fn heap_bytes(&self) -> usize {
        (self.cell_start.capacity() + self.cell_of.capacity()) * std::mem::size_of::<u32>()
    }

    /// Buckets `points` into cells of size `cell`; writes into `order` the input index of each
    /// sorted slot (a counting sort, stable, so equal cells keep input order).
    pub fn build(
        &mut self,
        points: &[DVec2],
        cell: f64,
        order: &mut Vec<u32>,
    ) -> Result<(), GridError> {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for (i, p) in points.iter().enumerate() {
            if !p.is_finite() {
                return Err(GridError::NonFinite(i));
            }
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if points.is_empty() {
            lo = DVec2::ZERO;
            hi = DVec2::ZERO;
        }
        self.inv_cell = 1.0 / cell;
        // One empty cell of margin on each side keeps the 3×3 stencil in range without checks.
        self.origin = lo - DVec2::splat(cell);
        let span = (hi - self.origin) * self.inv_cell;
        let (nxf, nyf) = (span.x.floor() + 2.0, span.y.floor() + 2.0);
        let limit = MAX_CELLS_PER_PARTICLE * points.len().max(1024);
        if nxf * nyf > limit as f64 {
            return Err(GridError::TooManyCells((nxf * nyf) as usize));
        }
        self.nx = nxf as usize;
        self.ny = nyf as usize;
        let ncells = self.nx * self.ny;

        self.cell_start.clear();
        self.cell_start.resize(ncells + 1, 0);
        self.cell_of.clear();
        for p in points {
            let c = self.cell_index(*p);
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        order.clear();
        order.resize(points.len(), 0);
        // Fill with a running cursor per cell, reusing cell_start shifted by one.
        // cell_of[i] becomes the slot of input i (a running cursor per cell), so no cursor array
        // is allocated.
        for (i, c) in self.cell_of.iter_mut().enumerate() {
            let slot = self.cell_start[*c as usize];
            self.cell_start[*c as usize] += 1;
            order[slot as usize] = i as u32;
            *c = slot;
        }
        // The cursors ended at the next cell's start: shift back to restore the starts.
        for c in (1..=ncells).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
        Ok(())
    }

    /// Row-major cell index of a point inside the grid.
    #[inline(always)]
    fn cell_index(&self, p: DVec2) -> usize {
        let q = (p - self.origin) * self.inv_cell;
        let cx = (q.x as usize).min(self.nx - 1);
        let cy = (q.y as usize).min(self.ny - 1);
        cy * self.nx + cx
    }

    /// The centre cell `(cx, cy)` of the 3×3 block searched around `p`: its own cell, clamped one
    /// cell in from the border so the block stays inside the grid.
    #[inline(always)]
    pub fn stencil_cell(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin) * self.inv_cell;
        let cx = (q.x as usize).clamp(1, self.nx.saturating_sub(2).max(1));
        let cy = (q.y as usize).clamp(1, self.ny.saturating_sub(2).max(1));
        (cx, cy)
    }

    /// The three contiguous ranges of sorted indices in the 3×3 block centred on cell
    /// `(cx, cy)` (a value of [`CellGrid::stencil_cell`]); no division, as it runs per particle.
    #[inline(always)]
    pub fn block_ranges(&self, (cx, cy): (usize, usize)) -> [Range<usize>; 3] {
        let ncells = self.nx * self.ny;
        let row = |y: usize| {
            let first = y * self.nx + cx - 1;
            self.cell_start[first] as usize..self.cell_start[(first + 3).min(ncells)] as usize
        };
        [row(cy - 1), row(cy), row((cy + 1).min(self.ny - 1))]
    }

    /// The three contiguous ranges of sorted indices that may lie within one cell size of `p`.
    #[inline(always)]
    pub fn candidates(&self, p: DVec2) -> [Range<usize>; 3] {
        self.block_ranges(self.stencil_cell(p))
    }

    /// The sorted slot of each input point of the last [`CellGrid::build`] (the inverse of
    /// `order`).
    pub fn slot_of_input(&self) -> &[u32] {
        &self.cell_of
    }

    /// Cell size, m.
    pub fn cell_size(&self) -> f64 {
        1.0 / self.inv_cell
    }

    /// Number of cells (for diagnostics and tests).
    pub fn cell_count(&self) -> usize {
        self.nx * self.ny
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair within the cell size is found through the candidates, against brute force.
    #[test]
    fn candidates_cover_all_close_pairs() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        for _ in 0..500 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = (s >> 11) as f64 / (1u64 << 53) as f64;
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let y = (s >> 11) as f64 / (1u64 << 53) as f64;
            pts.push(DVec2::new(x * 0.3 - 0.1, y * 0.2));
        }
        let cell = 0.02;
        let mut grid = CellGrid::default();
        let mut order = Vec::new();
        grid.build(&pts, cell, &mut order).unwrap();
        let sorted: Vec<DVec2> = order.iter().map(|&i| pts[i as usize]).collect();
        let mut seen = order.clone();
        seen.sort();
        assert_eq!(
            seen,
            (0..500).collect::<Vec<u32>>(),
            "order is a permutation"
        );
        for (a, pa) in sorted.iter().enumerate() {
            let mut found: Vec<usize> = grid
                .candidates(*pa)
                .into_iter()
                .flatten()
                .filter(|&b| (sorted[b] - *pa).length() < cell)
                .collect();
            found.sort();
            let brute: Vec<usize> = (0..sorted.len())
                .filter(|&b| (sorted[b] - *pa).length() < cell)
                .collect();
            assert_eq!(found, brute, "particle {a}");
        }
    }

    #[test]
    fn non_finite_and_escaped_particles_are_errors() {
        let mut grid = CellGrid::default();
        let mut order = Vec::new();
        let bad = [DVec2::ZERO, DVec2::new(f64::NAN, 0.0)];
        assert_eq!(
            grid.build(&bad, 0.1, &mut order),
            Err(GridError::NonFinite(1))
        );
        let far = [DVec2::ZERO, DVec2::new(1e9, 1e9)];
        assert!(matches!(
            grid.build(&far, 0.1, &mut order),
            Err(GridError::TooManyCells(_))
        ));
    }
}
