//! The pressure acceleration: the `pressureForce` family of `system/sphDict`. Each function
//! returns the contribution of neighbour `j` to particle `i`; both forms are antisymmetric in
//! (i, j) for equal masses, so momentum is conserved to rounding (tested).

pub mod becker2007;
pub mod muller2003;

use super::MethodContext;
use crate::registry::Family;

/// The `pressureForce` family: one line per method.
pub static FAMILY: Family<PressureForce, MethodContext> = Family {
    key: "pressureForce",
    default: "becker2007",
    entries: &[becker2007::ENTRY, muller2003::ENTRY],
};

/// Pressure force, as chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PressureForce {
    /// `(p_i/ρ_i² + p_j/ρ_j²)`
    Becker2007,
    /// `(p_i + p_j)/(2ρ_j)/ρ_i`
    Muller2003,
}
