//! Reader for OpenFOAM-style dictionary files (`system/controlDict`,
//! `constant/transportProperties`, ascii field files, ...).
//!
//! The parser is hand written for this crate: a byte-level lexer that tracks
//! 1-based line and column (columns count characters, not bytes, and a tab
//! counts as one column) feeding a recursive-descent parser.  Every failure is
//! a [`FoamError`] whose message starts with `file:line:col:` where `file` is
//! the path exactly as it was given (or as it was joined for an `#include`).
//!
//! # Grammar accepted
//!
//! ```text
//! file        := body EOF
//! body        := { item }
//! item        := keyword '{' body '}'          sub-dictionary (no ';' needed after '}')
//!              | keyword value ';'             entry; value may be empty (`key;`)
//!              | '$' name [';']                merge the entries of dictionary `name` here
//!              | '#include' path [';']         parse `path` into the current dictionary
//!              | '#includeIfPresent' path      (also #sinclude, #includeOptional) silently
//!                                              skipped when the file does not exist
//!              | '#inputMode' word [';']       accepted and ignored
//!              | '#remove' (keyword | '(' keyword* ')') [';']
//!              | ';'                           stray semicolons (e.g. `};`) are ignored
//! keyword     := word | string                 e.g. `deltaT`, `div(phi,U)`, `"(U|k)"`
//! value       := { token }                     `$name` tokens are replaced by the tokens of
//!                                              the referenced entry; `key $dict;` copies a dict
//! token       := word | number | string | list | dims
//!              | integer '(' list-body ')'     counted list `N( ... )`: N must equal the number
//!                                              of elements.  N must touch '(' or be separated
//!                                              from it by a line break (field-file style
//!                                              `300000\n(\n...\n)`); `5 (1 2 3)` on one line is
//!                                              two tokens (blockMesh `arc 1 5 (x y z)`).
//!              | integer '{' token '}'         uniform list `N{v}`: N copies of v
//! list        := '(' list-body ')'
//! list-body   := { token | [word] '{' body '}' }   dictionaries may appear inside lists
//!                                              (`boundary ( inlet { type patch; } )`); a word
//!                                              followed by a dictionary counts as ONE element
//! dims        := '[' number{5 or 7} ']'        [kg m s K mol A cd] exponents -> Token::Dims
//!              | '[' text ']'                  named form `[m^2 s^-1]` -> Token::RawDims
//! word        := run of characters other than whitespace and `{ } ; " [ ]`, not starting with
//!                `(` `)` `$` `#`; may contain balanced parentheses (`div(phi,U)`),
//!                `.` `_` `:` `<` `>` `,` `/` `^` `|` `-` `+` `*` and non-ASCII characters
//! number      := ['+'|'-'] digits ['.' digits] [('e'|'E') ['+'|'-'] digits]  (also `.5`, `1.`)
//! string      := '"' { char | '\"' | '\\' } '"'  may span lines; other escapes are kept as is
//!              | '#{' verbatim text '#}'       verbatim block, stored as Token::Str
//! name        := macro name: `a`, `a.b.c` (scoped: search `a` outward, then descend),
//!                `:a.b` (from the top level), `..a` (from the parent dictionary), `${a.b}`
//! comments    := '//' to end of line | '/*' ... '*/' (not nested)
//! ```
//!
//! Semantics:
//! * duplicate keys: the last one wins; it is moved to the position of the last definition
//!   and keeps the last definition's [`Pos`].  (Unlike OpenFOAM's default `#inputMode merge`,
//!   duplicate sub-dictionaries are replaced, not merged.)
//! * `$name` looks in the dictionary being built, then in each enclosing one, up to the top
//!   level of the file (included files see the including file's entries).  Only entries that
//!   appear *before* the reference are visible.
//! * `#include "file"`: relative to the directory of the including file; `$FOAM_CASE/`,
//!   `<case>/`, `<system>/` and `<constant>/` prefixes are taken relative to the case
//!   directory (the parent of the directory holding the top-level file).  A top-level
//!   `FoamFile` header inside an included file is dropped.  Include cycles are errors.
//! * `#includeEtc`, `#includeFunc`, `#calc`, `#codeStream` and other directives are rejected
//!   with a clear error.
//! * a `FoamFile` header with `format binary;` is rejected (only ascii is supported).
//!
//! Performance: the lexer does not allocate for punctuation or numbers and positions are
//! only materialised into [`Pos`] for entries and errors: a field file with 300k `(x y z)`
//! vectors (~10 MB of text) parses in about 0.15 s in a release build.
//!
//! Limits, so that hostile or broken input produces an error instead of a stack overflow, an
//! out-of-memory abort or a hang:
//! * nesting of lists/dictionaries: 500 levels (macro copies included); `#include` depth: 64;
//! * only regular files are read (a FIFO or `/dev/zero` would block or never end), each at most
//!   64 MiB, and at most 256 MiB for a file and all its includes together;
//! * tokens produced by `$name` expansion and by uniform lists `N{v}`: 10 M per top-level file
//!   (includes share the budget).  Each copy of a macro is charged in full, so a value that
//!   doubles itself line after line (`x ($x $x);`) stops after about 23 lines instead of
//!   growing to 2^40 tokens; a real case's macros copy a few tokens each;
//! * user text echoed in messages (keys, words, values, macro names) is cut to 60 characters
//!   with `…`, paths to 256; the formatting itself stops at the cut.
//!
//! Redefining a key is O(1) amortised: the replaced slot is left stale and the entry vector is
//! compacted when half of it is stale and when the dictionary is finished.

use std::collections::HashMap;
use std::fmt;
use std::fs;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Floating point type used by the parser.
pub type Real = f64;

/// Dimension exponents in OpenFOAM order: `[kg m s K mol A cd]`.
pub type Dims7 = [f64; 7];

/// Maximum `#include` nesting depth.
const MAX_INCLUDE_DEPTH: usize = 64;
/// Maximum nesting of lists and dictionaries (guards the recursion).
const MAX_NESTING: usize = 500;
/// Tokens that `$name` expansion and uniform lists `N{v}` may produce per top-level file.
/// A token costs 32 bytes or more, so the budget keeps such copies to a few hundred MB, while
/// a 300k-vector field copied once (1.2 M tokens) still fits several times.
const MAX_EXPANDED_TOKENS: usize = 10_000_000;
/// Largest file read, top level or included: ten times the largest ascii field files the
/// solver writes for a million particles.
const MAX_FILE_BYTES: u64 = 64 << 20;
/// Text read for one top-level file and all its includes, so that including a large file
/// many times cannot add up to gigabytes.
const MAX_TOTAL_BYTES: u64 = 256 << 20;
/// Characters of user text (keys, words, values) echoed in a message.
const ECHO_MAX: usize = 60;
/// Characters of a path echoed in a message (cut in the middle: the file name is at the end).
const PATH_ECHO_MAX: usize = 256;

// ---------------------------------------------------------------------------
// Positions, tokens, values, errors
// ---------------------------------------------------------------------------

/// A location in a dictionary file: file path as given, 1-based line and column.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Pos {
    pub file: Arc<PathBuf>,
    pub line: usize,
    pub col: usize,
}

impl Pos {
    pub fn new(file: impl Into<PathBuf>, line: usize, col: usize) -> Pos {
        Pos {
            file: Arc::new(file.into()),
            line,
            col,
        }
    }
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.display(), self.line, self.col)
    }
}

/// One token of an entry's value.
#[derive(Debug, Clone, PartialEq)]
pub enum Token {
    /// An OpenFOAM word: `yes`, `uniform`, `List<vector>`, `div(phi,U)`.
    Word(String),
    /// Any number (integers included).
    Number(f64),
    /// A quoted string (without the quotes, `\"` and `\\` unescaped) or a `#{ #}` block.
    Str(String),
    /// `( ... )` or `N( ... )`; counted lists are checked and stored without the count.
    List(Vec<Token>),
    /// Numeric dimensions `[0 2 -1 0 0 0 0]` (5 or 7 exponents, as written).
    Dims(Vec<f64>),
    /// Named dimensions such as `[m^2 s^-1]`, whitespace-normalised, without brackets.
    RawDims(String),
    /// A dictionary appearing inside a list (`boundary ( inlet { type patch; } )`).
    Dict(Box<Dict>),
}

/// The value of an entry.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Dict(Dict),
    Tokens(Vec<Token>),
}

/// `key value;` or `key { ... }`; `pos` is the position of the key.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub key: String,
    pub value: Value,
    pub pos: Pos,
}

/// Errors from reading, parsing or querying dictionaries.  Every variant with a
/// position displays as `file:line:col: message`.
#[derive(Debug, thiserror::Error)]
pub enum FoamError {
    /// The top-level file could not be read.
    #[error("{}: cannot read file: {source}", clip_path(.path))]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An `#include`d file could not be read; `pos` is the `#include` directive.
    #[error("{pos}: cannot read included file '{}': {source}", clip_path(.path))]
    Include {
        pos: Pos,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file includes itself, directly or indirectly; `chain` lists the files.
    #[error("{pos}: include cycle: {}", fmt_chain(.chain))]
    IncludeCycle { pos: Pos, chain: Vec<PathBuf> },
    /// Lexical or grammatical error.
    #[error("{pos}: {msg}")]
    Syntax { pos: Pos, msg: String },
    /// `$name` does not refer to any visible entry.
    #[error(
        "{pos}: unknown macro '${0}': no entry '{0}' in this or any enclosing dictionary",
        clip(.name, ECHO_MAX)
    )]
    UnknownMacro { pos: Pos, name: String },
    /// A required entry is absent; `pos` is the dictionary's position, `dict` its path.
    #[error("{pos}: missing required entry '{}' in {}", clip(.key, ECHO_MAX), dict_label(.dict))]
    Missing { pos: Pos, key: String, dict: String },
    /// An entry has the wrong type/shape; `pos` is the entry's key.
    #[error("{pos}: bad value for '{}': expected {expected}, found {found}", clip(.key, ECHO_MAX))]
    BadValue {
        pos: Pos,
        key: String,
        expected: String,
        found: String,
    },
    /// [`Dict::check_keys`] found a key that is not allowed.
    #[error("{pos}: unknown entry '{}' in {}{}; allowed entries: {}", clip(.key, ECHO_MAX), dict_label(.dict), fmt_suggestion(.suggestion), .allowed.join(", "))]
    UnknownKey {
        pos: Pos,
        key: String,
        dict: String,
        allowed: Vec<String>,
        suggestion: Option<String>,
    },
    /// A semantic error raised by the caller via [`Dict::error_at`].
    #[error("{pos}: '{}': {msg}", clip(.key, ECHO_MAX))]
    Invalid { pos: Pos, key: String, msg: String },
    /// The input would exceed one of the parser's resource limits (tokens produced by
    /// macro expansion and uniform lists, text read through `#include`).
    #[error("{pos}: {msg}")]
    Limit { pos: Pos, msg: String },
}

