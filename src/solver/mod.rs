//! The SPH step, weakly compressible or implicit: one stepper per pressure solver over a shared
//! fluid system, with the step in the usual order: neighbours → density → pressure → forces →
//! time step → integrate.
//!
//! * [`wcsph::Wcsph`]: weakly compressible SPH (Monaghan 1992; Becker & Teschner 2007), the
//!   pressure explicitly from the density through the equation of state.
//! * [`dfsph::Dfsph`]: divergence-free SPH (Bender & Koschier 2015, 2017), the pressure from
//!   two implicit solves ([`pressure_solver::dfsph_bender2017`]).
//! * [`fluid_system::FluidSystem`]: what both step: the particles, the grid and the sort into
//!   cell order, the neighbour lists, the boundary samples, the loads, the position update
//!   and its stability check, the probes; [`forces`] is the force pass of both.
//!
//! ```text
//! compute():  sort particles by cell ─ density ρ_i = m Σ W (+ wall weight) ─ p_i = EOS(ρ_i)
//!             (DFSPH: the last solves' κ) ─ a_i = −m Σ (p_i/ρ_i² + p_j/ρ_j²) ∇W (or Müller's
//!             average; DFSPH: none) + viscosity + surface tension + g ─ boundary
//! advance(Δt): (DFSPH: the two solves) ─ integrate ─ particle shifting ─ reflection walls
//!             ─ stability check
//! ```
//!
//! Every per-particle sum is gathered by the particle itself over its neighbours in grid order,
//! so the result is bit-identical for any number of threads. The step allocates nothing once
//! the buffers have grown on the first step.

pub mod body_loads;
pub mod boundary;
pub mod density_diffusion;
pub mod dfsph;
pub mod eos;
pub mod fluid_system;
pub mod forces;
pub mod hydrostatic_start;
pub mod integrator;
pub mod load_sums;
pub mod motion;
pub mod pressure_force;
pub mod pressure_solver;
pub mod settling;
pub mod shifting;
pub mod surface_tension;
pub mod time_step;
pub mod viscosity;
pub mod wcsph;

use crate::geometry::Walls;
use crate::kernel::{KernelChoice, KernelSet};
use crate::math::{Real, Vec3};
use crate::particles::ParticleSet;
use boundary::friction::Friction;
use boundary::particles_akinci2012::BoundaryParticles;
use boundary::Boundary;
use density_diffusion::DensityDiffusion;
use eos::{Eos, EosCoeffs};
use integrator::Integrator;
use pressure_force::PressureForce;
use pressure_solver::{PressureSolver, SolverStats};
use shifting::Shifting;
use surface_tension::SurfaceTension;
use surface_tension::SurfaceTerm;
use time_step::StepLimits;
use viscosity::{Viscosity, ViscosityTerm};

/// Quantities of the rest of a case that the methods' derived defaults use, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodContext {
    /// Δx \[m\]
    pub spacing: f64,
    /// h \[m\]
    pub support: f64,
    /// |g| [m/s²]
    pub g: f64,
    /// Height of the tallest fluid block above the floor \[m\].
    pub fluid_height: f64,
    /// ν of the physical properties [m²/s].
    pub nu: f64,
    /// σ of the physical properties [N/m].
    pub sigma: f64,
}

/// The methods a run uses, each with its resolved parameters (what `system/sphDict` selects).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Methods {
    pub kernel: KernelChoice,
    pub eos: Eos,
    /// Summation or continuity density, with its diffusion term.
    pub density: DensityDiffusion,
    pub pressure_force: PressureForce,
    pub viscosity: Viscosity,
    pub surface_tension: SurfaceTension,
    /// How the solids act on the fluid.
    pub boundary: Boundary,
    /// Wall friction (boundary particles only).
    pub friction: Friction,
    pub integrator: Integrator,
    /// WCSPH (pressure from the equation of state) or an implicit solver (DFSPH).
    pub pressure_solver: PressureSolver,
    /// Particle shifting after the position update.
    pub shifting: Shifting,
    /// The settling stage before the start (a run's, not a step's: [`crate::app`]).
    pub settling: settling::Settling,
}

