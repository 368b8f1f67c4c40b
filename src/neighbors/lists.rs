//! Neighbour lists, built once per step and reused by every later pass of the step.
//!
//! The lists are stored per chunk of consecutive (cell-sorted) query particles: chunk `c` holds
//! the neighbours of its particles back to back (in the grid's visiting order) and their
//! offsets. A chunk is filled by one worker, so the build is parallel without atomics and the
//! order is the same for any number of threads; the buffers keep their capacity, so after the
//! first steps a rebuild allocates nothing. With h = 2Δx a fluid particle has about 33
//! neighbours.
//!
//! **Compact indices.** A neighbour is stored as its sorted index relative to the query
//! particle's own, `j − i`, in 16 bits: the particles are cell-sorted, so a neighbour lies at
//! most two cell layers away in the sort order (±2 500 particles in `cases/damBreak`). A chunk
//! with one neighbour beyond ±32 767 (a very large or very flat case) stores all its
//! neighbours as absolute `u32` indices instead; the choice is per chunk, so the inner loops
//! have no per-entry branch. 2 bytes per pair instead of 4: ~66 B per particle less.

use crate::memory::{reserve, AllocError};
use rayon::prelude::*;
use std::ops::Range;

/// The neighbours of one chunk of query particles.
#[derive(Debug, Clone, Default)]
pub struct ChunkLists {
    /// `j − i` of every neighbour, back to back (unless `wide`).
    near: Vec<i16>,
    /// Absolute neighbour indices, back to back (when `wide`).
    far: Vec<u32>,
    /// Some neighbour of this chunk did not fit in `near`: the chunk is stored in `far`.
    wide: bool,
    /// Sorted index of the chunk's first particle.
    first: usize,
    /// Entries `off[l]..off[l + 1]` are the neighbours of the chunk's `l`-th particle.
    pub off: Vec<u32>,
}

