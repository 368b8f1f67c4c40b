//! # sphwater — SPH water in OpenFOAM-style cases, VTK out
//!
//! **`sph-solve CASE`** reads an OpenFOAM-style case ([`case`]: `system/controlDict`,
//! `system/sphDict`, `system/geometryDict`, `constant/physicalProperties`, `constant/g`),
//! seeds particles on a lattice ([`case::geometry`]) or resumes from the latest time folder,
//! and integrates weakly compressible SPH ([`solver`]): a cell-sorted uniform grid
//! ([`neighbors`]), density summation with the chosen [`kernel`] set, an equation of state,
//! symmetric pressure, viscosity and surface-tension forces, wall handling, and a CFL time
//! step that lands on write times. At each write time it writes a restartable time folder
//! (OpenFOAM lagrangian layout, [`io::foam_fields`]) and a frame of a VTU series
//! ([`io::vtk`], [`io::series`]); probes sample pressure and velocity every step.
//!
//! **`sph-surface CASE`** reads those time folders, evaluates the SPH colour field with
//! isotropic or anisotropic (Yu & Turk 2010) kernels on a sparse grid, extracts the iso-surface
//! with marching cubes ([`surface`]) and writes a VTP series and binary PLY meshes.
//!
//! Both pipelines live in [`app`] and return [`Result`]; the binaries only parse arguments.

pub mod app;
pub mod case;
pub mod error;
pub mod function_objects;
pub mod geometry;
pub mod io;
pub mod kernel;
pub mod math;
pub mod memory;
pub mod neighbors;
pub mod parallel;
pub mod particles;
pub mod registry;
pub mod solver;
pub mod surface;

pub use error::{Error, Result};