/// Particles per parallel work item.
pub const CHUNK: usize = 256;

/// Numbers per solid in the per-chunk load sums.
pub(crate) const LOAD_COMPONENTS: usize = 12;

/// The fluid's load on one solid (the domain walls or an obstacle) \[N\] and its moment about
/// the origin [N m], from the boundary particles' pressure and wall-friction terms.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolidLoad {
    /// Pressure force \[N\].
    pub pressure: [f64; 3],
    /// Viscous (wall friction) force \[N\].
    pub viscous: [f64; 3],
    /// Moment of the pressure force about the origin [N m].
    pub pressure_moment: [f64; 3],
    /// Moment of the viscous force about the origin [N m].
    pub viscous_moment: [f64; 3],
}

/// The loads of the integer sums `fixed` ([`load_sums`]): per solid, [`LOAD_COMPONENTS`]
/// numbers, the pressure force, the viscous force, the pressure moment and the viscous moment.
pub fn solid_loads(fixed: &[i128]) -> Vec<SolidLoad> {
    let f = load_sums::vector;
    fixed
        .chunks_exact(LOAD_COMPONENTS)
        .map(|v| SolidLoad {
            pressure: f(v, 0),
            viscous: f(v, 1),
            pressure_moment: f(v, 2),
            viscous_moment: f(v, 3),
        })
        .collect()
}

/// The cell size, as a fraction of the support radius, of the grids whose candidates are
/// tested one at a time (DFSPH's passes, [`CellGrid::for_each_neighbor`]). Half-size cells make
/// a query visit 25 rows of ≈5 cells (≈125 candidates at h = 2Δx) instead of 9 rows of 3 cells
/// (≈216): there the distance checks, not the kernel evaluations, dominate the neighbour loops.
pub(crate) const CELL_FRACTION: Real = 0.5;

/// The cell size, as a fraction of the support radius, of the grids whose candidates are
/// tested four at a time ([`CellGrid::gather_neighbors`]): WCSPH's fluid grid and boundary
/// samples' grid. There a row of cells costs about as much as two blocks of four
/// candidates (instruction counts, docs/performance.md 2026-12-22), so the classic 27-cell
/// query (9 rows of ≈24 candidates at h = 2Δx) beats half-size cells (25 rows of ≈5): −11 %
/// instructions per WCSPH step.
pub(crate) const SCAN_CELL_FRACTION: Real = 1.0;

/// The numerical set-up of a run, in working precision.
#[derive(Debug, Clone)]
pub struct Setup {
    pub kernel: KernelChoice,
    /// Δx \[m\]
    pub spacing: Real,
    /// Support radius h \[m\].
    pub h: Real,
    /// Particle mass \[kg\], calibrated so the seeding lattice has density ρ0.
    pub mass: Real,
    /// ρ0 [kg/m³]
    pub rho0: Real,
    /// Gravity [m/s²].
    pub g: Vec3,
    pub eos: EosCoeffs,
    /// Speed of sound c [m/s].
    pub sound_speed: Real,
    /// Summation or continuity density.
    pub density: DensityDiffusion,
    pub pressure_force: PressureForce,
    /// The viscosity with its coefficients from the set-up ([`ViscosityTerm::prepare`]).
    pub viscosity: Viscosity,
    /// The surface tension with its coefficients ([`SurfaceTerm::prepare`]).
    pub surface_tension: SurfaceTension,
    /// How the solids act on the fluid; the solids themselves are `walls`.
    pub boundary: Boundary,
    /// Kinematic viscosity of the no-slip wall force [m²/s]; 0 for slip walls.
    pub wall_nu: Real,
    pub integrator: Integrator,
    pub pressure_solver: PressureSolver,
    /// Particle shifting after the position update.
    pub shifting: Shifting,
    /// Solid surfaces.
    pub walls: Walls,
    /// Time-step limits.
    pub limits: StepLimits,
    /// Sum the loads on the solids every step (a `forces` function object asks for them).
    pub loads: bool,
    /// The obstacles in prescribed motion and the floating bodies (empty: every solid at rest).
    pub motions: Vec<motion::BodyMotion>,
}