impl FoamError {
    /// The position the error refers to, if any.
    pub fn pos(&self) -> Option<&Pos> {
        match self {
            FoamError::Io { .. } => None,
            FoamError::Include { pos, .. }
            | FoamError::IncludeCycle { pos, .. }
            | FoamError::Syntax { pos, .. }
            | FoamError::UnknownMacro { pos, .. }
            | FoamError::Missing { pos, .. }
            | FoamError::BadValue { pos, .. }
            | FoamError::UnknownKey { pos, .. }
            | FoamError::Invalid { pos, .. }
            | FoamError::Limit { pos, .. } => Some(pos),
        }
    }
}

fn dict_label(name: &str) -> String {
    if name.is_empty() {
        "the top-level dictionary".to_string()
    } else {
        format!("dictionary '{}'", clip(name, ECHO_MAX))
    }
}

fn fmt_suggestion(s: &Option<String>) -> String {
    match s {
        Some(s) => format!(" (did you mean '{}'?)", clip(s, ECHO_MAX)),
        None => String::new(),
    }
}

fn fmt_chain(chain: &[PathBuf]) -> String {
    chain
        .iter()
        .map(|p| clip_path(p))
        .collect::<Vec<_>>()
        .join(" -> ")
}

fn child_name(parent: &str, key: &str) -> String {
    if parent.is_empty() {
        key.to_string()
    } else {
        format!("{parent}.{key}")
    }
}

/// Formats a number the way a user would write it (`1000`, `0.01`, `1e-06`).
fn fmt_num(x: f64) -> String {
    if x.is_finite() && x == x.trunc() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else if x != 0.0 && x.is_finite() && (x.abs() >= 1e15 || x.abs() < 1e-4) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn fmt_dims(d: &[f64]) -> String {
    let parts: Vec<String> = d.iter().map(|&x| fmt_num(x)).collect();
    format!("[{}]", parts.join(" "))
}

/// `x` as text, cut to `max` characters followed by `…`.  Formatting stops at the cut, so
/// describing a list of millions of tokens or a key read from a huge file stays cheap.
fn clip(x: impl fmt::Display, max: usize) -> String {
    struct Bounded {
        out: String,
        left: usize,
        cut: bool,
    }
    impl fmt::Write for Bounded {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            for c in s.chars() {
                if self.left == 0 {
                    self.cut = true;
                    return Err(fmt::Error);
                }
                self.out.push(c);
                self.left -= 1;
            }
            Ok(())
        }
    }
    let mut w = Bounded {
        out: String::new(),
        left: max,
        cut: false,
    };
    // An error here only means the cut was reached.
    let _ = fmt::Write::write_fmt(&mut w, format_args!("{x}"));
    if w.cut {
        w.out.push('…');
    }
    w.out
}

/// A path for a message, cut in the middle so that the file name stays visible.
fn clip_path(p: &Path) -> String {
    let s = p.to_string_lossy();
    let n = s.chars().count();
    if n <= PATH_ECHO_MAX {
        return s.into_owned();
    }
    let head = PATH_ECHO_MAX / 2;
    let tail = PATH_ECHO_MAX - head - 1;
    let mut out: String = s.chars().take(head).collect();
    out.push('…');
    out.extend(s.chars().skip(n - tail));
    out
}

impl fmt::Display for Token {
    /// Writes the token in dictionary syntax.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Token::Word(w) => f.write_str(w),
            Token::Number(x) => f.write_str(&fmt_num(*x)),
            Token::Str(s) => {
                f.write_str("\"")?;
                for c in s.chars() {
                    match c {
                        '"' => f.write_str("\\\"")?,
                        '\\' => f.write_str("\\\\")?,
                        c => write!(f, "{c}")?,
                    }
                }
                f.write_str("\"")
            }
            Token::List(items) => write!(f, "({})", Spaced(items)),
            Token::Dims(d) => f.write_str(&fmt_dims(d)),
            Token::RawDims(s) => write!(f, "[{s}]"),
            Token::Dict(d) => {
                f.write_str("{ ")?;
                for e in d.entries() {
                    write_entry_inline(f, e)?;
                    f.write_str(" ")?;
                }
                f.write_str("}")
            }
        }
    }
}

fn write_entry_inline(f: &mut fmt::Formatter<'_>, e: &Entry) -> fmt::Result {
    match &e.value {
        Value::Dict(d) => {
            write!(f, "{} {{ ", e.key)?;
            for c in d.entries() {
                write_entry_inline(f, c)?;
                f.write_str(" ")?;
            }
            f.write_str("}")
        }
        Value::Tokens(ts) => {
            f.write_str(&e.key)?;
            for t in ts {
                write!(f, " {t}")?;
            }
            f.write_str(";")
        }
    }
}

impl Token {
    /// Short human description used in error messages: `word 'yes'`, `number 3`, ...
    pub fn describe(&self) -> String {
        match self {
            Token::Word(w) => format!("word '{}'", clip(w, ECHO_MAX)),
            Token::Number(x) => format!("number {}", fmt_num(*x)),
            Token::Str(s) => format!("string \"{}\"", clip(s, ECHO_MAX)),
            Token::List(_) => format!("list {}", clip(self, ECHO_MAX)),
            Token::Dims(_) | Token::RawDims(_) => format!("dimensions {}", clip(self, ECHO_MAX)),
            Token::Dict(_) => "a dictionary".to_string(),
        }
    }
    pub fn as_number(&self) -> Option<f64> {
        match self {
            Token::Number(x) => Some(*x),
            _ => None,
        }
    }
    pub fn as_word(&self) -> Option<&str> {
        match self {
            Token::Word(w) => Some(w),
            _ => None,
        }
    }
    pub fn as_list(&self) -> Option<&[Token]> {
        match self {
            Token::List(l) => Some(l),
            _ => None,
        }
    }
    /// `(x y z)` -> `[x, y, z]`.
    pub fn as_vector(&self) -> Option<[f64; 3]> {
        match self {
            Token::List(l) => match l.as_slice() {
                [Token::Number(x), Token::Number(y), Token::Number(z)] => Some([*x, *y, *z]),
                _ => None,
            },
            _ => None,
        }
    }
}

impl Value {
    pub fn as_dict(&self) -> Option<&Dict> {
        match self {
            Value::Dict(d) => Some(d),
            Value::Tokens(_) => None,
        }
    }
    pub fn as_tokens(&self) -> Option<&[Token]> {
        match self {
            Value::Tokens(t) => Some(t),
            Value::Dict(_) => None,
        }
    }
    /// Short human description used in error messages.
    pub fn describe(&self) -> String {
        match self {
            Value::Dict(_) => "a dictionary".to_string(),
            Value::Tokens(t) if t.is_empty() => "an empty value".to_string(),
            Value::Tokens(t) if t.len() == 1 => t[0].describe(),
            Value::Tokens(t) => {
                format!("{} tokens: {}", t.len(), clip(Spaced(t), ECHO_MAX))
            }
        }
    }
}

/// Tokens separated by spaces, written lazily (see [`clip`]).
struct Spaced<'a>(&'a [Token]);

impl fmt::Display for Spaced<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, x) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(" ")?;
            }
            write!(f, "{x}")?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Dict
// ---------------------------------------------------------------------------

/// An ordered dictionary of entries.  `pos` is the position of the dictionary's
/// keyword (or `file:1:1` for a file's top level); `name` is the dotted path
/// from the top level (`""` for the top level, `solvers.p` for a nested one).
#[derive(Debug, Clone, PartialEq)]
pub struct Dict {
    /// Entries in order.  While the parser fills a dictionary, a redefined or removed key
    /// leaves its old slot behind (stale, value emptied) so that redefinition is O(1);
    /// `index` points at live slots only, hence a slot `i` is live exactly when
    /// `index[entries[i].key] == i`.  Every dictionary handed out is compacted.
    entries: Vec<Entry>,
    index: HashMap<String, usize>,
    /// Stale slots in `entries`.
    stale: usize,
    pos: Pos,
    name: String,
}

impl Dict {
    /// An empty dictionary.
    pub fn new(name: impl Into<String>, pos: Pos) -> Dict {
        Dict {
            entries: Vec::new(),
            index: HashMap::new(),
            stale: 0,
            pos,
            name: name.into(),
        }
    }

    /// Inserts an entry; an existing entry with the same key is removed first
    /// (last wins, at the last position).  Replacing a key costs O(len); the parser
    /// avoids that by leaving replaced slots stale and compacting once per dictionary.
    pub fn insert(&mut self, entry: Entry) {
        self.insert_lazy(entry);
        self.compact();
    }

    /// Removes and returns an entry.
    pub fn remove(&mut self, key: &str) -> Option<Entry> {
        let e = self.remove_lazy(key);
        self.compact();
        e
    }

