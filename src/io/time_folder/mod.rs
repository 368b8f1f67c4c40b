//! OpenFOAM time folders, in one place: listing them ([`time_folders`], [`parse_time_name`]),
//! putting back what a killed write left ([`recover_interrupted_writes`]), reading a state
//! back ([`read_state`]) and checking that it fits the case ([`check_state_fits`]), writing a
//! time folder with its VTU frame and series entry ([`TimeFolderWriter`]) and making the
//! particle series whole again at a restart ([`rebuild_series`]).
//!
//! A time folder `<time>/` holds `uniform/time` (the exact time, step index and step),
//! `uniform/sph` (the spacing and mass the particles were seeded with), with floating bodies
//! `uniform/rigidBodyMotionState` (their state, [`rigid_bodies`]), and the cloud's fields in
//! `lagrangian/<cloud>/` ([`super::foam_fields`]).

pub mod rigid_bodies;
mod series;
mod state;
mod writer;

pub use series::{rebuild_series, Rebuilt};
pub use state::{check_state_fits, read_state, read_uniform_sph, UniformSph};
pub use writer::{
    cloud_fields, frame_point_arrays, sync_folder, write_particle_frame, write_uniform,
    FolderFormat, Snapshot, TimeFolderWriter, WriteTarget, Written,
};

use super::foam_fields as ff;
use super::IoError;
use crate::error::Result;
use std::fs;
use std::path::Path;

/// The complete time folders of the case in `dir` (a numeric name, `uniform/time` and the
/// cloud's positions, plain or `positions.gz`), in time order, each with its exact time: the
/// value of its `uniform/time` (the name where that cannot be read). A name holds
/// `timePrecision` significant digits and may round below or above the time that wrote it, so
/// the exact time is what meets a series entry; a user's time (`startTime`, `-time`) meets
/// the name or the exact time ([`crate::case::time_name::folder_is`]).
pub fn time_folders(dir: &Path, cloud: &str) -> Result<Vec<(f64, String)>> {
    let mut out = Vec::new();
    let rd = fs::read_dir(dir).map_err(|e| IoError::os(dir, e))?;
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(t) = parse_time_name(&name) else {
            continue;
        };
        let p = e.path();
        if p.join("uniform/time").is_file()
            && ff::find_field(&p.join("lagrangian").join(cloud).join("positions")).is_some()
        {
            out.push((folder_time(&p).unwrap_or(t), name));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// The time a folder name stands for: a finite number as OpenFOAM writes times (`0.05`,
/// `1e-05`, `-1`), not `nan`, `inf` or `infinity`, which Rust's parser would take.
pub fn parse_time_name(name: &str) -> Option<f64> {
    let first = name.chars().next()?;
    if !(first.is_ascii_digit() || matches!(first, '-' | '+' | '.')) {
        return None;
    }
    name.parse::<f64>().ok().filter(|t| t.is_finite())
}

/// The time a folder's `uniform/time` records, `None` when it has none (not a time folder).
pub fn folder_time(folder: &Path) -> Option<f64> {
    let ut = crate::case::foam::read_file(&folder.join("uniform/time")).ok()?;
    ut.scalar("value").ok()
}

/// Puts back what a kill between two renames left: `.NAME.old` is a whole time folder moved
/// aside while its replacement was renamed in; with no `NAME` beside it, it is restored.
/// Temporary folders and files (`.NAME.tmp`, the series' temporary index and frames) are
/// removed. Returns the names restored.
pub fn recover_interrupted_writes(dir: &Path) -> Result<Vec<String>> {
    let mut restored = Vec::new();
    let rd = fs::read_dir(dir).map_err(|e| IoError::os(dir, e))?;
    let mut entries: Vec<_> = rd.flatten().map(|e| e.file_name()).collect();
    entries.sort();
    for os in entries {
        let name = os.to_string_lossy().into_owned();
        let Some(inner) = name.strip_prefix('.') else {
            continue;
        };
        let path = dir.join(&name);
        if let Some(time) = inner.strip_suffix(".old") {
            if parse_time_name(time).is_none() {
                continue;
            }
            let fin = dir.join(time);
            if fin.exists() {
                fs::remove_dir_all(&path).map_err(|e| IoError::os(&path, e))?;
            } else {
                super::rename(&path, &fin).map_err(|e| IoError::os(&fin, e))?;
                restored.push(time.to_string());
            }
        } else if let Some(time) = inner
            .strip_suffix(".tmp")
            .or_else(|| inner.strip_suffix(".purge"))
        {
            // a folder being written, or one purgeWrite had moved aside to delete
            if parse_time_name(time).is_some() && path.is_dir() {
                fs::remove_dir_all(&path).map_err(|e| IoError::os(&path, e))?;
            }
        }
    }
    // the one-cell mesh and case.foam, which every start writes again
    let mesh = dir.join("constant/polyMesh");
    for (d, prefix) in [(mesh.as_path(), ""), (dir, "case.foam")] {
        for e in fs::read_dir(d).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(&format!(".{prefix}"))
                && name.ends_with(".tmp")
                && e.path().is_file()
            {
                let _ = fs::remove_file(e.path());
            }
        }
    }
    let vtk = dir.join("VTK");
    if let Ok(rd) = fs::read_dir(&vtk) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            // only sph-solve's own temporaries (sph-surface may be writing beside it)
            if (name.starts_with(".particles") || name.starts_with(".boundary"))
                && name.ends_with(".tmp")
            {
                let _ = fs::remove_file(e.path());
            }
        }
    }
    Ok(restored)
}
