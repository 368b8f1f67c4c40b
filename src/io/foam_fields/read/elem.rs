//! The element types of the field lists: their binary size, their shortest ascii form and
//! the checks of a value read back (finite reals, labels in range).

use super::{Cursor, MAX_LABEL};
use crate::io::IoError;
use crate::math::{Real, Vec3};

/// An element type the reader knows: its binary size and the shortest ascii form.
pub(super) trait Elem: Copy {
    /// bytes of one binary element
    const BYTES: usize;
    /// least ascii bytes of one entry with its separator, to bound a declared size by the file
    const MIN_ASCII: usize;
    /// what an entry looks like, for messages
    const WHAT: &'static str;
    fn from_ascii(c: &mut Cursor, i: usize) -> Result<Self, IoError>;
    /// the element as stored, whatever its value
    fn from_binary_unchecked(b: &[u8]) -> Self;
    /// whether a value decoded by `from_binary_unchecked` is acceptable
    fn is_valid(&self) -> bool;
    /// why `b` is not an acceptable element
    fn from_binary(b: &[u8]) -> Result<Self, String>;
}

fn binary_real(b: &[u8]) -> Result<Real, String> {
    let d = f64::from_le_bytes(b.try_into().unwrap());
    let v = d as Real;
    if v.is_finite() {
        Ok(v)
    } else if d.is_finite() {
        Err(format!(
            "value {d:e} overflows single precision: expected a finite number"
        ))
    } else {
        Err(format!(
            "value {d} (bits {:#018x}) is not finite: expected a finite number",
            d.to_bits()
        ))
    }
}

impl Elem for Real {
    const BYTES: usize = 8;
    const MIN_ASCII: usize = 2;
    const WHAT: &'static str = "a number";
    fn from_ascii(c: &mut Cursor, i: usize) -> Result<Self, IoError> {
        c.real(i)
    }
    fn from_binary_unchecked(b: &[u8]) -> Self {
        f64::from_le_bytes(b.try_into().unwrap()) as Real
    }
    fn is_valid(&self) -> bool {
        self.is_finite()
    }
    fn from_binary(b: &[u8]) -> Result<Self, String> {
        binary_real(b)
    }
}

impl Elem for Vec3 {
    const BYTES: usize = 24;
    const MIN_ASCII: usize = "(0 0 0)".len();
    const WHAT: &'static str = "a vector '(x y z)'";
    fn from_ascii(c: &mut Cursor, i: usize) -> Result<Self, IoError> {
        c.vec3(i)
    }
    fn from_binary_unchecked(b: &[u8]) -> Self {
        Vec3::from_fn(|j, _| Real::from_binary_unchecked(&b[8 * j..8 * j + 8]))
    }
    fn is_valid(&self) -> bool {
        self.iter().all(|c| c.is_finite())
    }
    fn from_binary(b: &[u8]) -> Result<Self, String> {
        let comp =
            |j: usize| binary_real(&b[8 * j..8 * j + 8]).map_err(|e| format!("component {j}: {e}"));
        Ok(Vec3::new(comp(0)?, comp(1)?, comp(2)?))
    }
}

impl Elem for u32 {
    const BYTES: usize = 4;
    const MIN_ASCII: usize = 2;
    const WHAT: &'static str = "a label";
    fn from_ascii(c: &mut Cursor, i: usize) -> Result<Self, IoError> {
        c.label(i, "label")
    }
    fn from_binary_unchecked(b: &[u8]) -> Self {
        i32::from_le_bytes(b.try_into().unwrap()) as u32
    }
    fn is_valid(&self) -> bool {
        *self <= MAX_LABEL as u32
    }
    fn from_binary(b: &[u8]) -> Result<Self, String> {
        let v = i32::from_le_bytes(b.try_into().unwrap());
        u32::try_from(v)
            .map_err(|_| format!("label {v} is negative: expected 0 ≤ label ≤ {MAX_LABEL}"))
    }
}

/// A classic `positions` entry, `(x y z) celli`.
#[derive(Clone, Copy)]
pub(super) struct Position(pub(super) Vec3);

impl Elem for Position {
    const BYTES: usize = 0; // binary positions are refused before reading
    const MIN_ASCII: usize = "(0 0 0) 0".len();
    const WHAT: &'static str = "a position '(x y z) celli'";
    fn from_ascii(c: &mut Cursor, i: usize) -> Result<Self, IoError> {
        let x = c.vec3(i)?;
        c.label(i, "cell label after '(x y z)'")?;
        Ok(Position(x))
    }
    fn from_binary_unchecked(_: &[u8]) -> Self {
        unreachable!("binary positions are refused before reading")
    }
    fn is_valid(&self) -> bool {
        true
    }
    fn from_binary(_: &[u8]) -> Result<Self, String> {
        unreachable!("binary positions are refused before reading")
    }
}
