//! Writing field files, `uniform/time`, `uniform/sph`, other `uniform/` dictionaries and the
//! one-cell mesh, each through a
//! temporary name ([`crate::io::write_atomic_with`]).

use super::{stored_path, WriteFormat};
use crate::io::{write_atomic_with, IoError};
use crate::math::{Real, Vec3};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

fn header(
    w: &mut impl Write,
    format: WriteFormat,
    class: &str,
    location: &str,
    object: &str,
) -> io::Result<()> {
    let fmt = match format {
        WriteFormat::Ascii => "ascii",
        WriteFormat::Binary => "binary",
    };
    writeln!(
        w,
        "/*--------------------------------*- C++ -*----------------------------------*\\"
    )?;
    writeln!(
        w,
        "  sphwater {}: SPH water, OpenFOAM-compatible output",
        env!("CARGO_PKG_VERSION")
    )?;
    writeln!(
        w,
        "\\*---------------------------------------------------------------------------*/"
    )?;
    writeln!(
        w,
        "FoamFile\n{{\n    version     2.0;\n    format      {fmt};"
    )?;
    if format == WriteFormat::Binary {
        writeln!(w, "    arch        \"LSB;label=32;scalar=64\";")?;
    }
    writeln!(
        w,
        "    class       {class};\n    location    \"{location}\";\n    object      {object};\n}}"
    )?;
    writeln!(
        w,
        "// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //\n"
    )
}

/// The writer of one field file: straight into the temporary file, or through gzip.
enum FieldOut<'a> {
    Plain(&'a mut BufWriter<File>),
    Gzip(BufWriter<flate2::write::GzEncoder<&'a mut BufWriter<File>>>),
}

impl Write for FieldOut<'_> {
    #[inline]
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            FieldOut::Plain(w) => w.write(buf),
            FieldOut::Gzip(w) => w.write(buf),
        }
    }
    #[inline]
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match self {
            FieldOut::Plain(w) => w.write_all(buf),
            FieldOut::Gzip(w) => w.write_all(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            FieldOut::Plain(w) => w.flush(),
            FieldOut::Gzip(w) => w.flush(),
        }
    }
}

/// Writes a field file atomically (temporary name, fsync, rename), gzip-compressed under
/// `NAME.gz` when `compressed`.
fn write_field_file(
    path: &Path,
    compressed: bool,
    f: impl FnOnce(&mut FieldOut) -> io::Result<()>,
) -> Result<(), IoError> {
    write_atomic_with(&stored_path(path, compressed), |w| {
        if !compressed {
            return f(&mut FieldOut::Plain(w));
        }
        // zlib's default level, as OpenFOAM's gzstream uses
        let gz = flate2::write::GzEncoder::new(w, flate2::Compression::default());
        let mut out = FieldOut::Gzip(BufWriter::with_capacity(1 << 16, gz));
        f(&mut out)?;
        let FieldOut::Gzip(b) = out else {
            unreachable!("built as Gzip above")
        };
        b.into_inner().map_err(|e| e.into_error())?.finish()?;
        Ok(())
    })
}

/// The order a field file lists the particles in: `None` as they lie in memory, `Some(order)`
/// the particles `order[0], order[1], …` (the canonical id order of a time folder,
/// [`crate::io::id_order`]).
pub type Order<'a> = Option<&'a [u32]>;

/// The `k`-th index of `order` over `n` values.
#[inline]
fn at(order: Order, k: usize) -> usize {
    order.map_or(k, |o| o[k] as usize)
}

