//! Viscosity of Müller, Charypar & Gross (2003), eq. 14, the symmetrised Laplacian form
//! `f_i = μ Σ_j m_j (v_j − v_i)/ρ_j ∇²W(r_i − r_j, h)`, acceleration `a_i = f_i/ρ_i`, with the
//! viscosity kernel's Laplacian (eq. 22) for the Müller set and Brookshaw's `−2W'/r` otherwise.

use crate::math::{Real, Vec3};
use crate::registry::{param, Default::*, Entry, Method, Range};

/// Registry entry `muller2003`.
pub(super) const ENTRY: Entry<super::Viscosity, crate::solver::MethodContext> = Entry {
    method: Method {
        name: "muller2003",
        summary: "μ Σ m_j (v_j − v_i)/ρ_j ∇²W, μ = ρ ν from physicalProperties",
        citation: "Müller, Charypar & Gross 2003, eq. 14",
        params: &[param(
            "nu",
            "m^2/s",
            Derived("nu of constant/physicalProperties"),
            Range::NonNegative,
            "kinematic viscosity override",
        )],
    },
    build: |p, c| {
        Ok(super::Viscosity::Muller2003 {
            nu: p.get_or("nu", c.nu),
        })
    },
};

/// `(v_j − v_i)/ρ_j ∇²W`; the caller multiplies the sum by `μ m / ρ_i`.
#[inline(always)]
pub fn pair(v_i: &Vec3, v_j: &Vec3, rho_j: Real, lap_w: Real) -> Vec3 {
    (v_j - v_i) * (lap_w / rho_j)
}
