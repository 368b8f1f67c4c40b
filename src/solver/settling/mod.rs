//! Settling before the start: the `settling` family of `system/sphDict`. A fresh seeding puts
//! the water on a cubic lattice in whole open cells, so it starts up to a spacing short of a
//! solid whose surface lies off the lattice (a mesh obstacle, a box wall between lattice
//! planes). Released at t = 0, the water runs into those gaps under gravity and a few particles
//! reach the surface faster than its boundary samples push back (docs/methods.md, the submerged
//! sphere). A settling stage lets the water creep into the gaps first, in damped pseudo-time
//! before the start, and the run starts from the settled state.
//!
//! * `none` (the default): the run starts from the seeding (and its hydrostatic start).
//! * `dynamicRelaxation` ([`dynamic_relaxation_day1965`]): the solver's own steps with the
//!   velocities damped, for water at rest among solids at rest.

pub mod dynamic_relaxation_day1965;

use super::MethodContext;
use crate::registry::{Entry, Family, Method};

/// The `settling` family: one line per method.
pub static FAMILY: Family<Settling, MethodContext> = Family {
    key: "settling",
    default: "none",
    entries: &[NONE, dynamic_relaxation_day1965::ENTRY],
};

const NONE: Entry<Settling, MethodContext> = Entry {
    method: Method {
        name: "none",
        summary: "no settling: the run starts from the seeding",
        citation: "-",
        params: &[],
    },
    build: |_, _| Ok(Settling::None),
};

/// The settling stage, as chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Settling {
    /// The run starts from the seeding.
    None,
    /// Damped pseudo-time steps before the start (Day 1965).
    DynamicRelaxation(dynamic_relaxation_day1965::DynamicRelaxation),
}

impl Settling {
    /// `true` when the water settles before the start.
    pub fn active(&self) -> bool {
        !matches!(self, Settling::None)
    }
}
