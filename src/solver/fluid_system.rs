//! The fluid system both pressure solvers step: the particles and their accelerations, the
//! cell grid with the sort and permutation into cell order, the neighbour lists the density
//! pass builds, the boundary samples, the loads on the solids, the particle shifts, the
//! position update with its stability check, and the probes (`sample`, `fraction`).
//!
//! What differs between the solvers (how the density and the pressure are found, what the
//! solver keeps between steps) lives in their steppers, [`super::wcsph::Wcsph`] and
//! [`super::dfsph::Dfsph`], which own a `FluidSystem` each.

use super::boundary::moving_solids::{sample_with_motion, MovingSolids};
use super::boundary::particles_akinci2012::BoundaryParticles;
use super::boundary::wall_weight_harada2007::WallWeight;
use super::boundary::{self, Boundary};
use super::load_sums::{self, LoadRegion};
use super::shifting::{self, Shifting};
use super::{solid_loads, Setup, SolidLoad, SolverError, CHUNK, LOAD_COMPONENTS};
use crate::kernel::KernelSet;
use crate::math::{Real, Vec3};
use crate::memory::{reserve, AllocError};
use crate::neighbors::{CellGrid, NeighborLists, SoaPositions};
use crate::particles::{ParticleSet, PermuteScratch};
use rayon::prelude::*;

/// The state and buffers shared by the steppers, for kernel set `K`.
pub struct FluidSystem<K: KernelSet> {
    pub(super) k: K,
    pub(super) setup: Setup,
    pub(super) ps: ParticleSet,
    pub(super) acc: Vec<Vec3>,
    pub(super) grid: CellGrid,
    /// The sorted positions by component (the vector scan's candidate tests).
    pub(super) soa: SoaPositions,
    perm: Vec<u32>,
    scratch: PermuteScratch,
    pub(super) wall_weight: Option<WallWeight>,
    /// Boundary particles (`boundary akinci2012`).
    pub(super) bnd: Option<BoundaryParticles>,
    /// `bnd` is every sample of the solids, as sampled at construction (not yet cut to a
    /// subdomain by [`FluidSystem::restrict_boundary`]).
    bnd_whole: bool,
    /// Fluid neighbours of every particle, built by the density pass.
    pub(super) nl: NeighborLists,
    /// Boundary-particle neighbours of every particle, built by the density pass.
    pub(super) bl: NeighborLists,
    /// Per-chunk load sums of the force pass (integers, [`super::load_sums`]).
    pub(super) load_parts: Vec<i128>,
    /// Their total: per solid the [`LOAD_COMPONENTS`] integers of `loads`.
    pub(super) loads_fixed: Vec<i128>,
    /// The particles whose loads count (`None`: all; a decomposed run's rank: its own).
    pub(super) load_region: Option<LoadRegion>,
    /// Particles the boundary-particle backstop put back inside the solids' surface.
    pub(super) wall_crossings: u64,
    /// The same by solid (0 the domain walls, k + 1 obstacle k).
    pub(super) crossings_by_solid: Vec<u64>,
    /// Loads on the solids from the last `compute` (index: 0 domain walls, k + 1 obstacle k).
    pub(super) loads: Vec<SolidLoad>,
    /// `p/ρ²` of every particle, from the density pass.
    pub(super) p_over_rho2: Vec<Real>,
    /// This step's particle shifts (empty with `particleShifting none`).
    shift: Vec<Vec3>,
    /// The boundary samples' velocities in the no-slip viscous term (Adami et al. 2012's
    /// mirror of the fluid's; empty with slip walls).
    pub(super) wall_v: Vec<Vec3>,
    /// The solids' own velocity at each sample (empty: at rest).
    pub(super) solid_v: Vec<Vec3>,
    /// The solids in prescribed motion and their samples (`None`: every solid at rest).
    pub(super) moving: Option<MovingSolids>,
    /// DFSPH: the pressure loads of the last solves on the floating bodies (index: solid).
    pub(super) reaction: Vec<SolidLoad>,
    /// Their per-chunk sums and total (integers, [`super::load_sums`]).
    pub(super) reaction_parts: Vec<i128>,
    pub(super) reaction_fixed: Vec<i128>,
    /// The solids whose loads the force pass sums (index: solid; empty: all): the floating
    /// bodies only when no `forces` function object asks for loads.
    pub(super) load_mask: Vec<bool>,
    /// Which samples the fluid reaches this step (scratch).
    wall_active: Vec<bool>,
    /// The passes' buffers of `particleShifting sun2017`.
    shift_work: shifting::sun2017::Work,
}

