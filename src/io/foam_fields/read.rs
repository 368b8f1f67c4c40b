//! Reading field files back. Every damaged or inconsistent file is an `IoError::Format` naming
//! the file, the line (for ascii) and what was expected. A restart must never continue from a
//! truncated or misread state, so the reader checks the whole list structure, not only the
//! values it needs.

use super::find_field;
use crate::io::IoError;
use crate::math::{Real, Vec3};
use elem::{Elem, Position};
use std::path::{Path, PathBuf};

mod elem;

/// Labels are 32 bit in the `arch` sphwater writes (and in OpenFOAM's default build).
const MAX_LABEL: u64 = i32::MAX as u64;

/// What a compressed field is inflated to first, for its header and list size [bytes].
const PREFIX: u64 = 1 << 20;

/// The most one list entry can take [bytes]: an ascii vector at 17 digits is under 90.
const MAX_ENTRY_BYTES: u64 = 96;

/// Room after the list for its closing bracket, whitespace and comments [bytes].
const TRAILER: u64 = 1 << 16;

/// A field file split into its header format and the byte offset of the list body.
struct FieldFile {
    path: PathBuf,
    bytes: Vec<u8>,
    binary: bool,
    /// offset just after the header
    body: usize,
}

/// How the list after the header begins.
enum Body {
    /// `N(`: offset just after the `(`.
    List { n: usize, open: usize },
    /// `N{`: one value for all entries (OpenFOAM writes uniform ascii lists this way).
    Uniform { n: usize, open: usize },
    /// OpenFOAM writes an empty binary list as a bare `0`.
    Empty,
}

/// Bytes that end an ascii token: whitespace and list/dictionary punctuation. A table keeps
/// the per-byte test of the token scan to one load.
const SEP: [bool; 256] = {
    let mut t = [false; 256];
    let mut c = 0;
    while c < 256 {
        let b = c as u8;
        t[c] = b.is_ascii_whitespace() || matches!(b, b'(' | b')' | b'{' | b'}' | b';');
        c += 1;
    }
    t
};

#[inline]
fn is_sep(c: u8) -> bool {
    SEP[c as usize]
}

impl FieldFile {
    /// Opens `path`, or `path.gz` when only that exists: a regular file only, a compressed one
    /// inflated no further than its header's list size allows ([`FieldFile::inflate_bounded`]).
    fn open(path: &Path) -> Result<Self, IoError> {
        let path = find_field(path).unwrap_or_else(|| path.to_path_buf());
        crate::io::require_regular_file(&path)?;
        let mut file = std::fs::File::open(&path).map_err(|e| IoError::os(&path, e))?;
        let p = path.clone();
        let os = |e| IoError::os(&p, e);
        let mut f = Self {
            path,
            bytes: Vec::new(),
            binary: false,
            body: 0,
        };
        if p.extension().is_some_and(|e| e == "gz") {
            let mut raw = Vec::new();
            super::read_rest(&mut file, &p, &mut raw, 0)?;
            f.inflate_bounded(&raw)?;
        } else {
            // the header first: the particle count that a failed allocation names
            super::read_fallibly(&mut file, PREFIX, &mut f.bytes, &p, 0, os)?;
            if f.bytes.len() as u64 == PREFIX {
                let n = f.declared();
                super::read_rest(&mut file, &p, &mut f.bytes, n)?;
            }
        }
        (f.binary, f.body) = f.header()?;
        Ok(f)
    }

    /// The list size the header in `bytes` declares; 0 when it cannot be read (yet).
    fn declared(&mut self) -> usize {
        let Ok(header) = self.header() else { return 0 };
        (self.binary, self.body) = header;
        match self.list_start() {
            Ok(Body::List { n, .. } | Body::Uniform { n, .. }) => n,
            _ => 0,
        }
    }