    /// Like [`Dict::insert`], but a replaced entry only goes stale.  The caller must call
    /// [`Dict::compact`] before the dictionary is seen from outside the parser.
    fn insert_lazy(&mut self, entry: Entry) {
        let slot = self.entries.len();
        if let Some(old) = self.index.insert(entry.key.clone(), slot) {
            // Free the old value now: a chain of redefinitions must not keep every copy.
            self.entries[old].value = Value::Tokens(Vec::new());
            self.stale += 1;
        }
        self.entries.push(entry);
        self.compact_if_half_stale();
    }

    fn remove_lazy(&mut self, key: &str) -> Option<Entry> {
        let i = self.index.remove(key)?;
        let hole = Entry {
            key: String::new(),
            value: Value::Tokens(Vec::new()),
            pos: self.pos.clone(),
        };
        self.stale += 1;
        let e = std::mem::replace(&mut self.entries[i], hole);
        self.compact_if_half_stale();
        Some(e)
    }

    /// Compacting only when stale slots outnumber live ones keeps the total work linear in
    /// the number of insertions and the memory within twice the live entries.
    fn compact_if_half_stale(&mut self) {
        if self.stale > self.entries.len() / 2 {
            self.compact();
        }
    }

    /// Drops stale slots, keeping the order of the live entries.
    fn compact(&mut self) {
        if self.stale == 0 {
            return;
        }
        let index = &self.index;
        let mut i = 0;
        self.entries.retain(|e| {
            let live = index.get(&e.key) == Some(&i);
            i += 1;
            live
        });
        for (j, e) in self.entries.iter().enumerate() {
            if let Some(slot) = self.index.get_mut(&e.key) {
                *slot = j;
            }
        }
        self.stale = 0;
    }

    pub fn get(&self, key: &str) -> Option<&Entry> {
        self.index.get(key).map(|&i| &self.entries[i])
    }
    pub fn contains(&self, key: &str) -> bool {
        self.index.contains_key(key)
    }
    pub fn keys(&self) -> impl Iterator<Item = &str> + '_ {
        self.entries.iter().map(|e| e.key.as_str())
    }
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }
    pub fn len(&self) -> usize {
        self.entries.len() - self.stale
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn pos(&self) -> &Pos {
        &self.pos
    }
    /// Dotted path of this dictionary from the file's top level (`""` at top level).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The file this dictionary was read from.
    pub fn file(&self) -> &Path {
        &self.pos.file
    }
    /// The `FoamFile { ... }` header, if present.
    pub fn header(&self) -> Option<&Dict> {
        self.subdict_opt("FoamFile")
    }

    /// Looks up a scoped name (`a.b.c`, or `:a.b` meaning the same) within this
    /// dictionary, trying the whole name as a key first.
    pub fn lookup(&self, scoped: &str) -> Option<&Entry> {
        resolve_in(self, scoped.strip_prefix(':').unwrap_or(scoped))
    }

    /// Renames this dictionary (and the paths of nested dictionaries).
    fn rebase(&mut self, name: String) {
        for e in &mut self.entries {
            if let Value::Dict(d) = &mut e.value {
                d.rebase(child_name(&name, &e.key));
            }
        }
        self.name = name;
    }

    fn qualified(&self, key: &str) -> String {
        child_name(&self.name, key)
    }

    fn missing(&self, key: &str) -> FoamError {
        FoamError::Missing {
            pos: self.pos.clone(),
            key: key.to_string(),
            dict: self.name.clone(),
        }
    }

    fn bad(&self, e: &Entry, expected: &str) -> FoamError {
        FoamError::BadValue {
            pos: e.pos.clone(),
            key: self.qualified(&e.key),
            expected: expected.to_string(),
            found: e.value.describe(),
        }
    }

    fn required(&self, key: &str) -> Result<&Entry, FoamError> {
        self.get(key).ok_or_else(|| self.missing(key))
    }

    fn optional<'a, T>(
        &'a self,
        key: &str,
        default: T,
        f: impl FnOnce(&'a Dict, &'a Entry) -> Result<T, FoamError>,
    ) -> Result<T, FoamError> {
        match self.get(key) {
            None => Ok(default),
            Some(e) => f(self, e),
        }
    }

    /// The raw tokens of a (non-dictionary) entry.
    pub fn tokens(&self, key: &str) -> Result<&[Token], FoamError> {
        let e = self.required(key)?;
        e.value
            .as_tokens()
            .ok_or_else(|| self.bad(e, "a value (not a dictionary)"))
    }

    fn single<'a>(&self, e: &'a Entry) -> Option<&'a Token> {
        match &e.value {
            Value::Tokens(t) if t.len() == 1 => Some(&t[0]),
            _ => None,
        }
    }

    fn scalar_of(&self, e: &Entry) -> Result<f64, FoamError> {
        match self.single(e) {
            Some(Token::Number(x)) => Ok(*x),
            _ => Err(self.bad(e, "a number")),
        }
    }
    /// `key 0.01;`
    pub fn scalar(&self, key: &str) -> Result<f64, FoamError> {
        self.scalar_of(self.required(key)?)
    }
    pub fn scalar_or(&self, key: &str, default: f64) -> Result<f64, FoamError> {
        self.optional(key, default, |d, e| d.scalar_of(e))
    }

    fn integer_of(&self, e: &Entry) -> Result<i64, FoamError> {
        match self.single(e) {
            Some(Token::Number(x)) if x.fract() == 0.0 && x.abs() <= 9.007_199_254_740_992e15 => {
                Ok(*x as i64)
            }
            _ => Err(self.bad(e, "an integer")),
        }
    }
    /// `key 20;` (an integral number; `20.0` is accepted, `20.5` is not).
    pub fn integer(&self, key: &str) -> Result<i64, FoamError> {
        self.integer_of(self.required(key)?)
    }
    pub fn integer_or(&self, key: &str, default: i64) -> Result<i64, FoamError> {
        self.optional(key, default, |d, e| d.integer_of(e))
    }

    fn word_of<'a>(&self, e: &'a Entry) -> Result<&'a str, FoamError> {
        match self.single(e) {
            Some(Token::Word(w)) | Some(Token::Str(w)) => Ok(w),
            _ => Err(self.bad(e, "a word")),
        }
    }
    /// `key timeStep;` (a quoted string is accepted too).
    pub fn word(&self, key: &str) -> Result<&str, FoamError> {
        self.word_of(self.required(key)?)
    }
    pub fn word_or<'a>(&'a self, key: &str, default: &'a str) -> Result<&'a str, FoamError> {
        self.optional(key, default, |d, e| d.word_of(e))
    }

    fn boolean_of(&self, e: &Entry) -> Result<bool, FoamError> {
        const EXPECTED: &str = "a switch (yes/no, on/off, true/false, y/n)";
        match self.single(e) {
            Some(Token::Word(w)) => match w.to_ascii_lowercase().as_str() {
                "yes" | "on" | "true" | "y" => Ok(true),
                "no" | "off" | "false" | "n" => Ok(false),
                _ => Err(self.bad(e, EXPECTED)),
            },
            _ => Err(self.bad(e, EXPECTED)),
        }
    }
    /// `key yes;` — yes/no/on/off/true/false/y/n, case-insensitive.
    pub fn boolean(&self, key: &str) -> Result<bool, FoamError> {
        self.boolean_of(self.required(key)?)
    }
    pub fn boolean_or(&self, key: &str, default: bool) -> Result<bool, FoamError> {
        self.optional(key, default, |d, e| d.boolean_of(e))
    }

    fn vector_of(&self, e: &Entry) -> Result<[f64; 3], FoamError> {
        self.single(e)
            .and_then(Token::as_vector)
            .ok_or_else(|| self.bad(e, "a vector (x y z)"))
    }
    /// `key (0 -9.81 0);`
    pub fn vector(&self, key: &str) -> Result<[f64; 3], FoamError> {
        self.vector_of(self.required(key)?)
    }
    pub fn vector_or(&self, key: &str, default: [f64; 3]) -> Result<[f64; 3], FoamError> {
        self.optional(key, default, |d, e| d.vector_of(e))
    }

    /// `key ((0 0 0) (1 1 1));` or `key 2((0 0 0) (1 1 1));`
    pub fn vector_list(&self, key: &str) -> Result<Vec<[f64; 3]>, FoamError> {
        let e = self.required(key)?;
        const EXPECTED: &str = "a list of vectors ((x y z) ...)";
        let items = self
            .single(e)
            .and_then(Token::as_list)
            .ok_or_else(|| self.bad(e, EXPECTED))?;
        let mut out = Vec::with_capacity(items.len());
        for (i, t) in items.iter().enumerate() {
            match t.as_vector() {
                Some(v) => out.push(v),
                None => {
                    return Err(FoamError::BadValue {
                        pos: e.pos.clone(),
                        key: self.qualified(key),
                        expected: EXPECTED.to_string(),
                        found: format!("{} as element {}", t.describe(), i + 1),
                    })
                }
            }
        }
        Ok(out)
    }

    /// `key (1 2.5 3);`
    pub fn scalar_list(&self, key: &str) -> Result<Vec<f64>, FoamError> {
        let e = self.required(key)?;
        let items = self
            .single(e)
            .and_then(Token::as_list)
            .ok_or_else(|| self.bad(e, "a list of numbers (a b c ...)"))?;
        items
            .iter()
            .map(|t| {
                t.as_number()
                    .ok_or_else(|| self.bad(e, "a list of numbers (a b c ...)"))
            })
            .collect()
    }

    /// `key (inlet outlet "wall");`
    pub fn word_list(&self, key: &str) -> Result<Vec<String>, FoamError> {
        let e = self.required(key)?;
        const EXPECTED: &str = "a list of words (a b c ...)";
        let items = self
            .single(e)
            .and_then(Token::as_list)
            .ok_or_else(|| self.bad(e, EXPECTED))?;
        items
            .iter()
            .map(|t| match t {
                Token::Word(w) | Token::Str(w) => Ok(w.clone()),
                _ => Err(self.bad(e, EXPECTED)),
            })
            .collect()
    }

    fn dims_of(&self, e: &Entry, t: &Token) -> Result<Dims7, FoamError> {
        let numeric = |v: &[f64]| -> Option<Dims7> {
            let mut d = [0.0; 7];
            match v.len() {
                5 | 7 => {
                    d[..v.len()].copy_from_slice(v);
                    Some(d)
                }
                _ => None,
            }
        };
        let got = match t {
            Token::Dims(v) => numeric(v),
            Token::RawDims(s) => parse_named_dims(s),
            _ => None,
        };
        got.ok_or_else(|| FoamError::BadValue {
            pos: e.pos.clone(),
            key: self.qualified(&e.key),
            expected: "dimensions [kg m s K mol A cd] (7 exponents, or SI base/derived unit names)"
                .to_string(),
            found: t.describe(),
        })
    }

    fn check_dims(
        &self,
        e: &Entry,
        got: Option<Dims7>,
        expected: Option<Dims7>,
    ) -> Result<(), FoamError> {
        if let (Some(g), Some(x)) = (got, expected) {
            if g.iter().zip(x.iter()).any(|(a, b)| (a - b).abs() > 1e-12) {
                return Err(FoamError::BadValue {
                    pos: e.pos.clone(),
                    key: self.qualified(&e.key),
                    expected: format!("dimensions {}", fmt_dims(&x)),
                    found: format!("dimensions {}", fmt_dims(&g)),
                });
            }
        }
        Ok(())
    }

    /// Shared by the dimensioned getters: strips an optional leading name word
    /// and optional dimensions, returning (dims, value token).
    fn dimensioned_parts<'a>(
        &self,
        e: &'a Entry,
        expected: &str,
    ) -> Result<(Option<Dims7>, &'a Token), FoamError> {
        let toks = e.value.as_tokens().ok_or_else(|| self.bad(e, expected))?;
        let rest = match toks {
            [Token::Word(_), rest @ ..] if !rest.is_empty() => rest,
            _ => toks,
        };
        match rest {
            [v] => Ok((None, v)),
            [d @ (Token::Dims(_) | Token::RawDims(_)), v] => Ok((Some(self.dims_of(e, d)?), v)),
            _ => Err(self.bad(e, expected)),
        }
    }

    /// `rho [1 -3 0 0 0 0 0] 1000;`, `rho rho [1 -3 0 0 0 0 0] 1000;` or `rho 1000;`.
    /// Dimensions given with 5 exponents are padded to 7.  When dims are given and
    /// `expected_dims` is `Some`, a mismatch is a `BadValue` printing both.
    pub fn dimensioned_scalar(
        &self,
        key: &str,
        expected_dims: Option<Dims7>,
    ) -> Result<(f64, Option<Dims7>), FoamError> {
        const EXPECTED: &str =
            "a dimensioned scalar (`value`, `[dims] value` or `name [dims] value`)";
        let e = self.required(key)?;
        let (dims, v) = self.dimensioned_parts(e, EXPECTED)?;
        let x = v.as_number().ok_or_else(|| self.bad(e, EXPECTED))?;
        self.check_dims(e, dims, expected_dims)?;
        Ok((x, dims))
    }

    /// `g [0 1 -2 0 0 0 0] (0 -9.81 0);`, `g g [..] (..);` or `g (0 -9.81 0);`.
    pub fn dimensioned_vector(
        &self,
        key: &str,
        expected_dims: Option<Dims7>,
    ) -> Result<([f64; 3], Option<Dims7>), FoamError> {
        const EXPECTED: &str =
            "a dimensioned vector (`(x y z)`, `[dims] (x y z)` or `name [dims] (x y z)`)";
        let e = self.required(key)?;
        let (dims, v) = self.dimensioned_parts(e, EXPECTED)?;
        let x = v.as_vector().ok_or_else(|| self.bad(e, EXPECTED))?;
        self.check_dims(e, dims, expected_dims)?;
        Ok((x, dims))
    }

    /// The sub-dictionary `key { ... }`.
    pub fn subdict(&self, key: &str) -> Result<&Dict, FoamError> {
        let e = self.required(key)?;
        e.value.as_dict().ok_or_else(|| {
            self.bad(
                e,
                &format!("a dictionary ({} {{ ... }})", clip(key, ECHO_MAX)),
            )
        })
    }
    pub fn subdict_opt(&self, key: &str) -> Option<&Dict> {
        self.get(key).and_then(|e| e.value.as_dict())
    }

    /// Errors on the first key not in `allowed` (a top-level `FoamFile` header
    /// is always allowed).  The message names the bad key's position, lists the
    /// allowed keys and suggests the closest one.
    pub fn check_keys(&self, allowed: &[&str]) -> Result<(), FoamError> {
        for e in &self.entries {
            if allowed.contains(&e.key.as_str()) || (self.name.is_empty() && e.key == "FoamFile") {
                continue;
            }
            let key_len = e.key.chars().count();
            let suggestion = allowed
                .iter()
                // The distance is at least the length difference: skipping those keeps a
                // huge key from costing len(key) x len(allowed) per candidate.
                .filter(|a| key_len.abs_diff(a.chars().count()) <= (a.len() / 3).max(1))
                .map(|a| {
                    (
                        edit_distance(&e.key.to_ascii_lowercase(), &a.to_ascii_lowercase()),
                        a,
                    )
                })
                .filter(|(d, a)| *d <= (a.len() / 3).max(1))
                .min_by_key(|(d, _)| *d)
                .map(|(_, a)| a.to_string());
            return Err(FoamError::UnknownKey {
                pos: e.pos.clone(),
                key: e.key.clone(),
                dict: self.name.clone(),
                allowed: allowed.iter().map(|s| s.to_string()).collect(),
                suggestion,
            });
        }
        Ok(())
    }

    /// A semantic error positioned at entry `key` (or at the dictionary when
    /// `key` is absent): `file:line:col: 'key': msg`.
    pub fn error_at(&self, key: &str, msg: impl Into<String>) -> FoamError {
        let pos = self
            .get(key)
            .map(|e| e.pos.clone())
            .unwrap_or_else(|| self.pos.clone());
        FoamError::Invalid {
            pos,
            key: self.qualified(key),
            msg: msg.into(),
        }
    }

    fn write_indented(&self, f: &mut fmt::Formatter<'_>, indent: usize) -> fmt::Result {
        let pad = "    ".repeat(indent);
        for e in &self.entries {
            match &e.value {
                Value::Dict(d) => {
                    writeln!(f, "{pad}{}\n{pad}{{", fmt_key(&e.key))?;
                    d.write_indented(f, indent + 1)?;
                    writeln!(f, "{pad}}}")?;
                }
                Value::Tokens(ts) => {
                    write!(f, "{pad}{}", fmt_key(&e.key))?;
                    for t in ts {
                        write!(f, " {t}")?;
                    }
                    writeln!(f, ";")?;
                }
            }
        }
        Ok(())
    }
}

