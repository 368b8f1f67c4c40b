//! Neighbour lists, built once per step and reused by every later pass of the step.
//!
//! The lists are stored per chunk of consecutive (cell-sorted) query particles: chunk `c` holds
//! the neighbour indices of its particles back to back (`u32`, in the grid's visiting order)
//! and their offsets. A chunk is filled by one worker, so the build is parallel without atomics
//! and the order is the same for any number of threads; the buffers keep their capacity, so
//! after the first steps a rebuild allocates nothing. With h = 2Δx a fluid particle has about
//! 33 neighbours: 4 bytes each.

use rayon::prelude::*;

/// The neighbours of one chunk of query particles.
#[derive(Debug, Clone, Default)]
pub struct ChunkLists {
    /// Neighbour indices, back to back.
    pub idx: Vec<u32>,
    /// `idx[off[l]..off[l + 1]]` are the neighbours of the chunk's `l`-th particle.
    pub off: Vec<u32>,
}

impl ChunkLists {
    /// Starts the lists of a chunk (keeps the capacity).
    #[inline]
    pub fn clear(&mut self) {
        self.idx.clear();
        self.off.clear();
        self.off.push(0);
    }
    /// Closes the list of the current particle.
    #[inline(always)]
    pub fn end_particle(&mut self) {
        self.off.push(self.idx.len() as u32);
    }
    /// The neighbours of the chunk's `l`-th particle.
    #[inline(always)]
    pub fn of(&self, l: usize) -> &[u32] {
        &self.idx[self.off[l] as usize..self.off[l + 1] as usize]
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
    /// The neighbours of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        self.chunks[i / self.chunk].of(i % self.chunk)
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
            cl.clear();
            for i in c * chunk..((c + 1) * chunk).min(n) {
                visit(i, &mut |j| cl.idx.push(j as u32));
                cl.end_particle();
            }
        });
    }
    /// Total number of stored neighbours.
    pub fn entries(&self) -> usize {
        self.chunks.iter().map(|c| c.idx.len()).sum()
    }
    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.chunks
            .iter()
            .map(|c| (c.idx.capacity() + c.off.capacity()) * 4)
            .sum::<usize>()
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
                let mut a: Vec<usize> = l.of(i).iter().map(|&j| j as usize).collect();
                let mut b = brute_force_neighbors(&x, &x[i], 0.02);
                a.sort();
                b.sort();
                assert_eq!(a, b, "particle {i}, chunk {chunk}");
            }
            println!(
                "chunk {chunk}: {} entries, {} per particle",
                l.entries(),
                l.entries() / x.len()
            );
        }
    }
}
