//! OpenFOAM lagrangian fields: `<time>/lagrangian/<cloud>/{positions,U,rho,p,origId}` and
//! `<time>/uniform/time`, plus the one-cell `constant/polyMesh` and `case.foam` that let
//! ParaView's built-in OpenFOAM reader (vtkOpenFOAMReader) show the particles.
//!
//! `positions` is always written in the classic `(x y z) celli` ascii format with class
//! `Cloud<passiveParticle>`: that is the form vtkOpenFOAMReader reads. The other fields follow
//! `writeFormat`: ascii, or OpenFOAM binary (`N(` raw little-endian doubles / 32-bit labels `)`).
//!
//! Ascii values are written in the shortest form that reads back to the same `f32`, whatever
//! `writePrecision` says, so that a restart continues bit for bit.
//!
//! With `writeCompression on` every field file (positions included) is written gzip-compressed
//! as `NAME.gz`, as OpenFOAM writes it; `uniform/time` stays plain text. The readers take
//! `NAME` or, when it is absent, `NAME.gz` ([`find_field`]), so a restart or `sph-surface` reads
//! either form; line numbers in their messages count lines of the decompressed text.
//!
//! The readers accept what the writer produces and the OpenFOAM list forms around it (`N(...)`,
//! `N{v}`, `0()`, a bare binary `0`), and refuse anything else with an
//! [`IoError::Format`](crate::io::IoError::Format) naming the file, the line and what was
//! expected: a truncated or incomplete entry, a list not
//! closed by `)` or followed by more data, a count that differs from the declared size, a binary
//! body of the wrong byte count, a non-finite value, a negative or non-integer label.
//!
//! Writing is in `write.rs`, reading in `read.rs`; the `FoamFile` header of a field file is read
//! with the dictionary parser of [`crate::case::foam`].

mod read;
mod write;

pub use read::{read_label_field, read_positions, read_scalar_field, read_vector_field};
pub use write::{
    write_box_mesh, write_field, write_positions, write_uniform_dict, write_uniform_sph,
    write_uniform_time, FieldValue,
};

use std::path::{Path, PathBuf};

/// `writeFormat` of the controlDict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WriteFormat {
    /// Human-readable text.
    Ascii,
    /// OpenFOAM binary lists (little endian, label 32 bit, scalar 64 bit).
    Binary,
}

/// The name a field file `path` is stored under: `NAME.gz` when compressed.
pub fn stored_path(path: &Path, compressed: bool) -> PathBuf {
    if !compressed {
        return path.to_path_buf();
    }
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".gz");
    path.with_file_name(name)
}

/// The field file `path` as stored: `path` itself, else `path.gz`; `None` when neither is a
/// file. The plain file is taken first, as OpenFOAM's file lookup does.
pub fn find_field(path: &Path) -> Option<PathBuf> {
    if path.is_file() {
        return Some(path.to_path_buf());
    }
    let gz = stored_path(path, true);
    gz.is_file().then_some(gz)
}
