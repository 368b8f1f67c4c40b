//! Density diffusion of Fourtakas, Domínguez, Vacondio & Rogers (2019), "Local uniform
//! stencil (LUST) boundary condition for arbitrary 3-D boundaries in parallel smoothed particle
//! hydrodynamics (SPH) models", Computers & Fluids 190, 346–361: the δ-SPH term of Molteni &
//! Colagrossi (2009) acts on the *dynamic* density only, `ψ_ij = (ρ_j − ρ_i) − ρ^H_ji`, where
//! `ρ^H_ji = ρ_j^H − ρ_i^H` is the hydrostatic density difference between the two particles'
//! heights. Here it is linearised in the height difference, `ρ^H_ji = ρ0 g·x_ji / c²` (the
//! exact Tait form `ρ0((1 + ρ0 g·x_ji/B)^(1/γ) − 1)` differs by `O((g d/c²)²)`, < 10⁻⁴ of
//! ρ0 for the default speed of sound). A resting column then keeps its hydrostatic density.

use crate::math::{Lanes, Real, Vec3};
use crate::registry::{param, Default::*, Entry, Method, Range};

/// Registry entry `fourtakas2019`.
pub(super) const ENTRY: Entry<super::DensityDiffusion, crate::solver::MethodContext> = Entry {
    method: Method {
        name: "fourtakas2019",
        summary: "continuity density with δ-SPH diffusion of the dynamic density only (hydrostatic part removed)",
        citation: "Fourtakas, Domínguez, Vacondio & Rogers 2019; Molteni & Colagrossi 2009",
        params: &[param("delta", "-", Value(0.1), Range::Closed(0.0, 1.0), "diffusion coefficient δ")],
    },
    build: |p, _| Ok(super::DensityDiffusion::Fourtakas2019 { delta: p.get_or("delta", 0.1) }),
};

/// `(ρ_j − ρ_i) − ρ0 g·x_ji/c²` with `x_ij = x_i − x_j` and `rho0_over_c2 = ρ0/c²`.
#[inline(always)]
pub fn psi(rho_i: Real, rho_j: Real, g: &Vec3, x_ij: &Vec3, rho0_over_c2: Real) -> Real {
    (rho_j - rho_i) + rho0_over_c2 * g.dot(x_ij)
}

/// [`psi`] of four pairs at once (`x_ij` by component), lane for lane the same value.
#[inline(always)]
pub fn psi_lanes(
    rho_i: Real,
    rho_j: Lanes,
    g: &Vec3,
    x_ij: [Lanes; 3],
    rho0_over_c2: Real,
) -> Lanes {
    let g_x =
        Lanes::splat(g.x) * x_ij[0] + Lanes::splat(g.y) * x_ij[1] + Lanes::splat(g.z) * x_ij[2];
    (rho_j - Lanes::splat(rho_i)) + Lanes::splat(rho0_over_c2) * g_x
}
