//! Domain decomposition: the solver's particles split over ranks by space, each rank stepping
//! its own subdomain plus a halo, with the same answer bit for bit on any number of ranks.
//!
//! ```text
//! decompose (rcb.rs): the lattice of support-wide cells cut into one box per rank, each
//!   holding an equal share of the particles (recursive coordinate bisection)
//! every step (distributed.rs):
//!   exchange: each rank sends every particle it owns to every other rank whose window (its
//!     box widened by HALO_LEVELS cells) holds the particle's cell; its own stay in place, and
//!     with what arrives they are the window
//!   compute + advance: the serial stepper over the window, in the canonical order
//!   keep: the particles whose cell lies in the rank's own box; the rest is the halo
//!   reductions: the step's speed and acceleration maxima over the owned particles
//! ```
//!
//! **Why the answer does not depend on the rank count.** The solver sorts its particles by
//! lattice cell and, within a cell, by id ([`crate::neighbors::CellGrid::sort_by_key`]), so
//! any subset of the particles sorts into the relative order the whole set has. A particle's
//! neighbour sequence (rows of cells, then that order) is therefore the same in a window as in
//! the whole domain, as long as the window holds every particle the result depends on: its
//! neighbours, their neighbours, and so on to the depth of the step's chain of passes. The halo
//! is that deep ([`HALO_LEVELS`]), so the owned particles' new states are the serial run's bit
//! for bit; the maxima are exact in any order. The test `tests/parallel_decomposition.rs` steps
//! the serial and the decomposed systems side by side and compares every owned particle.
//!
//! **What is done and what is not.** The decomposition, the exchange, the migration, the
//! rebalancing and the bit-identical step of both solvers over a [`Comm`] (DFSPH's solves
//! exchange the halo's velocities after every sweep through [`crate::solver::Halo`]), with
//! in-process ranks for the tests ([`thread_comm`]) and Open MPI under the cargo feature `mpi`
//! ([`mpi_comm`]); the time loop of `sph-solve -parallel` (`app::run_solve_decomposed`) and
//! its output, every file written by all ranks together as the serial run writes it
//! ([`output`]); the function objects sampled by all ranks together (the loads summed exactly
//! over the ranks, [`crate::solver::load_sums`]); moving and floating solids, whose samples and
//! bodies every rank holds and steps alike. The halo is recomputed, not exchanged pass by pass,
//! which costs redundant work on the halo (docs/parallel.md). Not decomposed yet: reading the
//! start state per rank (each rank reads it whole), `writeCompression`.

pub mod distributed;
#[cfg(feature = "mpi")]
pub mod mpi_comm;
pub mod output;
pub mod rcb;
pub mod thread_comm;

use crate::math::{Real, Vec3};
use crate::particles::ParticleSet;

/// Depth of the halo in support-wide cells: the chain of neighbour passes of a step. The force
/// on a particle reads its neighbours' pressures (one level), which read their neighbours'
/// positions and velocities (two); the wall pressures of the samples it touches read the fluid
/// around them (two); particle shifting reads the neighbours' concentration or normals, one
/// level more (three). DFSPH's densities and factors are one level deep and its solves get the
/// halo's velocities after every sweep, so the same depth covers it.
pub const HALO_LEVELS: usize = 3;

/// What the decomposition needs from a transport: point-to-point exchange between all ranks
/// and two exact reductions. Every rank calls every method in the same order.
pub trait Comm {
    /// This rank, `0..size`.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Sends `out[r]` to rank `r` (every rank, itself included) and returns what each rank sent
    /// to this one, indexed by the sender.
    fn exchange(&self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
    /// The largest `v` over all ranks.
    fn max_f64(&self, v: f64) -> f64;
    /// Element-wise sums of `v` over all ranks (exact: integers).
    fn sum_u64(&self, v: &mut [u64]);
}

/// The trivial transport of a run on one rank.
#[derive(Debug, Clone, Copy, Default)]
pub struct Serial;

impl Comm for Serial {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn exchange(&self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        out
    }
    fn max_f64(&self, v: f64) -> f64 {
        v
    }
    fn sum_u64(&self, _: &mut [u64]) {}
}

/// A box of lattice cells, `lo[a] <= c[a] < hi[a]` on each axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellBox {
    pub lo: [usize; 3],
    pub hi: [usize; 3],
}

impl CellBox {
    /// Whether cell `c` lies in the box.
    pub fn contains(&self, c: [usize; 3]) -> bool {
        (0..3).all(|a| self.lo[a] <= c[a] && c[a] < self.hi[a])
    }
    /// The box widened by `n` cells on every side (clamped at 0; the lattice clamps points
    /// into its border cells, so no cell lies beyond `hi`).
    pub fn widened(&self, n: usize) -> Self {
        Self {
            lo: self.lo.map(|l| l.saturating_sub(n)),
            hi: self.hi.map(|h| h.saturating_add(n)),
        }
    }
    /// Whether the two boxes share a cell.
    pub fn meets(&self, other: &CellBox) -> bool {
        (0..3).all(|a| self.lo[a] < other.hi[a] && other.lo[a] < self.hi[a])
    }
    /// Cells in the box.
    pub fn cells(&self) -> usize {
        (0..3).map(|a| self.hi[a] - self.lo[a]).product()
    }
}

/// Bytes of one packed particle: x, v (3 × f32 each), ρ, p, id, and for an implicit solver κ,
/// κ^v and the κ before the last.
fn packed_len(implicit: bool) -> usize {
    36 + if implicit { 12 } else { 0 }
}

/// Appends particle `i` of `ps` to `buf` (little-endian, the fields of [`packed_len`]; κ and
/// κ^v and the previous κ when `implicit`, and `ps` then has them).
fn pack(ps: &ParticleSet, i: usize, implicit: bool, buf: &mut Vec<u8>) {
    for c in ps.x[i].iter().chain(ps.v[i].iter()) {
        buf.extend_from_slice(&c.to_le_bytes());
    }
    buf.extend_from_slice(&ps.rho[i].to_le_bytes());
    buf.extend_from_slice(&ps.p[i].to_le_bytes());
    buf.extend_from_slice(&ps.id[i].to_le_bytes());
    if implicit {
        buf.extend_from_slice(&ps.kappa[i].to_le_bytes());
        buf.extend_from_slice(&ps.kappa_v[i].to_le_bytes());
        buf.extend_from_slice(&ps.kappa_prev[i].to_le_bytes());
    }
}

/// Appends the particles packed in `buf` to `ps`.
fn unpack(buf: &[u8], implicit: bool, ps: &mut ParticleSet) {
    let real = |b: &[u8], k: usize| Real::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap());
    for b in buf.chunks_exact(packed_len(implicit)) {
        ps.x.push(Vec3::new(real(b, 0), real(b, 1), real(b, 2)));
        ps.v.push(Vec3::new(real(b, 3), real(b, 4), real(b, 5)));
        ps.rho.push(real(b, 6));
        ps.p.push(real(b, 7));
        ps.id
            .push(u32::from_le_bytes(b[32..36].try_into().unwrap()));
        if implicit {
            ps.kappa.push(real(b, 9));
            ps.kappa_v.push(real(b, 10));
            ps.kappa_prev.push(real(b, 11));
        }
    }
}
