//! The decomposed step: a serial stepper over each rank's window (its box and halo), the
//! particles exchanged after every step (see the module notes of [`super`]).

use super::{pack, packed_len, rcb, unpack, CellBox, Comm, HALO_LEVELS};
use crate::math::{Real, Vec3};
use crate::memory::AllocError;
use crate::neighbors::CellGrid;
use crate::particles::ParticleSet;
use crate::solver::boundary::particles_akinci2012::BoundaryParticles;
use crate::solver::load_sums::LoadRegion;
use crate::solver::Halo;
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
    /// The step became unstable.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// Another rank failed (it reports why); every rank stops at the same point.
    #[error("another rank stopped the run")]
    OtherRank,
}

/// Every rank's outcome of a collective stage: an error on any rank is an error on all, so no
/// rank waits in the next exchange for one that has stopped.
fn agree<T, E: Into<DecomposeError>>(
    comm: &dyn Comm,
    local: Result<T, E>,
) -> Result<T, DecomposeError> {
    let failed = comm.max_f64(if local.is_err() { 1.0 } else { 0.0 }) > 0.0;
    match local {
        Err(e) => Err(e.into()),
        Ok(_) if failed => Err(DecomposeError::OtherRank),
        Ok(v) => Ok(v),
    }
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
    /// Bytes this rank sent to other ranks so far.
    sent: u64,
    /// The velocity exchange of the implicit solves: which owned particles each rank's halo
    /// holds, and which halo particles each rank owns (indices into the window, in its order).
    lists: HaloLists,
    /// Rank 0's copy of every boundary sample, taken before its stepper's set was cut to the
    /// subdomain, until [`Decomposed::take_whole_boundary`] hands it out.
    whole: Option<BoundaryParticles>,
}