fn fmt_key(k: &str) -> String {
    let plain = !k.is_empty()
        && !k.starts_with(['(', ')', '$', '#'])
        && !k.bytes().any(|b| is_hard_delim(b) || b == b'/');
    if plain {
        k.to_string()
    } else {
        Token::Str(k.to_string()).to_string()
    }
}

impl fmt::Display for Dict {
    /// Writes the dictionary back in OpenFOAM syntax (entries in order, 4-space indent).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write_indented(f, 0)
    }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// Named dimensions: products of `unit` or `unit^exp` separated by spaces or
/// `*`, with `/` dividing by everything after it.  Units: kg m s K mol A cd,
/// N Pa J W Hz; `-` or empty means dimensionless.
fn parse_named_dims(s: &str) -> Option<Dims7> {
    let spaced = s.replace('/', " / ").replace('*', " ");
    let mut out = [0.0; 7];
    let mut sign = 1.0;
    for part in spaced.split_whitespace() {
        if part == "/" {
            sign = -1.0;
            continue;
        }
        if part == "-" || part == "1" {
            continue;
        }
        let (unit, exp) = match part.split_once('^') {
            Some((u, e)) => (u, e.parse::<f64>().ok()?),
            None => (part, 1.0),
        };
        let base: Dims7 = match unit {
            "kg" => [1., 0., 0., 0., 0., 0., 0.],
            "m" => [0., 1., 0., 0., 0., 0., 0.],
            "s" => [0., 0., 1., 0., 0., 0., 0.],
            "K" => [0., 0., 0., 1., 0., 0., 0.],
            "mol" => [0., 0., 0., 0., 1., 0., 0.],
            "A" => [0., 0., 0., 0., 0., 1., 0.],
            "cd" => [0., 0., 0., 0., 0., 0., 1.],
            "N" => [1., 1., -2., 0., 0., 0., 0.],
            "Pa" => [1., -1., -2., 0., 0., 0., 0.],
            "J" => [1., 2., -2., 0., 0., 0., 0.],
            "W" => [1., 2., -3., 0., 0., 0., 0.],
            "Hz" => [0., 0., -1., 0., 0., 0., 0.],
            _ => return None,
        };
        for (o, b) in out.iter_mut().zip(base.iter()) {
            *o += sign * exp * b;
        }
    }
    Some(out)
}

fn resolve_in<'a>(d: &'a Dict, path: &str) -> Option<&'a Entry> {
    if let Some(e) = d.get(path) {
        return Some(e);
    }
    for (i, _) in path.match_indices('.') {
        if let Some(Value::Dict(sub)) = d.get(&path[..i]).map(|e| &e.value) {
            if let Some(e) = resolve_in(sub, &path[i + 1..]) {
                return Some(e);
            }
        }
    }
    None
}

