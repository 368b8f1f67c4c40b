//! The `interfaceHeight` function object: the height of the free surface above the floor and
//! above fixed locations, `height.dat` with a row per sampled step.

use super::record_file::RecordFile;
use super::Sampler;
use crate::case::control::InterfaceHeight;
use crate::case::time_name::format_g;
use crate::case::Case;
use crate::error::Result;
use crate::io::IoError;
use crate::math::{Real, Vec3};
use std::io::Write;
use std::path::Path;

/// One `interfaceHeight` function object: for each location, the fluid fraction is integrated
/// along the vertical (−g) line through it, from the domain's floor to its top, in steps of
/// Δx/4 (as OpenFOAM integrates alpha; solids on the line count as filled): `hB` is the height
/// of the free surface above the floor, `hL` above the location.
pub(super) struct HeightFile {
    locations: Vec<Vec3>,
    every: u64,
    up: Vec3,
    floor: Real,
    top: Real,
    ds: Real,
    pub(super) w: RecordFile,
}

/// The upward direction (against gravity; +y without gravity) and the heights of the domain's
/// lowest and highest corners along it.
pub(super) fn vertical_extent(case: &Case) -> (Vec3, Real, Real) {
    let g = crate::math::vec3(case.physical.g);
    let up = if g.norm() > 0.0 {
        -g / g.norm()
    } else {
        Vec3::y()
    };
    let d = &case.geometry.domain;
    let corners: Vec<Real> = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { d.min.x } else { d.max.x },
                if i & 2 == 0 { d.min.y } else { d.max.y },
                if i & 4 == 0 { d.min.z } else { d.max.z },
            )
            .dot(&up)
        })
        .collect();
    let floor = corners.iter().copied().fold(Real::MAX, Real::min);
    let top = corners.iter().copied().fold(Real::MIN, Real::max);
    (up, floor, top)
}

impl HeightFile {
    /// Creates `height.dat` in `dir` with its header (a file that keeps nothing unless
    /// `writes`); `extent` is [`vertical_extent`].
    pub(super) fn open(
        case: &Case,
        fo: &InterfaceHeight,
        dir: &Path,
        (up, floor, top): (Vec3, Real, Real),
        writes: bool,
    ) -> Result<Self> {
        let path = dir.join("height.dat");
        let mut w = RecordFile::create_or_discard(&path, writes)?;
        let io = |e| IoError::os(&path, e);
        writeln!(
            w,
            "# Interface height [m]: hB above the floor, hL above the location"
        )
        .map_err(io)?;
        for (k, x) in fo.locations.iter().enumerate() {
            writeln!(w, "# Location {k} ({} {} {})", x.x, x.y, x.z).map_err(io)?;
        }
        write!(w, "# {:>14}", "Time").map_err(io)?;
        for k in 0..fo.locations.len() {
            write!(w, " {:>14} {:>14}", format!("hB{k}"), format!("hL{k}")).map_err(io)?;
        }
        writeln!(w).map_err(io)?;
        Ok(Self {
            locations: fo.locations.clone(),
            every: fo.every,
            up,
            floor,
            top,
            ds: 0.25 * case.sph.spacing as Real,
            w,
        })
    }

    /// Points on each location's line.
    fn line_len(&self) -> usize {
        ((self.top - self.floor) / self.ds).ceil() as usize
    }

    /// The points along the vertical line through location `x0`, floor to top, `ds` apart.
    fn line(&self, x0: &Vec3) -> impl Iterator<Item = Vec3> + '_ {
        let h0 = x0.dot(&self.up);
        let base = x0 - self.up * (h0 - self.floor);
        (0..self.line_len()).map(move |k| base + self.up * ((k as Real + 0.5) * self.ds))
    }

    /// A row at step `step`, when it is a sampling step (collective in a decomposed run,
    /// [`Sampler`]: every location's line in one call).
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
        let points: Vec<Vec3> = self.locations.iter().flat_map(|x| self.line(x)).collect();
        let fractions = at.fractions(&points);
        let n = self.line_len();
        write!(self.w, "{:>16}", format_g(t, 12))?;
        for (k, x0) in self.locations.iter().enumerate() {
            let line = &fractions[k * n..(k + 1) * n];
            let h0 = x0.dot(&self.up);
            // a solid counts as filled: the line's "interface" is the top of the water or of
            // the solid beneath it, whichever is higher
            let hb = line.iter().fold(0.0f64, |hb, f| {
                hb + f.unwrap_or(1.0) as f64 * self.ds as f64
            });
            let hl = hb - (h0 - self.floor) as f64;
            write!(
                self.w,
                " {:>14} {:>14}",
                format_g(hb, prec),
                format_g(hl, prec)
            )?;
        }
        writeln!(self.w)
    }
}