/// Index lists of the halo exchange, per rank (see [`Decomposed`]).
#[derive(Debug, Default)]
struct HaloLists {
    send: Vec<Vec<u32>>,
    recv: Vec<Vec<u32>>,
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
        Self::new_with(comm, setup, particles, |_| {})
    }

    /// [`Decomposed::new`], with `prepare` applied to the window's stepper before its first
    /// `compute`: the moving solids placed at the start time (and a restart's floating bodies
    /// set to their state first), on every rank alike. Every rank holds every boundary sample
    /// when a solid moves (the samples are placed from the whole set each step), so the
    /// bodies' states, poses and speeds are the same on every rank; their loads are summed over
    /// the ranks ([`crate::solver::Halo::sum_loads`]).
    pub fn new_with(
        comm: &'c dyn Comm,
        setup: Setup,
        particles: ParticleSet,
        prepare: impl FnOnce(&mut dyn Stepper),
    ) -> Result<Self, DecomposeError> {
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
        let mut particles = particles;
        if implicit {
            // a fresh start's warm start, as the serial stepper makes it
            particles.fill_missing_stiffness();
        } else {
            particles.clear_stiffness();
        }
        let cells: Vec<[usize; 3]> = particles.x.iter().map(|x| lattice.coords(x)).collect();
        let boxes = rcb::bisect(comm, full, &cells);
        let mut window = particles;
        exchange(comm, &boxes, &mut window, &cells, implicit);
        let reach = boundary_reach(&lattice, &boxes[comm.rank()]);
        let mut whole = None;
        let mut stepper = agree(
            comm,
            try_new_stepper(setup, window).and_then(|mut s| {
                prepare(s.as_mut());
                if comm.rank() == 0 {
                    whole = s.boundary().cloned(); // for `VTK/boundary.vtu`, written once
                }
                s.restrict_boundary(reach.0, reach.1)?;
                Ok(s)
            }),
        )?;
        stepper.set_load_region(Some(own_region(&lattice, &boxes[comm.rank()])));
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
            sent: 0,
            lists: HaloLists::default(),
            whole,
        };
        d.mark_owned();
        Ok(d)
    }

    /// Marks the window's owned particles and lists the halo exchange: both sides list the
    /// particles in their window's order, which is the canonical order, so the k-th velocity a
    /// rank sends is the k-th its neighbour expects.
    fn mark_owned(&mut self) {
        let me = self.comm.rank();
        let lattice = &self.lattice;
        let windows: Vec<CellBox> = self.boxes.iter().map(|b| b.widened(HALO_LEVELS)).collect();
        let size = self.comm.size();
        self.owned.clear();
        let lists = &mut self.lists;
        lists.send.resize(size, Vec::new());
        lists.recv.resize(size, Vec::new());
        lists
            .send
            .iter_mut()
            .chain(lists.recv.iter_mut())
            .for_each(Vec::clear);
        // the ranks whose windows meet this box, and those whose boxes meet this window
        let (mine_box, my_window) = (self.boxes[me], windows[me]);
        let near: Vec<usize> = (0..size)
            .filter(|&r| r != me && windows[r].meets(&mine_box))
            .collect();
        let owners: Vec<usize> = (0..size)
            .filter(|&r| r != me && self.boxes[r].meets(&my_window))
            .collect();
        for (i, x) in self.stepper.particles().x.iter().enumerate() {
            let c = lattice.coords(x);
            let mine = mine_box.contains(c);
            self.owned.push(mine);
            if mine {
                for &r in near.iter().filter(|&&r| windows[r].contains(c)) {
                    lists.send[r].push(i as u32);
                }
            } else if let Some(&r) = owners.iter().find(|&&r| self.boxes[r].contains(c)) {
                lists.recv[r].push(i as u32);
            }
        }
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
        // the moving walls' speed: the same on every rank (each holds every moving sample)
        let v = (v as f64).sqrt().max(self.stepper.solid_speed());
        (self.comm.max_f64(v), self.comm.max_f64((a as f64).sqrt()))
    }

    /// Integrates by `dt` to `time` ([`Stepper::advance`] over the window), exchanges the owned
    /// particles into the new windows (rebalancing first when the load is uneven) and computes
    /// the new state.
    pub fn advance(&mut self, dt: f64, step: u64, time: f64) -> Result<(), DecomposeError> {
        let halo = WindowHalo {
            comm: self.comm,
            owned: &self.owned,
            lists: &self.lists,
        };
        agree(self.comm, self.stepper.advance_with(dt, step, time, &halo))?;
        // the owned particles, in place: the halo's states of this step are dropped
        retain(self.stepper.particles_mut(), &self.owned);
        let ps = self.stepper.particles();
        let cells: Vec<[usize; 3]> = ps.x.iter().map(|x| self.lattice.coords(x)).collect();
        let now = self.imbalance(&cells);
        if now > REBALANCE_IMBALANCE.max(self.balanced + 0.05) {
            self.boxes = rcb::bisect(self.comm, self.full, &cells);
            self.rebalances += 1;
            self.balanced = self.imbalance(&cells);
            let reach = boundary_reach(&self.lattice, &self.boxes[self.comm.rank()]);
            agree(self.comm, self.stepper.restrict_boundary(reach.0, reach.1))?;
            self.count_own_loads();
        }
        let ps = self.stepper.particles_mut();
        self.sent += exchange(self.comm, &self.boxes, ps, &cells, self.implicit);
        self.stepper.compute();
        self.mark_owned();
        Ok(())
    }

    /// The most particles a rank would own in the current boxes, over the mean.
    fn imbalance(&self, cells: &[[usize; 3]]) -> f64 {
        let size = self.comm.size();
        let mut counts = vec![0u64; size];
        let reach = cell_bounds(cells);
        let near: Vec<usize> = (0..size).filter(|&r| self.boxes[r].meets(&reach)).collect();
        for c in cells {
            if let Some(&r) = near.iter().find(|&&r| self.boxes[r].contains(*c)) {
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

    /// The values `(p, U, ρ)` at the points `xs` (`None` where dry), as the serial stepper
    /// interpolates them ([`Decomposed::answered`]). Collective.
    pub fn sample_points(&self, xs: &[Vec3]) -> Vec<Option<(Real, Vec3, Real)>> {
        self.answered(xs, |x| {
            self.stepper
                .sample(x)
                .map(|(p, u, rho)| [p, u.x, u.y, u.z, rho])
        })
        .into_iter()
        .map(|v| v.map(|v| (v[0], Vec3::new(v[1], v[2], v[3]), v[4])))
        .collect()
    }

    /// The fluid fractions at the points `xs` (`None` inside a solid), as the serial stepper
    /// interpolates them ([`Decomposed::answered`]). Collective.
    pub fn fractions(&self, xs: &[Vec3]) -> Vec<Option<Real>> {
        self.answered(xs, |x| self.stepper.fraction(x).map(|f| [f]))
            .into_iter()
            .map(|v| v.map(|[f]| f))
            .collect()
    }

    /// `answer` at each point of `xs`, given by the rank whose box holds the point's cell (its
    /// window holds every particle and sample within a support of the point, in the canonical
    /// order, so the answer is the serial run's) and shared with all ranks. Collective: every
    /// rank calls it with the same points.
    fn answered<const N: usize>(
        &self,
        xs: &[Vec3],
        answer: impl Fn(&Vec3) -> Option<[Real; N]>,
    ) -> Vec<Option<[Real; N]>> {
        let mine = self.boxes[self.comm.rank()];
        let mut msg = Vec::new();
        for (k, x) in xs.iter().enumerate() {
            if !mine.contains(self.lattice.coords(x)) {
                continue;
            }
            msg.extend_from_slice(&(k as u32).to_le_bytes());
            match answer(x) {
                Some(v) => {
                    msg.push(1);
                    for r in v {
                        msg.extend_from_slice(&r.to_le_bytes());
                    }
                }
                None => msg.push(0),
            }
        }
        let got = self.comm.exchange(vec![msg; self.comm.size()]);
        let mut out = vec![None; xs.len()];
        for b in &got {
            let mut at = 0;
            let real = |o: usize| Real::from_le_bytes(b[o..o + 4].try_into().expect("4 bytes"));
            while at < b.len() {
                let k = u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes")) as usize;
                let wet = b[at + 4] != 0;
                at += 5;
                if wet {
                    out[k] = Some(std::array::from_fn(|q| real(at + 4 * q)));
                    at += 4 * N;
                }
            }
        }
        out
    }

    /// The loads on every solid from the whole fluid: each rank's exact integer sums over the
    /// particles it owns ([`crate::solver::load_sums`]), added over the ranks, so the serial
    /// run's bit for bit. Collective.
    pub fn loads(&self) -> Vec<crate::solver::SolidLoad> {
        let mut sums = self.stepper.loads_fixed().to_vec();
        sum_fixed(self.comm, &mut sums);
        crate::solver::solid_loads(&sums)
    }

    /// Makes the stepper count the loads of the particles in this rank's box.
    fn count_own_loads(&mut self) {
        let region = own_region(&self.lattice, &self.boxes[self.comm.rank()]);
        self.stepper.set_load_region(Some(region));
    }

    /// Every boundary sample of the case, as the serial stepper holds them (same cells, same
    /// order), on rank 0: for `VTK/boundary.vtu`, which rank 0 writes once. The copy taken at
    /// the start is handed out once; `None` after that, on other ranks and without boundary
    /// particles.
    pub fn take_whole_boundary(&mut self) -> Option<BoundaryParticles> {
        self.whole.take()
    }

    /// Particles this rank owns.
    pub fn owned_len(&self) -> usize {
        self.owned.iter().filter(|&&o| o).count()
    }

    /// Particles over all ranks.
    pub fn total_particles(&self) -> u64 {
        let mut n = [self.owned.iter().filter(|&&o| o).count() as u64];
        self.comm.sum_u64(&mut n);
        n[0]
    }

    /// The crossings the backstop caught over all ranks (in all, then by solid).
    pub fn wall_crossings(&self) -> (u64, Vec<u64>) {
        let s = self.stepper.as_ref();
        let mut v = vec![s.wall_crossings()];
        v.extend_from_slice(s.wall_crossings_by_solid());
        self.comm.sum_u64(&mut v);
        (v[0], v[1..].to_vec())
    }

    /// The transport.
    pub fn comm(&self) -> &'c dyn Comm {
        self.comm
    }

    /// The particles this rank owns (in the stepper's canonical order).
    pub fn owned_particles(&self) -> ParticleSet {
        select(self.stepper.particles(), &self.owned, self.implicit)
    }

    /// Multiplies the velocity of every particle in the window by `factor`: the owned ones and
    /// the halo's copies, which their owners scale alike (the settling stage's damping).
    pub fn damp_velocities(&mut self, factor: Real) {
        let v = &mut self.stepper.particles_mut().v;
        v.iter_mut().for_each(|v| *v *= factor);
    }

    /// Particles in this rank's window: owned and halo.
    pub fn window_len(&self) -> usize {
        self.owned.len()
    }

    /// This rank's box and everyone's.
    pub fn boxes(&self) -> &[CellBox] {
        &self.boxes
    }

    /// Bytes of particles this rank sent to the other ranks so far (halo and migration).
    pub fn sent_bytes(&self) -> u64 {
        self.sent
    }

    /// How many times the boxes were cut again.
    pub fn rebalances(&self) -> u64 {
        self.rebalances
    }

    /// The stepper over the window. Its particles include the halo; its loads, crossing counts
    /// and solver statistics are this rank's window's, not reduced over the ranks.
    pub fn stepper(&self) -> &dyn Stepper {
        self.stepper.as_ref()
    }
}

/// Room for exactly `n` particles in every array (grown by pushes, they would hold up to twice
/// that).
fn reserve_exact(ps: &mut ParticleSet, n: usize, implicit: bool) {
    ps.x.reserve_exact(n);
    ps.v.reserve_exact(n);
    ps.rho.reserve_exact(n);
    ps.p.reserve_exact(n);
    ps.id.reserve_exact(n);
    if implicit {
        ps.kappa.reserve_exact(n);
        ps.kappa_v.reserve_exact(n);
        ps.kappa_prev.reserve_exact(n);
    }
}

/// The particles of `ps` where `keep` is set.
fn select(ps: &ParticleSet, keep: &[bool], implicit: bool) -> ParticleSet {
    let mut out = ParticleSet::default();
    reserve_exact(&mut out, keep.iter().filter(|&&k| k).count(), implicit);
    for (i, _) in keep.iter().enumerate().filter(|(_, k)| **k) {
        out.x.push(ps.x[i]);
        out.v.push(ps.v[i]);
        out.rho.push(ps.rho[i]);
        out.p.push(ps.p[i]);
        out.id.push(ps.id[i]);
        if implicit {
            out.kappa.push(ps.kappa[i]);
            out.kappa_v.push(ps.kappa_v[i]);
            out.kappa_prev.push(ps.kappa_prev[i]);
        }
    }
    out
}

/// Keeps the particles of `ps` where `keep` is set, in their order (in place).
fn retain(ps: &mut ParticleSet, keep: &[bool]) {
    fn keep_in<T>(v: &mut Vec<T>, keep: &[bool]) {
        let mut k = keep.iter();
        v.retain(|_| *k.next().expect("one flag per particle"));
    }
    keep_in(&mut ps.x, keep);
    keep_in(&mut ps.v, keep);
    keep_in(&mut ps.rho, keep);
    keep_in(&mut ps.p, keep);
    keep_in(&mut ps.id, keep);
    if !ps.kappa.is_empty() {
        keep_in(&mut ps.kappa, keep);
        keep_in(&mut ps.kappa_v, keep);
        keep_in(&mut ps.kappa_prev, keep);
    }
}

/// Turns `ps`, this rank's particles (their lattice cells `cells`), into its new window, in
/// place: sends each particle to every other rank whose window holds its cell, keeps those its
/// own window holds (after a step: all it owned, since a particle moves less than a cell; at
/// the start or after a rebalance some go) and appends what the other ranks sent. Returns the
/// bytes sent. The window is unsorted: the stepper sorts it into the canonical order. A rank's
/// own particles are never packed: they stay where they are.
fn exchange(
    comm: &dyn Comm,
    boxes: &[CellBox],
    ps: &mut ParticleSet,
    cells: &[[usize; 3]],
    implicit: bool,
) -> u64 {
    let me = comm.rank();
    let windows: Vec<CellBox> = boxes.iter().map(|b| b.widened(HALO_LEVELS)).collect();
    let mut out = vec![Vec::new(); comm.size()];
    // only the ranks whose windows meet these particles' cells are tested
    let reach = cell_bounds(cells);
    let near: Vec<usize> = (0..comm.size())
        .filter(|&r| r != me && windows[r].meets(&reach))
        .collect();
    for (i, c) in cells.iter().enumerate() {
        for &r in near.iter().filter(|&&r| windows[r].contains(*c)) {
            pack(ps, i, implicit, &mut out[r]);
        }
    }
    let sent = out.iter().map(|m| m.len() as u64).sum();
    let keep: Vec<bool> = cells.iter().map(|c| windows[me].contains(*c)).collect();
    if keep.iter().any(|k| !k) {
        retain(ps, &keep);
    }
    let got = comm.exchange(out);
    let n: usize = got.iter().map(|b| b.len() / packed_len(implicit)).sum();
    reserve_exact(ps, n, implicit);
    for b in &got {
        unpack(b, implicit, ps);
    }
    sent
}

/// The [`Halo`] of a window: owned particles by the boxes, reductions and the velocity
/// exchange over the [`Comm`].
struct WindowHalo<'a> {
    comm: &'a dyn Comm,
    owned: &'a [bool],
    lists: &'a HaloLists,
}

