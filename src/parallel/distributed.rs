//! The decomposed step: a serial stepper over each rank's window (its box and halo), the
//! particles exchanged after every step (see the module notes of [`super`]).

use super::{pack, packed_len, rcb, unpack, CellBox, Comm, HALO_LEVELS};
use crate::math::Vec3;
use crate::memory::AllocError;
use crate::neighbors::CellGrid;
use crate::particles::ParticleSet;
use crate::solver::{try_new_stepper, Setup, SolverError, Stepper};

/// Rebalance when the most loaded rank owns more than this many times the mean, and 5 % more
/// than right after the last cut (cuts fall on cell planes, so a small case may never get
/// below the threshold; it is not cut again every step for that).
pub const REBALANCE_IMBALANCE: f64 = 1.10;

/// Why a decomposed system cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum DecomposeError {
    /// What the decomposition does not handle yet.
    #[error("the decomposed solver does not support {0} yet; run on one rank")]
    Unsupported(&'static str),
    /// A buffer of the stepper.
    #[error(transparent)]
    Memory(#[from] AllocError),
}

/// One rank's part of a decomposed system.
pub struct Decomposed<'c> {
    comm: &'c dyn Comm,
    stepper: Box<dyn Stepper>,
    /// Support-wide cells over the domain and its padding: the lattice of the boxes.
    lattice: CellGrid,
    full: CellBox,
    boxes: Vec<CellBox>,
    /// Which of the stepper's particles this rank owns (in the stepper's order).
    owned: Vec<bool>,
    implicit: bool,
    /// Rebalances so far.
    rebalances: u64,
    /// The imbalance right after the last cut.
    balanced: f64,
}

impl<'c> Decomposed<'c> {
    /// This rank's part of the system of `setup` whose particles are, over all ranks,
    /// `particles` (any split: each rank passes some, every particle on exactly one rank). The
    /// boxes are cut at once and the first `compute` is done.
    pub fn new(
        comm: &'c dyn Comm,
        setup: Setup,
        particles: ParticleSet,
    ) -> Result<Self, DecomposeError> {
        if setup.pressure_solver.implicit() {
            return Err(DecomposeError::Unsupported(
                "DFSPH (its solves need the halo exchanged every iteration)",
            ));
        }
        if !setup.motions.is_empty() {
            return Err(DecomposeError::Unsupported("moving or floating solids"));
        }
        let h = setup.h;
        let pad = Vec3::repeat(h);
        let lattice = CellGrid::new(
            setup.walls.domain.min - pad,
            setup.walls.domain.max + pad,
            h,
        );
        let full = CellBox {
            lo: [0; 3],
            hi: lattice.dims(),
        };
        let implicit = setup.pressure_solver.implicit();
        let cells: Vec<[usize; 3]> = particles.x.iter().map(|x| lattice.coords(x)).collect();
        let boxes = rcb::bisect(comm, full, &cells);
        let window = exchange(comm, &lattice, &boxes, &particles, None, implicit);
        let mut stepper = try_new_stepper(setup, window)?;
        stepper.compute();
        let mut d = Self {
            comm,
            stepper,
            lattice,
            full,
            boxes,
            owned: Vec::new(),
            implicit,
            rebalances: 0,
            balanced: 1.0,
        };
        d.mark_owned();
        Ok(d)
    }

    fn mark_owned(&mut self) {
        let b = self.boxes[self.comm.rank()];
        let lattice = &self.lattice;
        self.owned.clear();
        self.owned.extend(
            self.stepper
                .particles()
                .x
                .iter()
                .map(|x| b.contains(lattice.coords(x))),
        );
    }

    /// The largest speed [m/s] and acceleration [m/s²] over all ranks' owned particles: the
    /// serial [`Stepper::extremes`] (exact: maxima).
    pub fn extremes(&self) -> (f64, f64) {
        let (ps, acc) = (self.stepper.particles(), self.stepper.accelerations());
        let (mut v, mut a) = (0.0f32, 0.0f32);
        for (i, _) in self.owned.iter().enumerate().filter(|(_, o)| **o) {
            v = v.max(ps.v[i].norm_squared());
            a = a.max(acc[i].norm_squared());
        }
        (
            self.comm.max_f64((v as f64).sqrt()),
            self.comm.max_f64((a as f64).sqrt()),
        )
    }

