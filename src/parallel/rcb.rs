//! Recursive coordinate bisection (Berger & Bokhari 1987, "A partitioning strategy for
//! nonuniform problems on multiprocessors", IEEE Transactions on Computers C-36(5), 570–580):
//! the lattice is cut in two across its longest axis at the cell plane that splits the
//! particles in proportion to the ranks on each side, and each half again, until every rank
//! has a box.
//!
//! Cuts fall on cell planes, so a box is a set of whole cells and every rank decides a
//! particle's owner from its cell alone. Each level of the recursion is one integer
//! reduction of the particle counts per cell plane, so all ranks find the same cuts.

use super::{CellBox, Comm};

/// One box per rank over `full` (the whole lattice), the particles of `cells` (this rank's
/// owned particles' cell coordinates) split in proportion to the ranks of each side. Empty
/// boxes are possible only where there are more ranks than cells.
pub fn bisect(comm: &dyn Comm, full: CellBox, cells: &[[usize; 3]]) -> Vec<CellBox> {
    let size = comm.size();
    let mut nodes = vec![(full, 0..size)];
    while nodes.iter().any(|(_, r)| r.len() > 1) {
        // the cut axis of each node to split: its longest extent (the lowest axis on a tie)
        let axes: Vec<usize> = nodes
            .iter()
            .map(|(b, _)| (0..3).rev().max_by_key(|&a| b.hi[a] - b.lo[a]).unwrap())
            .collect();
        // one histogram per node along its axis, all of this level in one reduction
        let mut offsets = Vec::with_capacity(nodes.len() + 1);
        offsets.push(0);
        for ((b, _), &a) in nodes.iter().zip(&axes) {
            offsets.push(offsets.last().unwrap() + (b.hi[a] - b.lo[a]));
        }
        let mut hist = vec![0u64; *offsets.last().unwrap()];
        for c in cells {
            if let Some(k) = nodes.iter().position(|(b, _)| b.contains(*c)) {
                if nodes[k].1.len() > 1 {
                    let a = axes[k];
                    hist[offsets[k] + c[a] - nodes[k].0.lo[a]] += 1;
                }
            }
        }
        comm.sum_u64(&mut hist);
        let mut next = Vec::with_capacity(2 * nodes.len());
        for (k, (b, ranks)) in nodes.into_iter().enumerate() {
            if ranks.len() == 1 {
                next.push((b, ranks));
                continue;
            }
            let a = axes[k];
            let h = &hist[offsets[k]..offsets[k + 1]];
            let total: u64 = h.iter().sum();
            let left = ranks.len() / 2;
            // the share of the left ranks, times the rank count to stay in integers
            let target = total as u128 * left as u128;
            let n = ranks.len() as u128;
            let (mut best, mut best_err, mut prefix) = (0, u128::MAX, 0u64);
            for cut in 0..=h.len() {
                let err = (prefix as u128 * n).abs_diff(target);
                if err < best_err {
                    (best, best_err) = (cut, err);
                }
                if cut < h.len() {
                    prefix += h[cut];
                }
            }
            let (mut l, mut r) = (b, b);
            l.hi[a] = b.lo[a] + best;
            r.lo[a] = b.lo[a] + best;
            next.push((l, ranks.start..ranks.start + left));
            next.push((r, ranks.start + left..ranks.end));
        }
        nodes = next;
    }
    nodes.sort_by_key(|(_, r)| r.start);
    nodes.into_iter().map(|(b, _)| b).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parallel::Serial;

    #[test]
    fn one_rank_gets_the_whole_lattice() {
        let full = CellBox {
            lo: [0; 3],
            hi: [5, 6, 7],
        };
        assert_eq!(bisect(&Serial, full, &[[1, 2, 3]]), vec![full]);
    }
}
