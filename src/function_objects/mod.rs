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
use crate::math::{Real, Vec3};
use crate::solver::{SolidLoad, Stepper};
use forces::ForceFiles;
use interface_height::HeightFile;
use motion::MotionFile;
use probes::ProbeSet;
use record_file::RecordFile;
use std::fs;
use std::path::PathBuf;

/// What the function objects read from the system at a sampling step: the serial stepper
/// itself, or in a decomposed run every rank together (each method is then collective: every
/// rank calls it with the same arguments, in the same order, and gets the same answer).
pub trait Sampler {
    /// The stepper (a decomposed rank's, over its window: what every rank holds alike, such as
    /// the moving solids' state).
    fn stepper(&self) -> &dyn Stepper;
    /// `(p, U, ρ)` at the points, `None` where dry ([`Stepper::sample`]).
    fn values(&self, xs: &[Vec3]) -> Vec<Option<(Real, Vec3, Real)>>;
    /// The fluid fraction at the points, `None` inside a solid ([`Stepper::fraction`]).
    fn fractions(&self, xs: &[Vec3]) -> Vec<Option<Real>>;
    /// The loads on every solid from the whole fluid ([`Stepper::loads`]).
    fn loads(&self) -> Vec<SolidLoad>;
}

/// The serial run's [`Sampler`]: the stepper, which holds every particle.
pub struct Whole<'a>(pub &'a dyn Stepper);

impl Sampler for Whole<'_> {
    fn stepper(&self) -> &dyn Stepper {
        self.0
    }
    fn values(&self, xs: &[Vec3]) -> Vec<Option<(Real, Vec3, Real)>> {
        xs.iter().map(|x| self.0.sample(x)).collect()
    }
    fn fractions(&self, xs: &[Vec3]) -> Vec<Option<Real>> {
        xs.iter().map(|x| self.0.fraction(x)).collect()
    }
    fn loads(&self) -> Vec<SolidLoad> {
        self.0.loads().to_vec()
    }
}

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

/// `postProcessing/<name>/<startTime>/`, created when `writes`.
fn function_dir(case: &Case, name: &str, start_name: &str, writes: bool) -> Result<PathBuf> {
    let dir = case.dir.join("postProcessing").join(name).join(start_name);
    if writes {
        fs::create_dir_all(&dir).map_err(|e| IoError::os(&dir, e))?;
    }
    Ok(dir)
}

impl FunctionObjects {
    /// Opens the files of every function object of the case for a run starting at the time
    /// folder `start_name`. Until the first write time they stay under temporary names.
    pub fn open(case: &Case, start_name: &str) -> Result<Self> {
        Self::open_on(case, start_name, true)
    }

    /// [`FunctionObjects::open`] on a rank of a decomposed run: the first rank (`writes`)
    /// writes the files; the others sample alike, since the sampling is collective, into files
    /// that keep nothing.
    pub fn open_on(case: &Case, start_name: &str, writes: bool) -> Result<Self> {
        let c = &case.control;
        let dir = |name: &str| function_dir(case, name, start_name, writes);
        let mut probes = Vec::new();
        for pr in &c.probes {
            probes.push(ProbeSet::open(pr, &dir(&pr.name)?, writes)?);
        }
        let mut forces = Vec::new();
        for fo in &c.forces {
            forces.push(ForceFiles::open(case, fo, &dir(&fo.name)?, writes)?);
        }
        let extent = interface_height::vertical_extent(case);
        let mut heights = Vec::new();
        for fo in &c.heights {
            heights.push(HeightFile::open(case, fo, &dir(&fo.name)?, extent, writes)?);
        }
        let mut motions = Vec::new();
        for (k, m) in case.motions.iter().enumerate() {
            let law = m.law.name();
            motions.push(MotionFile::open(k, &m.name, law, &dir(&m.name)?, writes)?);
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

    fn sample(&mut self, at: &dyn Sampler, t: f64, step: u64) -> std::io::Result<()> {
        let prec = self.precision;
        // every function object is sampled (a decomposed run's sampling is collective) before
        // an error is returned
        let mut first_error = None;
        let mut keep = |r: std::io::Result<()>| {
            if let Err(e) = r {
                first_error.get_or_insert(e);
            }
        };
        for p in &mut self.probes {
            keep(p.sample(at, t, step, prec));
        }
        for h in &mut self.heights {
            keep(h.sample(at, t, step, prec));
        }
        if self.forces.iter().any(|f| f.samples_at(step)) {
            let loads = at.loads();
            for f in &mut self.forces {
                keep(f.sample(&loads, t, step, prec));
            }
        }
        for m in &mut self.motions {
            keep(m.sample(at.stepper(), t, prec));
        }
        first_error.map_or(Ok(()), Err)
    }

    /// Samples at step `step` (rows in memory; to the files once they pass a MiB), from the
    /// serial stepper or a decomposed run's ranks ([`Sampler`]).
    pub fn record(&mut self, at: &dyn Sampler, t: f64, step: u64) -> Result<()> {
        // rows go to memory first: only a commit touches the disk
        self.sample(at, t, step)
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