/// Resolves a macro name against the stack of dictionaries being built
/// (innermost last).
fn resolve<'a>(stack: &'a [Dict], name: &str) -> Option<&'a Entry> {
    if let Some(rest) = name.strip_prefix(':') {
        return resolve_in(stack.first()?, rest);
    }
    let dots = name.bytes().take_while(|&b| b == b'.').count();
    if dots > 0 {
        let idx = stack.len().checked_sub(dots)?;
        return resolve_in(&stack[idx], &name[dots..]);
    }
    stack.iter().rev().find_map(|d| resolve_in(d, name))
}

// ---------------------------------------------------------------------------
// Lexer
// ---------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Gap {
    None,
    Space,
    Newline,
}

#[derive(Debug)]
enum Lx {
    LBrace,
    RBrace,
    LParen,
    RParen,
    Semi,
    Word(String),
    Num(f64, Option<i64>),
    Str(String),
    Macro(String),
    Directive(String),
    Dims(Token),
    Eof,
}

impl Lx {
    fn describe(&self) -> String {
        match self {
            Lx::LBrace => "'{'".into(),
            Lx::RBrace => "'}'".into(),
            Lx::LParen => "'('".into(),
            Lx::RParen => "')'".into(),
            Lx::Semi => "';'".into(),
            Lx::Word(w) => format!("word '{}'", clip(w, ECHO_MAX)),
            Lx::Num(x, _) => format!("number {}", fmt_num(*x)),
            Lx::Str(s) => format!("string \"{}\"", clip(s, ECHO_MAX)),
            Lx::Macro(m) => format!("'${}'", clip(m, ECHO_MAX)),
            Lx::Directive(d) => format!("'#{}'", clip(d, ECHO_MAX)),
            Lx::Dims(t) => t.describe(),
            Lx::Eof => "end of file".into(),
        }
    }
}

struct Lexed {
    kind: Lx,
    line: usize,
    col: usize,
    /// What separated this token from the previous one.
    gap: Gap,
}

#[inline]
fn is_hard_delim(c: u8) -> bool {
    matches!(
        c,
        b' ' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c | b'{' | b'}' | b';' | b'"' | b'[' | b']'
    )
}

struct Lexer<'s> {
    src: &'s str,
    b: &'s [u8],
    i: usize,
    line: usize,
    col: usize,
    file: Arc<PathBuf>,
    peeked: Option<Lexed>,
    /// Line where the most recently returned token started.
    last_line: usize,
}

impl<'s> Lexer<'s> {
    fn new(src: &'s str, file: Arc<PathBuf>) -> Self {
        let src = src.strip_prefix('\u{feff}').unwrap_or(src);
        Lexer {
            src,
            b: src.as_bytes(),
            i: 0,
            line: 1,
            col: 1,
            file,
            peeked: None,
            last_line: 1,
        }
    }

    fn pos(&self, line: usize, col: usize) -> Pos {
        Pos {
            file: self.file.clone(),
            line,
            col,
        }
    }

    fn err(&self, line: usize, col: usize, msg: impl Into<String>) -> FoamError {
        FoamError::Syntax {
            pos: self.pos(line, col),
            msg: msg.into(),
        }
    }

    #[inline]
    fn at(&self, k: usize) -> Option<u8> {
        self.b.get(self.i + k).copied()
    }

    #[inline]
    fn bump(&mut self) {
        let c = self.b[self.i];
        self.i += 1;
        if c == b'\n' {
            self.line += 1;
            self.col = 1;
        } else if c & 0xC0 != 0x80 {
            self.col += 1;
        }
    }

    #[inline]
    fn comment_start_at(&self, i: usize) -> bool {
        self.b[i] == b'/' && matches!(self.b.get(i + 1), Some(b'/') | Some(b'*'))
    }

    fn next(&mut self) -> Result<Lexed, FoamError> {
        let t = match self.peeked.take() {
            Some(t) => t,
            None => self.lex()?,
        };
        self.last_line = t.line;
        Ok(t)
    }

    fn peek(&mut self) -> Result<&Lexed, FoamError> {
        if self.peeked.is_none() {
            let t = self.lex()?;
            self.peeked = Some(t);
        }
        Ok(self.peeked.as_ref().expect("just filled"))
    }

    fn skip_trivia(&mut self) -> Result<Gap, FoamError> {
        let mut gap = Gap::None;
        while let Some(c) = self.at(0) {
            match c {
                b' ' | b'\t' | b'\r' | 0x0b | 0x0c => {
                    self.i += 1;
                    self.col += 1;
                    gap = gap.max(Gap::Space);
                }
                b'\n' => {
                    self.bump();
                    gap = Gap::Newline;
                }
                b'/' if self.at(1) == Some(b'/') => {
                    while let Some(c) = self.at(0) {
                        if c == b'\n' {
                            break;
                        }
                        self.bump();
                    }
                    gap = gap.max(Gap::Space);
                }
                b'/' if self.at(1) == Some(b'*') => {
                    let (line, col) = (self.line, self.col);
                    self.bump();
                    self.bump();
                    loop {
                        match self.at(0) {
                            None => {
                                return Err(self.err(
                                    line,
                                    col,
                                    "unterminated block comment: expected '*/', found end of file",
                                ))
                            }
                            Some(b'*') if self.at(1) == Some(b'/') => {
                                self.bump();
                                self.bump();
                                break;
                            }
                            Some(_) => self.bump(),
                        }
                    }
                    gap = if self.line > line {
                        Gap::Newline
                    } else {
                        gap.max(Gap::Space)
                    };
                }
                _ => break,
            }
        }
        Ok(gap)
    }

    fn lex(&mut self) -> Result<Lexed, FoamError> {
        let gap = self.skip_trivia()?;
        let (line, col) = (self.line, self.col);
        let kind = match self.at(0) {
            None => Lx::Eof,
            Some(c) => match c {
                b'{' | b'}' | b'(' | b')' | b';' => {
                    self.bump();
                    match c {
                        b'{' => Lx::LBrace,
                        b'}' => Lx::RBrace,
                        b'(' => Lx::LParen,
                        b')' => Lx::RParen,
                        _ => Lx::Semi,
                    }
                }
                b'[' => self.lex_dims(line, col)?,
                b']' => {
                    return Err(self.err(line, col, "unexpected ']' without a matching '['"));
                }
                b'"' => Lx::Str(self.lex_string(line, col)?),
                b'$' => Lx::Macro(self.lex_macro(line, col)?),
                b'#' => self.lex_directive(line, col)?,
                _ => self.lex_number_or_word(),
            },
        };
        Ok(Lexed {
            kind,
            line,
            col,
            gap,
        })
    }

    fn starts_number(&self) -> bool {
        let d = |k: usize| self.at(k).is_some_and(|c| c.is_ascii_digit());
        match self.at(0) {
            Some(c) if c.is_ascii_digit() => true,
            Some(b'-') | Some(b'+') => d(1) || (self.at(1) == Some(b'.') && d(2)),
            Some(b'.') => d(1),
            _ => false,
        }
    }

    fn lex_number_or_word(&mut self) -> Lx {
        let start = self.i;
        if self.starts_number() {
            let mut j = start;
            while j < self.b.len() {
                let c = self.b[j];
                if is_hard_delim(c) || c == b'(' || c == b')' || self.comment_start_at(j) {
                    break;
                }
                j += 1;
            }
            let s = &self.src[start..j];
            if let Ok(x) = s.parse::<f64>() {
                // A successful parse means the slice is ASCII: one column per byte.
                self.col += j - start;
                self.i = j;
                let digits = s.strip_prefix(['-', '+']).unwrap_or(s);
                let int = if !digits.is_empty() && digits.bytes().all(|c| c.is_ascii_digit()) {
                    s.parse::<i64>().ok()
                } else {
                    None
                };
                return Lx::Num(x, int);
            }
        }
        // A word; may contain balanced parentheses (`div(phi,U)`).  If the word
        // ends with unclosed parentheses, it stops before the first of them.
        let mut depth = 0usize;
        let mut open: Option<(usize, usize)> = None;
        while self.i < self.b.len() {
            let c = self.b[self.i];
            if is_hard_delim(c) || self.comment_start_at(self.i) {
                break;
            }
            if c == b'(' {
                if depth == 0 {
                    open = Some((self.i, self.col));
                }
                depth += 1;
            } else if c == b')' {
                if depth == 0 {
                    break;
                }
                depth -= 1;
            }
            self.bump();
        }
        if depth > 0 {
            let (i, col) = open.expect("depth > 0 implies an opening parenthesis");
            self.i = i;
            self.col = col;
        }
        Lx::Word(self.src[start..self.i].to_string())
    }

    fn lex_string(&mut self, line: usize, col: usize) -> Result<String, FoamError> {
        self.bump(); // opening quote
        let mut out = String::new();
        let mut seg = self.i;
        loop {
            match self.at(0) {
                None => {
                    return Err(self.err(
                        line,
                        col,
                        "unterminated string: expected closing '\"', found end of file",
                    ))
                }
                Some(b'"') => {
                    out.push_str(&self.src[seg..self.i]);
                    self.bump();
                    return Ok(out);
                }
                Some(b'\\') => {
                    out.push_str(&self.src[seg..self.i]);
                    self.bump();
                    match self.at(0) {
                        Some(b'"') => {
                            out.push('"');
                            self.bump();
                        }
                        Some(b'\\') => {
                            out.push('\\');
                            self.bump();
                        }
                        Some(b'\n') => self.bump(), // line continuation
                        _ => out.push('\\'),
                    }
                    seg = self.i;
                }
                Some(_) => self.bump(),
            }
        }
    }

