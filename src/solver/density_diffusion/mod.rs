//! How the density evolves: the `densityDiffusion` family of `system/sphDict`.
//!
//! * `none`: summation density, `ρ_i = Σ_j m W_ij (+ walls)`, recomputed every step.
//! * `molteni2009`, `fourtakas2019`: the continuity equation
//!   `dρ_i/dt = Σ_j m (v_i − v_j)·∇_i W_ij + Σ_b ψ_b v_i·∇_i W_ib + D_i` (Monaghan 1992, eq. 4.4,
//!   with the boundary particles at rest) integrated in time, plus a diffusive term `D_i`
//!   (δ-SPH) that removes the high-frequency pressure noise of weakly compressible SPH:
//!   `D_i = 2 δ ℓ c Σ_j ψ_ij (x_ji·∇_i W_ij)/|x_ij|² m/ρ_j`, ℓ = h/2 the smoothing length,
//!   applied between fluid particles only. With continuity density the free surface keeps the
//!   density it starts with, so the hydrostatic initial state needs no compression.

pub mod fourtakas2019;
pub mod molteni_colagrossi2009;

use super::MethodContext;
use crate::registry::{Entry, Family, Method};

/// The `densityDiffusion` family: one line per method.
pub static FAMILY: Family<DensityDiffusion, MethodContext> = Family {
    key: "densityDiffusion",
    default: "fourtakas2019",
    entries: &[NONE, molteni_colagrossi2009::ENTRY, fourtakas2019::ENTRY],
};

const NONE: Entry<DensityDiffusion, MethodContext> = Entry {
    method: Method {
        name: "none",
        summary: "summation density ρ = Σ m W, recomputed every step (no continuity equation)",
        citation: "Monaghan 1992, eq. 2.7",
        params: &[],
    },
    build: |_, _| Ok(DensityDiffusion::None),
};

/// The density model, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DensityDiffusion {
    /// Summation density.
    None,
    /// Continuity density with `ψ_ij = ρ_j − ρ_i`.
    Molteni2009 {
        /// δ
        delta: f64,
    },
    /// Continuity density with `ψ_ij = (ρ_j − ρ_i) − (ρ_j^H − ρ_i^H)`.
    Fourtakas2019 {
        /// δ
        delta: f64,
    },
}

impl DensityDiffusion {
    /// `true` for the continuity-equation methods.
    pub fn continuity(&self) -> bool {
        !matches!(self, DensityDiffusion::None)
    }
    /// δ (0 for summation density).
    pub fn delta(&self) -> f64 {
        match *self {
            DensityDiffusion::None => 0.0,
            DensityDiffusion::Molteni2009 { delta } | DensityDiffusion::Fourtakas2019 { delta } => {
                delta
            }
        }
    }
}
