//! The `probes` function object: pressure, density or velocity at fixed points, one file per
//! field and a row per sampled step.

use super::record_file::RecordFile;
use super::Sampler;
use crate::case::control::Probes;
use crate::case::time_name::format_g;
use crate::case::Case;
use crate::error::Result;
use crate::geometry::Solid;
use crate::io::IoError;
use crate::math::{Real, Vec3};
use std::io::Write;
use std::path::Path;

/// One `probes` function object: its points, its sampling interval in steps and one file per
/// field.
pub(super) struct ProbeSet {
    locations: Vec<Vec3>,
    every: u64,
    pub(super) files: Vec<(String, RecordFile)>,
}

impl ProbeSet {
    /// Creates the files in `dir`, each with its header (files that keep nothing unless
    /// `writes`, [`RecordFile::create_or_discard`]).
    pub(super) fn open(pr: &Probes, dir: &Path, writes: bool) -> Result<Self> {
        let mut files = Vec::new();
        for f in &pr.fields {
            let path = dir.join(f);
            let mut w = RecordFile::create_or_discard(&path, writes)?;
            let io = |e| IoError::os(&path, e);
            for (k, x) in pr.locations.iter().enumerate() {
                writeln!(w, "# Probe {k} ({} {} {})", x.x, x.y, x.z).map_err(io)?;
            }
            write!(w, "# {:>14}", "Probe").map_err(io)?;
            for k in 0..pr.locations.len() {
                write!(w, " {k:>14}").map_err(io)?;
            }
            writeln!(w, "\n# {:>14}", "Time").map_err(io)?;
            files.push((f.clone(), w));
        }
        Ok(Self {
            locations: pr.locations.clone(),
            every: pr.every,
            files,
        })
    }

    /// A row per field at step `step`, when it is a sampling step (collective in a decomposed
    /// run, [`Sampler`]).
    pub(super) fn sample(
        &mut self,
        at: &dyn Sampler,
        t: f64,
        step: u64,
        prec: usize,
    ) -> std::io::Result<()> {
        if !step.is_multiple_of(self.every) {
            return Ok(());
        }
        let vals: Vec<_> = at
            .values(&self.locations)
            .into_iter()
            // a dry point (in air) reads nan, distinct from a wet point at p = 0
            .map(|v| v.unwrap_or((Real::NAN, Vec3::repeat(Real::NAN), Real::NAN)))
            .collect();
        for (field, w) in self.files.iter_mut() {
            write!(w, "{:>16}", format_g(t, 12))?;
            for (p, u, rho) in &vals {
                match field.as_str() {
                    "p" => write!(w, " {:>14}", format_g(*p as f64, prec))?,
                    "rho" => write!(w, " {:>14}", format_g(*rho as f64, prec))?,
                    _ => write!(
                        w,
                        " ({} {} {})",
                        format_g(u.x as f64, prec),
                        format_g(u.y as f64, prec),
                        format_g(u.z as f64, prec)
                    )?,
                }
            }
            writeln!(w)?;
        }
        Ok(())
    }
}

/// The warnings for probe points outside the domain or inside an obstacle (they read nan while
/// dry, so they are not errors).
pub fn location_warnings(case: &Case) -> Vec<String> {
    let g = &case.geometry;
    let mut out = Vec::new();
    for pr in &case.control.probes {
        for x in &pr.locations {
            let where_ = if !g.domain.contains(x) {
                Some("outside the domain".to_string())
            } else {
                g.obstacles
                    .iter()
                    .find(|(_, o)| match o {
                        Solid::Box(b) => (0..3).all(|k| x[k] > b.min[k] && x[k] < b.max[k]),
                        Solid::Mesh(m) => m.contains(x),
                    })
                    .map(|(n, _)| format!("inside obstacle '{n}'"))
            };
            if let Some(w) = where_ {
                out.push(format!(
                    "system/controlDict: probe ({} {} {}) of '{}' is {w}; it will read nan",
                    x.x, x.y, x.z, pr.name
                ));
            }
        }
    }
    out
}
