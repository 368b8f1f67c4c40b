//! Writing a time folder, its VTU frame and the particle series' entry.

use super::{ff, folder_time, time_folders};
use crate::case::time_name::{same_time, time_name};
use crate::error::{Error, Result};
use crate::io::series::Series;
use crate::io::vtk::{write_particles_vtu, PointArray};
use crate::io::IoError;
use crate::math::Real;
use crate::particles::ParticleSet;
use std::fs;
use std::path::{Path, PathBuf};

/// The VTU frame of a particle state. The point data carry the time folders' field names, so
/// a ParaView user of OpenFOAM finds `U` and `p` in both.
pub fn write_particle_frame(path: &Path, ps: &ParticleSet) -> Result<()> {
    // streamed from the particle arrays: a frame needs no copy of itself
    write_particles_vtu(
        path,
        &ps.x,
        &[
            PointArray::Vector("U", &ps.v),
            PointArray::Scalar("rho", &ps.rho),
            PointArray::Scalar("p", &ps.p),
            PointArray::Ids("origId", &ps.id),
        ],
    )?;
    Ok(())
}

/// One state to write: the particles, `(time, step index, last step)`, the spacing and
/// mass that `uniform/sph` records, and any further `uniform/` dictionaries.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    /// The particle state.
    pub particles: &'a ParticleSet,
    /// Simulated time \[s\].
    pub time: f64,
    /// Step index.
    pub step: u64,
    /// The last step \[s\] (`deltaT` of `uniform/time`).
    pub dt: f64,
    /// Particle spacing \[m\].
    pub spacing: Real,
    /// Particle mass \[kg\].
    pub mass: Real,
    /// Further dictionaries of `uniform/`: `(object name, entries)` (the floating bodies'
    /// state, [`super::rigid_bodies`]).
    pub uniform: &'a [(&'a str, String)],
}

/// How the controlDict in force has the folders written.
#[derive(Debug, Clone, Copy)]
pub struct FolderFormat {
    /// `writeFormat` of the fields.
    pub format: ff::WriteFormat,
    /// `writeCompression`: fields as `NAME.gz`.
    pub compressed: bool,
    /// `purgeWrite`: keep this many newest folders (0: all).
    pub purge_write: usize,
}

/// What one write did.
#[derive(Debug, Clone)]
pub struct Written {
    /// The time folder's name.
    pub name: String,
    /// Set when `timePrecision` had to be raised to give the folder a name of its own: the
    /// line that says so.
    pub notice: Option<String>,
}

/// Writes the time folders of a run and the frames of its particle series
/// (`VTK/particles.vtu.series`, `.pvd`).
#[derive(Debug)]
pub struct TimeFolderWriter {
    dir: PathBuf,
    cloud: String,
    series: Series,
    /// Names of the folders written, in order.
    pub written: Vec<String>,
    last_name: Option<String>,
    /// The case's first time folder, which `purgeWrite` never removes.
    first_folder: Option<String>,
    /// `timePrecision`, raised (and kept, as OpenFOAM keeps it) when a name would repeat.
    precision: usize,
}

impl TimeFolderWriter {
    /// A writer for the case in `dir`, continuing `series`; `first_folder` is never purged.
    pub fn new(
        dir: &Path,
        cloud: &str,
        series: Series,
        precision: usize,
        first_folder: Option<String>,
    ) -> Self {
        Self {
            dir: dir.to_path_buf(),
            cloud: cloud.to_string(),
            series,
            written: Vec::new(),
            last_name: None,
            first_folder,
            precision,
        }
    }

    /// The folder name of write time `t`: `timePrecision` digits, raised while the name
    /// equals the previous write's or names a folder that holds another time (a start folder,
    /// an earlier run's), so no write ever replaces a folder of another time. OpenFOAM keeps a
    /// raised precision for the rest of the run, and so does this.
    fn name_for(&mut self, t: f64) -> Result<(String, Option<String>)> {
        let start = self.precision;
        loop {
            let name = time_name(t, self.precision);
            let folder = self.dir.join(&name);
            let clash = Some(&name) == self.last_name.as_ref()
                || (folder.exists() && !folder_time(&folder).is_some_and(|ft| same_time(ft, t)));
            if !clash {
                let notice = (self.precision > start).then(|| format!(
                    "Increased the timePrecision from {start} to {} to distinguish the time folder of t = {t:e} s from an existing one",
                    self.precision
                ));
                return Ok((name, notice));
            }
            if self.precision >= 17 {
                // 17 digits tell any two f64 apart: what is left is a folder that is not a
                // time folder (no uniform/time); never delete what this program did not write
                return Err(Error::Setup(format!(
                    "{}: a folder named {name} exists and is not a time folder of t = {t} s (its uniform/time is missing or holds another time); move it away",
                    folder.display()
                )));
            }
            self.precision += 1;
        }
    }