    /// Inflates the gzip stream `raw` into `self.bytes`: first [`PREFIX`] bytes, enough for the
    /// header and the list size `N`; then at most what `N` values can take ([`MAX_ENTRY_BYTES`]
    /// each, ascii or binary, and [`TRAILER`] for the closing bracket and comments). A stream
    /// that inflates past that is refused as soon as it does, so a small damaged or hostile
    /// file cannot inflate to gigabytes first.
    fn inflate_bounded(&mut self, raw: &[u8]) -> Result<(), IoError> {
        let gz_err = |path: &Path, e: std::io::Error| {
            IoError::Format {
            path: path.to_path_buf(),
            line: 0,
            msg: format!("not a whole gzip stream ({e}): expected a gzip-compressed field file (writeCompression on), truncated or damaged?"),
        }
        };
        let mut dec = flate2::read::MultiGzDecoder::new(raw);
        let path = self.path.clone();
        let err = |e| gz_err(&path, e);
        super::read_fallibly(&mut dec, PREFIX, &mut self.bytes, &path, 0, err)?;
        if (self.bytes.len() as u64) < PREFIX {
            return Ok(());
        }
        (self.binary, self.body) = self.header()?;
        let n = match self.list_start()? {
            Body::List { n, .. } | Body::Uniform { n, .. } => n as u64,
            Body::Empty => 0,
        };
        let cap = self.body as u64 + n * MAX_ENTRY_BYTES + TRAILER;
        let room = cap.saturating_sub(self.bytes.len() as u64);
        super::read_fallibly(&mut dec, room + 1, &mut self.bytes, &path, n as usize, err)?;
        if self.bytes.len() as u64 > cap {
            return Err(IoError::Format {
                path: self.path.clone(),
                line: 0,
                msg: format!(
                    "inflates past the {cap} bytes that the {n} values its header declares can take: a damaged file, or not a field file"
                ),
            });
        }
        Ok(())
    }

    /// Reads the `FoamFile { ... }` header: its extent by a scan (the body after it may be
    /// binary), its entries with the dictionary parser. Returns (binary, offset after `}`).
    fn header(&self) -> Result<(bool, usize), IoError> {
        let b = &self.bytes;
        let k = self.skip_ws(0);
        if !b[k..].starts_with(b"FoamFile") {
            return Err(self.err(
                k,
                format!(
                    "expected a 'FoamFile {{ ... }}' header, found {}",
                    self.show(k)
                ),
            ));
        }
        let open = self.skip_ws(k + b"FoamFile".len());
        if b.get(open) != Some(&b'{') {
            return Err(self.err(
                open,
                format!("expected '{{' after FoamFile, found {}", self.show(open)),
            ));
        }
        let close = self.header_end(open + 1)?;
        // the entries between the braces, parsed on the lines they stand on in the file
        let lines_before = b[..=open].iter().filter(|&&c| c == b'\n').count();
        let text = "\n".repeat(lines_before) + &String::from_utf8_lossy(&b[open + 1..close]);
        let d = crate::case::foam::parse_str(&text, &self.path).map_err(|e| self.foam_err(e))?;
        let words = |key: &str| {
            d.get(key).map(|e| {
                let tokens = e.value.as_tokens().unwrap_or_default();
                let text: Vec<String> = tokens.iter().map(|t| t.to_string()).collect();
                (e.pos.line, tokens.len(), text.join(" "))
            })
        };
        let at_line = |line: usize, msg: String| IoError::Format {
            path: self.path.clone(),
            line,
            msg,
        };
        let binary = match words("format") {
            None => false,
            Some((_, _, v)) if v == "ascii" => false,
            Some((_, _, v)) if v == "binary" => true,
            Some((line, n, _)) if n > 1 => {
                return Err(at_line(
                    line,
                    "FoamFile entry 'format' has several words: expected ';' after its value"
                        .into(),
                ))
            }
            Some((line, _, v)) => {
                return Err(at_line(
                    line,
                    format!("FoamFile format is '{v}': expected ascii or binary"),
                ))
            }
        };
        if let (true, Some((line, _, a))) = (binary, words("arch")) {
            let ok = a.trim_matches('"').split(';').all(|part| {
                let part = part.trim();
                !(part == "MSB"
                    || (part.starts_with("label=") && part != "label=32")
                    || (part.starts_with("scalar=") && part != "scalar=64"))
            });
            if !ok {
                return Err(at_line(
                    line,
                    format!(
                        "FoamFile arch {a} is not supported: expected \"LSB;label=32;scalar=64\""
                    ),
                ));
            }
        }
        Ok((binary, close + 1))
    }

