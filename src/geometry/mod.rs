//! The solid shapes of a case and what is asked of them, below both the case reader and the
//! solver: the shapes of fluid blocks, the obstacles and the walls of the domain with their
//! inside and distance tests ([`solids`]), closed triangle surfaces with their inside test
//! ([`trisurface`]), and the lattice seeding of the fluid blocks ([`seeding`]).
//!
//! This module imports nothing from `case/`, `solver/` or `app/`: the case translates its
//! dictionaries into these types, and the solver takes them as they are.

pub mod seeding;
pub mod solids;
pub mod trisurface;

pub use seeding::{FluidBlock, Geometry, Perturbation, Seeding};
pub use solids::{in_obstacle, Shape, Solid, Walls};
pub use trisurface::TriSurface;
