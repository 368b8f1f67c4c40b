//! The `forces` function object: the pressure and viscous force on solids and their moment
//! about a centre of rotation, `force.dat` and `moment.dat` with a row per sampled step.

use super::record_file::RecordFile;
use crate::case::control::Forces;
use crate::case::time_name::format_g;
use crate::case::Case;
use crate::error::Result;
use crate::io::IoError;
use crate::math::Vec3;
use crate::solver::SolidLoad;
use std::io::Write;
use std::path::Path;

/// One `forces` function object's files: the summed solids (index into `Stepper::loads`),
/// the centre of rotation and the two writers.
pub(super) struct ForceFiles {
    solids: Vec<usize>,
    cofr: Vec3,
    every: u64,
    pub(super) force: RecordFile,
    pub(super) moment: RecordFile,
}

impl ForceFiles {
    /// Creates `force.dat` and `moment.dat` in `dir`, each with its header (files that keep
    /// nothing unless `writes`).
    pub(super) fn open(case: &Case, fo: &Forces, dir: &Path, writes: bool) -> Result<Self> {
        let solids = fo
            .patches
            .iter()
            .map(|p| {
                case.geometry
                    .obstacles
                    .iter()
                    .position(|(n, _)| n == p)
                    .map_or(0, |k| k + 1)
            })
            .collect();
        let open = |file: &str, what: &str| -> Result<RecordFile> {
            let path = dir.join(file);
            let mut w = RecordFile::create_or_discard(&path, writes)?;
            let c = fo.cofr;
            writeln!(
                w,
                "# {what}\n# patches   : ({})\n# CofR      : ({} {} {})\n#\n# {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14} {:>14}",
                fo.patches.join(" "),
                c.x, c.y, c.z,
                "Time", "total_x", "total_y", "total_z", "pressure_x", "pressure_y",
                "pressure_z", "viscous_x", "viscous_y", "viscous_z"
            )
            .map_err(|e| IoError::os(&path, e))?;
            Ok(w)
        };
        Ok(Self {
            solids,
            cofr: fo.cofr,
            every: fo.every,
            force: open("force.dat", "Force [N]")?,
            moment: open("moment.dat", "Moment [N m]")?,
        })
    }

    /// Whether step `step` is one of its sampling steps.
    pub(super) fn samples_at(&self, step: u64) -> bool {
        step.is_multiple_of(self.every)
    }

    /// A row of each file at step `step`, when it is a sampling step and the solver sums
    /// `loads` (those of every solid over the whole domain).
    pub(super) fn sample(
        &mut self,
        loads: &[SolidLoad],
        t: f64,
        step: u64,
        prec: usize,
    ) -> std::io::Result<()> {
        if !self.samples_at(step) || loads.is_empty() {
            return Ok(());
        }
        // the moment about CofR from the moments about the origin: M_c = M_0 − c × F
        let c = [self.cofr.x as f64, self.cofr.y as f64, self.cofr.z as f64];
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let (mut fp, mut fv, mut mp, mut mv) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
        for &s in &self.solids {
            let l = &loads[s];
            for q in 0..3 {
                fp[q] += l.pressure[q];
                fv[q] += l.viscous[q];
                mp[q] += l.pressure_moment[q];
                mv[q] += l.viscous_moment[q];
            }
        }
        let (cp, cv) = (cross(c, fp), cross(c, fv));
        for q in 0..3 {
            mp[q] -= cp[q];
            mv[q] -= cv[q];
        }
        for (w, p, v) in [(&mut self.force, fp, fv), (&mut self.moment, mp, mv)] {
            write!(w, "{:>16}", format_g(t, 12))?;
            for q in 0..3 {
                write!(w, " {:>14}", format_g(p[q] + v[q], prec))?;
            }
            for x in p.iter().chain(v.iter()) {
                write!(w, " {:>14}", format_g(*x, prec))?;
            }
            writeln!(w)?;
        }
        Ok(())
    }
}