impl ChunkLists {
    /// Starts the lists of a chunk whose first particle is `first` (keeps the capacity).
    #[inline]
    pub fn clear(&mut self, first: usize) {
        self.near.clear();
        self.far.clear();
        self.wide = false;
        self.first = first;
        self.off.clear();
        self.off.push(0);
    }
    /// Appends neighbour `j` to the list of the current particle, `i`.
    #[inline(always)]
    pub fn push(&mut self, i: usize, j: usize) {
        if !self.wide {
            let d = j as isize - i as isize;
            if d >= i16::MIN as isize && d <= i16::MAX as isize {
                self.near.push(d as i16);
                return;
            }
            self.widen();
        }
        self.far.push(j as u32);
    }
    /// Appends the neighbours `js` to the list of the current particle, `i` (as many
    /// [`ChunkLists::push`]es, with the range test once for the whole list).
    #[inline]
    pub fn extend(&mut self, i: usize, js: &[u32]) {
        if !self.wide {
            let (lo, hi) = js
                .iter()
                .fold((u32::MAX, 0), |(lo, hi), &j| (lo.min(j), hi.max(j)));
            let fits = js.is_empty()
                || (lo as isize - i as isize >= i16::MIN as isize
                    && hi as isize - i as isize <= i16::MAX as isize);
            if fits {
                let i = i as i32;
                self.near.extend(js.iter().map(|&j| (j as i32 - i) as i16));
                return;
            }
            self.widen();
        }
        self.far.extend_from_slice(js);
    }
    /// Converts the chunk to absolute indices (cold: a neighbour beyond ±32 767).
    #[cold]
    #[inline(never)]
    fn widen(&mut self) {
        self.far.clear();
        let n = self.near.len();
        for l in 0..self.off.len() {
            let a = self.off[l] as usize;
            let b = self.off.get(l + 1).map_or(n, |&b| b as usize);
            let i = (self.first + l) as isize;
            self.far
                .extend(self.near[a..b].iter().map(|&d| (i + d as isize) as u32));
        }
        self.near.clear();
        self.wide = true;
    }
    /// Closes the list of the current particle.
    #[inline(always)]
    pub fn end_particle(&mut self) {
        let n = if self.wide {
            self.far.len()
        } else {
            self.near.len()
        };
        self.off.push(n as u32);
    }
    /// The entries of the chunk's `l`-th particle (the range of its pair data).
    #[inline(always)]
    pub fn range(&self, l: usize) -> Range<usize> {
        self.off[l] as usize..self.off[l + 1] as usize
    }
    /// Number of neighbours of the chunk's `l`-th particle.
    #[inline(always)]
    pub fn len(&self, l: usize) -> usize {
        (self.off[l + 1] - self.off[l]) as usize
    }
    /// `true` when the chunk has no particles.
    pub fn is_empty(&self) -> bool {
        self.off.len() <= 1
    }
    /// Number of entries of the chunk.
    pub fn entries(&self) -> usize {
        *self.off.last().unwrap_or(&0) as usize
    }
    /// Calls `f(n, j)` for the chunk's `l`-th particle's neighbours `j`, `n` counting from 0.
    ///
    /// `f` is called from one place: with a loop per layout (relative or absolute indices) it
    /// had two call sites, and the force pass's closure, too large to be inlined twice, was
    /// called per pair with its captures reloaded from memory (~140 instructions per pair,
    /// measured with callgrind). The layout test per entry is the same for the whole chunk, so
    /// it is predicted.
    #[inline(always)]
    pub fn for_each(&self, l: usize, mut f: impl FnMut(usize, usize)) {
        let r = self.range(l);
        let i = (self.first + l) as isize;
        let (near, far): (&[i16], &[u32]) = if self.wide {
            (&[], &self.far[r])
        } else {
            (&self.near[r], &[])
        };
        let rel = near.iter().map(move |&d| (i + d as isize) as usize);
        let abs = far.iter().map(|&j| j as usize);
        for (n, j) in rel.chain(abs).enumerate() {
            f(n, j);
        }
    }
    /// Writes the chunk's `l`-th particle's neighbours (sorted indices, in list order) to
    /// `out` (cleared first): for loops that take the neighbours a block at a time.
    #[inline(always)]
    pub fn decode(&self, l: usize, out: &mut Vec<u32>) {
        out.clear();
        let r = self.range(l);
        if self.wide {
            out.extend_from_slice(&self.far[r]);
        } else {
            let i = (self.first + l) as i32;
            out.extend(self.near[r].iter().map(|&d| (i + d as i32) as u32));
        }
    }
    /// Calls `f(j, data[e])` for the chunk's `l`-th particle's neighbours `j`, `e` the entry:
    /// `data` holds one value per entry of the chunk (pair data), read without bounds checks.
    #[inline(always)]
    pub fn for_each_with<T: Copy>(&self, l: usize, data: &[T], mut f: impl FnMut(usize, T)) {
        let r = self.range(l);
        let data = &data[r.clone()];
        if self.wide {
            for (&j, &t) in self.far[r].iter().zip(data) {
                f(j as usize, t);
            }
        } else {
            let i = (self.first + l) as isize;
            for (&d, &t) in self.near[r].iter().zip(data) {
                f((i + d as isize) as usize, t);
            }
        }
    }
    /// Calls `f(j)` for every entry of the chunk.
    pub fn for_each_entry(&self, mut f: impl FnMut(usize)) {
        for l in 0..self.off.len().saturating_sub(1) {
            self.for_each(l, |_, j| f(j));
        }
    }
    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.near.capacity() * 2 + (self.far.capacity() + self.off.capacity()) * 4
    }
}

/// Neighbour lists of `n` query particles in chunks of `chunk`.
#[derive(Debug, Clone, Default)]
pub struct NeighborLists {
    /// The chunks, in particle order.
    pub chunks: Vec<ChunkLists>,
    chunk: usize,
}

