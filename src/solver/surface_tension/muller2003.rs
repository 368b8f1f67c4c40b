//! Colour-field surface tension of Müller, Charypar & Gross (2003), eqs. 15-19: the smoothed
//! colour field `c_S = Σ m_j/ρ_j W`, its gradient `n = ∇c_S` (eq. 17) and Laplacian,
//! curvature `κ = −∇²c_S/|n|` (eq. 18), force `f = −σ ∇²c_S n/|n|` (eq. 19) applied where
//! `|n|` exceeds a threshold. Not momentum conserving (Becker & Teschner 2007 §3.3 criticise it).

use crate::math::{Real, Vec3};
use crate::registry::{param, Default::*, Entry, Method, Range};

/// Registry entry `muller2003`.
pub(super) const ENTRY: Entry<super::SurfaceTension, crate::solver::MethodContext> = Entry {
    method: Method {
        name: "muller2003",
        summary: "colour-field CSF force −σ ∇²c n/|n| where |n| exceeds a threshold",
        citation: "Müller, Charypar & Gross 2003, eqs. 15-19",
        params: &[
            param(
                "sigma",
                "N/m",
                Derived("sigma of constant/physicalProperties"),
                Range::NonNegative,
                "surface tension coefficient override",
            ),
            param(
                "threshold",
                "1/m",
                Derived("1/(2 h): surface particles only"),
                Range::NonNegative,
                "|n| above which the force acts",
            ),
        ],
    },
    build: |p, c| {
        Ok(super::SurfaceTension::Muller2003 {
            sigma: p.get_or("sigma", c.sigma),
            threshold: p.get_or("threshold", 0.5 / c.support),
        })
    },
};

/// Running sums of `n` and `∇²c_S` for one particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct ColourSums {
    /// `Σ m_j/ρ_j ∇W`
    pub n: Vec3,
    /// `Σ m_j/ρ_j ∇²W`
    pub lap: Real,
}

impl ColourSums {
    /// Adds neighbour `j` (`m_j/ρ_j` is `vol_j`).
    #[inline(always)]
    pub fn add(&mut self, vol_j: Real, grad_w: Vec3, lap_w: Real) {
        self.n += grad_w * vol_j;
        self.lap += lap_w * vol_j;
    }
    /// Acceleration `f/ρ_i` for coefficient `sigma` and threshold on |n|.
    #[inline(always)]
    pub fn acceleration(&self, sigma: Real, threshold: Real, rho_i: Real) -> Vec3 {
        let nn = self.n.norm();
        if nn <= threshold || nn <= 0.0 {
            return Vec3::zeros();
        }
        self.n * (-sigma * self.lap / (nn * rho_i))
    }
}
