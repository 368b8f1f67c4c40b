//! Neighbour search: a uniform grid over cell-sorted particles, bounded by the particles.
//!
//! Every step the particles are sorted by cell with a stable counting sort (O(N), serial, so the
//! order never depends on the thread count), the solver's by id within each cell
//! ([`CellGrid::sort_by_key`]: an order of positions and ids only, the same for any subset of
//! whole cells); the particle arrays are then permuted into that order, which makes each run of
//! cells along x one contiguous slice of memory. A query for a
//! point visits, for each (y, z) row of cells it touches, one contiguous slice: nine slices for
//! the classic 27-cell query with cell size = support radius (as in Müller et al. 2003), which
//! WCSPH uses; cells of half the support radius give 25 shorter rows with about 40 % fewer
//! candidates, the better choice where candidates are tested one at a time (DFSPH). The solver
//! builds neighbour lists from it once per step ([`lists`]); WCSPH fills them with
//! [`CellGrid::gather_neighbors`], which first collects a query's rows, then tests their
//! candidates four at a time.
//!
//! The box given to [`CellGrid::new`] (the solver's: the domain) only fixes the *lattice*: the
//! origin and cell edge that decide which cell a point falls in, and the clamping of points
//! outside the box into its border cells. Nothing is allocated over it. Each [`CellGrid::sort`]
//! stores cells only where the particles are:
//! * **dense window** — a `cell_start` table over the particles' current bounding box in cell
//!   units (plus one empty cell of padding per side), when it has at most
//!   [`DENSE_CELLS_PER_PARTICLE`] cells per particle (or [`DENSE_MIN_CELLS`] in all). A dense
//!   table over the whole domain cost 7 GB for 1000 particles in a 6 m box;
//! * **sparse** — otherwise (particles spread thinly over a large box): the sorted list of
//!   occupied cells' lattice indices and their particle ranges; a query row is found by two
//!   binary searches. This is the "sort by cell index" variant of compact cell tables
//!   (Ihmsen, Akinci, Becker & Teschner 2011, "A parallel SPH implementation on multi-core
//!   CPUs", Computer Graphics Forum 30(1), §4.2: index sort), chosen over their hashed
//!   variant because a sorted list keeps the cells in lattice order, so nothing depends on a
//!   hash function or on the thread count.
//!
//! Both layouts sort by the lattice index of the same lattice (cell coordinates are always
//! computed from the box origin with one formula, never from the window's corner, so rounding
//! cannot move a cell boundary) and visit the same rows in the same order: the particle order and
//! every neighbour sequence are bit for bit those of a dense table over the whole box, whatever
//! layout a step uses.
//!
//! Neighbours are always visited in the same order (z row, y row, then particle order), so sums
//! over neighbours are reproducible bit for bit.

pub mod lists;
pub use lists::NeighborLists;

use crate::math::{Lanes, Real, Vec3, LANES};
use wide::CmpLt;

/// A dense window may hold up to this many cells per particle (4 bytes each). The shipped
/// cases need at most ≈ 10 over their whole domain (cell = h/2 = Δx), so they always run dense.
pub const DENSE_CELLS_PER_PARTICLE: usize = 32;
/// A dense window of up to this many cells (256 KiB) is always allowed, whatever the count.
pub const DENSE_MIN_CELLS: usize = 1 << 16;
/// Largest lattice extent per axis: `2²¹` cells keep every lattice index below `2⁶³` (a `u64`
/// key of the sparse layout); beyond that f32 positions could not resolve the cells anyway.
const MAX_DIM: usize = 1 << 21;