impl Halo for WindowHalo<'_> {
    fn owned(&self) -> Option<&[bool]> {
        Some(self.owned)
    }

    fn reduce(&self, sum: u128, worst: f64, count: u64) -> (u128, f64, u64) {
        let [l0, l1, l2, l3] = limbs(sum);
        let mut v = [l0, l1, l2, l3, count];
        self.comm.sum_u64(&mut v);
        // each limb back at its place, saturating: a sum that saturated on one rank
        // ([`crate::solver::fixed_point`]) stays saturated
        let total = (0..4).fold(0u128, |t, k| {
            // only the top limb can overflow: its bits above 32 lie past bit 127
            let limb = if k == 3 && v[3] >> 32 != 0 {
                u128::MAX
            } else {
                (v[k] as u128) << (32 * k)
            };
            t.saturating_add(limb)
        });
        (total, self.comm.max_f64(worst), v[4])
    }

    fn sum_loads(&self, v: &mut [i128]) {
        sum_fixed(self.comm, v);
    }

    fn sync_velocities(&self, v: &mut [Vec3]) {
        let out: Vec<Vec<u8>> = self
            .lists
            .send
            .iter()
            .map(|idx| {
                let mut b = Vec::with_capacity(12 * idx.len());
                for &i in idx {
                    for c in v[i as usize].iter() {
                        b.extend_from_slice(&c.to_le_bytes());
                    }
                }
                b
            })
            .collect();
        let got = self.comm.exchange(out);
        for (idx, b) in self.lists.recv.iter().zip(&got) {
            assert_eq!(b.len(), 12 * idx.len(), "halo lists out of step");
            for (&i, c) in idx.iter().zip(b.chunks_exact(12)) {
                let f = |k: usize| f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap());
                v[i as usize] = Vec3::new(f(0), f(1), f(2));
            }
        }
    }
}

