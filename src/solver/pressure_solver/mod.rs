//! How the pressure is found: the `pressureSolver` family of `system/sphDict`.
//!
//! * `wcsph` (the default): weakly compressible SPH. The pressure follows explicitly from the
//!   density through the `equationOfState`, `p_i = EOS(ρ_i)` (Monaghan 1994; Becker & Teschner
//!   2007), and enters the `pressureForce`. The step is limited by the speed of sound.
//! * `dfsph` ([`dfsph_bender2017`]): divergence-free SPH, an implicit solver that iterates the
//!   pressure until the density error and the velocity divergence are below tolerances. The
//!   step is limited by the flow speed only, about 10× longer than WCSPH's at the same spacing.
//!   It uses summation density; `equationOfState`, `densityDiffusion` and `pressureForce` are
//!   WCSPH's and are not used (the equation of state's speed of sound still scales the
//!   `artificial` viscosity).

pub mod dfsph_bender2017;
pub mod hold_off_walls;
pub mod pair_codec;
pub mod wall_pressure_band2018;

use super::MethodContext;
use crate::math::Real;
use crate::registry::{Entry, Family, Method};
pub use dfsph_bender2017::Dfsph;

/// The `pressureSolver` family: one line per method.
pub static FAMILY: Family<PressureSolver, MethodContext> = Family {
    key: "pressureSolver",
    default: "wcsph",
    entries: &[WCSPH, dfsph_bender2017::ENTRY],
};

const WCSPH: Entry<PressureSolver, MethodContext> = Entry {
    method: Method {
        name: "wcsph",
        summary: "weakly compressible: p = EOS(ρ) explicitly, acoustic CFL step",
        citation: "Monaghan 1994; Becker & Teschner 2007",
        params: &[],
    },
    build: |_, _| Ok(PressureSolver::Wcsph),
};

/// Pressure solver, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PressureSolver {
    /// Explicit pressure from the equation of state.
    Wcsph,
    /// Divergence-free SPH with its tolerances.
    Dfsph(Dfsph),
}

impl PressureSolver {
    /// `true` for the implicit solvers (their step is not limited by a speed of sound).
    pub fn implicit(&self) -> bool {
        !matches!(self, PressureSolver::Wcsph)
    }
}

/// What the implicit solver did over a run: totals since the start (or restart) of the run,
/// and the last step's final errors.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolverStats {
    /// Steps solved.
    pub steps: u64,
    /// Iterations of the constant-density solver, summed over the steps.
    pub iterations: u64,
    /// Iterations of the divergence-free solver, summed over the steps.
    pub iterations_v: u64,
    /// Average density error of the last step, a fraction of ρ0.
    pub density_error: f64,
    /// Average `Δt Dρ/Dt` of the last step, a fraction of ρ0.
    pub divergence_error: f64,
    /// The last step's density errors, fractions of ρ0: the worst particle's, the 99.9th and
    /// the 99th percentiles.
    pub density_error_percentiles: [f64; 3],
    /// The largest of each of `density_error_percentiles` over the run's steps.
    pub density_error_percentiles_max: [f64; 3],
    /// Steps whose constant-density solve stopped at `maxIterations` above a tolerance.
    pub unconverged: u64,
}

/// What a solve did: its iterations, the final average and largest error (fractions of ρ0),
/// and, for the constant-density solve, the 99.9th and 99th percentiles of the particles'
/// density errors.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Solve {
    /// Iterations.
    pub iterations: u32,
    /// Average error.
    pub mean: f64,
    /// Largest error of any particle.
    pub worst: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// 99th percentile.
    pub p99: f64,
}

/// Records one step's DFSPH solves (of step `dt`) in the run's statistics.
pub fn record(stats: &mut SolverStats, cfg: &Dfsph, dt: Real, density: Solve, divergence: Solve) {
    stats.steps += 1;
    stats.iterations += density.iterations as u64;
    stats.iterations_v += divergence.iterations as u64;
    stats.density_error = density.mean;
    stats.divergence_error = divergence.mean;
    stats.density_error_percentiles = [density.worst, density.p999, density.p99];
    for (m, v) in stats
        .density_error_percentiles_max
        .iter_mut()
        .zip(stats.density_error_percentiles)
    {
        *m = m.max(v);
    }
    if density.mean > cfg.density_tolerance(dt) || density.worst > cfg.max_error_worst {
        stats.unconverged += 1;
    }
}