impl<K: KernelSet> FluidSystem<K> {
    /// A system over `particles` whose grid cells are `cell_fraction` of the support wide;
    /// `gather` prepares the boundary samples for the vector scan. The per-particle buffers
    /// are reserved at their expected size here ([`FluidSystem::reserve`]), so a case too big
    /// for the memory stops before its first step with the buffer, its bytes and the particle
    /// count.
    pub(super) fn new(
        mut setup: Setup,
        particles: ParticleSet,
        cell_fraction: Real,
        gather: bool,
    ) -> Result<Self, AllocError> {
        // a floating body moves by the fluid's loads: they are summed every step, on the
        // floating bodies only unless a `forces` function object asks for all
        let floating = setup.motions.iter().any(|m| m.law.rigid_body().is_some());
        let mut load_mask = Vec::new();
        if floating && !setup.loads {
            load_mask = vec![false; 1 + setup.walls.obstacles.len()];
            for m in setup
                .motions
                .iter()
                .filter(|m| m.law.rigid_body().is_some())
            {
                load_mask[m.obstacle + 1] = true;
            }
        }
        setup.loads |= floating;
        let h = setup.h;
        let pad = Vec3::repeat(h);
        let cell = h * cell_fraction;
        let grid = CellGrid::new(
            setup.walls.domain.min - pad,
            setup.walls.domain.max + pad,
            cell,
        );
        let k = K::new(h);
        let setup_solids = setup.walls.obstacles.len();
        let wall_weight = match setup.boundary {
            Boundary::Penalty {
                wall_weight: true, ..
            } => Some(WallWeight::new(&k, setup.mass, setup.spacing)),
            _ => None,
        };
        let n = particles.len();
        crate::memory::set_stage(crate::memory::Stage::BoundarySampling, n);
        // the samples' buffers are fallible; their errors name the case's fluid particles
        let of_case = |e: AllocError| AllocError { particles: n, ..e };
        let mut bnd = match setup.boundary {
            Boundary::Particles { layers } if setup.motions.is_empty() => Some(
                BoundaryParticles::sample_solids(
                    &setup.walls.domain,
                    &setup.walls.obstacles,
                    setup.spacing,
                    layers,
                    setup.mass,
                    cell,
                    h,
                )
                .map_err(of_case)?,
            ),
            Boundary::Particles { layers } => {
                Some(Self::moving_samples(&setup, layers, cell).map_err(of_case)?)
            }
            _ => None,
        };
        if let Some(b) = bnd.as_mut().filter(|_| gather) {
            b.enable_gather().map_err(of_case)?;
        }
        crate::memory::set_stage(crate::memory::Stage::SolverBuffers, n);
        let moving = bnd
            .as_ref()
            .filter(|_| !setup.motions.is_empty())
            .map(|b| MovingSolids::new(setup.motions.clone(), b, setup_solids));
        let mut sys = Self {
            k,
            setup,
            bnd_whole: bnd.is_some(),
            bnd,
            nl: NeighborLists::default(),
            bl: NeighborLists::default(),
            acc: Vec::new(),
            ps: particles,
            grid,
            soa: SoaPositions::default(),
            perm: Vec::new(),
            scratch: PermuteScratch::default(),
            wall_weight,
            load_parts: Vec::new(),
            loads_fixed: Vec::new(),
            load_region: None,
            wall_crossings: 0,
            crossings_by_solid: vec![0; 1 + setup_solids],
            loads: Vec::new(),
            p_over_rho2: Vec::new(),
            shift: Vec::new(),
            wall_v: Vec::new(),
            solid_v: Vec::new(),
            moving,
            reaction: Vec::new(),
            reaction_parts: Vec::new(),
            reaction_fixed: Vec::new(),
            load_mask,
            wall_active: Vec::new(),
            shift_work: Default::default(),
        };
        sys.reserve()?;
        sys.acc.resize(sys.ps.len(), Vec3::zeros());
        Ok(sys)
    }