/// The particles of a rank's box `own`, whose loads it counts.
fn own_region(lattice: &CellGrid, own: &CellBox) -> LoadRegion {
    LoadRegion {
        lattice: lattice.clone(),
        lo: own.lo,
        hi: own.hi,
    }
}

/// Adds the integers `v` (two's complement, wrapping: exact while the total fits) element-wise
/// over all ranks, in 32-bit limbs so that each limb's sum stays below 2⁶⁴ for fewer than 2³²
/// ranks.
pub(crate) fn sum_fixed(comm: &dyn Comm, v: &mut [i128]) {
    if comm.size() == 1 || v.is_empty() {
        return;
    }
    let mut all: Vec<u64> = v.iter().flat_map(|&x| limbs(x as u128)).collect();
    comm.sum_u64(&mut all);
    for (x, l) in v.iter_mut().zip(all.chunks_exact(4)) {
        let t = (0..4).fold(0u128, |t, k| t.wrapping_add((l[k] as u128) << (32 * k)));
        *x = t as i128;
    }
}

/// `x` in 32-bit limbs, least significant first, each in a `u64`: the limbs of fewer than 2³²
/// ranks sum without overflow ([`sum_fixed`], the DFSPH error sum of `WindowHalo::reduce`).
fn limbs(x: u128) -> [u64; 4] {
    std::array::from_fn(|k| ((x >> (32 * k)) & 0xffff_ffff) as u64)
}

/// The smallest box holding `cells` (an empty box when there are none).
fn cell_bounds(cells: &[[usize; 3]]) -> CellBox {
    let mut b = CellBox {
        lo: [usize::MAX; 3],
        hi: [0; 3],
    };
    for c in cells {
        b.lo = std::array::from_fn(|a| b.lo[a].min(c[a]));
        b.hi = std::array::from_fn(|a| b.hi[a].max(c[a] + 1));
    }
    b
}

/// The region whose boundary samples a window's particles can reach: the window widened by one
/// more support-wide cell.
fn boundary_reach(lattice: &CellGrid, b: &CellBox) -> (Vec3, Vec3) {
    let w = b.widened(HALO_LEVELS + 1);
    lattice.region(w.lo, w.hi)
}
