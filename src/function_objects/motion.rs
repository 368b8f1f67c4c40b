//! The motion record of every obstacle in prescribed motion and every floating body:
//! `postProcessing/<name>/<start>/motion.dat`, one row per step, `Time x y z qw qx qy qz Ux Uy
//! Uz wx wy wz`: the body's reference point (the centre of its bounding box as given, moved; a
//! floating body's centre of mass), its orientation as a unit
//! quaternion, the velocity at the reference point and the angular velocity. Written for every
//! moving body, with or without `functions` in controlDict.

use super::record_file::RecordFile;
use crate::case::time_name::format_g;
use crate::error::Result;
use crate::io::IoError;
use crate::solver::Stepper;
use std::io::Write;
use std::path::Path;

/// One moving body's `motion.dat`.
pub(super) struct MotionFile {
    /// Index among the stepper's moving bodies.
    body: usize,
    pub(super) w: RecordFile,
}

impl MotionFile {
    /// Creates `motion.dat` in `dir` with its header, for moving body `body` named `name`,
    /// whose law is `law` (a file that keeps nothing unless `writes`).
    pub(super) fn open(
        body: usize,
        name: &str,
        law: &str,
        dir: &Path,
        writes: bool,
    ) -> Result<Self> {
        let path = dir.join("motion.dat");
        let mut w = RecordFile::create_or_discard(&path, writes)?;
        let cols = [
            "Time", "x", "y", "z", "qw", "qx", "qy", "qz", "Ux", "Uy", "Uz", "wx", "wy", "wz",
        ];
        // a floating body's reference point is its centre of mass
        let point = if law == crate::solver::motion::rigid_body::METHOD.name {
            "centre of mass"
        } else {
            "reference point"
        };
        let mut head = format!(
            "# Motion of {name} (type {law}): {point} [m], orientation quaternion, velocity [m/s], angular velocity [rad/s]\n#\n# {:>14}",
            cols[0]
        );
        for c in &cols[1..] {
            head.push_str(&format!(" {c:>14}"));
        }
        writeln!(w, "{head}").map_err(|e| IoError::os(&path, e))?;
        Ok(Self { body, w })
    }

    /// A row at time `t`: the body's state where the stepper has placed it.
    pub(super) fn sample(
        &mut self,
        stepper: &dyn Stepper,
        t: f64,
        prec: usize,
    ) -> std::io::Result<()> {
        let Some(m) = stepper.moving_solids() else {
            return Ok(());
        };
        let (body, s) = (&m.bodies()[self.body], &m.states[self.body]);
        let c = s.place(&body.centre);
        let u = s.velocity_at(&c);
        let q = s.rot.quaternion();
        let row = [
            c.x, c.y, c.z, q.w, q.i, q.j, q.k, u.x, u.y, u.z, s.omega.x, s.omega.y, s.omega.z,
        ];
        write!(self.w, "{:>16}", format_g(t, 12))?;
        for x in row {
            write!(self.w, " {:>14}", format_g(x, prec))?;
        }
        writeln!(self.w)
    }
}