/// A uniform lattice of cubic cells holding cell-sorted particle ranges, stored only over the
/// particles (see the module notes).
#[derive(Debug, Clone)]
pub struct CellGrid {
    origin: Vec3,
    cell: Real,
    inv_cell: Real,
    /// Cells of the lattice along x, y, z (padding included); points beyond are clamped in.
    dims: [usize; 3],
    /// Cells per particle allowed in a dense window, and the window size always allowed.
    dense_budget: (usize, usize),
    /// `true`: the last sort used the sparse layout.
    sparse: bool,
    /// Dense window: its lowest and highest lattice cell per axis.
    win_lo: [usize; 3],
    win_hi: [usize; 3],
    win_dims: [usize; 3],
    /// Dense window: `cell_start[c]..cell_start[c + 1]` are the (sorted) particles of window
    /// cell `c`.
    cell_start: Vec<u32>,
    /// Dense window: per-particle cell index (sort scratch).
    cell_of: Vec<u32>,
    /// Sparse: the occupied cells' lattice indices, ascending.
    occupied: Vec<u64>,
    /// Sparse: `occ_start[k]..occ_start[k + 1]` are the particles of `occupied[k]`.
    occ_start: Vec<u32>,
    /// Sparse: (lattice index, original particle index) pairs (sort scratch).
    keyed: Vec<(u64, u32)>,
    /// Dense window: bit `c` is clear when no query of radius `reach_radius` from a point
    /// filed in cell `c` can find a particle (see [`CellGrid::build_reach`]); empty: not built.
    reach: Vec<u64>,
    reach_radius: Real,
    /// The dilation's two cell masks, kept between builds (a grid of moving boundary samples
    /// rebuilds its table every step).
    reach_scratch: (Vec<bool>, Vec<bool>),
}

impl CellGrid {
    /// A lattice of cells of edge `cell` \[m\] covering `[lo, hi]`, padded by one cell on every
    /// side so that queries at the box edge need no special case. Allocates nothing: cells are
    /// stored by [`CellGrid::sort`], over the particles only.
    pub fn new(lo: Vec3, hi: Vec3, cell: Real) -> Self {
        assert!(cell > 0.0, "cell size must be positive");
        let origin = lo - Vec3::repeat(cell);
        let ext = hi - lo;
        let n = |e: Real| ((e / cell).ceil() as usize).clamp(1, MAX_DIM - 2) + 2;
        Self {
            origin,
            cell,
            inv_cell: 1.0 / cell,
            dims: [n(ext.x), n(ext.y), n(ext.z)],
            dense_budget: (DENSE_CELLS_PER_PARTICLE, DENSE_MIN_CELLS),
            sparse: false,
            win_lo: [0; 3],
            win_hi: [0; 3],
            win_dims: [1; 3],
            cell_start: vec![0; 2],
            cell_of: Vec::new(),
            occupied: Vec::new(),
            occ_start: Vec::new(),
            keyed: Vec::new(),
            reach: Vec::new(),
            reach_radius: 0.0,
            reach_scratch: (Vec::new(), Vec::new()),
        }
    }

    /// A grid over the bounding box of `positions`.
    pub fn around(positions: &[Vec3], cell: Real) -> Self {
        let (lo, hi) = bounding_box(positions);
        Self::new(lo, hi, cell)
    }

    /// Changes the dense-window budget: at most `per_particle` cells per particle, or `min`
    /// cells in all (`(0, 0)` forces the sparse layout; the results are the same either way).
    pub fn with_dense_budget(mut self, per_particle: usize, min: usize) -> Self {
        self.dense_budget = (per_particle, min);
        self
    }

    /// The region \[m\] of the cells `lo..hi` (per axis): their corners, open to infinity where
    /// the range reaches the lattice's border cells, which hold the points outside the box.
    pub fn region(&self, lo: [usize; 3], hi: [usize; 3]) -> (Vec3, Vec3) {
        let (mut a, mut b) = (
            Vec3::repeat(Real::NEG_INFINITY),
            Vec3::repeat(Real::INFINITY),
        );
        for k in 0..3 {
            if lo[k] > 0 {
                a[k] = self.origin[k] + lo[k] as Real * self.cell;
            }
            if hi[k] < self.dims[k] {
                b[k] = self.origin[k] + hi[k] as Real * self.cell;
            }
        }
        (a, b)
    }

    /// Cell edge length \[m\].
    pub fn cell_size(&self) -> Real {
        self.cell
    }

    /// Number of cells of the lattice along x, y, z (padding included).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// `true` when the last [`CellGrid::sort`] stored the occupied cells only (sparse layout).
    pub fn is_sparse(&self) -> bool {
        self.sparse
    }

    /// Lattice cell coordinate of `x` along `axis`: the one formula every layout uses.
    #[inline(always)]
    fn coord(&self, x: Real, axis: usize) -> usize {
        // clamp first: points outside the box are filed in the border cells; for a
        // non-negative value the truncating cast is the floor (and avoids a libm call)
        let c = ((x - self.origin[axis]) * self.inv_cell).max(0.0);
        (c.min(MAX_DIM as Real) as u32 as usize).min(self.dims[axis] - 1)
    }

