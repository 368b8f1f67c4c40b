//! The fluid's loads on the solids summed exactly, so that they are the same bit for bit on any
//! number of threads and ranks (issue 26: "every global sum exact or order-fixed").
//!
//! A fluid particle's reactions on one solid are summed in f64 over its boundary samples, in
//! its neighbour-list order (the canonical order, the same in a subdomain's window as in the
//! whole domain), and the particle's sum is then added to the loads as an integer of
//! 2⁻⁴⁰ N (or N m) units. Integer sums do not depend on the order of their terms: neither on
//! how the particles are cut into chunks for the threads nor on which rank holds a particle.
//! A rank of a decomposed run counts the particles it owns only ([`LoadRegion`]) and the ranks'
//! integer sums are added together. The unit, 2⁻⁴⁰ ≈ 9·10⁻¹³, is far below what a load file
//! prints; an i128 holds ±2⁸⁷ ≈ 1.5·10²⁶ of them.

use crate::math::Vec3;
use crate::neighbors::CellGrid;

/// Units per newton (or newton metre) of the integer load sums: 2⁴⁰.
pub const LOAD_SCALE: f64 = 1_099_511_627_776.0;

/// `v` as an integer of `1/LOAD_SCALE` units (toward zero; a NaN as 0).
#[inline]
pub fn to_fixed(v: f64) -> i128 {
    (v * LOAD_SCALE) as i128
}

/// An integer load sum as a float.
#[inline]
pub fn from_fixed(v: i128) -> f64 {
    v as f64 / LOAD_SCALE
}

/// The `k`-th vector of a solid's integer sums `v` (`v[3k..3k + 3]`) as floats.
pub fn vector(v: &[i128], k: usize) -> [f64; 3] {
    [0, 1, 2].map(|q| from_fixed(v[3 * k + q]))
}

/// One particle's run of pairs with one solid: `N` numbers summed in f64, added to the integer
/// sums (`N` per solid) when the solid changes and at the particle's end ([`LoadRun::flush`]).
/// Where a particle's run breaks depends on its neighbour sequence only, which is canonical.
pub(super) struct LoadRun<const N: usize> {
    owner: Option<usize>,
    v: [f64; N],
}

impl<const N: usize> LoadRun<N> {
    pub(super) fn new() -> Self {
        Self {
            owner: None,
            v: [0.0; N],
        }
    }

    /// Adds `terms` of solid `owner`.
    #[inline(always)]
    pub(super) fn add(&mut self, owner: usize, terms: [f64; N], sums: &mut [i128]) {
        if self.owner != Some(owner) {
            self.flush(sums);
            self.owner = Some(owner);
        }
        for (s, t) in self.v.iter_mut().zip(terms) {
            *s += t;
        }
    }

    /// Adds the run so far to `sums` and starts empty.
    #[inline]
    pub(super) fn flush(&mut self, sums: &mut [i128]) {
        if let Some(o) = self.owner.take() {
            for (s, v) in sums[o * N..(o + 1) * N].iter_mut().zip(self.v) {
                *s = s.wrapping_add(to_fixed(v));
            }
            self.v = [0.0; N];
        }
    }
}

/// Adds the per-chunk integer sums `parts` (`stride` numbers each) into `total` (`stride`).
pub(super) fn add_parts(total: &mut Vec<i128>, parts: &[i128], stride: usize) {
    total.clear();
    if stride == 0 {
        return; // no loads summed
    }
    total.resize(stride, 0);
    for part in parts.chunks(stride) {
        for (t, p) in total.iter_mut().zip(part) {
            *t = t.wrapping_add(*p);
        }
    }
}

/// The particles whose loads a system counts, when it is a rank's window of a decomposed run:
/// those whose cell of `lattice` lies in `lo..hi`, the rank's own box (each particle is owned by
/// one rank, so the ranks' sums add up to the whole domain's).
#[derive(Debug, Clone)]
pub struct LoadRegion {
    pub lattice: CellGrid,
    pub lo: [usize; 3],
    pub hi: [usize; 3],
}

impl LoadRegion {
    /// Whether a particle at `x` counts.
    pub fn contains(&self, x: &Vec3) -> bool {
        let c = self.lattice.coords(x);
        (0..3).all(|a| self.lo[a] <= c[a] && c[a] < self.hi[a])
    }
}

/// Whether a particle at `x` counts in `region` (none: every particle).
#[inline]
pub(super) fn counted(region: Option<&LoadRegion>, x: &Vec3) -> bool {
    region.is_none_or(|r| r.contains(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integer_sums_do_not_depend_on_the_order_of_their_terms() {
        // terms of very different sizes, whose f64 sum depends on the order
        let terms: Vec<f64> = (0..1000i32)
            .map(|k| ((k * 7919) % 1000) as f64 * 1e-3 * 10f64.powi(k % 7 - 3))
            .collect();
        let fixed = |ts: &mut dyn Iterator<Item = &f64>| {
            ts.fold(0i128, |s, &t| s.wrapping_add(to_fixed(t)))
        };
        let forward = fixed(&mut terms.iter());
        let backward = fixed(&mut terms.iter().rev());
        let float_fwd: f64 = terms.iter().sum();
        let float_bwd: f64 = terms.iter().rev().sum();
        println!(
            "f64: {float_fwd:e} vs {float_bwd:e}; fixed: {:e} vs {:e}",
            from_fixed(forward),
            from_fixed(backward)
        );
        assert_eq!(forward, backward);
        assert!((from_fixed(forward) - float_fwd).abs() < 1e-9 * float_fwd.abs());
    }

    #[test]
    fn a_run_flushes_when_the_solid_changes() {
        let mut sums = vec![0i128; 2 * 2];
        let mut run = LoadRun::<2>::new();
        run.add(0, [1.0, 2.0], &mut sums);
        run.add(0, [0.5, 0.5], &mut sums);
        run.add(1, [-1.0, 4.0], &mut sums);
        run.flush(&mut sums);
        let got: Vec<f64> = sums.iter().map(|v| from_fixed(*v)).collect();
        assert_eq!(got, vec![1.5, 2.5, -1.0, 4.0]);
    }
}