    /// Integrates by `dt` to `time` ([`Stepper::advance`] over the window), exchanges the owned
    /// particles into the new windows (rebalancing first when the load is uneven) and computes
    /// the new state.
    pub fn advance(&mut self, dt: f64, step: u64, time: f64) -> Result<(), SolverError> {
        self.stepper.advance(dt, step, time)?;
        let ps = self.stepper.particles();
        let mine = select(ps, &self.owned, self.implicit);
        let cells: Vec<[usize; 3]> = mine.x.iter().map(|x| self.lattice.coords(x)).collect();
        let now = self.imbalance(&cells);
        if now > REBALANCE_IMBALANCE.max(self.balanced + 0.05) {
            self.boxes = rcb::bisect(self.comm, self.full, &cells);
            self.rebalances += 1;
            self.balanced = self.imbalance(&cells);
        }
        let window = exchange(
            self.comm,
            &self.lattice,
            &self.boxes,
            &mine,
            Some(&cells),
            self.implicit,
        );
        *self.stepper.particles_mut() = window;
        self.stepper.compute();
        self.mark_owned();
        Ok(())
    }

    /// The most particles a rank would own in the current boxes, over the mean.
    fn imbalance(&self, cells: &[[usize; 3]]) -> f64 {
        let size = self.comm.size();
        let mut counts = vec![0u64; size];
        for c in cells {
            if let Some(r) = self.boxes.iter().position(|b| b.contains(*c)) {
                counts[r] += 1;
            }
        }
        self.comm.sum_u64(&mut counts);
        let total: u64 = counts.iter().sum();
        let max = counts.iter().copied().max().unwrap_or(0);
        if total == 0 {
            1.0
        } else {
            max as f64 * size as f64 / total as f64
        }
    }

    /// The particles this rank owns (in the stepper's canonical order).
    pub fn owned_particles(&self) -> ParticleSet {
        select(self.stepper.particles(), &self.owned, self.implicit)
    }

    /// Particles in this rank's window: owned and halo.
    pub fn window_len(&self) -> usize {
        self.owned.len()
    }

    /// This rank's box and everyone's.
    pub fn boxes(&self) -> &[CellBox] {
        &self.boxes
    }

    /// How many times the boxes were cut again.
    pub fn rebalances(&self) -> u64 {
        self.rebalances
    }

    /// The stepper over the window.
    pub fn stepper(&self) -> &dyn Stepper {
        self.stepper.as_ref()
    }
}

/// The particles of `ps` where `keep` is set.
fn select(ps: &ParticleSet, keep: &[bool], implicit: bool) -> ParticleSet {
    let mut out = ParticleSet::default();
    for (i, _) in keep.iter().enumerate().filter(|(_, k)| **k) {
        out.x.push(ps.x[i]);
        out.v.push(ps.v[i]);
        out.rho.push(ps.rho[i]);
        out.p.push(ps.p[i]);
        out.id.push(ps.id[i]);
        if implicit {
            out.kappa.push(ps.kappa[i]);
            out.kappa_v.push(ps.kappa_v[i]);
        }
    }
    out
}

/// Sends each of `mine` (this rank's owned particles, their lattice cells `cells` when known)
/// to every rank whose window holds its cell; returns this rank's new window (unsorted: the
/// stepper sorts it into the canonical order).
fn exchange(
    comm: &dyn Comm,
    lattice: &CellGrid,
    boxes: &[CellBox],
    mine: &ParticleSet,
    cells: Option<&[[usize; 3]]>,
    implicit: bool,
) -> ParticleSet {
    let windows: Vec<CellBox> = boxes.iter().map(|b| b.widened(HALO_LEVELS)).collect();
    let mut out = vec![Vec::new(); comm.size()];
    for i in 0..mine.len() {
        let c = cells.map_or_else(|| lattice.coords(&mine.x[i]), |c| c[i]);
        for (r, w) in windows.iter().enumerate() {
            if w.contains(c) {
                pack(mine, i, &mut out[r]);
            }
        }
    }
    let got = comm.exchange(out);
    let mut window = ParticleSet::default();
    let n: usize = got.iter().map(|b| b.len() / packed_len(implicit)).sum();
    window.x.reserve(n);
    for b in &got {
        unpack(b, implicit, &mut window);
    }
    window
}
