//! Boundary particles after Akinci, Ihmsen, Akinci, Solenthaler & Teschner (2012), "Versatile
//! rigid-fluid coupling for incompressible SPH", ACM TOG 31(4), sec. 3 (eqs. 4–10):
//!
//! * The solids are sampled by static particles `b`, each with a volume `V_b` and the
//!   "mass" `ψ_b = ρ0 V_b` (eq. 5; Akinci's `V_b = 1/Σ_k W_bk` over the boundary samples, eq. 4,
//!   compensates an irregular single-layer sampling).
//! * They enter every fluid density sum (eq. 6): `ρ_i = Σ_j m_j W_ij + Σ_b ψ_b W_ib`, so a
//!   particle next to a wall, an edge or a corner has a complete neighbourhood.
//! * They enter the pressure force as particles of their own pressure (Akinci 2012 eq. 10 in
//!   the symmetric form): `a_i −= Σ_b ψ_b (p_i/ρ_i² + p_b/ρ_b²) ∇W_ib`, where `p_b` is
//!   extrapolated from the fluid around the sample each step after Adami, Hu & Adams (2012),
//!   "A generalized wall boundary condition for smoothed particle hydrodynamics", JCP 231,
//!   eq. 27 (a wall at rest): `p_b = Σ_f (p_f + ρ_f g·(x_b − x_f)) W_bf / Σ_f W_bf`, and
//!   `ρ_b = EOS⁻¹(p_b)`, so a resting column is in equilibrium at the wall too.
//!
//! Measured on the resting column (see `docs/methods.md`): Akinci's one-sided term
//! `ψ_b p_i/ρ_i²` alone carries only half the wall pressure, so the near-wall fluid compresses
//! (the column sank by 0.45 Δx); mirroring the particle's own pressure onto the wall
//! (`p_b = p_i`, Band et al. 2018) balances it but is not energy-consistent and fed a growing
//! oscillation at low viscosity. Adami's extrapolation is both consistent and stable.
//!
//! Sampling ([`BoundaryParticles::sample_solids`], by `super::sampling_cut_cell`): the solids
//! are filled, to `layers` lattice spacings beyond their surface, on the cells of the very
//! lattice the fluid is seeded on (`min + (i + ½) Δx`): one sample per cut or solid cell, at
//! the centroid of the cell's solid part, with `ψ_b` the lattice mass times the cell's solid
//! fraction. Where the faces lie on lattice planes, fluid and boundary together form one
//! complete lattice and every particle, next to walls, edges, corners and obstacles included,
//! starts at the interior density. On that lattice Akinci's `1/Σ_k W_bk` over a complete
//! neighbourhood is exactly the lattice volume `m/ρ0`, which is what a whole cell's sample
//! gets: evaluated over the boundary samples alone, as the paper does for its single layer, it
//! would count the missing fluid half of a surface sample's neighbourhood and over-weight a
//! multi-layer wall about 2×.

#[cfg(test)]
use crate::geometry::in_obstacle;
use crate::geometry::{Solid, Walls};
use crate::kernel::KernelSet;
use crate::math::{to_lanes, Aabb, Lanes, Real, Vec3, LANES};
use crate::memory::{filled, reserve, AllocError};
use crate::neighbors::{CellGrid, Gathered, NeighborLists, SoaPositions};
use crate::particles::permute;
use crate::registry::{param, Default::*, Entry, Method, Range};
use crate::solver::eos::{density_of_pressure, EosCoeffs};
use crate::solver::MethodContext;
use rayon::prelude::*;

/// Registry entry `akinci2012`.
pub(super) const ENTRY: Entry<super::Boundary, MethodContext> = Entry {
    method: Method {
        name: "akinci2012",
        summary: "static boundary particles (layers on the fluid lattice) in the density sum and, with pressures extrapolated from the fluid, in the pressure force",
        citation: "Akinci et al. 2012, eqs. 4-10; Adami, Hu & Adams 2012, eq. 27",
        params: &[param(
            "layers",
            "-",
            Derived("ceil(supportFactor): the kernel support"),
            Range::Count,
            "layers of boundary particles beyond each solid surface",
        )],
    },
    build: |p, c| {
        let layers = p.get_or("layers", (c.support / c.spacing - 1e-9).ceil());
        Ok(super::Boundary::Particles {
            layers: layers.max(1.0) as usize,
        })
    },
};

