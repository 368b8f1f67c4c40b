//! Wendland C2 kernel in 3-D (Wendland 1995; normalisation as tabulated by Dehnen & Aly 2012,
//! MNRAS 425, Table 1): with `q = r/h` and support radius `h`,
//! `W = 21/(2π h³) (1 − q)⁴ (1 + 4q)`. It has no pairing instability, which makes it the modern
//! default for weakly compressible SPH. The viscosity Laplacian is Brookshaw's (1985)
//! `−2 W'(r)/r`.

use super::KernelSet;
use crate::math::{Real, Vec3, PI};
use crate::registry::{Entry, Method};

/// Registry entry: `kernel { type {}; }` for this set.
pub(crate) const ENTRY: Entry<super::KernelChoice, ()> = Entry {
    method: Method {
        name: <WendlandC2 as KernelSet>::NAME,
        summary: "Wendland C2 for all terms (no pairing instability), Brookshaw Laplacian",
        citation: "Wendland 1995; Dehnen & Aly 2012 Table 1",
        params: &[],
    },
    build: |_, _| Ok(super::KernelChoice::WendlandC2),
};

/// Wendland C2 kernel set.
#[derive(Debug, Clone, Copy)]
pub struct WendlandC2 {
    h: Real,
    inv_h: Real,
    h2: Real,
    sigma: Real,
}

impl KernelSet for WendlandC2 {
    const NAME: &'static str = "wendlandC2";

    fn new(h: Real) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            h2: h * h,
            sigma: 21.0 / (2.0 * PI * h * h * h),
        }
    }

    #[inline(always)]
    fn support(&self) -> Real {
        self.h
    }

    #[inline(always)]
    fn w(&self, r2: Real) -> Real {
        if r2 >= self.h2 {
            return 0.0;
        }
        let q = r2.sqrt() * self.inv_h;
        let d = 1.0 - q;
        let d2 = d * d;
        self.sigma * d2 * d2 * (1.0 + 4.0 * q)
    }

    #[inline(always)]
    fn grad_w(&self, rij: Vec3, r: Real) -> Vec3 {
        if r >= self.h || r <= 1e-12 {
            return Vec3::zeros();
        }
        // dW/dr / r = −20 σ q (1 − q)³ / (h r) = −20 σ (1 − q)³ / h²
        let q = r * self.inv_h;
        let d = 1.0 - q;
        rij * (-20.0 * self.sigma * d * d * d * self.inv_h * self.inv_h)
    }

    #[inline(always)]
    fn grad_scale(&self, r: Real, _inv_r: Real) -> Real {
        let d = (1.0 - r * self.inv_h).max(0.0);
        -20.0 * self.sigma * d * d * d * self.inv_h * self.inv_h
    }

    #[inline(always)]
    fn lap_w(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let q = r * self.inv_h;
        let d = 1.0 - q;
        40.0 * self.sigma * d * d * d * self.inv_h * self.inv_h
    }

    #[inline(always)]
    fn lap_value(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let q = r * self.inv_h;
        let d = 1.0 - q;
        -60.0 * self.sigma * self.inv_h * self.inv_h * d * d * (1.0 - 2.0 * q)
    }

    #[inline(always)]
    fn dw_dr(&self, r: Real) -> Real {
        if r >= self.h {
            return 0.0;
        }
        let q = r * self.inv_h;
        let d = 1.0 - q;
        -20.0 * self.sigma * q * d * d * d * self.inv_h
    }
}