    /// The lattice cell of `x` per axis (points outside the box clamped into its border cells).
    pub fn coords(&self, x: &Vec3) -> [usize; 3] {
        [self.coord(x.x, 0), self.coord(x.y, 1), self.coord(x.z, 2)]
    }

    /// Window cell coordinate: the lattice coordinate clamped into the dense window. The
    /// window's border cells are empty padding (or the lattice's own border cells), so the
    /// clamping drops no particle a lattice-wide table would have visited.
    #[inline(always)]
    fn wcoord(&self, x: Real, axis: usize) -> usize {
        // the window lies inside the lattice, so its clamp includes the lattice's
        let c = ((x - self.origin[axis]) * self.inv_cell).max(0.0);
        // through u32 (exact below MAX_DIM): a float-to-u64 cast costs three times the
        // instructions, and a query computes six of these
        let c = c.min(MAX_DIM as Real) as u32 as usize;
        c.clamp(self.win_lo[axis], self.win_hi[axis]) - self.win_lo[axis]
    }

    /// Linear lattice index of the cell holding `x` (x fastest). The sort orders particles by
    /// it in either layout.
    #[inline(always)]
    pub fn cell_index(&self, x: &Vec3) -> usize {
        self.coord(x.x, 0) + self.dims[0] * (self.coord(x.y, 1) + self.dims[1] * self.coord(x.z, 2))
    }

    #[inline(always)]
    fn window_index(&self, x: &Vec3) -> usize {
        self.wcoord(x.x, 0)
            + self.win_dims[0] * (self.wcoord(x.y, 1) + self.win_dims[1] * self.wcoord(x.z, 2))
    }

    /// Sorts the particles by cell (stable: particles of one cell keep their order). On return
    /// `perm[k]` is the old index of the particle that goes to position `k`; permute every
    /// particle attribute with it (see [`crate::particles::permute`]) before querying.
    pub fn sort(&mut self, positions: &[Vec3], perm: &mut Vec<u32>) {
        self.reach.clear();
        let n = positions.len();
        // the window: the particles' lattice cells (coord is monotonic, so the cells of the
        // bounding box's corners bound them), padded by one cell where the lattice allows
        let (lo, hi) = finite_bounding_box(positions);
        let mut cells = 1usize;
        for a in 0..3 {
            let (l, h) = if n == 0 {
                (0, 0)
            } else {
                (
                    self.coord(lo[a], a).saturating_sub(1),
                    (self.coord(hi[a], a) + 1).min(self.dims[a] - 1),
                )
            };
            self.win_lo[a] = l;
            self.win_hi[a] = h.max(l);
            self.win_dims[a] = self.win_hi[a] - l + 1;
            cells = cells.saturating_mul(self.win_dims[a]);
        }
        let (per, min) = self.dense_budget;
        let budget = per.saturating_mul(n).max(min).min(u32::MAX as usize - 1);
        self.sparse = cells > budget;
        if self.sparse {
            // the sparse layout works in lattice coordinates: its "window" is the lattice
            self.win_lo = [0; 3];
            self.win_hi = [0, 1, 2].map(|a| self.dims[a] - 1);
            self.win_dims = self.dims;
            self.sort_sparse(positions, perm);
            // the dense buffers may have been sized for a window many times this one's
            self.cell_start = vec![0; 2];
            self.cell_of = Vec::new();
        } else {
            self.sort_dense(positions, cells, perm);
            self.occupied = Vec::new();
            self.occ_start = Vec::new();
            self.keyed = Vec::new();
        }
    }

    /// [`CellGrid::sort`], with the particles of each cell in ascending `keys` order (the
    /// particles' ids): the order then depends on the positions and ids only, never on the order
    /// the particles came in, so any subset of whole cells (a rank's subdomain with its halo,
    /// [`crate::parallel`]) sorts into exactly the order the cells have in the whole set.
    /// Particles mostly keep their cell from one step to the next, so each cell arrives nearly
    /// in key order and the insertion sort costs about one comparison per particle.
    pub fn sort_by_key(&mut self, positions: &[Vec3], keys: &[u32], perm: &mut Vec<u32>) {
        debug_assert_eq!(positions.len(), keys.len());
        self.sort(positions, perm);
        let starts = if self.sparse {
            &self.occ_start
        } else {
            &self.cell_start
        };
        for w in starts.windows(2) {
            let (s, e) = (w[0] as usize, w[1] as usize);
            for k in s + 1..e {
                let v = perm[k];
                let key = keys[v as usize];
                let mut j = k;
                while j > s && keys[perm[j - 1] as usize] > key {
                    perm[j] = perm[j - 1];
                    j -= 1;
                }
                perm[j] = v;
            }
        }
    }