    /// The offset of the `}` that closes the header opened before `k`: quoted strings and
    /// comments are skipped, nested braces counted.
    fn header_end(&self, mut k: usize) -> Result<usize, IoError> {
        let b = &self.bytes;
        let mut depth = 0usize;
        loop {
            k = self.skip_ws(k);
            match b.get(k) {
                None => {
                    return Err(self.err(k, "unterminated FoamFile header: expected '}'"));
                }
                Some(b'}') if depth == 0 => return Ok(k),
                Some(b'}') => depth -= 1,
                Some(b'{') => depth += 1,
                Some(b'"') => {
                    // a quoted value may hold ';' and braces (the arch string holds ';')
                    k += 1;
                    while k < b.len() && b[k] != b'"' {
                        k += if b[k] == b'\\' { 2 } else { 1 };
                    }
                }
                Some(_) => {}
            }
            k += 1;
        }
    }

    /// A dictionary parser error in the header, as a format error of this file at its line.
    fn foam_err(&self, e: crate::case::foam::FoamError) -> IoError {
        let (line, msg) = match e.pos() {
            Some(pos) => {
                let full = e.to_string();
                let prefix = format!("{pos}: ");
                let msg = full.strip_prefix(&prefix).unwrap_or(&full).to_string();
                (pos.line, msg)
            }
            None => (0, e.to_string()),
        };
        IoError::Format {
            path: self.path.clone(),
            line,
            msg,
        }
    }

