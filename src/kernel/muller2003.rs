//! Müller, Charypar & Gross (2003), "Particle-based fluid simulation for interactive
//! applications", SCA '03: the poly6 kernel (eq. 20) for densities, Desbrun's spiky kernel
//! (eq. 21) for the pressure gradient and the viscosity kernel (eq. 22) whose Laplacian
//! `45/(π h⁶)(h − r)` is positive everywhere, for the viscosity force (eq. 14).

use super::KernelSet;
use crate::math::{Lanes, Real, Vec3, PI};
use crate::registry::{Entry, Method};

/// Registry entry: `kernel { type muller2003; }`.
pub(crate) const ENTRY: Entry<super::KernelChoice, ()> = Entry {
    method: Method {
        name: <Muller2003 as KernelSet>::NAME,
        summary: "poly6 for densities, spiky gradient for pressure, viscosity-kernel Laplacian",
        citation: "Müller, Charypar & Gross 2003, eqs. 20-22",
        params: &[],
    },
    build: |_, _| Ok(super::KernelChoice::Muller2003),
};

/// Müller et al. (2003) kernel triple: poly6 / spiky / viscosity.
#[derive(Debug, Clone, Copy)]
pub struct Muller2003 {
    h: Real,
    h2: Real,
    poly6: Real,
    spiky: Real,
    visc_lap: Real,
}

impl KernelSet for Muller2003 {
    const NAME: &'static str = "muller2003";

    fn new(h: Real) -> Self {
        let h2 = h * h;
        let h3 = h2 * h;
        let h6 = h3 * h3;
        let h9 = h6 * h3;
        Self {
            h,
            h2,
            poly6: 315.0 / (64.0 * PI * h9),
            spiky: 15.0 / (PI * h6),
            visc_lap: 45.0 / (PI * h6),
        }
    }

    #[inline(always)]
    fn support(&self) -> Real {
        self.h
    }

    /// Poly6, eq. (20): `315/(64 π h⁹) (h² − r²)³`.
    #[inline(always)]
    fn w(&self, r2: Real) -> Real {
        if r2 >= self.h2 {
            return 0.0;
        }
        let d = self.h2 - r2;
        self.poly6 * d * d * d
    }

    /// [`KernelSet::w`] in four lanes: the same products, the support test as a blend.
    #[inline(always)]
    fn w_lanes(&self, r2: Lanes) -> Lanes {
        let h2 = Lanes::splat(self.h2);
        let d = h2 - r2;
        wide::CmpGe::cmp_ge(r2, h2).blend(Lanes::ZERO, Lanes::splat(self.poly6) * d * d * d)
    }

    /// [`KernelSet::grad_scale`] in four lanes (`max` of a non-NaN difference and 0 is the
    /// scalar `max`).
    #[inline(always)]
    fn grad_scale_lanes(&self, r: Lanes, inv_r: Lanes) -> Lanes {
        let d = (Lanes::splat(self.h) - r).fast_max(Lanes::ZERO);
        Lanes::splat(-3.0 * self.spiky) * d * d * inv_r
    }

    /// Spiky gradient, from eq. (21): `−45/(π h⁶) (h − r)² r̂`.
    #[inline(always)]
    fn grad_w(&self, rij: Vec3, r: Real) -> Vec3 {
        if r >= self.h || r <= 1e-12 {
            return Vec3::zeros();
        }
        let d = self.h - r;
        rij * (-3.0 * self.spiky * d * d / r)
    }

    #[inline(always)]
    fn grad_scale(&self, r: Real, inv_r: Real) -> Real {
        let d = (self.h - r).max(0.0);
        -3.0 * self.spiky * d * d * inv_r
    }

    /// Viscosity kernel Laplacian, from eq. (22): `45/(π h⁶) (h − r)`.
    #[inline(always)]
    fn lap_w(&self, r: Real) -> Real {
        if r >= self.h {
            0.0
        } else {
            self.visc_lap * (self.h - r)
        }
    }

    /// The viscosity kernel itself, eq. (22):
    /// `15/(2π h³) (−r³/(2h³) + r²/h² + h/(2r) − 1)`.
    fn lap_profile(&self, r: Real) -> Option<Real> {
        if r >= self.h {
            return Some(0.0);
        }
        let h = self.h;
        let q = r / h;
        Some(15.0 / (2.0 * PI * h * h * h) * (-0.5 * q * q * q + q * q + 0.5 / q - 1.0))
    }

    /// ∇² of poly6: `−945/(32 π h⁹)(h² − r²)(3h² − 7r²)`.
    #[inline(always)]
    fn lap_value(&self, r: Real) -> Real {
        let r2 = r * r;
        if r2 >= self.h2 {
            return 0.0;
        }
        -6.0 * self.poly6 * (self.h2 - r2) * (3.0 * self.h2 - 7.0 * r2)
    }

    fn grad_profile(&self, r: Real) -> Real {
        self.spiky_w(r)
    }

    #[inline(always)]
    fn dw_dr(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h2 - r * r;
        -6.0 * self.poly6 * r * d * d
    }
}

impl Muller2003 {
    /// Spiky kernel value, eq. (21): `15/(π h⁶)(h − r)³` (exposed for the normalisation test).
    pub fn spiky_w(&self, r: Real) -> Real {
        if r >= self.h {
            0.0
        } else {
            let d = self.h - r;
            self.spiky * d * d * d
        }
    }
}