    fn sort_dense(&mut self, positions: &[Vec3], cells: usize, perm: &mut Vec<u32>) {
        let n = positions.len();
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.clear();
        cell_of.extend(positions.iter().map(|x| self.window_index(x) as u32));
        self.cell_of = cell_of;
        // a window far smaller than the largest one seen gives the memory back
        if self.cell_start.capacity() > 4 * (cells + 1) + DENSE_MIN_CELLS {
            self.cell_start = Vec::new();
        }
        let starts = &mut self.cell_start;
        starts.clear();
        starts.resize(cells + 1, 0);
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

    fn sort_sparse(&mut self, positions: &[Vec3], perm: &mut Vec<u32>) {
        let mut keyed = std::mem::take(&mut self.keyed);
        keyed.clear();
        keyed.extend(
            positions
                .iter()
                .enumerate()
                .map(|(i, x)| (self.cell_index(x) as u64, i as u32)),
        );
        // the pairs are distinct, so any sort yields the stable order by cell
        keyed.sort_unstable();
        perm.clear();
        perm.extend(keyed.iter().map(|&(_, i)| i));
        self.occupied.clear();
        self.occ_start.clear();
        for (k, &(c, _)) in keyed.iter().enumerate() {
            if self.occupied.last() != Some(&c) {
                self.occupied.push(c);
                self.occ_start.push(k as u32);
            }
        }
        self.occ_start.push(keyed.len() as u32);
        self.keyed = keyed;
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
        // one loop and one call of `f` for both layouts: with two, the caller's closure was no
        // longer inlined and the solver's neighbour loops ran 10 % more instructions
        let [x0, x1, y0, y1, z0, z1] = self.query_box(x, radius);
        let [nx, ny, _] = self.win_dims;
        // sparse: the rows come in ascending lattice order, so each search starts where the
        // last one ended
        let mut from = 0;
        for iz in z0..=z1 {
            for iy in y0..=y1 {
                let row = nx * (iy + ny * iz);
                let (a, b) = if self.sparse {
                    self.sparse_row((row + x0) as u64, (row + x1) as u64, &mut from)
                } else {
                    (
                        self.cell_start[row + x0] as usize,
                        self.cell_start[row + x1 + 1] as usize,
                    )
                };
                if a < b {
                    f(a..b);
                }
            }
        }
    }

    /// The particles of the occupied cells with lattice index in `[c0, c1]`, by two binary
    /// searches from `*from` on.
    #[inline]
    fn sparse_row(&self, c0: u64, c1: u64, from: &mut usize) -> (usize, usize) {
        let occ = &self.occupied[..];
        let ka = occ[*from..].partition_point(|&c| c < c0) + *from;
        let kb = occ[ka..].partition_point(|&c| c <= c1) + ka;
        *from = kb;
        (self.occ_start[ka] as usize, self.occ_start[kb] as usize)
    }

    /// Volume \[m³\] of the block of cells that [`CellGrid::for_each_slice`] visits for `(x,
    /// radius)`, counted as if the lattice had no edge (where it has one, fewer cells are
    /// visited, so a fill measured against this volume errs low).
    pub fn slice_box_volume(&self, x: &Vec3, radius: Real) -> Real {
        (0..3)
            .map(|a| {
                let lo = ((x[a] - radius - self.origin[a]) * self.inv_cell).floor();
                let hi = ((x[a] + radius - self.origin[a]) * self.inv_cell).floor();
                (hi - lo + 1.0) * self.cell
            })
            .product()
    }

    /// Tabulates, for the current particles (dense layout only), which cells a query of
    /// `radius` can find particles from: a cell is marked when a non-empty cell lies within
    /// `⌈radius/cell⌉ + 1` cells of it along every axis (the query's cells lie within
    /// `⌈radius/cell⌉` of its own, the one more covers rounding). For a static set queried
    /// from many points far from it (the boundary samples, from every fluid particle), the
    /// test spares the query's rows. Cleared by [`CellGrid::sort`].
    pub fn build_reach(&mut self, radius: Real) {
        self.reach.clear();
        if self.sparse {
            return;
        }
        let d = (radius / self.cell).ceil() as usize + 1;
        let [nx, ny, nz] = self.win_dims;
        let n = nx * ny * nz;
        let (mut a, mut b) = std::mem::take(&mut self.reach_scratch);
        a.clear();
        a.extend((0..n).map(|c| self.cell_start[c + 1] > self.cell_start[c]));
        b.clear();
        b.resize(n, false);
        // a separable dilation by d cells: along x, then y, then z; on each line a cell is
        // reached when an occupied cell lies within d before it (forward sweep) or after it
        // (backward sweep)
        for (stride, len) in [(1, nx), (nx, ny), (nx * ny, nz)] {
            for outer in (0..n).step_by(stride * len) {
                for base in outer..outer + stride {
                    let mut last = usize::MAX;
                    for m in 0..len {
                        let c = base + m * stride;
                        if a[c] {
                            last = m;
                        }
                        b[c] = last != usize::MAX && m - last <= d;
                    }
                    let mut next = usize::MAX;
                    for m in (0..len).rev() {
                        let c = base + m * stride;
                        if a[c] {
                            next = m;
                        }
                        b[c] |= next != usize::MAX && next - m <= d;
                    }
                }
            }
            std::mem::swap(&mut a, &mut b);
        }
        self.reach.resize(n.div_ceil(64), 0);
        for (c, _) in a.iter().enumerate().filter(|(_, &r)| r) {
            self.reach[c / 64] |= 1 << (c % 64);
        }
        self.reach_radius = radius;
        self.reach_scratch = (a, b);
    }

    /// `false` only when a query of `radius` at `x` is sure to find no particle (a table from
    /// [`CellGrid::build_reach`] for at least this radius says so); `true` otherwise.
    #[inline(always)]
    pub fn may_reach(&self, x: &Vec3, radius: Real) -> bool {
        if self.reach.is_empty() || radius > self.reach_radius {
            return true;
        }
        let c = self.window_index(x);
        self.reach[c / 64] >> (c % 64) & 1 == 1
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

    /// The window cells `[x0, x1, y0, y1, z0, z1]` of the cube of half-width `radius` around
    /// `x`.
    #[inline(always)]
    fn query_box(&self, x: &Vec3, radius: Real) -> [usize; 6] {
        [
            self.wcoord(x.x - radius, 0),
            self.wcoord(x.x + radius, 0),
            self.wcoord(x.y - radius, 1),
            self.wcoord(x.y + radius, 1),
            self.wcoord(x.z - radius, 2),
            self.wcoord(x.z + radius, 2),
        ]
    }

    /// The particle ranges of [`CellGrid::for_each_slice`]'s rows for the cells `q` (of
    /// [`CellGrid::query_box`]), in its order, empty rows included, into `rows` (at least
    /// `(y1 − y0 + 1)(z1 − z0 + 1)` long); returns the number of particles they hold.
    #[inline(always)]
    fn row_ranges(&self, q: [usize; 6], rows: &mut [(u32, u32)]) -> usize {
        let [x0, x1, y0, y1, z0, z1] = q;
        let [nx, ny, _] = self.win_dims;
        let mut total = 0;
        let mut k = 0;
        if self.sparse {
            let mut from = 0;
            for iz in z0..=z1 {
                for iy in y0..=y1 {
                    let row = nx * (iy + ny * iz);
                    let (a, b) = self.sparse_row((row + x0) as u64, (row + x1) as u64, &mut from);
                    rows[k] = (a as u32, b as u32);
                    k += 1;
                    total += b - a;
                }
            }
        } else {
            for iz in z0..=z1 {
                let plane = &self.cell_start[nx * ny * iz..];
                for iy in y0..=y1 {
                    let row = &plane[nx * iy..];
                    let (a, b) = (row[x0], row[x1 + 1]);
                    rows[k] = (a, b);
                    k += 1;
                    total += (b - a) as usize;
                }
            }
        }
        total
    }

    /// Files every sorted particle `j ≠ skip` with `|x − x_j| < radius` into `out.j[..out.len]`,
    /// in the order of [`CellGrid::for_each_neighbor`]; `soa` holds the sorted positions.
    ///
    /// The candidates of each row are tested four at a time ([`Lanes`]) and filed branch-free:
    /// every block stores its accepted lanes' indices packed to the front (`COMPRESS`) and
    /// the count advances by their number (about a third of the candidates are neighbours, so
    /// a branch per candidate mispredicts often). Each row's slices are bounds-checked once.
    #[inline(always)]
    pub fn gather_neighbors(
        &self,
        soa: &SoaPositions,
        x: &Vec3,
        radius: Real,
        skip: usize,
        out: &mut Gathered,
    ) {
        // first the rows' particle ranges, then their candidates: the row walk's bookkeeping
        // (layout, bounds, the output's size) stays out of the candidate loop, which then
        // keeps its values in registers
        let q = self.query_box(x, radius);
        out.rows
            .resize((q[3] - q[2] + 1) * (q[5] - q[4] + 1), (0, 0));
        let total = self.row_ranges(q, &mut out.rows);
        if out.j.len() < total + LANES {
            out.j
                .resize((total + LANES).max(2 * out.j.len()).max(64), 0);
        }
        let r2 = Lanes::splat(radius * radius);
        let (px, py, pz) = (Lanes::splat(x.x), Lanes::splat(x.y), Lanes::splat(x.z));
        let (sx, sy, sz) = (soa.x.as_ptr(), soa.y.as_ptr(), soa.z.as_ptr());
        let padded = soa.x.len().min(soa.y.len()).min(soa.z.len());
        // a row's blocks read up to LANES − 1 lanes past its end: the padding
        let sorted = if self.sparse {
            self.occ_start.last()
        } else {
            self.cell_start.last()
        };
        let sorted = sorted.map_or(0, |&n| n as usize);
        assert!(
            sorted + LANES <= padded + 1,
            "SoaPositions shorter than the grid's particles"
        );
        let mut n = 0;
        for &(a, b) in &out.rows {
            let (a, b) = (a as usize, b as usize);
            let len = b - a;
            if len > 64 {
                // a row of a dense clump
                let r2 = radius * radius;
                for j in (a..b).filter(|&j| j != skip) {
                    // the lanes' operations, so the same candidates pass
                    let (_, d2) = separation(x, &Vec3::new(soa.x[j], soa.y[j], soa.z[j]));
                    if d2 < r2 {
                        out.j[n] = j as u32;
                        n += 1;
                    }
                }
                continue;
            }
            // the candidates to file, one bit each: the row's, less the query itself
            let mut keep = u64::MAX.checked_shr((64 - len) as u32).unwrap_or(0);
            let s = skip.wrapping_sub(a);
            if s < len {
                keep &= !(1 << s);
            }
            // (taken per row, after any safe write to `out.j` above, so the pointer is fresh)
            let dst = out.j.as_mut_ptr();
            let mut at = U32Lanes::splat(a as u32);
            let mut t = 0;
            while t < len {
                // SAFETY: a + t + LANES ≤ b − 1 + LANES ≤ sorted − 1 + LANES ≤ padded
                // (asserted above: every row's particles are sorted ones); and
                // n + LANES ≤ total + LANES ≤ out.j.len() (resized above; n counts filed
                // candidates, at most `total`)
                let (cx, cy, cz, slot) = unsafe {
                    (
                        sx.add(a + t).cast::<[Real; LANES]>().read_unaligned(),
                        sy.add(a + t).cast::<[Real; LANES]>().read_unaligned(),
                        sz.add(a + t).cast::<[Real; LANES]>().read_unaligned(),
                        dst.add(n).cast::<[u32; LANES]>(),
                    )
                };
                let ex = px - Lanes::from(cx);
                let ey = py - Lanes::from(cy);
                let ez = pz - Lanes::from(cz);
                let e2 = ex * ex + ey * ey + ez * ez;
                let m = (e2.cmp_lt(r2).move_mask() as u64 & keep & 0xf) as usize;
                keep >>= LANES;
                let packed = at + U32Lanes::from(COMPRESS[m]);
                // SAFETY: see above
                unsafe { slot.write_unaligned(packed.to_array()) };
                // the number of accepted lanes: the mask's bit count, from a nibble table
                n += (POPCOUNT4 >> (4 * m)) as usize & 0xf;
                at += U32Lanes::splat(LANES as u32);
                t += LANES;
            }
        }
        out.len = n;
    }

    /// Makes room for the per-particle sort buffer of `n` particles.
    pub fn try_reserve(&mut self, n: usize) -> Result<(), crate::memory::AllocError> {
        crate::memory::reserve(&mut self.cell_of, n, "the neighbour grid", n)
    }

    /// Memory held by the grid \[bytes\].
    pub fn memory_bytes(&self) -> usize {
        (self.cell_start.capacity() + self.cell_of.capacity() + self.occ_start.capacity()) * 4
            + self.reach.capacity() * 8
            + self.reach_scratch.0.capacity()
            + self.reach_scratch.1.capacity()
            + self.occupied.capacity() * 8
            + self.keyed.capacity() * std::mem::size_of::<(u64, u32)>()
    }
}

/// The neighbours of one query (see [`CellGrid::gather_neighbors`]): `j[..len]`; the array is
/// longer (scratch for the candidates).
#[derive(Debug, Clone, Default)]
pub struct Gathered {
    /// Number of neighbours.
    pub len: usize,
    /// Sorted neighbour indices.
    pub j: Vec<u32>,
    /// The query's rows of cells (scratch).
    rows: Vec<(u32, u32)>,
}

/// Four `u32` lanes (the packed neighbour indices).
type U32Lanes = wide::u32x4;

/// For each 4-bit mask of accepted lanes: the accepted lanes' numbers packed to the front
/// (the rest 0).
const COMPRESS: [[u32; LANES]; 16] = {
    let mut t = [[0u32; LANES]; 16];
    let mut m = 0;
    while m < 16 {
        let (mut q, mut k) = (0, 0);
        while q < LANES {
            if m & (1 << q) != 0 {
                t[m][k] = q as u32;
                k += 1;
            }
            q += 1;
        }
        m += 1;
    }
    t
};

/// Nibble `m` holds the number of bits set in `m` (0 ≤ m < 16): a bit count without the
/// `popcnt` instruction, which the x86-64 baseline lacks.
const POPCOUNT4: u64 = {
    let (mut t, mut m) = (0u64, 0);
    while m < 16 {
        t |= ((m as u64).count_ones() as u64) << (4 * m);
        m += 1;
    }
    t
};

/// The sorted positions one array per component, padded by [`LANES`] entries so that a
/// block of lanes may start at any particle (for [`CellGrid::gather_neighbors`]).
#[derive(Debug, Clone, Default)]
pub struct SoaPositions {
    x: Vec<Real>,
    y: Vec<Real>,
    z: Vec<Real>,
}

impl SoaPositions {
    /// Makes room for `n` positions.
    pub fn try_reserve(&mut self, n: usize) -> Result<(), crate::memory::AllocError> {
        for a in [&mut self.x, &mut self.y, &mut self.z] {
            crate::memory::reserve(a, n + LANES, "the sorted positions", n)?;
        }
        Ok(())
    }
    /// Copies `positions` (after each sort).
    pub fn update(&mut self, positions: &[Vec3]) {
        for (a, dst) in [&mut self.x, &mut self.y, &mut self.z]
            .into_iter()
            .enumerate()
        {
            dst.clear();
            dst.extend(positions.iter().map(|p| p[a]));
            dst.extend([0.0; LANES]);
        }
    }
    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        (self.x.capacity() + self.y.capacity() + self.z.capacity()) * 4
    }
}

/// `x − q` and its squared length, with the candidate tests' operations (so a pair the scan
/// accepted has the `r²` it was accepted with).
#[inline(always)]
pub fn separation(x: &Vec3, q: &Vec3) -> (Vec3, Real) {
    let (dx, dy, dz) = (x.x - q.x, x.y - q.y, x.z - q.z);
    (Vec3::new(dx, dy, dz), dx * dx + dy * dy + dz * dz)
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

/// Bounding box of the non-NaN coordinates (a NaN coordinate is filed in the lattice's first
/// cell by [`CellGrid::sort`], which the window then includes).
fn finite_bounding_box(positions: &[Vec3]) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(Real::INFINITY);
    let mut hi = Vec3::repeat(Real::NEG_INFINITY);
    for p in positions {
        for a in 0..3 {
            // `min`/`max` skip NaN; a NaN coordinate counts as −∞ (the cell it is filed in)
            let v = if p[a].is_nan() {
                Real::NEG_INFINITY
            } else {
                p[a]
            };
            lo[a] = lo[a].min(v);
            hi[a] = hi[a].max(v);
        }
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