    fn line_of(&self, offset: usize) -> usize {
        1 + self.bytes[..offset.min(self.bytes.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    }

    fn err(&self, offset: usize, msg: impl Into<String>) -> IoError {
        IoError::Format {
            path: self.path.clone(),
            line: self.line_of(offset),
            msg: msg.into(),
        }
    }

    /// What sits at `k`, for a message: a quoted token, "end of file" or "binary data".
    fn show(&self, k: usize) -> String {
        let b = &self.bytes;
        if k >= b.len() {
            return "end of file".into();
        }
        let mut e = k + 1;
        if !is_sep(b[k]) {
            while e < b.len() && !is_sep(b[e]) && e - k < 24 {
                e += 1;
            }
        }
        let t = &b[k..e];
        if t.iter().any(|&c| !(c.is_ascii_graphic() || c == b' ')) {
            "binary data".into()
        } else {
            format!("'{}'", String::from_utf8_lossy(t))
        }
    }

    /// Skips whitespace and `//` / `/* */` comments from `k`.
    fn skip_ws(&self, mut k: usize) -> usize {
        let b = &self.bytes;
        loop {
            while k < b.len() && b[k].is_ascii_whitespace() {
                k += 1;
            }
            if k + 1 < b.len() && b[k] == b'/' && b[k + 1] == b'/' {
                while k < b.len() && b[k] != b'\n' {
                    k += 1;
                }
            } else if k + 1 < b.len() && b[k] == b'/' && b[k + 1] == b'*' {
                k += 2;
                while k + 1 < b.len() && !(b[k] == b'*' && b[k + 1] == b'/') {
                    k += 1;
                }
                k = (k + 2).min(b.len());
            } else {
                return k;
            }
        }
    }

    /// Reads the list size `N` and what opens the list.
    fn list_start(&self) -> Result<Body, IoError> {
        let b = &self.bytes;
        let s = self.skip_ws(self.body);
        let mut e = s;
        while e < b.len() && b[e].is_ascii_digit() {
            e += 1;
        }
        if e == s {
            return Err(self.err(
                s,
                format!(
                    "expected the list size N before '(', found {}",
                    self.show(s)
                ),
            ));
        }
        let digits = std::str::from_utf8(&b[s..e]).unwrap_or_default();
        let n = digits
            .parse::<u64>()
            .ok()
            .filter(|&n| n <= MAX_LABEL)
            .ok_or_else(|| {
                self.err(
                    s,
                    format!("list size {digits} is out of range: expected at most {MAX_LABEL} (32-bit labels)"),
                )
            })? as usize;
        let k = self.skip_ws(e);
        match b.get(k) {
            Some(b'(') => Ok(Body::List { n, open: k + 1 }),
            Some(b'{') if !self.binary => Ok(Body::Uniform { n, open: k + 1 }),
            None if self.binary && n == 0 => Ok(Body::Empty),
            _ => Err(self.err(
                k,
                format!(
                    "expected '(' after the list size {n}, found {}",
                    self.show(k)
                ),
            )),
        }
    }

    /// After the list's closing bracket at `k - 1` only whitespace and comments may follow.
    fn expect_end(&self, k: usize) -> Result<(), IoError> {
        let k = self.skip_ws(k);
        if k < self.bytes.len() {
            return Err(self.err(
                k,
                format!(
                    "expected nothing after the list's closing bracket, found {}",
                    self.show(k)
                ),
            ));
        }
        Ok(())
    }

    fn read<T: Elem>(&self) -> Result<Vec<T>, IoError> {
        match self.list_start()? {
            Body::Empty => Ok(Vec::new()),
            Body::List { n, open } if self.binary => self.binary_list(n, open),
            Body::List { n, open } => self.ascii_list(n, open),
            Body::Uniform { n, open } => self.uniform_list(n, open),
        }
    }

    fn binary_list<T: Elem>(&self, n: usize, open: usize) -> Result<Vec<T>, IoError> {
        let b = &self.bytes;
        let size = T::BYTES;
        let need = n * size; // n ≤ 2^31 and size ≤ 24: no overflow on 64-bit
        let end = open + need;
        if n == 0 {
            // an empty binary list has no bytes to mistake: tolerate `0( )`
            let k = self.skip_ws(open);
            if b.get(k) == Some(&b')') {
                self.expect_end(k + 1)?;
                return Ok(Vec::new());
            }
        }
        // trailing bytes after a ')' at the right place mean the count is wrong just the same
        let closed = b.get(end) == Some(&b')') && self.skip_ws(end + 1) == b.len();
        if !closed {
            let found = match b[open..].iter().rposition(|&c| c == b')') {
                Some(p) => format!("{p} bytes between '(' and the last ')'"),
                None => format!("{} bytes after '(' and no closing ')'", b.len() - open),
            };
            let ascii = b[open..b.len().min(open + 256)]
                .iter()
                .all(|&c| c.is_ascii_graphic() || c.is_ascii_whitespace());
            return Err(self.err(
                open,
                format!(
                    "header says binary but the body is not {n} × {size} = {need} bytes: found {found} (file size {} bytes){}",
                    b.len(),
                    if ascii {
                        "; the body looks like ascii text, is the header's 'format binary;' wrong?"
                    } else {
                        "; truncated or the list size is wrong"
                    }
                ),
            ));
        }
        // decode first, validate in a second pass: both loops stay branch-light
        let mut out: Vec<T> = self.values(n)?;
        out.extend(
            b[open..end]
                .chunks_exact(size)
                .map(T::from_binary_unchecked),
        );
        // a branch-free sweep (it vectorises), then the search for the culprit only on failure
        let all_valid = out.iter().fold(true, |ok, v| ok & v.is_valid());
        if let Some(i) = (!all_valid)
            .then(|| out.iter().position(|v| !v.is_valid()))
            .flatten()
        {
            let why = T::from_binary(&b[open + i * size..open + (i + 1) * size])
                .err()
                .unwrap_or_default();
            return Err(self.err(
                open,
                format!(
                    "binary list entry {i} of {n} (byte offset {}): {why}",
                    open + i * size
                ),
            ));
        }
        Ok(out)
    }

    fn ascii_list<T: Elem>(&self, n: usize, open: usize) -> Result<Vec<T>, IoError> {
        let room = self.bytes.len() - open;
        if n.saturating_mul(T::MIN_ASCII) > room {
            return Err(self.err(
                open,
                format!(
                    "declared list size {n} cannot fit: {n} entries need at least {} bytes, the file has {} bytes ({room} after '(')",
                    n.saturating_mul(T::MIN_ASCII),
                    self.bytes.len()
                ),
            ));
        }
        let mut c = Cursor { f: self, k: open };
        let mut out = self.values(n)?;
        for i in 0..n {
            c.ws();
            match c.peek() {
                None => {
                    return Err(c.fail(format!(
                        "file ends after {i} of {n} entries (truncated?): expected {}",
                        T::WHAT
                    )))
                }
                Some(b')') => {
                    return Err(c.fail(format!("list closed after {i} entries: its size says {n}")))
                }
                _ => out.push(T::from_ascii(&mut c, i)?),
            }
        }
        c.ws();
        match c.peek() {
            Some(b')') => {}
            None => {
                return Err(c.fail(format!(
                    "file ends before the ')' closing the list of {n} entries (truncated?)"
                )))
            }
            _ => {
                return Err(c.fail(format!(
                    "expected ')' closing the list of {n} entries, found {} (more entries than its size?)",
                    self.show(c.k)
                )))
            }
        }
        self.expect_end(c.k + 1)?;
        Ok(out)
    }

    fn uniform_list<T: Elem>(&self, n: usize, open: usize) -> Result<Vec<T>, IoError> {
        let mut c = Cursor { f: self, k: open };
        c.ws();
        let v = T::from_ascii(&mut c, 0)?;
        c.expect(b'}', "'}' closing the uniform list value")?;
        self.expect_end(c.k)?;
        // the file cannot bound a uniform list's size: the particle limit of the seeding
        // bounds it (a restart holds no more particles than a case may seed), and an
        // allocation that still fails is an error, not an abort
        let max = crate::particles::MAX_PARTICLES;
        if n > max {
            return Err(self.err(
                open,
                format!(
                    "uniform list of {n} entries: more than the {max} particles a case may hold"
                ),
            ));
        }
        let mut out = self.values(n)?;
        out.resize(n, v);
        Ok(out)
    }

    /// An empty buffer with room for the `n` values of the list, allocated fallibly.
    fn values<T>(&self, n: usize) -> Result<Vec<T>, IoError> {
        let mut out = Vec::new();
        crate::memory::reserve(&mut out, n, "the field's values", n)
            .map_err(|e| super::memory(&self.path, e))?;
        Ok(out)
    }
}

/// A position in an ascii list body.
struct Cursor<'a> {
    f: &'a FieldFile,
    k: usize,
}

impl<'a> Cursor<'a> {
    #[inline]
    fn ws(&mut self) {
        let b = &self.f.bytes;
        while self.k < b.len() && b[self.k].is_ascii_whitespace() {
            self.k += 1;
        }
        if self.k < b.len() && b[self.k] == b'/' {
            self.k = self.f.skip_ws(self.k);
        }
    }

