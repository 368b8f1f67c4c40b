//! The DFSPH stepper ([`dfsph_bender2017`]): the pressure from the two implicit solves.
//!
//! ```text
//! compute():  sort ─ summation density, DFSPH factors α_i and cached pair factors, neighbour
//!             lists ─ p_i = ρ_i (κ_i + κ^v_i) of the last solves ─ non-pressure forces (the
//!             pressure's wall terms enter the loads only)
//! advance(Δt): divergence-free solve ─ v += Δt a ─ constant-density solve ─ floating
//!             bodies (their pressure load from the solves: body_loads.rs) ─ solids placed ─
//!             x += Δt v (symplectic Euler) ─ shifting ─ reflection ─ stability check
//! ```

use super::fluid_system::{delegate_to_system, FluidSystem};
use super::pressure_solver::{self, dfsph_bender2017, hold_off_walls, PressureSolver, SolverStats};
use super::{Halo, Setup, SolverError, Stepper, CELL_FRACTION, CHUNK};
use crate::kernel::KernelSet;
use crate::math::Real;
use crate::memory::AllocError;
use crate::particles::ParticleSet;
use rayon::prelude::*;

/// DFSPH over a [`FluidSystem`], with the solver's own buffers and statistics.
pub struct Dfsph<K: KernelSet> {
    sys: FluidSystem<K>,
    /// The solver's tolerances and options.
    cfg: dfsph_bender2017::Dfsph,
    /// Buffers of the implicit pressure solver (factors, cached pair factors).
    work: dfsph_bender2017::Work,
    /// What the implicit pressure solver did.
    stats: SolverStats,
    /// The moving walls' part of every particle's divergence (empty: walls at rest).
    vb_div: Vec<Real>,
    /// [`hold_off_walls::threshold`] (0: `holdOffWalls` off, or no boundary particles).
    rho_b_rest: Real,
}

impl<K: KernelSet> Dfsph<K> {
    /// A system over `particles`, with the κ warm start of a fresh start (κ = p/ρ of the
    /// initial, hydrostatic, pressure) unless the particles carry one; the one-pair-at-a-time
    /// loops want half-size grid cells.
    /// Fails when a per-particle buffer cannot be allocated.
    pub fn new(setup: Setup, mut particles: ParticleSet) -> Result<Self, AllocError> {
        let PressureSolver::Dfsph(cfg) = setup.pressure_solver else {
            panic!("the DFSPH stepper needs pressureSolver dfsph");
        };
        let n = particles.len();
        particles.try_reserve(n, true)?;
        particles.fill_missing_stiffness();
        let sys = FluidSystem::new(setup, particles, CELL_FRACTION, false)?;
        let mut work = dfsph_bender2017::Work::default();
        work.try_reserve(n, CHUNK, sys.expected_neighbours())?;
        let st = &sys.setup;
        let rho_b_rest = if cfg.hold_off_walls && sys.bnd.is_some() {
            hold_off_walls::threshold(&sys.k, st.mass, st.spacing)
        } else {
            0.0
        };
        Ok(Self {
            sys,
            cfg,
            work,
            stats: SolverStats::default(),
            vb_div: Vec::new(),
            rho_b_rest,
        })
    }

    /// Summation density, DFSPH factors and lists; the pressure `p = κ ρ` of the last solve.
    fn density_and_factors(&mut self) {
        let st = &self.sys.setup;
        dfsph_bender2017::density_and_factors(
            &self.sys.k,
            &self.sys.grid,
            self.sys.bnd.as_ref(),
            st.mass,
            st.rho0,
            &self.sys.ps.x,
            &mut self.sys.ps.rho,
            &mut self.work,
            &mut self.sys.nl,
            &mut self.sys.bl,
            (
                st.g,
                self.sys
                    .moving
                    .as_ref()
                    .map_or(&[][..], |m| m.accel.as_slice()),
            ),
        );
        let n = self.sys.ps.len();
        self.sys.p_over_rho2.resize(n, 0.0);
        // the pressure of the last step's two solves together: the impulse they applied over Δt
        let (kappa, kappa_v, rho) = (&self.sys.ps.kappa, &self.sys.ps.kappa_v, &self.sys.ps.rho);
        self.sys
            .ps
            .p
            .par_iter_mut()
            .zip(self.sys.p_over_rho2.par_iter_mut())
            .enumerate()
            .for_each(|(i, (p, pr2))| {
                let k = kappa[i] + kappa_v[i];
                *p = k * rho[i];
                *pr2 = k / rho[i];
            });
    }

