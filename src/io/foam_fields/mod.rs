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
    write_box_mesh, write_field, write_field_data, write_positions, write_uniform_dict,
    write_uniform_sph, write_uniform_time, FieldData, FieldValue, Order, FIELD_TAIL,
};

use crate::io::IoError;
use crate::memory::{reserve, AllocError};
use std::io::Read;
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

/// Reads the rest of `file` (the field file `path`) into `bytes`, whose room is reserved
/// fallibly at the file's size: a file too big for the memory is an [`IoError::Memory`] naming
/// it, the bytes and the `particles` its header declares (0: not read yet).
fn read_rest(
    file: &mut std::fs::File,
    path: &Path,
    bytes: &mut Vec<u8>,
    particles: usize,
) -> Result<(), IoError> {
    let len = file.metadata().map_err(|e| IoError::os(path, e))?.len();
    reserve(bytes, len as usize, "the field file", particles).map_err(|e| memory(path, e))?;
    // sized to the file, so the read does not grow the buffer (a file that grows meanwhile
    // grows it as usual)
    file.read_to_end(bytes).map_err(|e| IoError::os(path, e))?;
    Ok(())
}

/// Appends to `buf` what `r` gives, up to `limit` bytes more, growing `buf` by doubling through
/// fallible reservations (an [`IoError::Memory`] naming `path` and the `particles`); a read
/// error is `read_err`'s.
fn read_fallibly(
    r: &mut impl Read,
    limit: u64,
    buf: &mut Vec<u8>,
    path: &Path,
    particles: usize,
    read_err: impl Fn(std::io::Error) -> IoError,
) -> Result<(), IoError> {
    let mut r = r.take(limit);
    let mut chunk = [0u8; 1 << 16];
    loop {
        let got = match r.read(&mut chunk) {
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(read_err(e)),
            Ok(0) => return Ok(()),
            Ok(k) => k,
        };
        if buf.capacity() - buf.len() < got {
            let want = (buf.len() + got)
                .max(buf.len().saturating_mul(2))
                .max(1 << 16);
            reserve(buf, want, "the field file", particles).map_err(|e| memory(path, e))?;
        }
        buf.extend_from_slice(&chunk[..got]);
    }
}

/// A reading buffer of `path` that could not be allocated.
fn memory(path: &Path, source: AllocError) -> IoError {
    IoError::Memory {
        path: path.to_path_buf(),
        source,
    }
}