/// Static boundary particles, cell-sorted once, with their own neighbour grid.
#[derive(Debug, Clone)]
pub struct BoundaryParticles {
    /// Positions \[m\] (cell-sorted).
    pub x: Vec<Vec3>,
    /// `ψ_b = ρ0 V_b` \[kg\].
    pub psi: Vec<Real>,
    /// Which solid each sample belongs to: 0 the domain walls, `k + 1` obstacle `k`.
    pub owner: Vec<u16>,
    /// Pressure \[Pa\] extrapolated from the fluid at the last step.
    pub p: Vec<Real>,
    /// `p_b/ρ_b²` with `ρ_b = EOS⁻¹(p_b)`, at the last step.
    pub p_over_rho2: Vec<Real>,
    /// Samples with a fluid particle within the support this step (only they need `p_b`).
    active: Vec<bool>,
    n_solids: usize,
    grid: CellGrid,
    /// The query radius the grid's reach table is built for.
    support: Real,
    /// `soa` is kept ([`BoundaryParticles::enable_gather`]).
    gather: bool,
    /// The positions by component, for [`CellGrid::gather_neighbors`].
    soa: SoaPositions,
}

impl BoundaryParticles {
    /// Samples the walls of `domain` and the `obstacles` (boxes or closed surfaces) on the cells
    /// of the fluid lattice of spacing `dx`, `layers` lattice spacings deep, each sample's `ψ`
    /// the lattice mass `psi` times the solid fraction of its cell
    /// ([`super::sampling_cut_cell::sample`]), in a grid of cells `cell` for queries of radius
    /// `support` (the kernel's). The samples' buffers are allocated fallibly.
    pub fn sample_solids(
        domain: &Aabb,
        obstacles: &[Solid],
        dx: Real,
        layers: usize,
        psi: Real,
        cell: Real,
        support: Real,
    ) -> Result<Self, AllocError> {
        let s = super::sampling_cut_cell::sample(domain, obstacles, dx, layers, psi)?;
        let mut b = Self::new(s.x, s.psi, s.owner, cell, support)?;
        b.ensure_solids(1 + obstacles.len());
        Ok(b)
    }

    /// The edge of the cells the samples are sorted in (their order follows it).
    pub fn cell_size(&self) -> Real {
        self.grid.cell_size()
    }

    /// Counts at least `n` solids (the domain walls and the obstacles, sampled or not).
    pub fn ensure_solids(&mut self, n: usize) {
        self.n_solids = self.n_solids.max(n);
    }

    /// Boundary particles at `x` with masses `psi` and owners, sorted into a grid of cells
    /// `cell` for queries of radius `support`. The per-sample buffers are allocated fallibly
    /// (the error's count is the samples').
    pub fn new(
        mut x: Vec<Vec3>,
        mut psi: Vec<Real>,
        mut owner: Vec<u16>,
        cell: Real,
        support: Real,
    ) -> Result<Self, AllocError> {
        let n = x.len();
        let what = "the boundary samples";
        let mut grid = CellGrid::around(&x, cell);
        let mut perm = Vec::new();
        grid.try_reserve(n).map_err(|e| AllocError { what, ..e })?;
        reserve(&mut perm, n, what, n)?;
        grid.sort(&x, &mut perm);
        grid.build_reach(support);
        let (mut s3, mut s1, mut s2) = (Vec::new(), Vec::new(), Vec::new());
        reserve(&mut s3, n, what, n)?;
        permute(&perm, &mut x, &mut s3);
        reserve(&mut s1, n, what, n)?;
        permute(&perm, &mut psi, &mut s1);
        reserve(&mut s2, n, what, n)?;
        permute(&perm, &mut owner, &mut s2);
        let n_solids = owner.iter().map(|&o| o as usize + 1).max().unwrap_or(0);
        Ok(Self {
            soa: SoaPositions::default(),
            x,
            psi,
            owner,
            p: filled(n, 0.0, what, n)?,
            p_over_rho2: filled(n, 0.0, what, n)?,
            active: filled(n, false, what, n)?,
            n_solids,
            grid,
            support,
            gather: false,
        })
    }