impl Setup {
    /// The set-up of `methods` for spacing `dx` and support `h` \[m\], rest density `rho0`,
    /// gravity `g`, the solid `walls`, the Courant number `max_co` and the step cap `max_dt`.
    #[allow(
        clippy::too_many_arguments,
        reason = "the case's numbers the set-up combines, each a different quantity from a different file"
    )]
    pub fn new(
        methods: &Methods,
        dx: f64,
        h: f64,
        rho0: f64,
        g: Vec3,
        walls: Walls,
        max_co: f64,
        max_dt: f64,
    ) -> Self {
        let mass = crate::with_kernel!(methods.kernel, K => crate::kernel::lattice_mass(&K::new(h as Real), dx as Real, rho0 as Real));
        let implicit = methods.pressure_solver.implicit();
        let c = methods.eos.sound_speed();
        // the viscous method's step limit
        let nu = methods.viscosity.step_nu();
        let mut viscosity = methods.viscosity;
        viscosity.prepare(&viscosity::TermSetup {
            h: h as Real,
            rho0: rho0 as Real,
            sound_speed: c as Real,
        });
        let mut surface_tension = methods.surface_tension;
        surface_tension.prepare();
        let wall_stiffness = match methods.boundary {
            Boundary::Penalty { stiffness, .. } => stiffness,
            _ => 0.0,
        };
        let wall_nu = match (methods.boundary, methods.friction) {
            (Boundary::Particles { .. }, Friction::NoSlip { nu }) => nu,
            _ => 0.0,
        };
        Self {
            kernel: methods.kernel,
            spacing: dx as Real,
            h: h as Real,
            mass,
            rho0: rho0 as Real,
            g,
            eos: EosCoeffs::new(&methods.eos, rho0),
            sound_speed: c as Real,
            // the implicit solvers use summation density
            density: if implicit {
                DensityDiffusion::None
            } else {
                methods.density
            },
            pressure_force: methods.pressure_force,
            viscosity,
            surface_tension,
            boundary: methods.boundary,
            wall_nu: wall_nu as Real,
            integrator: methods.integrator,
            pressure_solver: methods.pressure_solver,
            shifting: methods.shifting,
            walls,
            limits: StepLimits {
                max_co,
                spacing: dx,
                support: h,
                // an implicit solver's step follows the flow speed, not the sound speed
                sound_speed: if implicit { 0.0 } else { c },
                nu: nu.max(wall_nu),
                wall_stiffness,
                max_dt,
            },
            loads: false,
            motions: Vec::new(),
        }
    }
}

/// A run that became unstable.
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    /// A particle's state is not finite or it left the domain.
    #[error("unstable at step {step}, t = {time:.6e} s: particle {id} {what} (position ({:.4} {:.4} {:.4}) m, velocity ({:.3} {:.3} {:.3}) m/s); reduce deltaT or maxCo, or stiffen the boundary", x[0], x[1], x[2], v[0], v[1], v[2])]
    Unstable {
        /// Step index.
        step: u64,
        /// Simulated time \[s\].
        time: f64,
        /// Particle id.
        id: u32,
        /// What went wrong.
        what: &'static str,
        /// Its position.
        x: [Real; 3],
        /// Its velocity.
        v: [Real; 3],
    },
}

