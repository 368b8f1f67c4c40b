//! The solid shapes of a case and what is asked of them, below both the case reader and the
//! solver: the shapes of fluid blocks, the obstacles and the walls of the domain with their
//! inside and distance tests ([`solids`]), closed triangle surfaces with their inside test
//! ([`trisurface`]), the cells of the fluid lattice against the solids ([`lattice_cells`]:
//! open, solid or cut) and the lattice seeding of the fluid blocks in the open cells
//! ([`seeding`]); the exact volume, centroid and second moment of boxes and closed surfaces
//! ([`mass_properties`]) for floating bodies.
//!
//! This module imports nothing from `case/`, `solver/` or `app/`: the case translates its
//! dictionaries into these types, and the solver takes them as they are.

pub mod lattice_cells;
pub mod mass_properties;
pub mod seeding;
pub mod signed_distance_baerentzen2005;
pub mod solids;
pub mod trisurface;

pub use seeding::{FluidBlock, Geometry, Perturbation, Seeding};
pub use solids::{in_obstacle, lattice_units, Shape, Solid, WallPose, Walls};
pub use trisurface::TriSurface;