    fn lex_dims(&mut self, line: usize, col: usize) -> Result<Lx, FoamError> {
        self.bump(); // '['
        let start = self.i;
        loop {
            match self.at(0) {
                None => {
                    return Err(self.err(
                        self.line,
                        self.col,
                        format!("expected ']' to close the dimensions opened at {line}:{col}, found end of file"),
                    ))
                }
                Some(b']') => break,
                Some(c @ (b';' | b'{' | b'}' | b'[')) => {
                    return Err(self.err(
                        self.line,
                        self.col,
                        format!(
                            "expected ']' to close the dimensions opened at {line}:{col}, found '{}'",
                            c as char
                        ),
                    ))
                }
                Some(_) => self.bump(),
            }
        }
        let content = &self.src[start..self.i];
        self.bump(); // ']'
        let parts: Vec<&str> = content.split_whitespace().collect();
        if parts.is_empty() {
            return Ok(Lx::Dims(Token::Dims(vec![0.0; 7])));
        }
        let nums: Option<Vec<f64>> = parts
            .iter()
            .map(|p| {
                let c = p.as_bytes()[0];
                if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' {
                    p.parse::<f64>().ok()
                } else {
                    None
                }
            })
            .collect();
        match nums {
            Some(v) if v.len() == 7 || v.len() == 5 => Ok(Lx::Dims(Token::Dims(v))),
            Some(v) => Err(self.err(
                line,
                col,
                format!(
                    "expected 7 dimension exponents [kg m s K mol A cd] (or 5), found {}",
                    v.len()
                ),
            )),
            None => Ok(Lx::Dims(Token::RawDims(parts.join(" ")))),
        }
    }

    fn lex_macro(&mut self, line: usize, col: usize) -> Result<String, FoamError> {
        self.bump(); // '$'
        let name = if self.at(0) == Some(b'{') {
            self.bump();
            let start = self.i;
            while let Some(c) = self.at(0) {
                if matches!(c, b'}' | b'\n' | b';' | b'{') {
                    break;
                }
                self.bump();
            }
            if self.at(0) != Some(b'}') {
                return Err(self.err(
                    self.line,
                    self.col,
                    format!("expected '}}' to close the macro '${{' opened at {line}:{col}"),
                ));
            }
            let name = self.src[start..self.i].trim().to_string();
            self.bump();
            name
        } else {
            let start = self.i;
            while self.i < self.b.len() {
                let c = self.b[self.i];
                if is_hard_delim(c) || matches!(c, b'(' | b')' | b'$' | b'/') {
                    break;
                }
                self.bump();
            }
            self.src[start..self.i].to_string()
        };
        if name.is_empty() {
            return Err(self.err(line, col, "expected a macro name after '$'"));
        }
        Ok(name)
    }

    fn lex_directive(&mut self, line: usize, col: usize) -> Result<Lx, FoamError> {
        self.bump(); // '#'
        if self.at(0) == Some(b'{') {
            self.bump();
            let start = self.i;
            loop {
                match self.at(0) {
                    None => {
                        return Err(self.err(
                            line,
                            col,
                            "unterminated verbatim block: expected '#}', found end of file",
                        ))
                    }
                    Some(b'#') if self.at(1) == Some(b'}') => {
                        let s = self.src[start..self.i].to_string();
                        self.bump();
                        self.bump();
                        return Ok(Lx::Str(s));
                    }
                    Some(_) => self.bump(),
                }
            }
        }
        let start = self.i;
        while self
            .at(0)
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_')
        {
            self.bump();
        }
        if self.i == start {
            return Err(self.err(line, col, "expected a directive name after '#'"));
        }
        Ok(Lx::Directive(self.src[start..self.i].to_string()))
    }
}

// ---------------------------------------------------------------------------
// Parser
// ---------------------------------------------------------------------------

struct Ctx {
    /// Dictionaries being built, innermost last; `stack[0]` is the file's top level.
    stack: Vec<Dict>,
    /// Files being parsed: (canonical path, path for messages).
    includes: Vec<(PathBuf, PathBuf)>,
    /// Case directory for `$FOAM_CASE`, `<case>`, `<system>`, `<constant>`.
    case_dir: PathBuf,
    /// Current nesting of lists and dictionaries.
    depth: usize,
    /// Tokens produced so far by macro expansion and uniform lists (see [`MAX_EXPANDED_TOKENS`]).
    expanded: usize,
    /// Bytes of text read so far: the top-level file and its includes.
    bytes_read: u64,
}

struct Parser<'s, 'c> {
    lx: Lexer<'s>,
    ctx: &'c mut Ctx,
    /// For included files: the stack depth of the including dictionary, so
    /// that the included file's own `FoamFile` header can be dropped.
    include_base: Option<usize>,
    /// Dotted path of the entry whose value is being parsed (names dicts in lists).
    value_name: String,
}

impl Parser<'_, '_> {
    fn pos(&self, line: usize, col: usize) -> Pos {
        self.lx.pos(line, col)
    }

    fn syntax(&self, t: &Lexed, msg: impl Into<String>) -> FoamError {
        self.lx.err(t.line, t.col, msg)
    }

    fn cur(&mut self) -> &mut Dict {
        self.ctx
            .stack
            .last_mut()
            .expect("dictionary stack is never empty")
    }

    fn cur_name(&self) -> &str {
        &self
            .ctx
            .stack
            .last()
            .expect("dictionary stack is never empty")
            .name
    }

    fn skip_semicolon(&mut self) -> Result<(), FoamError> {
        if matches!(self.lx.peek()?.kind, Lx::Semi) {
            self.lx.next()?;
        }
        Ok(())
    }

    /// Looks up `$name`, returning a clone of the referenced value.  The copy is charged to
    /// the expansion budget before it is made, and must fit within the nesting limit.
    fn macro_value(&mut self, name: &str, t: &Lexed) -> Result<Value, FoamError> {
        let Some(e) = resolve(&self.ctx.stack, name) else {
            return Err(FoamError::UnknownMacro {
                pos: self.pos(t.line, t.col),
                name: name.to_string(),
            });
        };
        let left = MAX_EXPANDED_TOKENS - self.ctx.expanded;
        let mut m = Measure::new(left);
        if !m.value(&e.value, 0) {
            let msg = format!(
                "expanding '${}' would exceed the limit of {MAX_EXPANDED_TOKENS} tokens produced \
                 by $macro expansion and uniform lists in this file and its includes: {} so far, \
                 and '${}' holds more than the {left} left (is a macro copied into itself line \
                 after line?)",
                clip(name, ECHO_MAX),
                self.ctx.expanded,
                clip(name, ECHO_MAX),
            );
            return Err(FoamError::Limit {
                pos: self.pos(t.line, t.col),
                msg,
            });
        }
        if self.ctx.depth + m.depth > MAX_NESTING {
            return Err(self.syntax(
                t,
                format!(
                    "expanding '${}' would nest lists and dictionaries deeper than {MAX_NESTING} levels",
                    clip(name, ECHO_MAX)
                ),
            ));
        }
        let v = e.value.clone();
        self.ctx.expanded += m.tokens;
        Ok(v)
    }

    /// Pops the innermost dictionary, finished.
    fn pop_dict(&mut self) -> Dict {
        let mut d = self.ctx.stack.pop().expect("pushed by the caller");
        d.compact();
        d
    }

    /// Parses entries into the innermost dictionary until `}` (when `open` is
    /// the position of the dictionary being closed) or end of file.
    fn parse_body(&mut self, open: Option<&Pos>) -> Result<(), FoamError> {
        if let Some(p) = open {
            self.enter(p.line, p.col)?;
        }
        let r = self.parse_body_inner(open);
        if open.is_some() {
            self.ctx.depth -= 1;
        }
        r
    }

    fn parse_body_inner(&mut self, open: Option<&Pos>) -> Result<(), FoamError> {
        loop {
            let t = self.lx.next()?;
            match t.kind {
                Lx::Eof => {
                    if let Some(p) = open {
                        return Err(FoamError::Syntax {
                            pos: p.clone(),
                            msg: format!(
                                "unclosed dictionary '{}': expected '}}', found end of file",
                                clip(self.cur_name(), ECHO_MAX)
                            ),
                        });
                    }
                    return Ok(());
                }
                Lx::RBrace => {
                    if open.is_some() {
                        return Ok(());
                    }
                    return Err(self.syntax(
                        &t,
                        "expected a keyword, found '}' (no dictionary is open here)",
                    ));
                }
                Lx::Semi => continue,
                Lx::Word(ref k) | Lx::Str(ref k) => {
                    let key = k.clone();
                    let kpos = self.pos(t.line, t.col);
                    self.parse_entry(key, kpos)?;
                }
                Lx::Macro(ref name) => {
                    let v = self.macro_value(name, &t)?;
                    match v {
                        Value::Dict(d) => {
                            let base = self.cur_name().to_string();
                            let cur = self.cur();
                            for mut e in d.entries {
                                if let Value::Dict(sd) = &mut e.value {
                                    sd.rebase(child_name(&base, &e.key));
                                }
                                cur.insert_lazy(e);
                            }
                        }
                        Value::Tokens(_) => {
                            return Err(self.syntax(
                                &t,
                                format!(
                                    "expected a keyword, found '${0}': at keyword position a macro \
                                     must name a dictionary to merge, but '{0}' is a plain value",
                                    clip(name, ECHO_MAX)
                                ),
                            ))
                        }
                    }
                    self.skip_semicolon()?;
                }
                Lx::Directive(ref d) => {
                    let d = d.clone();
                    self.directive(&d, &t)?;
                }
                ref other => {
                    let msg = format!("expected a keyword, found {}", other.describe());
                    return Err(self.syntax(&t, msg));
                }
            }
        }
    }

    fn parse_entry(&mut self, key: String, kpos: Pos) -> Result<(), FoamError> {
        if matches!(self.lx.peek()?.kind, Lx::LBrace) {
            self.lx.next()?;
            let name = child_name(self.cur_name(), &key);
            self.ctx.stack.push(Dict::new(name, kpos.clone()));
            self.parse_body(Some(&kpos))?;
            let d = self.pop_dict();
            if key == "FoamFile" && self.include_base == Some(self.ctx.stack.len()) {
                return Ok(()); // header of an included file
            }
            self.cur().insert_lazy(Entry {
                key,
                value: Value::Dict(d),
                pos: kpos,
            });
            return Ok(());
        }
        let value = self.parse_value(&key, &kpos)?;
        self.cur().insert_lazy(Entry {
            key,
            value,
            pos: kpos,
        });
        Ok(())
    }