impl NeighborLists {
    /// Prepares `n.div_ceil(chunk)` chunks (reusing the buffers).
    pub fn prepare(&mut self, n: usize, chunk: usize) {
        self.chunk = chunk;
        self.chunks
            .resize_with(n.div_ceil(chunk), ChunkLists::default);
    }
    /// Prepares the chunks of `n` query particles and makes room in each for `per_particle`
    /// neighbours a particle (the lists' expected size), so the first builds need not grow
    /// them; an allocation the system refuses is an error naming the lists' bytes.
    pub fn try_reserve(
        &mut self,
        n: usize,
        chunk: usize,
        per_particle: usize,
        what: &'static str,
    ) -> Result<(), AllocError> {
        let all = AllocError {
            what,
            bytes: n.saturating_mul(per_particle * 2 + 4),
            particles: n,
        };
        let chunks = n.div_ceil(chunk);
        reserve(&mut self.chunks, chunks, what, n).map_err(|_| all.clone())?;
        self.prepare(n, chunk);
        for c in &mut self.chunks {
            reserve(&mut c.near, chunk * per_particle, what, n).map_err(|_| all.clone())?;
            reserve(&mut c.off, chunk + 1, what, n).map_err(|_| all.clone())?;
        }
        Ok(())
    }
    /// Calls `f(n, j)` for the neighbours `j` of particle `i`, `n` counting from 0.
    #[inline(always)]
    pub fn for_each(&self, i: usize, f: impl FnMut(usize, usize)) {
        self.chunks[i / self.chunk].for_each(i % self.chunk, f)
    }
    /// Writes the neighbours of particle `i` to `out` (see [`ChunkLists::decode`]).
    #[inline(always)]
    pub fn decode(&self, i: usize, out: &mut Vec<u32>) {
        self.chunks[i / self.chunk].decode(i % self.chunk, out)
    }
    /// Number of neighbours of particle `i`.
    #[inline(always)]
    pub fn len(&self, i: usize) -> usize {
        self.chunks[i / self.chunk].len(i % self.chunk)
    }
    /// `true` when there are no chunks.
    pub fn is_empty(&self) -> bool {
        self.chunks.is_empty()
    }
    /// The neighbours of particle `i`, collected (tests, diagnostics).
    pub fn to_vec(&self, i: usize) -> Vec<usize> {
        let mut v = Vec::with_capacity(self.len(i));
        self.for_each(i, |_, j| v.push(j));
        v
    }
    /// Builds the lists: `visit(i, push)` calls `push(j)` for each neighbour `j` of query `i`.
    pub fn build(
        &mut self,
        n: usize,
        chunk: usize,
        visit: impl Fn(usize, &mut dyn FnMut(usize)) + Sync,
    ) {
        self.prepare(n, chunk);
        self.chunks.par_iter_mut().enumerate().for_each(|(c, cl)| {
            cl.clear(c * chunk);
            for i in c * chunk..((c + 1) * chunk).min(n) {
                visit(i, &mut |j| cl.push(i, j));
                cl.end_particle();
            }
        });
    }
    /// Total number of stored neighbours.
    pub fn entries(&self) -> usize {
        self.chunks.iter().map(|c| c.entries()).sum()
    }
    /// Chunks stored with absolute (32-bit) indices.
    pub fn wide_chunks(&self) -> usize {
        self.chunks.iter().filter(|c| c.wide).count()
    }
    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.chunks.iter().map(|c| c.memory_bytes()).sum::<usize>()
            + self.chunks.capacity() * std::mem::size_of::<ChunkLists>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::neighbors::{brute_force_neighbors, CellGrid};

    #[test]
    fn lists_match_the_brute_force_reference_for_any_chunking() {
        let mut x: Vec<Vec3> = (0..700)
            .map(|k| {
                let f = |s: f32| ((k as f32 * s).sin() * 0.5 + 0.5) * 0.1;
                Vec3::new(f(1.3), f(2.7), f(0.9))
            })
            .collect();
        let mut grid = CellGrid::around(&x, 0.01);
        let mut perm = Vec::new();
        grid.sort(&x, &mut perm);
        crate::particles::permute(&perm, &mut x, &mut Vec::new());
        for chunk in [1, 7, 256] {
            let mut l = NeighborLists::default();
            l.build(x.len(), chunk, |i, push| {
                grid.for_each_neighbor(&x, &x[i], 0.02, |j, _, _| push(j))
            });
            for i in 0..x.len() {
                let mut a = l.to_vec(i);
                let mut b = brute_force_neighbors(&x, &x[i], 0.02);
                a.sort();
                b.sort();
                assert_eq!(a, b, "particle {i}, chunk {chunk}");
            }
            assert_eq!(l.wide_chunks(), 0);
            println!(
                "chunk {chunk}: {} entries, {} per particle, {} wide chunks",
                l.entries(),
                l.entries() / x.len(),
                l.wide_chunks()
            );
        }
    }

    #[test]
    fn a_chunk_with_a_far_neighbour_switches_to_absolute_indices() {
        // particle 100_000 (the chunk's second) has a neighbour 40 000 places away: the
        // entries already stored (relative) are converted and the rest stored absolute
        let mut c = ChunkLists::default();
        c.clear(99_999);
        c.push(99_999, 100_003);
        c.push(99_999, 99_990);
        c.end_particle();
        c.push(100_000, 100_001);
        c.push(100_000, 60_000);
        c.push(100_000, 99_998);
        c.end_particle();
        c.push(100_001, 100_000);
        c.end_particle();
        assert!(c.wide);
        let got: Vec<Vec<usize>> = (0..3)
            .map(|l| {
                let mut v = Vec::new();
                c.for_each(l, |n, j| {
                    assert_eq!(n, v.len());
                    v.push(j)
                });
                v
            })
            .collect();
        assert_eq!(
            got,
            vec![
                vec![100_003, 99_990],
                vec![100_001, 60_000, 99_998],
                vec![100_000]
            ]
        );
        assert_eq!(c.entries(), 6);
        c.clear(0);
        assert!(!c.wide && c.entries() == 0);
    }
}
