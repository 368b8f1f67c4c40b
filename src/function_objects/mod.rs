//! The controlDict's function objects, sampled by the time loop: `probes` ([`probes`]),
//! `forces` (`forces.rs`) and `interfaceHeight` (`interface_height.rs`), and the motion record
//! of every moving obstacle (`motion.rs`). Each writes
//! `postProcessing/<name>/<startTime>/` files through `record_file.rs`, in whole rows that
//! reach the disk at the write times.

mod forces;
mod interface_height;
mod motion;
pub mod probes;
mod record_file;

use crate::case::Case;
use crate::error::Result;
use crate::io::IoError;
use crate::solver::Stepper;
use forces::ForceFiles;
use interface_height::HeightFile;
use motion::MotionFile;
use probes::ProbeSet;
use record_file::RecordFile;
use std::fs;
use std::path::PathBuf;

/// Every function object of a run with its open files.
pub struct FunctionObjects {
    root: PathBuf,
    probes: Vec<ProbeSet>,
    forces: Vec<ForceFiles>,
    heights: Vec<HeightFile>,
    /// `motion.dat` of every moving obstacle.
    motions: Vec<MotionFile>,
    precision: usize,
}

/// `postProcessing/<name>/<startTime>/`, created.
fn function_dir(case: &Case, name: &str, start_name: &str) -> Result<PathBuf> {
    let dir = case.dir.join("postProcessing").join(name).join(start_name);
    fs::create_dir_all(&dir).map_err(|e| IoError::os(&dir, e))?;
    Ok(dir)
}

impl FunctionObjects {
    /// Opens the files of every function object of the case for a run starting at the time
    /// folder `start_name`. Until the first write time they stay under temporary names.
    pub fn open(case: &Case, start_name: &str) -> Result<Self> {
        let c = &case.control;
        let mut probes = Vec::new();
        for pr in &c.probes {
            probes.push(ProbeSet::open(
                pr,
                &function_dir(case, &pr.name, start_name)?,
            )?);
        }
        let mut forces = Vec::new();
        for fo in &c.forces {
            let dir = function_dir(case, &fo.name, start_name)?;
            forces.push(ForceFiles::open(case, fo, &dir)?);
        }
        let extent = interface_height::vertical_extent(case);
        let mut heights = Vec::new();
        for fo in &c.heights {
            let dir = function_dir(case, &fo.name, start_name)?;
            heights.push(HeightFile::open(case, fo, &dir, extent)?);
        }
        let mut motions = Vec::new();
        for (k, m) in case.motions.iter().enumerate() {
            let dir = function_dir(case, &m.name, start_name)?;
            motions.push(MotionFile::open(k, &m.name, m.law.name(), &dir)?);
        }
        Ok(Self {
            root: case.dir.join("postProcessing"),
            probes,
            forces,
            heights,
            motions,
            precision: c.write_precision,
        })
    }

    /// The function objects of a rank of a decomposed run other than the first: the probes'
    /// points without files (the rank takes part in their sampling), nothing else (the
    /// decomposed run refuses the other function objects, [`parallel_unsupported`]).
    pub fn ghost(case: &Case) -> Self {
        Self {
            root: case.dir.join("postProcessing"),
            probes: case.control.probes.iter().map(ProbeSet::ghost).collect(),
            forces: Vec::new(),
            heights: Vec::new(),
            motions: Vec::new(),
            precision: case.control.write_precision,
        }
    }

    fn sample(
        &mut self,
        stepper: &dyn Stepper,
        at: Option<&probes::PointValues>,
        t: f64,
        step: u64,
    ) -> std::io::Result<()> {
        let prec = self.precision;
        let serial = probes::stepper_values(stepper);
        let at = at.unwrap_or(&serial);
        // every probe set is sampled (a decomposed run's sampling is collective) before an
        // error is returned
        let mut first_error = None;
        for p in &mut self.probes {
            if let Err(e) = p.sample(at, t, step, prec) {
                first_error.get_or_insert(e);
            }
        }
        if let Some(e) = first_error {
            return Err(e);
        }
        for h in &mut self.heights {
            h.sample(stepper, t, step, prec)?;
        }
        for f in &mut self.forces {
            f.sample(stepper, t, step, prec)?;
        }
        for m in &mut self.motions {
            m.sample(stepper, t, prec)?;
        }
        Ok(())
    }

    /// Samples at step `step` (rows in memory; to the files once they pass a MiB).
    pub fn record(&mut self, stepper: &dyn Stepper, t: f64, step: u64) -> Result<()> {
        self.record_with(stepper, None, t, step)
    }

    /// [`FunctionObjects::record`] with the probes' values from `at` (a decomposed run's).
    pub fn record_with(
        &mut self,
        stepper: &dyn Stepper,
        at: Option<&probes::PointValues>,
        t: f64,
        step: u64,
    ) -> Result<()> {
        // rows go to memory first: only a commit touches the disk
        self.sample(stepper, at, t, step)
            .map_err(|e| IoError::os(&self.root, e))?;
        self.each(RecordFile::commit_if_large)
    }

    /// Commits every file's rows (at a write time).
    pub fn flush(&mut self) -> Result<()> {
        self.each(RecordFile::commit)
    }

    fn each(&mut self, mut f: impl FnMut(&mut RecordFile) -> std::io::Result<()>) -> Result<()> {
        let mut all: Vec<&mut RecordFile> = Vec::new();
        for ps in &mut self.probes {
            all.extend(ps.files.iter_mut().map(|(_, w)| w));
        }
        for fo in &mut self.forces {
            all.push(&mut fo.force);
            all.push(&mut fo.moment);
        }
        all.extend(self.heights.iter_mut().map(|h| &mut h.w));
        all.extend(self.motions.iter_mut().map(|m| &mut m.w));
        for w in all {
            f(w).map_err(|e| IoError::os(&w.path, e))?;
        }
        Ok(())
    }
}

/// The first function object a decomposed run cannot sample yet (forces, interface heights),
/// as `(type, name)`.
pub fn parallel_unsupported(case: &Case) -> Option<(&'static str, String)> {
    let c = &case.control;
    c.forces
        .first()
        .map(|f| ("forces", f.name.clone()))
        .or_else(|| {
            c.heights
                .first()
                .map(|h| ("interfaceHeight", h.name.clone()))
        })
}

/// Removes the unpublished files of killed runs' function objects
/// (`postProcessing/<name>/<start>/.FILE.tmp`).
pub fn remove_temporaries(case: &Case) {
    let c = &case.control;
    let names = c
        .probes
        .iter()
        .map(|p| &p.name)
        .chain(c.forces.iter().map(|f| &f.name))
        .chain(c.heights.iter().map(|h| &h.name))
        .chain(case.motions.iter().map(|m| &m.name));
    for name in names {
        let Ok(starts) = fs::read_dir(case.dir.join("postProcessing").join(name)) else {
            continue;
        };
        for start in starts.flatten() {
            let Ok(files) = fs::read_dir(start.path()) else {
                continue;
            };
            for f in files.flatten() {
                let n = f.file_name().to_string_lossy().into_owned();
                if n.starts_with('.') && n.ends_with(".tmp") {
                    let _ = fs::remove_file(f.path());
                }
            }
        }
    }
}