/// What one field file holds: `positions` (the classic Cloud format, every particle in cell 0)
/// or a field of one element type.
#[derive(Clone, Copy)]
pub enum FieldData<'a> {
    /// `positions`.
    Positions(&'a [Vec3]),
    /// A `vectorField`.
    Vectors(&'a [Vec3]),
    /// A `scalarField`.
    Scalars(&'a [Real]),
    /// A `labelField`.
    Labels(&'a [u32]),
}

impl FieldData<'_> {
    /// Values in the file.
    pub fn len(&self) -> usize {
        match self {
            FieldData::Positions(v) | FieldData::Vectors(v) => v.len(),
            FieldData::Scalars(v) => v.len(),
            FieldData::Labels(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The file's header and the list's opening (`N\n(\n` ascii, `N\n(` binary) for a list
    /// of `n` values in all; the bytes a file begins with, before its values.
    pub fn head(&self, format: WriteFormat, location: &str, object: &str, n: u64) -> Vec<u8> {
        let mut w = Vec::new();
        let (format, class) = match self {
            FieldData::Positions(_) => (WriteFormat::Ascii, "Cloud<passiveParticle>"),
            FieldData::Vectors(_) => (format, Vec3::CLASS),
            FieldData::Scalars(_) => (format, Real::CLASS),
            FieldData::Labels(_) => (format, u32::CLASS),
        };
        // writes into a Vec cannot fail
        let _ = header(&mut w, format, class, location, object);
        let _ = match format {
            WriteFormat::Ascii => writeln!(w, "{n}\n("),
            WriteFormat::Binary => write!(w, "{n}\n("),
        };
        w
    }

    /// Writes values `range` (in `order`) as the file lists them.
    pub fn write_values(
        &self,
        w: &mut impl Write,
        format: WriteFormat,
        order: Order,
        range: std::ops::Range<usize>,
    ) -> io::Result<()> {
        fn each<T: FieldValue>(
            w: &mut impl Write,
            format: WriteFormat,
            data: &[T],
            order: Order,
            range: std::ops::Range<usize>,
        ) -> io::Result<()> {
            for k in range {
                let v = data[at(order, k)];
                match format {
                    WriteFormat::Ascii => v.write_ascii(w)?,
                    WriteFormat::Binary => v.write_binary(w)?,
                }
            }
            Ok(())
        }
        match *self {
            FieldData::Positions(x) => {
                for k in range {
                    let p = x[at(order, k)];
                    writeln!(w, "({} {} {}) 0", p.x, p.y, p.z)?;
                }
                Ok(())
            }
            FieldData::Vectors(v) => each(w, format, v, order, range),
            FieldData::Scalars(v) => each(w, format, v, order, range),
            FieldData::Labels(v) => each(w, format, v, order, range),
        }
    }
}

/// The bytes a field file ends with, after its values.
pub const FIELD_TAIL: &[u8] = b")\n\n";

/// Writes a field file of `data` in `order`: `positions` in the classic Cloud format (always
/// ascii), a `vectorField`, `scalarField` or `labelField` in `format` (ascii `N ( v … )` or
/// binary `N(<raw bytes>)`). Gzip-compressed under `NAME.gz` when `compressed`.
pub fn write_field_data(
    path: &Path,
    (location, object): (&str, &str),
    (format, compressed): (WriteFormat, bool),
    data: FieldData,
    order: Order,
) -> Result<(), IoError> {
    write_field_file(path, compressed, |w| {
        let n = data.len();
        w.write_all(&data.head(format, location, object, n as u64))?;
        data.write_values(w, format, order, 0..n)?;
        w.write_all(FIELD_TAIL)
    })
}

/// Writes `positions` in the classic Cloud format, every particle in cell 0.
pub fn write_positions(
    path: &Path,
    location: &str,
    compressed: bool,
    x: &[Vec3],
) -> Result<(), IoError> {
    write_field_data(
        path,
        (location, "positions"),
        (WriteFormat::Ascii, compressed),
        FieldData::Positions(x),
        None,
    )
}

/// An element type of an OpenFOAM field file.
pub trait FieldValue: Copy {
    /// The file's `class` (`vectorField`, `scalarField`, `labelField`).
    const CLASS: &'static str;
    /// Ascii form of one element (shortest round-trip form for floats).
    fn write_ascii(&self, w: &mut impl Write) -> io::Result<()>;
    /// Binary form: doubles for floats, 32-bit labels.
    fn write_binary(&self, w: &mut impl Write) -> io::Result<()>;
    /// A field file of these values.
    fn field_data(data: &[Self]) -> FieldData<'_>;
}

impl FieldValue for Vec3 {
    const CLASS: &'static str = "vectorField";
    fn field_data(data: &[Self]) -> FieldData<'_> {
        FieldData::Vectors(data)
    }
    fn write_ascii(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(w, "({} {} {})", self.x, self.y, self.z)
    }
    fn write_binary(&self, w: &mut impl Write) -> io::Result<()> {
        for c in [self.x, self.y, self.z] {
            w.write_all(&(c as f64).to_le_bytes())?;
        }
        Ok(())
    }
}

impl FieldValue for Real {
    const CLASS: &'static str = "scalarField";
    fn field_data(data: &[Self]) -> FieldData<'_> {
        FieldData::Scalars(data)
    }
    fn write_ascii(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(w, "{self}")
    }
    fn write_binary(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(&(*self as f64).to_le_bytes())
    }
}

impl FieldValue for u32 {
    const CLASS: &'static str = "labelField";
    fn field_data(data: &[Self]) -> FieldData<'_> {
        FieldData::Labels(data)
    }
    fn write_ascii(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(w, "{self}")
    }
    fn write_binary(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(&(*self as i32).to_le_bytes())
    }
}

/// Writes a field file of `data` in its natural order ([`write_field_data`]).
pub fn write_field<T: FieldValue>(
    path: &Path,
    location: &str,
    object: &str,
    format: WriteFormat,
    compressed: bool,
    data: &[T],
) -> Result<(), IoError> {
    let fd = T::field_data(data);
    write_field_data(path, (location, object), (format, compressed), fd, None)
}

/// Writes `<time>/uniform/time` as OpenFOAM does (value, name, index, deltaT, deltaT0).
pub fn write_uniform_time(
    path: &Path,
    location: &str,
    value: f64,
    name: &str,
    index: u64,
    dt: f64,
) -> Result<(), IoError> {
    write_atomic_with(path, |w| {
        header(w, WriteFormat::Ascii, "dictionary", location, "time")?;
        writeln!(w, "value           {value:?};\nname            \"{name}\";\nindex           {index};\ndeltaT          {dt:?};\ndeltaT0         {dt:?};")
    })
}

/// Writes `<time>/uniform/sph`: the particle spacing \[m\] and mass \[kg\] the state was computed
/// with, so a restart after `particleSpacing` (or anything else the mass follows: the density
/// `rho`, the kernel) changed is refused rather than run with particles of one size and a mass
/// of another.
pub fn write_uniform_sph(
    path: &Path,
    location: &str,
    spacing: Real,
    mass: Real,
) -> Result<(), IoError> {
    write_atomic_with(path, |w| {
        header(w, WriteFormat::Ascii, "dictionary", location, "sph")?;
        writeln!(w, "particleSpacing {spacing:?};\nparticleMass    {mass:?};")
    })
}

/// Writes a dictionary `<time>/uniform/<object>` whose entries (after the header) are `body`.
pub fn write_uniform_dict(
    path: &Path,
    location: &str,
    object: &str,
    body: &str,
) -> Result<(), IoError> {
    write_atomic_with(path, |w| {
        header(w, WriteFormat::Ascii, "dictionary", location, object)?;
        write!(w, "{body}")
    })
}

/// Writes the one-cell `constant/polyMesh` of the box `[lo, hi]` and an empty `case.foam`.
pub fn write_box_mesh(case: &Path, lo: Vec3, hi: Vec3) -> Result<(), IoError> {
    let dir = case.join("constant").join("polyMesh");
    let loc = "constant/polyMesh";
    let (a, b) = (lo.map(|v| v as f64), hi.map(|v| v as f64));
    let pts = [
        [a.x, a.y, a.z],
        [b.x, a.y, a.z],
        [b.x, b.y, a.z],
        [a.x, b.y, a.z],
        [a.x, a.y, b.z],
        [b.x, a.y, b.z],
        [b.x, b.y, b.z],
        [a.x, b.y, b.z],
    ];
    // outward-pointing faces (right-hand rule), OpenFOAM hex ordering
    let faces = [
        [0, 4, 7, 3],
        [1, 2, 6, 5],
        [0, 1, 5, 4],
        [3, 7, 6, 2],
        [0, 3, 2, 1],
        [4, 5, 6, 7],
    ];
    write_atomic_with(&dir.join("points"), |w| {
        header(w, WriteFormat::Ascii, "vectorField", loc, "points")?;
        writeln!(w, "8\n(")?;
        for p in pts {
            writeln!(w, "({} {} {})", p[0], p[1], p[2])?;
        }
        writeln!(w, ")\n")
    })?;
    write_atomic_with(&dir.join("faces"), |w| {
        header(w, WriteFormat::Ascii, "faceList", loc, "faces")?;
        writeln!(w, "6\n(")?;
        for f in faces {
            writeln!(w, "4({} {} {} {})", f[0], f[1], f[2], f[3])?;
        }
        writeln!(w, ")\n")
    })?;
    write_atomic_with(&dir.join("owner"), |w| {
        header(w, WriteFormat::Ascii, "labelList", loc, "owner")?;
        writeln!(w, "6\n(\n0\n0\n0\n0\n0\n0\n)\n")
    })?;
    write_atomic_with(&dir.join("neighbour"), |w| {
        header(w, WriteFormat::Ascii, "labelList", loc, "neighbour")?;
        writeln!(w, "0\n(\n)\n")
    })?;
    write_atomic_with(&dir.join("boundary"), |w| {
        header(w, WriteFormat::Ascii, "polyBoundaryMesh", loc, "boundary")?;
        writeln!(w, "1\n(\n    walls\n    {{\n        type            wall;\n        inGroups        List<word> 1(wall);\n        nFaces          6;\n        startFace       0;\n    }}\n)\n")
    })?;
    write_atomic_with(&case.join("case.foam"), |_| Ok(()))
}
