//! Writing a time folder, its VTU frame and the particle series' entry.

use super::{ff, folder_time, time_folders};
use crate::case::time_name::{same_time, time_name};
use crate::error::{Error, Result};
use crate::io::series::Series;
use crate::io::vtk::{write_particles_vtu_in, PointArray};
use crate::io::IoError;
use crate::math::Real;
use crate::particles::ParticleSet;
use std::fs;
use std::path::{Path, PathBuf};

/// The field files of a cloud in a time folder, `(object name, data)`, in the order they are
/// written; an implicit solver's stiffnesses `kappa`, `kappaV`, `kappaPrev` when `implicit` (a
/// rank of a decomposed run may hold no particle, so the set's own arrays cannot say).
pub fn cloud_fields(ps: &ParticleSet, implicit: bool) -> Vec<(&'static str, ff::FieldData<'_>)> {
    use ff::FieldData::*;
    let mut out = vec![
        ("positions", Positions(&ps.x)),
        ("U", Vectors(&ps.v)),
        ("rho", Scalars(&ps.rho)),
        ("p", Scalars(&ps.p)),
        ("origId", Labels(&ps.id)),
    ];
    if implicit {
        out.push(("kappa", Scalars(&ps.kappa)));
        out.push(("kappaV", Scalars(&ps.kappa_v)));
        out.push(("kappaPrev", Scalars(&ps.kappa_prev)));
    }
    out
}

/// The point arrays of a particle frame. They carry the time folders' field names, so a
/// ParaView user of OpenFOAM finds `U` and `p` in both.
pub fn frame_point_arrays(ps: &ParticleSet) -> [PointArray<'_>; 4] {
    [
        PointArray::Vector("U", &ps.v),
        PointArray::Scalar("rho", &ps.rho),
        PointArray::Scalar("p", &ps.p),
        PointArray::Ids("origId", &ps.id),
    ]
}

/// The VTU frame of a particle state, the particles in id order (as in the time folders).
pub fn write_particle_frame(path: &Path, ps: &ParticleSet) -> Result<()> {
    write_frame_in(path, ps, &crate::io::id_order(&ps.id))
}

/// The VTU frame with the particles listed in `order` ([`crate::io::id_order`]), streamed from
/// the particle arrays through it: a frame needs no copy of itself.
fn write_frame_in(path: &Path, ps: &ParticleSet, order: &[u32]) -> Result<()> {
    write_particles_vtu_in(path, &ps.x, &frame_point_arrays(ps), Some(order))?;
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

/// Where one write goes ([`TimeFolderWriter::begin`]).
#[derive(Debug, Clone)]
pub struct WriteTarget {
    /// The time folder's name.
    pub name: String,
    /// The line about a raised `timePrecision`, if any.
    pub notice: Option<String>,
    /// The temporary folder written first.
    pub tmp: PathBuf,
    /// The frame's path and its name in the series.
    pub frame: PathBuf,
    frame_file: String,
    /// The frame's index in the series.
    pub index: usize,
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
        let target = self.begin(snap.time)?;
        // one sort for the folder and the frame
        let order = crate::io::id_order(&snap.particles.id);
        write_folder(&target.tmp, &target.name, &self.cloud, snap, fmt, &order)?;
        self.publish(&target)?;
        write_frame_in(&target.frame, snap.particles, &order)?;
        self.finish(target, snap.time, fmt)
    }

    /// The first stage of a write of time `t`: the folder's name, its temporary name (an old
    /// temporary removed) and the frame's file.
    pub fn begin(&mut self, t: f64) -> Result<WriteTarget> {
        let (name, notice) = self.name_for(t)?;
        let tmp = self.dir.join(format!(".{name}.tmp"));
        let _ = fs::remove_dir_all(&tmp);
        let index = self.series.frames.iter().filter(|f| f.time < t).count();
        Ok(self.target(name, notice, index))
    }

    /// The target of folder `name` with frame `index` (the temporary folder and the frame's
    /// path in this writer's case): what [`TimeFolderWriter::begin`] chose, rebuilt from its
    /// name and index on another rank of a decomposed run.
    pub fn target(&self, name: String, notice: Option<String>, index: usize) -> WriteTarget {
        WriteTarget {
            tmp: self.dir.join(format!(".{name}.tmp")),
            frame: self.series.frame_path(index),
            frame_file: self.series.frame_name(index),
            index,
            name,
            notice,
        }
    }

    /// Renames the written temporary folder into place.
    pub fn publish(&mut self, target: &WriteTarget) -> Result<()> {
        let (dir, name, tmp) = (&self.dir, &target.name, &target.tmp);
        let fin = dir.join(name);
        // the same time written again (a re-run): the old folder stays whole until the new
        // one is in place; a kill between the two renames leaves `.name.old`, which the next
        // start puts back (recover_interrupted_writes)
        let old = fin.exists().then(|| dir.join(format!(".{name}.old")));
        if let Some(old) = &old {
            let _ = fs::remove_dir_all(old);
            crate::io::rename(&fin, old).map_err(|e| IoError::os(&fin, e))?;
        }
        crate::io::rename(tmp, &fin).map_err(|e| IoError::os(&fin, e))?;
        crate::io::sync_dir(dir)?;
        if let Some(old) = &old {
            let _ = fs::remove_dir_all(old);
        }
        Ok(())
    }

    /// The last stage, once the frame is written: the two series indices (a kill before they
    /// are rewritten leaves a folder without its frame, which the next start rebuilds,
    /// `rebuild_series`) and `purgeWrite`.
    pub fn finish(&mut self, target: WriteTarget, t: f64, fmt: FolderFormat) -> Result<Written> {
        self.series.push(target.frame_file, t)?;
        self.purge(fmt.purge_write)?;
        self.last_name = Some(target.name.clone());
        self.written.push(target.name.clone());
        Ok(Written {
            name: target.name,
            notice: target.notice,
        })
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
/// and flushed to the disk, ready to be renamed into place. The particles are listed in id
/// order.
fn write_folder(
    tmp: &Path,
    name: &str,
    cloud: &str,
    snap: &Snapshot,
    fmt: FolderFormat,
    order: &[u32],
) -> Result<()> {
    let ps = snap.particles;
    let lag = tmp.join("lagrangian").join(cloud);
    let loc = format!("{name}/lagrangian/{cloud}");
    for (object, data) in cloud_fields(ps, !ps.kappa.is_empty()) {
        ff::write_field_data(
            &lag.join(object),
            (&loc, object),
            (fmt.format, fmt.compressed),
            data,
            Some(order),
        )?;
    }
    write_uniform(tmp, name, snap)?;
    sync_folder(tmp)
}

/// `uniform/time`, `uniform/sph` and the further `uniform/` dictionaries of `snap` in the
/// temporary folder `tmp` of time folder `name`.
pub fn write_uniform(tmp: &Path, name: &str, snap: &Snapshot) -> Result<()> {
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
    Ok(())
}

/// Flushes the temporary folder's entries: the files are on the disk (write_atomic); their
/// folders' entries must be too before the rename publishes the folder.
pub fn sync_folder(tmp: &Path) -> Result<()> {
    for d in [
        tmp.join("lagrangian"),
        tmp.join("uniform"),
        tmp.to_path_buf(),
    ] {
        crate::io::sync_dir(&d)?;
    }
    Ok(())
}