    /// Expected fluid neighbours of a particle: the lattice points in the support's sphere,
    /// `4/3 π (h/Δx)³` (33.5 at h = 2Δx).
    pub(super) fn expected_neighbours(&self) -> usize {
        let r = (self.setup.h / self.setup.spacing) as f64;
        (4.0 / 3.0 * std::f64::consts::PI * r * r * r).ceil() as usize
    }

    /// Reserves the buffers that scale with the particles: the accelerations, the sort's
    /// permutation and scratch, the sorted positions, `p/ρ²`, the grid's per-particle index and
    /// the neighbour lists (fluid at their expected size, boundary their offsets).
    fn reserve(&mut self) -> Result<(), AllocError> {
        let n = self.ps.len();
        reserve(&mut self.acc, n, "the accelerations", n)?;
        reserve(&mut self.perm, n, "the sort's permutation", n)?;
        self.scratch.try_reserve(n)?;
        self.soa.try_reserve(n)?;
        reserve(&mut self.p_over_rho2, n, "the pressures", n)?;
        self.grid.try_reserve(n)?;
        let k = self.expected_neighbours();
        self.nl
            .try_reserve(n, CHUNK, k, "the fluid neighbour lists")?;
        self.bl
            .try_reserve(n, CHUNK, 0, "the boundary neighbour lists")
    }

    /// The boundary samples of a case with moving solids ([`sample_with_motion`]), in a grid
    /// over the domain widened by the layers and the support, where the moving samples are
    /// sorted again every step.
    fn moving_samples(
        setup: &Setup,
        layers: usize,
        cell: Real,
    ) -> Result<BoundaryParticles, AllocError> {
        let (walls, h) = (&setup.walls, setup.h);
        let moving: Vec<bool> = (0..walls.obstacles.len())
            .map(|k| setup.motions.iter().any(|m| m.obstacle == k))
            .collect();
        let s = sample_with_motion(
            &walls.domain,
            &walls.obstacles,
            &moving,
            setup.spacing,
            layers,
            setup.mass,
        )?;
        let mut b = BoundaryParticles::new(s.x, s.psi, s.owner, cell, h)?;
        b.ensure_solids(1 + walls.obstacles.len());
        let pad = Vec3::repeat(h + (layers + 1) as Real * setup.spacing);
        b.widen_grid(walls.domain.min - pad, walls.domain.max + pad);
        let (x, psi, owner) = (b.x.clone(), b.psi.clone(), b.owner.clone());
        b.resort_from(&x, &psi, &owner, &mut Vec::new());
        Ok(b)
    }

    /// Places the moving solids at `t` (their samples, velocities and surfaces); nothing when
    /// every solid is at rest.
    pub(super) fn place_solids(&mut self, t: f64) {
        if let (Some(m), Some(b)) = (self.moving.as_mut(), self.bnd.as_mut()) {
            m.place(t, b, &mut self.setup.walls, &mut self.solid_v);
        }
    }

    /// Keeps the boundary samples inside `lo`–`hi`: a subdomain's share ([`crate::parallel`]),
    /// on the lattice and in the order of the whole set. The first call cuts the whole set
    /// sampled at construction; later ones (a rebalance) sample the solids at rest again.
    /// Nothing without boundary particles or with moving solids (every rank then holds the
    /// whole set).
    pub(super) fn restrict_boundary(&mut self, lo: Vec3, hi: Vec3) -> Result<(), AllocError> {
        let st = &self.setup;
        let Boundary::Particles { layers } = st.boundary else {
            return Ok(());
        };
        // moving samples are placed every step from the whole set: every rank keeps them all
        // (docs/parallel.md, moving and floating solids)
        let (None, Some(old)) = (self.moving.as_ref(), self.bnd.as_mut()) else {
            return Ok(());
        };
        let gather = old.gathers();
        if self.bnd_whole {
            old.retain_within(lo, hi);
            self.bnd_whole = false;
            return if gather { old.enable_gather() } else { Ok(()) };
        }
        let mut b = BoundaryParticles::sample_solids(
            &st.walls.domain,
            &st.walls.obstacles,
            st.spacing,
            layers,
            st.mass,
            self.grid.cell_size(),
            st.h,
        )?;
        b.retain_within(lo, hi);
        if gather {
            b.enable_gather()?;
        }
        self.bnd = Some(b);
        Ok(())
    }