    #[inline]
    fn peek(&self) -> Option<u8> {
        self.f.bytes.get(self.k).copied()
    }

    fn fail(&self, msg: String) -> IoError {
        self.f.err(self.k, msg)
    }

    #[inline]
    fn expect(&mut self, c: u8, what: &str) -> Result<(), IoError> {
        self.ws();
        if self.peek() == Some(c) {
            self.k += 1;
            return Ok(());
        }
        Err(self.fail(format!("expected {what}, found {}", self.f.show(self.k))))
    }

    /// The token at the cursor (after whitespace), up to the next separator.
    #[inline]
    fn token(&mut self) -> (usize, &'a [u8]) {
        self.ws();
        let b: &'a [u8] = &self.f.bytes;
        let s = self.k;
        while self.k < b.len() && !is_sep(b[self.k]) {
            self.k += 1;
        }
        (s, &b[s..self.k])
    }

    fn bad_token(&self, at: usize, t: &[u8], i: usize, what: &str) -> IoError {
        let found = if t.is_empty() {
            self.f.show(at)
        } else if t.iter().all(|c| c.is_ascii_graphic()) {
            format!("'{}'", String::from_utf8_lossy(&t[..t.len().min(40)]))
        } else {
            "binary data (the header says ascii: is the body binary?)".into()
        };
        self.f
            .err(at, format!("entry {i}: expected {what}, found {found}"))
    }

