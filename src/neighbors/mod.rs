//! Neighbour search: a uniform grid over cell-sorted particles.
//!
//! Every step the particles are sorted by cell with a stable counting sort (O(N), serial, so the
//! order never depends on the thread count); the particle arrays are then permuted into that
//! order, which makes each run of cells along x one contiguous slice of memory. A query for a
//! point visits, for each (y, z) row of cells it touches, one contiguous slice: nine slices for
//! the classic 27-cell query with cell size = support radius (seed report §1.1); the solver
//! uses cells of half the support radius, 25 shorter rows with about 40 % fewer candidates.
//! No neighbour lists are stored, which keeps memory at a few bytes per particle.
//!
//! Neighbours are always visited in the same order (z row, y row, then particle order), so sums
//! over neighbours are reproducible bit for bit.

pub mod lists;
pub use lists::NeighborLists;

use crate::math::{Real, Vec3};

/// A uniform grid of cubic cells over an axis-aligned box, holding cell-sorted particle ranges.
#[derive(Debug, Clone)]
pub struct CellGrid {
    origin: Vec3,
    cell: Real,
    inv_cell: Real,
    dims: [usize; 3],
    /// `cell_start[c]..cell_start[c + 1]` are the (sorted) particles of cell `c`.
    cell_start: Vec<u32>,
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// A grid of cells of edge `cell` [m] covering `[lo, hi]`, padded by one cell on every side
    /// so that queries at the box edge need no special case.
    pub fn new(lo: Vec3, hi: Vec3, cell: Real) -> Self {
        assert!(cell > 0.0, "cell size must be positive");
        let origin = lo - Vec3::repeat(cell);
        let ext = hi - lo;
        let dims = [
            ((ext.x / cell).ceil() as usize).max(1) + 2,
            ((ext.y / cell).ceil() as usize).max(1) + 2,
            ((ext.z / cell).ceil() as usize).max(1) + 2,
        ];
        let n = dims[0] * dims[1] * dims[2];
        Self {
            origin,
            cell,
            inv_cell: 1.0 / cell,
            dims,
            cell_start: vec![0; n + 1],
            cell_of: Vec::new(),
        }
    }

    /// A grid over the bounding box of `positions`.
    pub fn around(positions: &[Vec3], cell: Real) -> Self {
        let (lo, hi) = bounding_box(positions);
        Self::new(lo, hi, cell)
    }

    /// Cell edge length [m].
    pub fn cell_size(&self) -> Real {
        self.cell
    }

    /// Number of cells along x, y, z (padding included).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    #[inline(always)]
    fn coord(&self, x: Real, axis: usize) -> usize {
        // clamp first: points outside the box are filed in the border cells; for a
        // non-negative value the truncating cast is the floor (and avoids a libm call)
        let c = ((x - self.origin[axis]) * self.inv_cell).max(0.0);
        (c as usize).min(self.dims[axis] - 1)
    }

    /// Linear index of the cell holding `x` (x fastest).
    #[inline(always)]
    pub fn cell_index(&self, x: &Vec3) -> usize {
        self.coord(x.x, 0) + self.dims[0] * (self.coord(x.y, 1) + self.dims[1] * self.coord(x.z, 2))
    }

    /// Sorts the particles by cell with a stable counting sort. On return `perm[k]` is the old
    /// index of the particle that goes to position `k`; permute every particle attribute with it
    /// (see [`crate::particles::permute`]) before querying.
    pub fn sort(&mut self, positions: &[Vec3], perm: &mut Vec<u32>) {
        let n = positions.len();
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.clear();
        cell_of.extend(positions.iter().map(|x| self.cell_index(x) as u32));
        self.cell_of = cell_of;
        let starts = &mut self.cell_start;
        starts.iter_mut().for_each(|s| *s = 0);
        for &c in &self.cell_of {
            starts[c as usize + 1] += 1;
        }
        for c in 1..starts.len() {
            starts[c] += starts[c - 1];
        }
        perm.clear();
        perm.resize(n, 0);
        // scatter through a running cursor per cell (stable: equal cells keep their order);
        // `cell_of` is overwritten with the cursors' targets to avoid a second buffer
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            let k = self.cell_start[c] as usize;
            perm[k] = i as u32;
            self.cell_start[c] += 1;
        }
        // the cursors ended at each cell's end: shift back by one cell to restore the starts
        for c in (1..self.cell_start.len()).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
    }

    /// Calls `f(range)` for each contiguous slice of sorted particles whose cells intersect the
    /// cube of half-width `radius` around `x`.
    #[inline(always)]
    pub fn for_each_slice(
        &self,
        x: &Vec3,
        radius: Real,
        mut f: impl FnMut(std::ops::Range<usize>),
    ) {
        let x0 = self.coord(x.x - radius, 0);
        let x1 = self.coord(x.x + radius, 0);
        let y0 = self.coord(x.y - radius, 1);
        let y1 = self.coord(x.y + radius, 1);
        let z0 = self.coord(x.z - radius, 2);
        let z1 = self.coord(x.z + radius, 2);
        let [nx, ny, _] = self.dims;
        for iz in z0..=z1 {
            for iy in y0..=y1 {
                let row = nx * (iy + ny * iz);
                let a = self.cell_start[row + x0] as usize;
                let b = self.cell_start[row + x1 + 1] as usize;
                if a < b {
                    f(a..b);
                }
            }
        }
    }

    /// Calls `f(j, x − x_j, |x − x_j|²)` for every sorted particle `j` with `|x − x_j| < radius`.
    #[inline(always)]
    pub fn for_each_neighbor(
        &self,
        positions: &[Vec3],
        x: &Vec3,
        radius: Real,
        mut f: impl FnMut(usize, Vec3, Real),
    ) {
        let r2 = radius * radius;
        let (px, py, pz) = (x.x, x.y, x.z);
        self.for_each_slice(x, radius, |range| {
            // plain component arithmetic: measured with callgrind, nalgebra's generic operators
            // cost about twice the instructions in this loop
            for (k, q) in positions[range.clone()].iter().enumerate() {
                let (dx, dy, dz) = (px - q.x, py - q.y, pz - q.z);
                let d2 = dx * dx + dy * dy + dz * dz;
                if d2 < r2 {
                    f(range.start + k, Vec3::new(dx, dy, dz), d2);
                }
            }
        });
    }

    /// Memory held by the grid [bytes].
    pub fn memory_bytes(&self) -> usize {
        (self.cell_start.capacity() + self.cell_of.capacity()) * 4
    }
}

/// Axis-aligned bounding box of a point set (`(0,0,0)` twice for an empty set).
pub fn bounding_box(positions: &[Vec3]) -> (Vec3, Vec3) {
    if positions.is_empty() {
        return (Vec3::zeros(), Vec3::zeros());
    }
    let mut lo = positions[0];
    let mut hi = positions[0];
    for p in positions {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// Brute-force O(N²) neighbour query, the reference the tests compare the grid against.
pub fn brute_force_neighbors(positions: &[Vec3], x: &Vec3, radius: Real) -> Vec<usize> {
    let r2 = radius * radius;
    (0..positions.len())
        .filter(|&j| (x - positions[j]).norm_squared() < r2)
        .collect()
}