    /// Sorts the particles into cell order, by id within a cell (every particle array
    /// permuted): the canonical order that a subdomain's particles also take
    /// ([`CellGrid::sort_by_key`]).
    pub(super) fn sort(&mut self) {
        self.grid
            .sort_by_key(&self.ps.x, &self.ps.id, &mut self.perm);
        self.ps.permute(&self.perm, &mut self.scratch);
        self.acc.resize(self.ps.len(), Vec3::zeros());
    }

    /// The samples' mirrored velocities for the no-slip wall term ([`boundary::no_slip_adami2012`]),
    /// after the density pass built the lists; nothing with slip walls.
    pub(super) fn mirror_wall_velocities(&mut self) {
        let Some(b) = self.bnd.as_ref().filter(|_| self.setup.wall_nu > 0.0) else {
            return;
        };
        boundary::no_slip_adami2012::mirrored_velocities(
            &self.k,
            &self.grid,
            (&self.ps.x, &self.ps.v),
            b,
            &self.bl,
            &self.solid_v,
            &mut self.wall_active,
            &mut self.wall_v,
        );
    }

    /// Sums the per-chunk loads (integers: exact, so the same for any thread count).
    pub(super) fn reduce_loads(&mut self) {
        let n = if self.setup.loads {
            self.bnd.as_ref().map_or(0, |b| b.solids())
        } else {
            0
        };
        let stride = n * LOAD_COMPONENTS;
        load_sums::add_parts(&mut self.loads_fixed, &self.load_parts, stride);
        self.loads = solid_loads(&self.loads_fixed);
    }

    /// The part of the support at `x` filled by boundary particles, Σ_b (ψ_b/ρ0) W(x − x_b).
    fn solid_fraction(&self, x: &Vec3) -> Real {
        let mut solid = 0.0;
        if let Some(b) = &self.bnd {
            let rho0 = self.setup.rho0;
            b.for_each_neighbor(x, self.setup.h, |j, _, r2| {
                solid += b.psi[j] / rho0 * self.k.w(r2)
            });
        }
        solid
    }

    /// Largest speed [m/s] and acceleration [m/s²].
    pub(super) fn extremes(&self) -> (f64, f64) {
        let v = self
            .ps
            .v
            .par_iter()
            .map(|v| v.norm_squared())
            .reduce(|| 0.0, Real::max);
        let a = self
            .acc
            .par_iter()
            .map(|a| a.norm_squared())
            .reduce(|| 0.0, Real::max);
        // the time step respects the moving walls' speed too
        let v = (v as f64).sqrt().max(self.solid_speed());
        (v, (a as f64).sqrt())
    }

    /// The largest speed of a moving boundary sample [m/s] (0 with every solid at rest).
    pub(super) fn solid_speed(&self) -> f64 {
        match self.moving {
            Some(_) => MovingSolids::max_speed(&self.solid_v),
            None => 0.0,
        }
    }