    /// Sets the samples to `x` (with `psi` and `owner`, the same order), sorted into the grid
    /// again: `perm[k]` is then the index in `x` of the sample now at `k`. Used by moving
    /// solids every step, from their samples in one fixed order (so the sorted order depends on
    /// the positions only, not on the steps before). The grid's box stays: a sample outside it
    /// is filed in a border cell and still found.
    pub fn resort_from(&mut self, x: &[Vec3], psi: &[Real], owner: &[u16], perm: &mut Vec<u32>) {
        self.grid.sort(x, perm);
        self.grid.build_reach(self.support);
        self.x.clear();
        self.x.extend(perm.iter().map(|&i| x[i as usize]));
        self.psi.clear();
        self.psi.extend(perm.iter().map(|&i| psi[i as usize]));
        self.owner.clear();
        self.owner.extend(perm.iter().map(|&i| owner[i as usize]));
        if self.gather {
            self.soa.update(&self.x);
        }
    }

    /// Keeps the samples inside the box `lo`–`hi` (a subdomain's reach), in their order and on
    /// the same lattice, so every query inside the box finds the same samples in the same order
    /// as before ([`crate::parallel`]).
    pub fn retain_within(&mut self, lo: Vec3, hi: Vec3) {
        let keep: Vec<bool> = self
            .x
            .iter()
            .map(|x| (0..3).all(|a| lo[a] <= x[a] && x[a] <= hi[a]))
            .collect();
        fn marked<T: Copy>(v: &[T], keep: &[bool]) -> Vec<T> {
            v.iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(x, _)| *x)
                .collect()
        }
        let (x, psi, owner) = (
            marked(&self.x, &keep),
            marked(&self.psi, &keep),
            marked(&self.owner, &keep),
        );
        let n = x.len();
        (self.x, self.psi, self.owner) = (Vec::new(), Vec::new(), Vec::new());
        self.p = vec![0.0; n];
        self.p_over_rho2 = vec![0.0; n];
        self.active = vec![false; n];
        self.soa = SoaPositions::default();
        self.resort_from(&x, &psi, &owner, &mut Vec::new());
    }

    /// A grid over the box `lo`–`hi` instead of the samples' bounding box (for samples that
    /// move); call [`BoundaryParticles::resort_from`] after it.
    pub fn widen_grid(&mut self, lo: Vec3, hi: Vec3) {
        self.grid = CellGrid::new(lo, hi, self.grid.cell_size());
    }

    /// Whether the samples keep their positions by component for the vector scan
    /// ([`BoundaryParticles::enable_gather`]).
    pub fn gathers(&self) -> bool {
        self.gather
    }

    /// Number of solids (the domain walls and every obstacle): one more than the largest owner.
    pub fn solids(&self) -> usize {
        self.n_solids
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// `true` when there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Calls `f(b, x − x_b, |x − x_b|²)` for every sample within `radius` of `x`, in a fixed
    /// order.
    #[inline(always)]
    pub fn for_each_neighbor(&self, x: &Vec3, radius: Real, f: impl FnMut(usize, Vec3, Real)) {
        if !self.x.is_empty() && self.grid.may_reach(x, radius) {
            self.grid.for_each_neighbor(&self.x, x, radius, f);
        }
    }

    /// Keeps the positions by component too (12 B per sample), for
    /// [`BoundaryParticles::gather`].
    pub fn enable_gather(&mut self) -> Result<(), AllocError> {
        self.soa.try_reserve(self.x.len()).map_err(|e| AllocError {
            what: "the boundary samples",
            ..e
        })?;
        self.gather = true;
        self.soa.update(&self.x);
        Ok(())
    }

    /// Files the samples within `radius` of `x` into `out`, in the order of
    /// [`BoundaryParticles::for_each_neighbor`] (four candidates at a time). Needs
    /// [`BoundaryParticles::enable_gather`] first (panics otherwise).
    #[inline(always)]
    pub fn gather(&self, x: &Vec3, radius: Real, out: &mut Gathered) {
        if !self.x.is_empty() && self.grid.may_reach(x, radius) {
            self.grid
                .gather_neighbors(&self.soa, x, radius, usize::MAX, out);
        } else {
            out.len = 0;
        }
    }

    /// Marks the samples that appear in the fluid particles' boundary neighbour lists.
    pub fn mark_active(&mut self, lists: &NeighborLists) {
        self.active.iter_mut().for_each(|a| *a = false);
        for c in &lists.chunks {
            c.for_each_entry(|b| self.active[b] = true);
        }
    }

    /// Sets every active sample's pressure from the fluid around it (Adami, Hu & Adams 2012,
    /// eq. 27): `p_b = Σ_f (p_f + ρ_f (g − a_b)·(x_b − x_f)) W_bf / Σ_f W_bf`, `a_b` the sample's
    /// acceleration (`a_wall`, a moving solid's; empty: at rest), 0 without
    /// fluid neighbours and clamped at 0 when the equation of state clamps; and `p_b/ρ_b²` with
    /// `ρ_b = EOS⁻¹(p_b)`. Each sample gathers over the cell-sorted fluid in grid order, so the
    /// result does not depend on the thread count. `soa` holds the fluid's sorted positions.
    #[allow(
        clippy::too_many_arguments,
        reason = "the fluid arrays it reads (struct of arrays) with the grid, gravity and EOS it needs"
    )]
    pub fn extrapolate_pressure<K: KernelSet>(
        &mut self,
        k: &K,
        fluid: &CellGrid,
        soa: &SoaPositions,
        x: &[Vec3],
        p: &[Real],
        rho: &[Real],
        (g, a_wall): (&Vec3, &[Vec3]),
        eos: &EosCoeffs,
    ) {
        let h = k.support();
        let (xb, active) = (&self.x, &self.active);
        let splat = |g: &Vec3| (Lanes::splat(g.x), Lanes::splat(g.y), Lanes::splat(g.z));
        let g_rest = splat(g);
        self.p
            .par_iter_mut()
            .zip(self.p_over_rho2.par_iter_mut())
            .enumerate()
            .for_each_init(Gathered::default, |nb, (b, (pb, pr2))| {
                if !active[b] {
                    (*pb, *pr2) = (0.0, 0.0);
                    return;
                }
                let xb = xb[b];
                // a moving wall: g − a_w (Adami et al. 2012, eq. 27)
                let (gx, gy, gz) = match a_wall.get(b) {
                    Some(a) => splat(&(g - a)),
                    None => g_rest,
                };
                fluid.gather_neighbors(soa, &xb, h, usize::MAX, nb);
                // four fluid neighbours at a time; a padding lane lies far outside the support
                let (mut ws, mut ps) = (Lanes::ZERO, Lanes::ZERO);
                for block in nb.j[..nb.len].chunks(LANES) {
                    let mut f = [
                        [1e6 as Real; LANES],
                        [0.0; LANES],
                        [0.0; LANES],
                        [0.0; LANES],
                        [0.0; LANES],
                    ];
                    for (q, &j) in block.iter().enumerate() {
                        let j = j as usize;
                        f[0][q] = xb.x - x[j].x;
                        f[1][q] = xb.y - x[j].y;
                        f[2][q] = xb.z - x[j].z;
                        f[3][q] = p[j];
                        f[4][q] = rho[j];
                    }
                    let [ex, ey, ez, pf, rf] = to_lanes(f);
                    let w = k.w_lanes(ex * ex + ey * ey + ez * ez);
                    ws += w;
                    ps += (pf + rf * (gx * ex + gy * ey + gz * ez)) * w;
                }
                let (ws, ps) = (ws.reduce_add(), ps.reduce_add());
                let mut v = if ws > 0.0 { ps / ws } else { 0.0 };
                if eos.clamp {
                    v = v.max(0.0);
                }
                *pb = v;
                let rb = density_of_pressure(eos, v as f64) as Real;
                *pr2 = v / (rb * rb);
            });
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.x.capacity() * 12
            + self.psi.capacity() * 4
            + self.owner.capacity() * 2
            + (self.p.capacity() + self.p_over_rho2.capacity()) * 4
            + self.active.capacity()
            + self.grid.memory_bytes()
            + self.soa.memory_bytes()
    }
}