/// What an implicit solve needs beyond its own particles when they are a subdomain's window
/// ([`crate::parallel`]): which particles it owns, sums and maxima over all ranks, and the
/// halo's velocities from their owners after every sweep. [`Whole`] is the system that holds
/// every particle.
pub trait Halo {
    /// Which of the particles count (are owned here); `None`: all.
    fn owned(&self) -> Option<&[bool]>;
    /// The error sums ([`fixed_point`]), the largest error and the counted particles, over all
    /// ranks.
    fn reduce(&self, sum: u128, worst: f64, count: u64) -> (u128, f64, u64);
    /// Sets the halo particles' velocities to their owners' values.
    fn sync_velocities(&self, v: &mut [Vec3]);
    /// Adds the exact integer sums `v` ([`load_sums`]) element-wise over all ranks: the loads
    /// on the floating bodies from every rank's own particles.
    fn sum_loads(&self, v: &mut [i128]);
}

/// The [`Halo`] of a system that holds every particle: nothing to exchange.
#[derive(Debug, Clone, Copy, Default)]
pub struct Whole;

impl Halo for Whole {
    fn owned(&self) -> Option<&[bool]> {
        None
    }
    fn reduce(&self, sum: u128, worst: f64, count: u64) -> (u128, f64, u64) {
        (sum, worst, count)
    }
    fn sync_velocities(&self, _: &mut [Vec3]) {}
    fn sum_loads(&self, _: &mut [i128]) {}
}

/// The scale of [`fixed_point`]: 2⁶⁴ units per unit.
pub const FIXED_POINT_SCALE: f64 = 18_446_744_073_709_551_616.0;

/// A non-negative error as an integer of 2⁻⁶⁴ units (what lies below is dropped; from 2⁶⁴ on,
/// and for a NaN, it is `u128::MAX`, so a sum holding one never looks converged). Sums of these,
/// saturating ([`fixed_sum`]), are exact, so they do not depend on the order of the terms: the
/// same on any number of threads or ranks.
#[inline]
pub fn fixed_point(e: Real) -> u128 {
    if e.is_nan() {
        u128::MAX
    } else {
        (e.max(0.0) as f64 * FIXED_POINT_SCALE) as u128
    }
}

/// The sum of two [`fixed_point`] values, saturating at `u128::MAX`.
#[inline]
pub fn fixed_sum(a: u128, b: u128) -> u128 {
    a.saturating_add(b)
}