    fn parse_value(&mut self, key: &str, kpos: &Pos) -> Result<Value, FoamError> {
        let name = child_name(self.cur_name(), key);
        let outer = std::mem::replace(&mut self.value_name, name);
        let v = self.parse_value_inner(key, kpos);
        self.value_name = outer;
        v
    }

    fn parse_value_inner(&mut self, key: &str, kpos: &Pos) -> Result<Value, FoamError> {
        let mut toks = Vec::new();
        // Line of the last token followed by a line break (hint for a missing ';').
        let mut break_line = None;
        loop {
            let prev_line = self.lx.last_line;
            let t = self.lx.next()?;
            if t.gap == Gap::Newline {
                break_line = Some(prev_line);
            }
            match t.kind {
                Lx::Semi => return Ok(Value::Tokens(toks)),
                Lx::Word(w) => toks.push(Token::Word(w)),
                Lx::Str(s) => toks.push(Token::Str(s)),
                Lx::Dims(d) => toks.push(d),
                Lx::Num(x, int) => {
                    let tok = self.number(x, int, t.line, t.col)?;
                    toks.push(tok);
                }
                Lx::LParen => {
                    let items = self.parse_list(t.line, t.col, 0)?;
                    toks.push(Token::List(items));
                }
                Lx::Macro(ref name) => match self.macro_value(name, &t)? {
                    Value::Tokens(ts) => toks.extend(ts),
                    Value::Dict(mut d) => {
                        if toks.is_empty() && matches!(self.lx.peek()?.kind, Lx::Semi) {
                            self.lx.next()?;
                            d.rebase(child_name(self.cur_name(), key));
                            d.pos = kpos.clone();
                            return Ok(Value::Dict(d));
                        }
                        return Err(self.syntax(
                            &t,
                            format!(
                                "macro '${name}' refers to a dictionary; it can only be used alone \
                                 (`{key} ${name};`), not inside the value of '{key}'",
                                name = clip(name, ECHO_MAX),
                                key = clip(key, ECHO_MAX)
                            ),
                        ));
                    }
                },
                Lx::Directive(ref d) => {
                    let msg = format!(
                        "directive '#{}' is not allowed inside the value of '{}'",
                        clip(d, ECHO_MAX),
                        clip(key, ECHO_MAX)
                    );
                    return Err(self.syntax(&t, msg));
                }
                ref other => {
                    let mut msg = format!(
                        "expected ';' after value of '{}', found {}",
                        clip(key, ECHO_MAX),
                        other.describe()
                    );
                    if let Some(l) = break_line {
                        msg.push_str(&format!(" (missing ';' at the end of line {l}?)"));
                    }
                    return Err(self.syntax(&t, msg));
                }
            }
        }
    }

    /// A number token, or a counted list `N(...)` / uniform list `N{v}` when an
    /// integer is followed by `(` (touching or on a following line) or `{` (touching).
    fn number(
        &mut self,
        x: f64,
        int: Option<i64>,
        line: usize,
        col: usize,
    ) -> Result<Token, FoamError> {
        let Some(n) = int.filter(|&n| n >= 0) else {
            return Ok(Token::Number(x));
        };
        let next = self.lx.peek()?;
        match next.kind {
            Lx::LParen if next.gap != Gap::Space => {
                let t = self.lx.next()?;
                let items = self.parse_list(t.line, t.col, n as usize)?;
                let count = element_count(&items);
                if count as i64 != n {
                    return Err(self.lx.err(
                        line,
                        col,
                        format!(
                            "list count mismatch: expected {n} elements (from the count '{n}'), found {count}"
                        ),
                    ));
                }
                Ok(Token::List(items))
            }
            Lx::LBrace if next.gap == Gap::None => {
                let open = self.lx.next()?;
                let t = self.lx.next()?;
                let item = match t.kind {
                    Lx::Num(v, _) => Token::Number(v),
                    Lx::Word(w) => Token::Word(w),
                    Lx::Str(s) => Token::Str(s),
                    Lx::Dims(d) => d,
                    Lx::LParen => Token::List(self.parse_list(t.line, t.col, 0)?),
                    ref other => {
                        let msg = format!(
                            "expected a value inside the uniform list '{n}{{...}}' opened at {}:{}, found {}",
                            open.line,
                            open.col,
                            other.describe()
                        );
                        return Err(self.syntax(&t, msg));
                    }
                };
                let close = self.lx.next()?;
                if !matches!(close.kind, Lx::RBrace) {
                    let msg = format!(
                        "expected '}}' to close the uniform list '{n}{{...}}' opened at {}:{}, found {}",
                        open.line,
                        open.col,
                        close.kind.describe()
                    );
                    return Err(self.syntax(&close, msg));
                }
                let left = MAX_EXPANDED_TOKENS - self.ctx.expanded;
                let mut m = Measure::new(left);
                m.token(&item, 0);
                let total = (n as u64).saturating_mul(m.tokens as u64);
                if total > left as u64 {
                    let msg = format!(
                        "uniform list '{n}{{...}}' would hold {total} tokens ({n} copies of {} \
                         token(s)), bringing the tokens produced by $macro expansion and uniform \
                         lists over the limit of {MAX_EXPANDED_TOKENS} (already {} in this file \
                         and its includes)",
                        m.tokens, self.ctx.expanded
                    );
                    return Err(FoamError::Limit {
                        pos: self.pos(line, col),
                        msg,
                    });
                }
                self.ctx.expanded += total as usize;
                Ok(Token::List(vec![item; n as usize]))
            }
            _ => Ok(Token::Number(x)),
        }
    }

    /// Parses list elements after `(` (opened at line:col) up to the matching `)`.
    fn parse_list(&mut self, line: usize, col: usize, cap: usize) -> Result<Vec<Token>, FoamError> {
        self.enter(line, col)?;
        let r = self.parse_list_inner(line, col, cap);
        self.ctx.depth -= 1;
        r
    }

    fn enter(&mut self, line: usize, col: usize) -> Result<(), FoamError> {
        if self.ctx.depth >= MAX_NESTING {
            return Err(self.lx.err(
                line,
                col,
                format!("lists and dictionaries nested deeper than {MAX_NESTING} levels"),
            ));
        }
        self.ctx.depth += 1;
        Ok(())
    }

    fn parse_list_inner(
        &mut self,
        line: usize,
        col: usize,
        cap: usize,
    ) -> Result<Vec<Token>, FoamError> {
        let mut items = Vec::with_capacity(cap.min(1 << 20));
        // `word { ... }` pairs among items[..=scanned], counted as the list grows so that a
        // list of many dictionaries does not rescan all its items for each one.
        let (mut pairs, mut scanned) = (0, 0);
        loop {
            let t = self.lx.next()?;
            match t.kind {
                Lx::RParen => return Ok(items),
                Lx::Num(x, int) => {
                    let tok = self.number(x, int, t.line, t.col)?;
                    items.push(tok);
                }
                Lx::LParen => {
                    let inner = self.parse_list(t.line, t.col, 0)?;
                    items.push(Token::List(inner));
                }
                Lx::Word(w) => items.push(Token::Word(w)),
                Lx::Str(s) => items.push(Token::Str(s)),
                Lx::Dims(d) => items.push(d),
                Lx::Macro(ref name) => match self.macro_value(name, &t)? {
                    Value::Tokens(ts) => items.extend(ts),
                    Value::Dict(d) => items.push(Token::Dict(Box::new(d))),
                },
                Lx::LBrace => {
                    while scanned + 1 < items.len() {
                        if matches!(
                            items[scanned..scanned + 2],
                            [Token::Word(_), Token::Dict(_)]
                        ) {
                            pairs += 1;
                        }
                        scanned += 1;
                    }
                    let label = match items.last() {
                        Some(Token::Word(w)) => w.clone(),
                        _ => format!("({})", items.len() - pairs),
                    };
                    let name = child_name(&self.value_name, &label);
                    let p = self.pos(t.line, t.col);
                    self.ctx.stack.push(Dict::new(name, p.clone()));
                    self.parse_body(Some(&p))?;
                    let d = self.pop_dict();
                    items.push(Token::Dict(Box::new(d)));
                }
                Lx::Directive(ref d) => {
                    let msg = format!(
                        "directive '#{}' is not allowed inside a list",
                        clip(d, ECHO_MAX)
                    );
                    return Err(self.syntax(&t, msg));
                }
                ref other => {
                    let msg = format!(
                        "expected ')' to close the list opened at {line}:{col}, found {}",
                        other.describe()
                    );
                    return Err(self.syntax(&t, msg));
                }
            }
        }
    }

