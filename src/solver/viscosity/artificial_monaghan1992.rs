//! Artificial viscosity of Monaghan (1992), "Smoothed particle hydrodynamics", ARA&A 30,
//! eq. 4.1 (linear term), in the form used by Becker & Teschner (2007), eq. 11:
//! `Π_ij = −ν min(v_ij·x_ij, 0)/(|x_ij|² + ε ℓ²)`, `ν = 2 α ℓ c/(ρ_i + ρ_j)`, ε = 0.01,
//! acceleration `a_i = −Σ_j m_j Π_ij ∇W_ij`. ℓ is the smoothing length (h/2 here).
//! It damps approaching pairs only, which stabilises weakly compressible SPH.

use crate::math::{Lanes, Real, Vec3};
use crate::registry::{param, Default::*, Entry, Method, Range};

/// Registry entry `artificial`.
pub(super) const ENTRY: Entry<super::Viscosity, crate::solver::MethodContext> = Entry {
    method: Method {
        name: "artificial",
        summary: "Monaghan's artificial viscosity Π_ij on approaching pairs, for WCSPH stability",
        citation: "Monaghan 1992 eq. 4.1; Becker & Teschner 2007 eq. 11",
        params: &[param(
            "alpha",
            "-",
            Value(0.05),
            Range::NonNegative,
            "viscosity coefficient α (ν_eff ≈ α h c / 8)",
        )],
    },
    build: |p, _| {
        Ok(super::Viscosity::Artificial {
            alpha: p.get_or("alpha", 0.05),
        })
    },
};

/// The pair weight `min(v_ij·x_ij, 0)/((ρ_i + ρ_j)(|x_ij|² + ε ℓ²))`; the caller adds
/// `weight · ∇W` and multiplies the sum by `2 α ℓ c m`, which gives `a_i = −Σ m Π_ij ∇W`.
#[inline(always)]
pub fn pair_weight(v_ij: &Vec3, x_ij: &Vec3, r2: Real, rho_sum: Real, eps_l2: Real) -> Real {
    // branch-free: approaching and receding pairs come in about equal numbers, so a branch
    // on the sign mispredicts about every other pair of the force loop
    v_ij.dot(x_ij).min(0.0) / (rho_sum * (r2 + eps_l2))
}

/// [`pair_weight`] of four pairs at once, from `v_ij·x_ij` (lane for lane the same value).
#[inline(always)]
pub fn pair_weight_lanes(v_dot_x: Lanes, r2: Lanes, rho_sum: Lanes, eps_l2: Real) -> Lanes {
    v_dot_x.fast_min(Lanes::ZERO) / (rho_sum * (r2 + Lanes::splat(eps_l2)))
}
