//! δ-SPH density diffusion of Molteni & Colagrossi (2009), "A simple procedure to improve the
//! pressure evaluation in hydrodynamic context using the SPH", Comput. Phys. Commun. 180,
//! 861–872: the continuity equation gains `D_i = 2 δ ℓ c Σ_j (ρ_j − ρ_i)
//! (x_ji·∇_i W_ij)/|x_ij|² V_j`. Simple and cheap, but in a resting column it diffuses the
//! hydrostatic density gradient itself, so the pressure near the floor is biased low over time;
//! [`super::fourtakas2019`] removes that.

use crate::math::{Lanes, Real};
use crate::registry::{param, Default::*, Entry, Method, Range};

/// Registry entry `molteni2009`.
pub(super) const ENTRY: Entry<super::DensityDiffusion, crate::solver::MethodContext> = Entry {
    method: Method {
        name: "molteni2009",
        summary: "continuity density with δ-SPH diffusion 2δℓc Σ (ρ_j − ρ_i) x_ji·∇W/|x|² V_j",
        citation: "Molteni & Colagrossi 2009",
        params: &[param(
            "delta",
            "-",
            Value(0.1),
            Range::Closed(0.0, 1.0),
            "diffusion coefficient δ",
        )],
    },
    build: |p, _| {
        Ok(super::DensityDiffusion::Molteni2009 {
            delta: p.get_or("delta", 0.1),
        })
    },
};

/// `(ρ_j − ρ_i)`: the pair's density difference the term diffuses.
#[inline(always)]
pub fn psi(rho_i: Real, rho_j: Real) -> Real {
    rho_j - rho_i
}

/// [`psi`] of four pairs at once.
#[inline(always)]
pub fn psi_lanes(rho_i: Real, rho_j: Lanes) -> Lanes {
    rho_j - Lanes::splat(rho_i)
}
