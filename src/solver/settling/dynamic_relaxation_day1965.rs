//! Dynamic relaxation of A. S. Day (1965), "An introduction to dynamic relaxation", The
//! Engineer 219, 218–221: the static equilibrium of a system is found by integrating its own
//! equations of motion in pseudo-time with a viscous damping term, `dv/dt = a(x, v) − v/τ`,
//! until the motion has died out. Used here to settle freshly seeded water into the gaps the
//! lattice leaves at solids off it, the role particle packing plays in SPH set-ups
//! (Colagrossi, Bouscasse, Antuono & Marrone 2012, "Particle packing algorithm for SPH
//! schemes", Comput. Phys. Commun. 183, 1641–1653, sec. 1: a lattice that does not fit the
//! boundary releases spurious motion at the start).
//!
//! Each pseudo-step is one step of the run's own solver (its step size, its pressure, gravity
//! and viscosity, the backstop), after which every velocity is multiplied by `exp(−Δt/τ)`, the
//! exact decay of the damping term over the step, so the damping per unit of pseudo-time does
//! not depend on the step size (the split from the solver's step does). A particle falling
//! freely into a gap moves at most at the terminal speed `|g| τ`. The stage takes whole steps
//! until `duration` is reached (a last step cut short to land on it would leave DFSPH the
//! stiffness of a tiny step, κ ∝ 1/Δt², as its warm start: the resting column's probes read
//! 40 ρ|g|d at the start). Then the velocities are set to zero, and with them DFSPH's divergence stiffness κ^v (water at rest
//! has no divergence to correct); the settled positions and the rest of the solver's state
//! (the density of WCSPH's continuity equation, DFSPH's stiffness κ) are the state at
//! `startTime`.
//!
//! **Defaults** (measured on the submerged sphere of `tests/walls_geometry.rs`, Δx = 1 cm,
//! docs/methods.md): `τ = 0.3 sqrt(Δx/|g|)` (9.6 ms at 1 cm; the terminal speed 0.3
//! sqrt(|g|Δx), 0.09 m/s, against the 0.29–0.36 m/s at which undamped particles reached the
//! sphere) and `duration = 40 τ` (0.38 s at 1 cm). After 10 τ, about the time the terminal
//! speed takes to cross a gap of one spacing, the largest speed at the stage's end was 0.10
//! m/s under DFSPH (WCSPH 0.054) and the water released from it reached 0.24 m/s (0.14) over
//! the first 0.1 s; after 40 τ, 0.015 m/s (0.019) and 0.061 m/s (0.066), against 0.70 m/s
//! (0.63) from the seeding.
//!
//! Water at rest among solids at rest only: the case is refused when a fluid block starts
//! moving or a solid has a `motion` (the stage holds time at `startTime`). Water that is not in
//! equilibrium (a dam-break column) is not refused, but it flows during the stage: its column
//! slumps at up to `|g| τ`.

use super::Settling;
use crate::registry::{param, Default::*, Entry, Method, ParamError, Range};
use crate::solver::MethodContext;

/// Registry entry `dynamicRelaxation`.
pub(super) const ENTRY: Entry<Settling, MethodContext> = Entry {
    method: Method {
        name: "dynamicRelaxation",
        summary: "the run's own steps in pseudo-time before the start with the velocities damped by exp(−Δt/τ); the settled state, at rest, is the start",
        citation: "Day 1965 (dynamic relaxation); Colagrossi et al. 2012, sec. 1 (why)",
        params: &[
            param("dampingTime", "s", Derived("0.3 sqrt(particleSpacing/|g|): a terminal speed |g|τ of 0.3 sqrt(|g|Δx)"), Range::Positive, "the damping's time scale τ: every velocity decays by exp(−Δt/τ) per pseudo-step"),
            param("duration", "s", Derived("40 dampingTime"), Range::Positive, "pseudo-time the water settles for before startTime (whole steps: the stage ends with the first step at or past it)"),
        ],
    },
    build: |p, ctx| {
        let tau = match p.get("dampingTime") {
            Some(t) => t,
            None if ctx.g > 0.0 => 0.3 * (ctx.spacing / ctx.g).sqrt(),
            None => {
                return Err(ParamError {
                    key: "dampingTime",
                    message: "without gravity there is no default damping time: give dampingTime [s]".into(),
                })
            }
        };
        Ok(Settling::DynamicRelaxation(DynamicRelaxation {
            damping_time: tau,
            duration: p.get_or("duration", 40.0 * tau),
        }))
    },
};

/// The parameters of `dynamicRelaxation`, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicRelaxation {
    /// τ \[s\].
    pub damping_time: f64,
    /// Pseudo-time of the stage \[s\].
    pub duration: f64,
}

impl DynamicRelaxation {
    /// The factor on every velocity after a pseudo-step `dt` \[s\]: `exp(−dt/τ)`.
    pub fn damping(&self, dt: f64) -> f64 {
        (-dt / self.damping_time).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_composes_over_any_split_of_the_time() {
        // the exact decay: two half steps damp as one whole step
        let r = DynamicRelaxation {
            damping_time: 0.01,
            duration: 0.1,
        };
        let (one, halves) = (r.damping(0.004), r.damping(0.002) * r.damping(0.002));
        println!("exp(-0.4) = {one}, two halves {halves}");
        assert!((one - halves).abs() < 1e-15);
        assert!((one - (-0.4f64).exp()).abs() < 1e-15);
    }
}