    fn directive(&mut self, d: &str, t: &Lexed) -> Result<(), FoamError> {
        match d {
            "include" | "includeIfPresent" | "sinclude" | "includeOptional" => {
                let optional = d != "include";
                let a = self.lx.next()?;
                let path = match a.kind {
                    Lx::Str(s) | Lx::Word(s) => s,
                    ref other => {
                        let msg = format!(
                            "expected a file name after '#{d}' (e.g. #{d} \"file\"), found {}",
                            other.describe()
                        );
                        return Err(self.syntax(&a, msg));
                    }
                };
                self.include(&path, optional, self.pos(t.line, t.col))?;
                self.skip_semicolon()
            }
            "includeEtc" => Err(self.syntax(
                t,
                "'#includeEtc' is not supported (there is no OpenFOAM installation to search); \
                 copy the file into the case and use #include \"file\" instead",
            )),
            "includeFunc" | "includeFuncs" => Err(self.syntax(
                t,
                format!("'#{d}' (OpenFOAM function objects) is not supported"),
            )),
            "inputMode" => {
                let a = self.lx.next()?;
                match a.kind {
                    Lx::Word(_) => self.skip_semicolon(),
                    ref other => {
                        let msg = format!(
                            "expected a mode after '#inputMode' (merge, overwrite, ...), found {}",
                            other.describe()
                        );
                        Err(self.syntax(&a, msg))
                    }
                }
            }
            "remove" => {
                let a = self.lx.next()?;
                let keys: Vec<String> = match a.kind {
                    Lx::Word(w) | Lx::Str(w) => vec![w],
                    Lx::LParen => {
                        let items = self.parse_list(a.line, a.col, 0)?;
                        let mut keys = Vec::new();
                        for it in items {
                            match it {
                                Token::Word(w) | Token::Str(w) => keys.push(w),
                                other => {
                                    let msg = format!(
                                        "expected keywords in the list after '#remove', found {}",
                                        other.describe()
                                    );
                                    return Err(self.syntax(&a, msg));
                                }
                            }
                        }
                        keys
                    }
                    ref other => {
                        let msg = format!(
                            "expected a keyword or a list of keywords after '#remove', found {}",
                            other.describe()
                        );
                        return Err(self.syntax(&a, msg));
                    }
                };
                for k in keys {
                    self.cur().remove_lazy(&k);
                }
                self.skip_semicolon()
            }
            other => Err(self.syntax(
                t,
                format!(
                    "unsupported directive '#{}' (supported: #include, #includeIfPresent, \
                     #inputMode, #remove)",
                    clip(other, ECHO_MAX)
                ),
            )),
        }
    }

    fn include_path(&self, spec: &str, pos: &Pos) -> Result<PathBuf, FoamError> {
        let spec = spec.trim();
        let prefixed = [
            ("$FOAM_CASE", ""),
            ("${FOAM_CASE}", ""),
            ("<case>", ""),
            ("<system>", "system"),
            ("<constant>", "constant"),
        ];
        for (prefix, sub) in prefixed {
            if let Some(rest) = spec.strip_prefix(prefix) {
                let rest = rest.trim_start_matches('/');
                let mut p = self.ctx.case_dir.join(sub);
                if !rest.is_empty() {
                    p = p.join(rest);
                }
                return Ok(p);
            }
        }
        if spec.is_empty() {
            return Err(FoamError::Syntax {
                pos: pos.clone(),
                msg: "expected a file name after '#include', found an empty string".into(),
            });
        }
        if spec.starts_with('$') || spec.starts_with('~') || spec.starts_with('<') {
            return Err(FoamError::Syntax {
                pos: pos.clone(),
                msg: format!(
                    "cannot expand '{}' in an include path (only $FOAM_CASE, <case>, \
                     <system> and <constant> prefixes are supported)",
                    clip(spec, ECHO_MAX)
                ),
            });
        }
        let p = Path::new(spec);
        if p.is_absolute() {
            return Ok(p.to_path_buf());
        }
        let dir = self.lx.file.parent().unwrap_or(Path::new(""));
        Ok(dir.join(p))
    }

    fn include(&mut self, spec: &str, optional: bool, pos: Pos) -> Result<(), FoamError> {
        let path = self.include_path(spec, &pos)?;
        let text = match read_source(&path) {
            Ok(t) => t,
            Err(e) if optional && e.kind() == io::ErrorKind::NotFound => return Ok(()),
            Err(source) => return Err(FoamError::Include { pos, path, source }),
        };
        let total = self.ctx.bytes_read + text.len() as u64;
        if total > MAX_TOTAL_BYTES {
            let msg = format!(
                "including '{}' would bring the text read for this dictionary and its includes \
                 to {total} bytes, over the limit of {MAX_TOTAL_BYTES} bytes ({} MiB)",
                clip_path(&path),
                MAX_TOTAL_BYTES >> 20
            );
            return Err(FoamError::Limit { pos, msg });
        }
        self.ctx.bytes_read = total;
        let canon = fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        if self.ctx.includes.iter().any(|(c, _)| *c == canon) {
            let mut chain: Vec<PathBuf> =
                self.ctx.includes.iter().map(|(_, d)| d.clone()).collect();
            chain.push(path);
            return Err(FoamError::IncludeCycle { pos, chain });
        }
        if self.ctx.includes.len() >= MAX_INCLUDE_DEPTH {
            return Err(FoamError::Syntax {
                pos,
                msg: format!("#include nesting deeper than {MAX_INCLUDE_DEPTH} files"),
            });
        }
        self.ctx.includes.push((canon, path.clone()));
        let base = self.ctx.stack.len();
        let mut sub = Parser {
            lx: Lexer::new(&text, Arc::new(path)),
            ctx: &mut *self.ctx,
            include_base: Some(base),
            value_name: String::new(),
        };
        sub.parse_body(None)?;
        self.ctx.includes.pop();
        Ok(())
    }
}

/// Counts the tokens a copy of a value would hold (a list or dictionary counts itself plus
/// its contents, a dictionary entry one plus its value) and the nesting it would add.  It
/// gives up once the count passes `limit`, so measuring a huge value costs no more than that.
struct Measure {
    tokens: usize,
    depth: usize,
    limit: usize,
}

impl Measure {
    fn new(limit: usize) -> Self {
        Measure {
            tokens: 0,
            depth: 0,
            limit,
        }
    }

    /// `false` once the count has passed the limit.
    fn token(&mut self, t: &Token, level: usize) -> bool {
        self.tokens += 1;
        if self.tokens > self.limit {
            return false;
        }
        match t {
            Token::List(items) => {
                self.depth = self.depth.max(level + 1);
                items.iter().all(|x| self.token(x, level + 1))
            }
            Token::Dict(d) => self.dict(d, level + 1),
            _ => true,
        }
    }

    fn dict(&mut self, d: &Dict, level: usize) -> bool {
        self.depth = self.depth.max(level);
        d.entries.iter().all(|e| {
            self.tokens += 1;
            self.tokens <= self.limit && self.value(&e.value, level)
        })
    }

    fn value(&mut self, v: &Value, level: usize) -> bool {
        match v {
            Value::Tokens(ts) => ts.iter().all(|t| self.token(t, level)),
            Value::Dict(d) => self.dict(d, level + 1),
        }
    }
}

/// Number of list elements, counting `word { ... }` as one element.
fn element_count(items: &[Token]) -> usize {
    let mut n = items.len();
    for w in items.windows(2) {
        if matches!(w, [Token::Word(_), Token::Dict(_)]) {
            n -= 1;
        }
    }
    n
}

/// Reads a dictionary file.  Only regular files are read: opening a FIFO blocks until a
/// writer appears and a device such as `/dev/zero` never ends.  The size is checked before
/// reading and again while reading, since a file may grow in between (and files under
/// `/proc` report a size of 0).
fn read_source(path: &Path) -> io::Result<String> {
    let not_regular = |t: fs::FileType| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "not a regular file ({}); only regular files can be read as dictionaries",
                file_kind(t)
            ),
        )
    };
    let too_large = |size: String| {
        io::Error::new(
            io::ErrorKind::FileTooLarge,
            format!(
                "the file is {size} bytes, over the limit of {MAX_FILE_BYTES} bytes ({} MiB)",
                MAX_FILE_BYTES >> 20
            ),
        )
    };
    // Checked before opening: opening a FIFO would already block.
    let meta = fs::metadata(path)?;
    if !meta.is_file() {
        return Err(not_regular(meta.file_type()));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_large(meta.len().to_string()));
    }
    let file = fs::File::open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(not_regular(meta.file_type()));
    }
    let mut bytes = Vec::with_capacity(meta.len().min(MAX_FILE_BYTES) as usize);
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_large(format!("more than {MAX_FILE_BYTES}")));
    }
    Ok(bytes_to_string(bytes))
}

fn file_kind(t: fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

fn bytes_to_string(bytes: Vec<u8>) -> String {
    match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
    }
}

fn parse_impl(text: &str, file: &Path) -> Result<Dict, FoamError> {
    let bytes_read = text.len() as u64;
    let file = Arc::new(file.to_path_buf());
    let root = Dict::new(
        String::new(),
        Pos {
            file: file.clone(),
            line: 1,
            col: 1,
        },
    );
    let canon = fs::canonicalize(&*file).unwrap_or_else(|_| (*file).clone());
    let case_dir = file
        .parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let mut ctx = Ctx {
        stack: vec![root],
        includes: vec![(canon, (*file).clone())],
        case_dir,
        depth: 0,
        expanded: 0,
        bytes_read,
    };
    let mut p = Parser {
        lx: Lexer::new(text, file),
        ctx: &mut ctx,
        include_base: None,
        value_name: String::new(),
    };
    p.parse_body(None)?;
    let mut root = ctx.stack.pop().expect("top-level dictionary");
    root.compact();
    if let Some(h) = root.header() {
        if let Some(e) = h.get("format") {
            if matches!(e.value.as_tokens(), Some([Token::Word(w)]) if w == "binary") {
                return Err(FoamError::Syntax {
                    pos: e.pos.clone(),
                    msg: "binary format is not supported: expected 'format ascii;' \
                          (convert the file with foamFormatConvert)"
                        .into(),
                });
            }
        }
    }
    Ok(root)
}

/// Reads and parses a dictionary file, expanding `#include` and `$macros`.
/// Error messages name the file as `path` is given.
pub fn read_file(path: &Path) -> Result<Dict, FoamError> {
    let text = read_source(path).map_err(|source| FoamError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_impl(&text, path)
}

/// Parses dictionary text as if it were the contents of `file` (used for
/// messages and to resolve relative `#include`s; the file need not exist).
pub fn parse_str(text: &str, file: &Path) -> Result<Dict, FoamError> {
    parse_impl(text, file)
}