/// One SPH system, stepped by the time loop. The kernel is a type parameter of the
/// implementation; this trait object is called a few times per step only.
pub trait Stepper: Send {
    /// The particle state (cell-sorted order).
    fn particles(&self) -> &ParticleSet;
    /// The particle state to replace: a subdomain's window after an exchange
    /// ([`crate::parallel`]); the next [`Stepper::compute`] sorts it.
    fn particles_mut(&mut self) -> &mut ParticleSet;
    /// Keeps only the boundary samples inside `lo`–`hi` (a subdomain's reach), sampled again
    /// from the solids so that a box that moved gets its new samples; the same lattice and
    /// order as the whole set. Solids at rest only.
    fn restrict_boundary(&mut self, lo: Vec3, hi: Vec3) -> Result<(), crate::memory::AllocError>;
    /// Sorts, computes density, pressure and accelerations for the current state.
    fn compute(&mut self);
    /// Accelerations from the last [`Stepper::compute`].
    fn accelerations(&self) -> &[Vec3];
    /// Largest speed [m/s] and acceleration [m/s²] after [`Stepper::compute`].
    fn extremes(&self) -> (f64, f64);
    /// The largest speed of a moving boundary sample [m/s] (0 with every solid at rest): part
    /// of [`Stepper::extremes`]' speed.
    fn solid_speed(&self) -> f64;
    /// Integrates by `dt` to the time `time` (the moving solids are placed there first) and
    /// checks stability.
    fn advance(&mut self, dt: f64, step: u64, time: f64) -> Result<(), SolverError> {
        self.advance_with(dt, step, time, &Whole)
    }
    /// [`Stepper::advance`] of a subdomain's window: the implicit solves exchange the halo's
    /// velocities and reduce their errors through `halo`.
    fn advance_with(
        &mut self,
        dt: f64,
        step: u64,
        time: f64,
        halo: &dyn Halo,
    ) -> Result<(), SolverError>;
    /// Shepard-interpolated `(p, U, rho)` at `x` from the last computed state, the pressure
    /// with the hydrostatic correction of Adami et al. (2012, eq. 27); `None` in air.
    fn sample(&self, x: &Vec3) -> Option<(Real, Vec3, Real)>;
    /// The fluid fraction at `x`: the Shepard sum Σ_j V_j W(x − x_j) over the open (not wall)
    /// part of the support, clamped to [0, 1]; 1 inside the fluid, ½ at a flat free surface.
    /// `None` inside a solid (less than 5 % of the support open).
    fn fraction(&self, x: &Vec3) -> Option<Real>;
    /// The set-up.
    fn setup(&self) -> &Setup;
    /// Bytes held by particle arrays, accelerations and the grid.
    fn memory_bytes(&self) -> usize;
    /// The boundary particles, when the boundary method has them.
    fn boundary(&self) -> Option<&BoundaryParticles>;
    /// The loads on the solids from the last [`Stepper::compute`] (empty unless
    /// [`Setup::loads`] and boundary particles): index 0 the domain walls, `k + 1` obstacle `k`.
    fn loads(&self) -> &[SolidLoad];
    /// The same as exact integer sums ([`load_sums`], [`LOAD_COMPONENTS`] per solid), to be
    /// added over the ranks of a decomposed run.
    fn loads_fixed(&self) -> &[i128];
    /// Counts the loads of the particles in `region` only (`None`: all): a decomposed run's
    /// rank counts those it owns.
    fn set_load_region(&mut self, region: Option<load_sums::LoadRegion>);
    /// How many times a particle had crossed a solid's surface and was put back (boundary
    /// particles only; a resolved flow has none).
    fn wall_crossings(&self) -> u64;
    /// [`Stepper::wall_crossings`] by solid: 0 the domain walls, `k + 1` obstacle `k`.
    fn wall_crossings_by_solid(&self) -> &[u64];
    /// Iterations and errors of the implicit pressure solver (`None` for WCSPH).
    fn solver_stats(&self) -> Option<SolverStats>;
    /// Places the solids in prescribed motion at `t`, the floating bodies where their states
    /// have them (before the first [`Stepper::compute`] of a run; [`Stepper::advance`] moves
    /// them to its end time itself).
    fn place_solids(&mut self, t: f64);
    /// The solids in prescribed motion and the floating bodies (`None`: every solid at rest).
    fn moving_solids(&self) -> Option<&boundary::moving_solids::MovingSolids>;
    /// The same, to set the floating bodies' states (a restart; then [`Stepper::place_solids`]).
    fn moving_solids_mut(&mut self) -> Option<&mut boundary::moving_solids::MovingSolids>;
}

/// Builds the stepper for the case's pressure solver and kernel (dispatched once here).
/// Panics when the memory runs out; the binaries use [`try_new_stepper`].
pub fn new_stepper(setup: Setup, particles: ParticleSet) -> Box<dyn Stepper> {
    try_new_stepper(setup, particles).unwrap_or_else(|e| panic!("{e}"))
}

/// [`new_stepper`], with the per-particle buffers reserved fallibly: a case too big for the
/// memory is an error naming the buffer, its bytes and the particle count.
pub fn try_new_stepper(
    setup: Setup,
    particles: ParticleSet,
) -> Result<Box<dyn Stepper>, crate::memory::AllocError> {
    Ok(if setup.pressure_solver.implicit() {
        crate::with_kernel!(setup.kernel, K => Box::new(dfsph::Dfsph::<K>::new(setup, particles)?))
    } else {
        crate::with_kernel!(setup.kernel, K => Box::new(wcsph::Wcsph::<K>::new(setup, particles)?))
    })
}