    /// Moves the particles by `dt`: the particle shifts, then the position update (the
    /// integrator's, or `x += v Δt` when `velocities_set`: the solver has set v^{n+1},
    /// symplectic Euler), the shift, the reflection walls and the boundary-particle backstop;
    /// then the stability check. `owned` (a subdomain's window, [`super::Halo::owned`]) limits
    /// the crossing counts and the check to the particles this rank owns: a halo particle's
    /// state is dropped after the step.
    pub(super) fn move_particles(
        &mut self,
        dt: Real,
        velocities_set: bool,
        (step, time): (u64, f64),
        owned: Option<&[bool]>,
    ) -> Result<(), SolverError> {
        let st = &self.setup;
        let restitution = match st.boundary {
            Boundary::Reflect { restitution } => Some(restitution as Real),
            _ => None,
        };
        let integrator = st.integrator;
        let backstop = matches!(st.boundary, Boundary::Particles { .. });
        let st = &self.setup;
        let nb = shifting::Neighbourhood {
            nl: &self.nl,
            bl: &self.bl,
            bnd: self.bnd.as_ref(),
            x: &self.ps.x,
        };
        let consts = (st.mass, st.rho0, st.spacing);
        match &st.shifting {
            Shifting::None => {}
            Shifting::Lind2012(cfg) => {
                cfg.displacements(&self.k, &nb, consts, &self.ps.v, dt, &mut self.shift)
            }
            Shifting::Sun2017(cfg) => {
                let work = &mut self.shift_work;
                cfg.displacements(&self.k, &nb, consts, dt, work, &mut self.shift)
            }
        }
        let st = &self.setup;
        let walls = &st.walls;
        // empty without particle shifting
        let shift = &self.shift;
        let n_solids = self.crossings_by_solid.len();
        let caught: Vec<u64> = self
            .ps
            .x
            .par_iter_mut()
            .zip(self.ps.v.par_iter_mut())
            .zip(self.acc.par_iter())
            .enumerate()
            .map(|(i, ((x, v), a))| {
                if velocities_set {
                    *x += *v * dt;
                } else {
                    integrator.update(x, v, a, dt);
                }
                if let Some(s) = shift.get(i) {
                    *x += *s;
                }
                if let Some(e) = restitution {
                    boundary::reflection::reflect(walls, e, x, v);
                }
                let caught = if backstop {
                    boundary::particles_akinci2012::backstop(walls, x, v)
                } else {
                    None
                };
                caught.filter(|_| owned.is_none_or(|o| o[i]))
            })
            .fold(
                || vec![0u64; n_solids],
                |mut acc, s| {
                    if let Some(s) = s {
                        acc[s] += 1;
                    }
                    acc
                },
            )
            .reduce(
                || vec![0u64; n_solids],
                |mut a, b| {
                    a.iter_mut().zip(&b).for_each(|(a, b)| *a += b);
                    a
                },
            );
        for (t, c) in self.crossings_by_solid.iter_mut().zip(&caught) {
            *t += c;
        }
        let caught: u64 = caught.iter().sum();
        self.wall_crossings += caught;
        self.check(step, time, owned)
    }

    /// Stability: the offending particle with the smallest id, so the message is reproducible.
    fn check(&self, step: u64, time: f64, owned: Option<&[bool]>) -> Result<(), SolverError> {
        let (st, walls) = (&self.setup, &self.setup.walls);
        let lo = walls.domain.min - Vec3::repeat(st.h);
        let hi = walls.domain.max + Vec3::repeat(st.h);
        let (xs, vs, ids) = (&self.ps.x, &self.ps.v, &self.ps.id);
        let bad = (0..xs.len())
            .into_par_iter()
            .filter(|&i| owned.is_none_or(|o| o[i]))
            .filter_map(|i| {
                let (x, v) = (xs[i], vs[i]);
                let what = if !(x.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite()))
                {
                    "has a non-finite position or velocity"
                } else if (0..3).any(|k| x[k] < lo[k] || x[k] > hi[k]) {
                    "left the domain"
                } else {
                    return None;
                };
                Some((ids[i], i, what))
            })
            .min_by_key(|b| b.0);
        if let Some((id, i, what)) = bad {
            return Err(SolverError::Unstable {
                step,
                time,
                id,
                what,
                x: [xs[i].x, xs[i].y, xs[i].z],
                v: [vs[i].x, vs[i].y, vs[i].z],
            });
        }
        Ok(())
    }

    /// See [`super::Stepper::sample`].
    pub(super) fn sample(&self, x: &Vec3) -> Option<(Real, Vec3, Real)> {
        let (mut wsum, mut p, mut u, mut rho) = (0.0, 0.0, Vec3::zeros(), 0.0);
        let (m, g) = (self.setup.mass, self.setup.g);
        self.grid
            .for_each_neighbor(&self.ps.x, x, self.setup.h, |j, xj, r2| {
                let w = m / self.ps.rho[j] * self.k.w(r2);
                wsum += w;
                // each neighbour's pressure carried hydrostatically to the probe point
                // (Adami, Hu & Adams 2012, eq. 27, for a point at rest): no bias from a
                // one-sided neighbourhood at a wall or the free surface
                p += w * (self.ps.p[j] + self.ps.rho[j] * g.dot(&xj));
                u += self.ps.v[j] * w;
                rho += w * self.ps.rho[j];
            });
        // Shepard normalisation; a point is dry when fluid fills less than a quarter of the
        // open part of its support (the rest being wall: a probe in a floor-wall corner has
        // a quarter of a neighbourhood even when submerged)
        let solid = self.solid_fraction(x);
        if wsum < 0.25 * (1.0 - solid).max(0.0) || wsum <= 0.0 {
            return None;
        }
        let mut p = p / wsum;
        if self.setup.eos.clamp {
            p = p.max(0.0);
        }
        Some((p, u / wsum, rho / wsum))
    }

    /// See [`super::Stepper::fraction`].
    pub(super) fn fraction(&self, x: &Vec3) -> Option<Real> {
        let (m, h) = (self.setup.mass, self.setup.h);
        let mut w = 0.0;
        self.grid.for_each_neighbor(&self.ps.x, x, h, |j, _, r2| {
            w += m / self.ps.rho[j] * self.k.w(r2)
        });
        let open = 1.0 - self.solid_fraction(x);
        if open <= 0.05 {
            return None;
        }
        Some((w / open).clamp(0.0, 1.0))
    }

    /// Bytes held by the particle arrays, accelerations, grid, lists and buffers.
    pub(super) fn memory_bytes(&self) -> usize {
        self.ps.memory_bytes()
            + self.acc.capacity() * 12
            + self.grid.memory_bytes()
            + self.perm.capacity() * 4
            + self.soa.memory_bytes()
            + self.p_over_rho2.capacity() * 4
            + self.scratch.memory_bytes()
            + self.bnd.as_ref().map_or(0, |b| b.memory_bytes())
            + self.nl.memory_bytes()
            + self.bl.memory_bytes()
            + (self.shift.capacity() + self.wall_v.capacity() + self.solid_v.capacity()) * 12
            + self.wall_active.capacity()
            + self.shift_work.memory_bytes()
    }
}