/// The backstop behind the boundary particles: a fluid particle that has crossed a solid's
/// surface (a domain face, an obstacle box or mesh), which the boundary pressure should prevent
/// but a violent impact at the numerical speed of sound can force, is mirrored back inside and
/// loses its velocity into the solid (relative to a moving one), as an inelastic (e = 0) wall
/// would take it. Returns the
/// solid that caught it (0 the domain walls, `k + 1` obstacle `k`; the last one where it
/// crossed several), for the per-solid counts in the run summary. Measured on `cases/damBreak`
/// before it existed: 1–2 of 28 224 particles beyond the walls in 5 of 51 frames.
#[inline(always)]
pub fn backstop(walls: &Walls, x: &mut Vec3, v: &mut Vec3) -> Option<usize> {
    let mut caught = None;
    let (mut pos, mut vel) = (*x, *v);
    walls.for_each_contact_of(x, 0.0, |s, d, n| {
        if d < 0.0 {
            caught = Some(s);
            pos += n * (-2.0 * d);
            // relative to the solid (a moving one carries the particle out with it)
            let vn = if walls.poses.is_empty() {
                vel.dot(&n)
            } else {
                (vel - walls.velocity_of(s, x)).dot(&n)
            };
            if vn < 0.0 {
                vel -= n * vn;
            }
        }
    });
    *x = pos;
    *v = vel;
    caught
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::CubicSpline;

    #[test]
    fn fluid_and_boundary_form_one_complete_lattice() {
        // a fluid particle in the corner of the domain, next to a floor obstacle's edge: its
        // fluid neighbours plus the boundary samples must give the interior lattice density
        let dx = 0.01;
        let k = CubicSpline::new(2.0 * dx);
        let m = crate::kernel::lattice_mass(&k, dx, 1000.0);
        let domain = Aabb {
            min: Vec3::zeros(),
            max: Vec3::new(0.2, 0.2, 0.2),
        };
        let step = Aabb {
            min: Vec3::new(0.1, 0.0, 0.0),
            max: Vec3::new(0.12, 0.04, 0.2),
        };
        let b =
            BoundaryParticles::sample_solids(&domain, &[Solid::Box(step)], dx, 2, m, dx, 2.0 * dx)
                .unwrap();
        let fluid: Vec<Vec3> = (0..20)
            .flat_map(|k| (0..20).flat_map(move |j| (0..20).map(move |i| (i, j, k))))
            .map(|(i, j, kk)| Vec3::new(i as f32 + 0.5, j as f32 + 0.5, kk as f32 + 0.5) * dx)
            .filter(|x| !in_obstacle(x, &step))
            .collect();
        let rho = |x: &Vec3| {
            let mut s = 0.0;
            for y in &fluid {
                s += m * k.w((x - y).norm_squared());
            }
            b.for_each_neighbor(x, k.support(), |i, _, r2| s += b.psi[i] * k.w(r2));
            s
        };
        let mut worst: f32 = 0.0;
        for x in &fluid {
            worst = worst.max((rho(x) - 1000.0).abs());
        }
        println!(
            "{} boundary samples; worst |ρ − ρ0| over {} fluid particles = {worst:.4} kg/m³ (expected < 0.5)",
            b.len(),
            fluid.len()
        );
        assert!(worst < 0.5);
        assert!(b.owner.contains(&1) && b.owner.contains(&0));
    }
}