    #[inline]
    fn real(&mut self, i: usize) -> Result<Real, IoError> {
        let (at, t) = self.token();
        match std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<Real>().ok())
        {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(self.bad_real(at, t, i)),
        }
    }

    #[cold]
    #[inline(never)]
    fn bad_real(&self, at: usize, t: &[u8], i: usize) -> IoError {
        let s = String::from_utf8_lossy(t);
        let why = match (s.parse::<Real>(), s.parse::<f64>()) {
            (Err(_), _) => return self.bad_token(at, t, i, "a number"),
            (Ok(_), Ok(d)) if d.is_finite() => "overflows single precision",
            _ => "is not finite",
        };
        self.f.err(
            at,
            format!("entry {i}: value '{s}' {why}: expected a finite number"),
        )
    }

    #[inline]
    fn label(&mut self, i: usize, what: &str) -> Result<u32, IoError> {
        let (at, t) = self.token();
        if !t.is_empty() && t.len() <= 10 && t.iter().all(u8::is_ascii_digit) {
            let v = t.iter().fold(0u64, |v, &d| v * 10 + (d - b'0') as u64);
            if v <= MAX_LABEL {
                return Ok(v as u32);
            }
        }
        Err(self.bad_label(at, t, i, what))
    }

    #[cold]
    #[inline(never)]
    fn bad_label(&self, at: usize, t: &[u8], i: usize, what: &str) -> IoError {
        let s = String::from_utf8_lossy(t);
        let why = if t.first() == Some(&b'-') && s.parse::<i64>().is_ok() {
            "is negative"
        } else if s.parse::<u128>().is_ok() {
            "exceeds the 32-bit label range"
        } else {
            return self.bad_token(at, t, i, &format!("{what} (a non-negative integer)"));
        };
        self.f.err(
            at,
            format!("entry {i}: {what} '{s}' {why}: expected 0 ≤ label ≤ {MAX_LABEL}"),
        )
    }

    #[inline]
    fn vec3(&mut self, i: usize) -> Result<Vec3, IoError> {
        self.ws();
        if self.peek() != Some(b'(') {
            return Err(self.bad_bracket(i, "'(' opening a vector"));
        }
        self.k += 1;
        let v = Vec3::new(self.real(i)?, self.real(i)?, self.real(i)?);
        self.ws();
        if self.peek() != Some(b')') {
            return Err(self.bad_bracket(i, "')' closing the vector after 3 components"));
        }
        self.k += 1;
        Ok(v)
    }

    #[cold]
    #[inline(never)]
    fn bad_bracket(&self, i: usize, what: &str) -> IoError {
        let truncated = if self.k >= self.f.bytes.len() {
            " (truncated?)"
        } else {
            ""
        };
        self.fail(format!(
            "entry {i}: expected {what}, found {}{truncated}",
            self.f.show(self.k)
        ))
    }
}

/// Reads a classic-format `positions` file (`(x y z) celli` per particle).
pub fn read_positions(path: &Path) -> Result<Vec<Vec3>, IoError> {
    let f = FieldFile::open(path)?;
    if f.binary {
        return Err(f.err(
            1,
            "binary positions are not supported: expected 'format ascii;' (sphwater writes positions as ascii)",
        ));
    }
    Ok(f.read::<Position>()?.into_iter().map(|p| p.0).collect())
}

/// Reads a `vectorField` (ascii or binary).
pub fn read_vector_field(path: &Path) -> Result<Vec<Vec3>, IoError> {
    FieldFile::open(path)?.read()
}

/// Reads a `scalarField` (ascii or binary).
pub fn read_scalar_field(path: &Path) -> Result<Vec<Real>, IoError> {
    FieldFile::open(path)?.read()
}

/// Reads a `labelField` (ascii or binary).
pub fn read_label_field(path: &Path) -> Result<Vec<u32>, IoError> {
    FieldFile::open(path)?.read()
}