    /// The implicit solves of a step: divergence-free on the current velocities, then the
    /// non-pressure accelerations, then constant density on the predicted velocities.
    fn implicit_velocities(&mut self, cfg: &dfsph_bender2017::Dfsph, dt: Real, halo: &dyn Halo) {
        if let (Some(b), true) = (self.sys.bnd.as_ref(), self.sys.moving.is_some()) {
            let arrays = (
                self.sys.ps.x.as_slice(),
                b.x.as_slice(),
                self.sys.solid_v.as_slice(),
            );
            dfsph_bender2017::wall_divergence(&self.work, &self.sys.bl, arrays, &mut self.vb_div);
        }
        let sys = dfsph_bender2017::System {
            nl: &self.sys.nl,
            bl: &self.sys.bl,
            x: &self.sys.ps.x,
            xb: self.sys.bnd.as_ref().map_or(&[], |b| b.x.as_slice()),
            rho: &self.sys.ps.rho,
            rho0: self.sys.setup.rho0,
            vb_div: &self.vb_div,
            rho_b_rest: self.rho_b_rest,
            halo,
        };
        let div = if cfg.divergence {
            sys.solve_divergence(
                cfg,
                dt,
                &mut self.work,
                &mut self.sys.ps.v,
                &mut self.sys.ps.kappa_v,
            )
        } else {
            pressure_solver::Solve::default()
        };
        self.sys
            .ps
            .v
            .par_iter_mut()
            .zip(self.sys.acc.par_iter())
            .for_each(|(v, a)| *v += a * dt);
        // a halo particle's acceleration is its owner's only near the subdomain
        halo.sync_velocities(&mut self.sys.ps.v);
        let dens = sys.solve_density(
            cfg,
            dt,
            &mut self.work,
            &mut self.sys.ps.v,
            (
                &mut self.sys.ps.kappa,
                &mut self.sys.ps.kappa_prev,
                !cfg.divergence,
            ),
        );
        pressure_solver::record(&mut self.stats, cfg, dt, dens, div);
    }
}

impl<K: KernelSet> Stepper for Dfsph<K> {
    delegate_to_system!();

    fn compute(&mut self) {
        self.sys.sort();
        // (no wall-pressure extrapolation: the solves carry the wall pressure)
        self.density_and_factors();
        self.sys.forces(Some(&self.work));
        self.sys.reduce_loads();
    }

    fn advance_with(
        &mut self,
        dt: f64,
        step: u64,
        time: f64,
        halo: &dyn Halo,
    ) -> Result<(), SolverError> {
        let (dt64, dt) = (dt, dt as Real);
        let cfg = self.cfg;
        self.implicit_velocities(&cfg, dt, halo);
        if self.sys.moving.as_ref().is_some_and(|m| m.has_floating()) {
            // the solves' pressure on the floating bodies, then their step
            self.sys.implicit_wall_loads(&self.work.wall.kappa_b);
            self.sys.advance_bodies((dt64, time), true, halo);
        }
        // the walls at the new time, then the particles (their backstop against them)
        self.sys.place_solids(time);
        // the solver has set v^{n+1}; symplectic Euler
        self.sys
            .move_particles(dt, true, (step, time), halo.owned())
    }

    fn memory_bytes(&self) -> usize {
        self.sys.memory_bytes() + self.work.memory_bytes() + self.vb_div.capacity() * 4
    }

    fn solver_stats(&self) -> Option<SolverStats> {
        Some(self.stats)
    }
}