    /// Writes the time folder (under a temporary name, flushed to the disk, then renamed) and
    /// the VTU frame. `fmt` is the run control in force (controlDict may be re-read during the
    /// run).
    pub fn write(&mut self, snap: &Snapshot, fmt: FolderFormat) -> Result<Written> {
        let t = snap.time;
        let (name, notice) = self.name_for(t)?;
        let tmp = self.dir.join(format!(".{name}.tmp"));
        let _ = fs::remove_dir_all(&tmp);
        write_folder(&tmp, &name, &self.cloud, snap, fmt)?;
        let dir = &self.dir;
        let fin = dir.join(&name);
        // the same time written again (a re-run): the old folder stays whole until the new
        // one is in place; a kill between the two renames leaves `.name.old`, which the next
        // start puts back (recover_interrupted_writes)
        let old = fin.exists().then(|| dir.join(format!(".{name}.old")));
        if let Some(old) = &old {
            let _ = fs::remove_dir_all(old);
            crate::io::rename(&fin, old).map_err(|e| IoError::os(&fin, e))?;
        }
        crate::io::rename(&tmp, &fin).map_err(|e| IoError::os(&fin, e))?;
        crate::io::sync_dir(dir)?;
        if let Some(old) = &old {
            let _ = fs::remove_dir_all(old);
        }
        // VTU frame and the two series indices; a kill before the index is rewritten leaves
        // a folder without its frame, which the next start rebuilds (rebuild_series)
        let index = self.series.frames.iter().filter(|f| f.time < t).count();
        let file = self.series.frame_name(index);
        write_particle_frame(&self.series.frame_path(index), snap.particles)?;
        self.series.push(file, t)?;
        self.purge(fmt.purge_write)?;
        self.last_name = Some(name.clone());
        self.written.push(name.clone());
        Ok(Written { name, notice })
    }

    /// `purgeWrite N`: keep the N newest time folders (never the first one of the case).
    fn purge(&self, keep: usize) -> Result<()> {
        if keep == 0 {
            return Ok(());
        }
        let folders = time_folders(&self.dir, &self.cloud)?;
        let removable: Vec<_> = folders
            .iter()
            .filter(|(_, n)| Some(n) != self.first_folder.as_ref())
            .collect();
        if removable.len() > keep {
            for (_, n) in &removable[..removable.len() - keep] {
                // moved aside first, in one rename, so that a kill while deleting leaves no
                // half folder under a time name (the next start removes `.NAME.purge`)
                let p = self.dir.join(n);
                let aside = self.dir.join(format!(".{n}.purge"));
                crate::io::rename(&p, &aside).map_err(|e| IoError::os(&p, e))?;
                crate::io::sync_dir(&self.dir)?;
                fs::remove_dir_all(&aside).map_err(|e| IoError::os(&aside, e))?;
            }
        }
        Ok(())
    }
}

/// The fields, `uniform/time` and `uniform/sph` of time folder `name`, written into `tmp`
/// and flushed to the disk, ready to be renamed into place.
fn write_folder(
    tmp: &Path,
    name: &str,
    cloud: &str,
    snap: &Snapshot,
    fmt: FolderFormat,
) -> Result<()> {
    let (format, gz) = (fmt.format, fmt.compressed);
    let ps = snap.particles;
    let lag = tmp.join("lagrangian").join(cloud);
    let loc = format!("{name}/lagrangian/{cloud}");
    ff::write_positions(&lag.join("positions"), &loc, gz, &ps.x)?;
    ff::write_field(&lag.join("U"), &loc, "U", format, gz, &ps.v)?;
    ff::write_field(&lag.join("rho"), &loc, "rho", format, gz, &ps.rho)?;
    ff::write_field(&lag.join("p"), &loc, "p", format, gz, &ps.p)?;
    ff::write_field(&lag.join("origId"), &loc, "origId", format, gz, &ps.id)?;
    if !ps.kappa.is_empty() {
        ff::write_field(&lag.join("kappa"), &loc, "kappa", format, gz, &ps.kappa)?;
        ff::write_field(&lag.join("kappaV"), &loc, "kappaV", format, gz, &ps.kappa_v)?;
    }
    let uniform = format!("{name}/uniform");
    ff::write_uniform_time(
        &tmp.join("uniform/time"),
        &uniform,
        snap.time,
        name,
        snap.step,
        snap.dt,
    )?;
    ff::write_uniform_sph(&tmp.join("uniform/sph"), &uniform, snap.spacing, snap.mass)?;
    for (object, body) in snap.uniform {
        ff::write_uniform_dict(&tmp.join("uniform").join(object), &uniform, object, body)?;
    }
    // the files are on the disk (write_atomic); their folders' entries must be too before
    // the rename publishes the folder
    for d in [
        tmp.join("lagrangian"),
        tmp.join("uniform"),
        tmp.to_path_buf(),
    ] {
        crate::io::sync_dir(&d)?;
    }
    Ok(())
}