/// The [`super::Stepper`] methods that read the fluid system `self.sys` only.
macro_rules! delegate_to_system {
    () => {
        fn particles(&self) -> &crate::particles::ParticleSet {
            &self.sys.ps
        }
        fn particles_mut(&mut self) -> &mut crate::particles::ParticleSet {
            &mut self.sys.ps
        }
        fn restrict_boundary(
            &mut self,
            lo: crate::math::Vec3,
            hi: crate::math::Vec3,
        ) -> Result<(), crate::memory::AllocError> {
            self.sys.restrict_boundary(lo, hi)
        }
        fn accelerations(&self) -> &[crate::math::Vec3] {
            &self.sys.acc
        }
        fn extremes(&self) -> (f64, f64) {
            self.sys.extremes()
        }
        fn solid_speed(&self) -> f64 {
            self.sys.solid_speed()
        }
        fn sample(
            &self,
            x: &crate::math::Vec3,
        ) -> Option<(crate::math::Real, crate::math::Vec3, crate::math::Real)> {
            self.sys.sample(x)
        }
        fn fraction(&self, x: &crate::math::Vec3) -> Option<crate::math::Real> {
            self.sys.fraction(x)
        }
        fn setup(&self) -> &crate::solver::Setup {
            &self.sys.setup
        }
        fn boundary(
            &self,
        ) -> Option<&crate::solver::boundary::particles_akinci2012::BoundaryParticles> {
            self.sys.bnd.as_ref()
        }
        fn loads(&self) -> &[crate::solver::SolidLoad] {
            &self.sys.loads
        }
        fn loads_fixed(&self) -> &[i128] {
            &self.sys.loads_fixed
        }
        fn set_load_region(&mut self, region: Option<crate::solver::load_sums::LoadRegion>) {
            self.sys.load_region = region;
        }
        fn wall_crossings(&self) -> u64 {
            self.sys.wall_crossings
        }
        fn wall_crossings_by_solid(&self) -> &[u64] {
            &self.sys.crossings_by_solid
        }
        fn place_solids(&mut self, t: f64) {
            self.sys.place_solids(t)
        }
        fn moving_solids(&self) -> Option<&crate::solver::boundary::moving_solids::MovingSolids> {
            self.sys.moving.as_ref()
        }
        fn moving_solids_mut(
            &mut self,
        ) -> Option<&mut crate::solver::boundary::moving_solids::MovingSolids> {
            self.sys.moving.as_mut()
        }
    };
}
pub(super) use delegate_to_system;
