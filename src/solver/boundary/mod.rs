//! Boundary handling for the domain walls and every solid obstacle: the `boundary` family of
//! `system/sphDict`, and the `wallFriction` family ([`friction`]) of the boundary particles.
//!
//! * [`particles_akinci2012`]: static boundary particles sampling the solids, entering the
//!   density sum and the pressure force with their volumes (the default), placed by the
//!   cut-cell quadrature of [`sampling_cut_cell`];
//! * [`reflection`]: elastic / inelastic velocity reflection (Müller, Charypar & Gross 2003, §7);
//! * [`penalty`]: damped repulsion and an acceleration clamp near walls, optionally with the
//!   [`wall_weight_harada2007`] density correction.
//!
//! The solids themselves, with the signed distance and normal to each nearby solid surface that
//! the reflection and penalty methods and the stability check use, are
//! [`crate::geometry::Walls`].

pub mod friction;
pub mod moving_solids;
pub mod no_slip_adami2012;
pub mod no_slip_morris1997;
pub mod particles_akinci2012;
pub mod penalty;
pub mod reflection;
pub mod sampling_cut_cell;
pub mod wall_weight_harada2007;

use super::MethodContext;
use crate::registry::Family;

/// The `boundary` family: one line per method.
pub static FAMILY: Family<Boundary, MethodContext> = Family {
    key: "boundary",
    default: "akinci2012",
    entries: &[
        particles_akinci2012::ENTRY,
        reflection::ELASTIC,
        reflection::INELASTIC,
        penalty::ENTRY,
    ],
};

/// Wall handling, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Boundary {
    /// Boundary particles with Akinci et al. (2012) volumes.
    Particles {
        /// Layers of boundary particles beyond each solid surface.
        layers: usize,
    },
    /// Reflect with restitution `e` (1 for `elastic`).
    Reflect {
        /// e
        restitution: f64,
    },
    /// Damped repulsion within `radius` and an acceleration clamp.
    Penalty {
        /// r \[m\]
        radius: f64,
        /// α [1/s²]
        stiffness: f64,
        /// β [1/s]
        damping: f64,
        /// clamp [m/s²]
        max_acceleration: f64,
        /// Harada 2007 wall density
        wall_weight: bool,
    },
}
