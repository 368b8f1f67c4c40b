//! Running out of memory, in two layers.
//!
//! 1. **The big buffers are allocated fallibly.** A buffer that grows with the particles (the
//!    particle arrays, the solver's buffers, the boundary samples, a field read back at a
//!    restart, the surface's kernels) is reserved with `try_reserve_exact` through [`reserve`]
//!    (or [`filled`]). A buffer the system cannot give (a memory limit such as `ulimit -v`, or
//!    too little free memory) is an [`AllocError`] naming the buffer, its size in bytes and
//!    the particle count, which the binaries report with exit status 1. The solver's buffers
//!    are reserved once, at the start of a run, at their expected size; the step loop then
//!    grows them only by what a step adds.
//! 2. **Every other allocation has a backstop.** Rust's default for a failed allocation that
//!    is not fallible (a `Vec` growing inside a dependency, a small buffer) is a message, a
//!    backtrace and SIGABRT (status 134). The binaries install [`Backstop`] as their global
//!    allocator: it forwards every call to the system allocator and, only when one fails
//!    outside a fallible reservation, writes one line to stderr naming the bytes, the stage of
//!    the run ([`set_stage`]) and its particle count, and ends the process with status 1
//!    (`_exit`: no unwinding, no destructor, no buffer flushed, nothing allocated). Every
//!    output is written under a temporary name and renamed when whole, so an exit there leaves
//!    no half-written file under a real name; the next start removes the temporaries, as after
//!    a kill (docs/reliability.md).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU8, AtomicUsize, Ordering};
use std::sync::OnceLock;

/// A big buffer that could not be allocated.
#[derive(Debug, Clone)]
pub struct AllocError {
    /// The buffer, as a phrase ("the particle arrays").
    pub what: &'static str,
    /// Bytes asked for.
    pub bytes: usize,
    /// Particles the buffer was for (0: not known where it failed, and left out).
    pub particles: usize,
}

impl std::fmt::Display for AllocError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mib = self.bytes as f64 / (1024.0 * 1024.0);
        write!(
            f,
            "cannot allocate {} bytes ({mib:.1} MiB) for {}",
            self.bytes, self.what
        )?;
        if self.particles > 0 {
            write!(f, " of {} particles", self.particles)?;
        }
        write!(f, ": the system refused the memory (a limit such as `ulimit -v`, or too little free memory); use a coarser particleSpacing, or a machine with more memory")
    }
}

impl std::error::Error for AllocError {}

thread_local! {
    /// Set while this thread makes a fallible reservation: a failure there is the caller's to
    /// report, not the backstop's. Const-initialised and without a destructor, so reading it
    /// from the allocator allocates nothing.
    static FALLIBLE: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f` with the backstop stood down on this thread: an allocation that fails inside
/// returns null to its caller (a `try_reserve` then returns its error). `f` should make one
/// fallible reservation and nothing else.
fn fallibly<R>(f: impl FnOnce() -> R) -> R {
    let was = FALLIBLE.with(|c| c.replace(true));
    let r = f();
    FALLIBLE.with(|c| c.set(was));
    r
}

/// Makes room for at least `len` elements in `v` (its length stays), or says which buffer of
/// how many `particles` could not be allocated. Reserves exactly `len`, so a buffer sized once
/// does not hold twice what it needs.
pub fn reserve<T>(
    v: &mut Vec<T>,
    len: usize,
    what: &'static str,
    particles: usize,
) -> Result<(), AllocError> {
    let more = len.saturating_sub(v.len());
    fallibly(|| v.try_reserve_exact(more)).map_err(|_| AllocError {
        what,
        bytes: len.saturating_mul(std::mem::size_of::<T>()),
        particles,
    })
}

/// A vector of `len` copies of `value`, allocated fallibly ([`reserve`]).
pub fn filled<T: Clone>(
    len: usize,
    value: T,
    what: &'static str,
    particles: usize,
) -> Result<Vec<T>, AllocError> {
    let mut v = Vec::new();
    reserve(&mut v, len, what, particles)?;
    v.resize(len, value);
    Ok(v)
}

/// Appends `x`, doubling the capacity fallibly when `v` is full: for buffers whose final size
/// is not known before they are filled (the boundary samples).
#[inline]
pub fn push<T>(
    v: &mut Vec<T>,
    x: T,
    what: &'static str,
    particles: usize,
) -> Result<(), AllocError> {
    if v.len() == v.capacity() {
        let want = v.len().saturating_mul(2).max(1024);
        reserve(v, want, what, particles)?;
    }
    v.push(x);
    Ok(())
}

/// What a run is doing, for the backstop's message. One value for the process: `sph-surface`
/// reconstructs several frames at once, and the last one to set it names the stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Stage {
    /// Reading the case, before any particle.
    StartUp = 0,
    /// Seeding the fluid blocks.
    Seeding,
    /// Reading a time folder's fields (a restart, or a frame of `sph-surface`).
    ReadingFields,
    /// Sampling the solids with boundary particles.
    BoundarySampling,
    /// Reserving the solver's buffers.
    SolverBuffers,
    /// The time loop.
    Stepping,
    /// Writing a time folder and its VTU frame.
    Writing,
    /// Reconstructing a surface (`sph-surface`).
    Surface,
    /// Writing a surface frame (`sph-surface`).
    WritingSurface,
}

impl Stage {
    const ALL: [Stage; 9] = [
        Stage::StartUp,
        Stage::Seeding,
        Stage::ReadingFields,
        Stage::BoundarySampling,
        Stage::SolverBuffers,
        Stage::Stepping,
        Stage::Writing,
        Stage::Surface,
        Stage::WritingSurface,
    ];

    /// The stage's name in `SPHWATER_FAULT_ALLOC_FAIL` ([`set_stage`]).
    pub fn name(self) -> &'static str {
        match self {
            Stage::StartUp => "startUp",
            Stage::Seeding => "seeding",
            Stage::ReadingFields => "readingFields",
            Stage::BoundarySampling => "boundarySampling",
            Stage::SolverBuffers => "solverBuffers",
            Stage::Stepping => "stepping",
            Stage::Writing => "writing",
            Stage::Surface => "surface",
            Stage::WritingSurface => "writingSurface",
        }
    }

    /// The stage as the backstop's message says it ("while ...").
    pub fn text(self) -> &'static str {
        match self {
            Stage::StartUp => "starting up",
            Stage::Seeding => "seeding the particles",
            Stage::ReadingFields => "reading a time folder's fields",
            Stage::BoundarySampling => "sampling the boundary particles",
            Stage::SolverBuffers => "reserving the solver's buffers",
            Stage::Stepping => "stepping",
            Stage::Writing => "writing a time folder and its VTU frame",
            Stage::Surface => "reconstructing a surface",
            Stage::WritingSurface => "writing a surface frame",
        }
    }
}

static STAGE: AtomicU8 = AtomicU8::new(0);
static STAGE_PARTICLES: AtomicUsize = AtomicUsize::new(0);

/// Records what the run is doing and for how many particles (0: not known yet), for the
/// backstop's message. Two relaxed stores.
///
/// The fault hook of the tests: with `SPHWATER_FAULT_ALLOC_FAIL=STAGE#N@K` (`STAGE` a
/// [`Stage::name`], `N` and `K` 1 when left out), the `K`-th allocation of at least 64 KiB
/// after the `N`-th start of that stage fails as one the system refuses (the allocator
/// returns null, as under `ulimit -v`). It aims a failure at one stage, which a memory limit
/// cannot do where a stage allocates little (a write streams its arrays); the crash tests'
/// `SPHWATER_FAULT_KILL_AFTER_RENAME` is its sibling. Unset, the allocator pays one size
/// comparison.
pub fn set_stage(stage: Stage, particles: usize) {
    STAGE.store(stage as u8, Ordering::Relaxed);
    STAGE_PARTICLES.store(particles, Ordering::Relaxed);
    if let Some(f) = fault_target() {
        // armed for the aimed start of the stage only, until the next stage begins
        let aimed = f.stage == stage && ENTRIES.fetch_add(1, Ordering::Relaxed) + 1 == f.entry;
        FAULT_COUNTDOWN.store(f.allocation, Ordering::Relaxed);
        FAULT_ARMED.store(aimed, Ordering::Relaxed);
    }
}

/// Where `SPHWATER_FAULT_ALLOC_FAIL` aims.
struct FaultTarget {
    stage: Stage,
    entry: u32,
    allocation: u32,
}

fn fault_target() -> Option<&'static FaultTarget> {
    static TARGET: OnceLock<Option<FaultTarget>> = OnceLock::new();
    TARGET
        .get_or_init(|| {
            let v = std::env::var("SPHWATER_FAULT_ALLOC_FAIL").ok()?;
            let (rest, allocation) = match v.split_once('@') {
                Some((r, k)) => (r, k.parse().ok()?),
                None => (v.as_str(), 1),
            };
            let (name, entry) = match rest.split_once('#') {
                Some((s, n)) => (s, n.parse().ok()?),
                None => (rest, 1),
            };
            let stage = Stage::ALL.into_iter().find(|s| s.name() == name)?;
            Some(FaultTarget {
                stage,
                entry,
                allocation,
            })
        })
        .as_ref()
}

/// Starts of the aimed stage so far.
static ENTRIES: AtomicU32 = AtomicU32::new(0);
/// Set once the aimed stage has started: the allocations of 64 KiB or more count down.
static FAULT_ARMED: AtomicBool = AtomicBool::new(false);
static FAULT_COUNTDOWN: AtomicU32 = AtomicU32::new(0);
/// The smallest allocation the fault hook counts.
const FAULT_MIN: usize = 1 << 16;

/// Whether the fault hook fails this allocation of `size` bytes.
#[inline]
fn injected(size: usize) -> bool {
    size >= FAULT_MIN && FAULT_ARMED.load(Ordering::Relaxed) && countdown()
}

#[cold]
fn countdown() -> bool {
    if FAULT_COUNTDOWN.fetch_sub(1, Ordering::Relaxed) == 1 {
        FAULT_ARMED.store(false, Ordering::Relaxed);
        return true;
    }
    false
}

/// The stage last set.
pub fn stage() -> (Stage, usize) {
    let s = STAGE.load(Ordering::Relaxed) as usize;
    (
        Stage::ALL.get(s).copied().unwrap_or(Stage::StartUp),
        STAGE_PARTICLES.load(Ordering::Relaxed),
    )
}

/// The global allocator of `sph-solve` and `sph-surface`: the system allocator, and on an
/// allocation it cannot give outside a fallible reservation, one line on stderr and exit
/// status 1 instead of Rust's abort (see the module's notes). On success it costs one
/// comparison with null.
pub struct Backstop {
    program: &'static str,
}

impl Backstop {
    /// The backstop of the program `program` (the message's first word).
    pub const fn new(program: &'static str) -> Self {
        Self { program }
    }

    /// An allocation of `bytes` failed: returns when the thread is in a fallible reservation
    /// (the caller gets null), else never.
    #[cold]
    #[inline(never)]
    fn failed(&self, bytes: usize) {
        if FALLIBLE.try_with(|c| c.get()).unwrap_or(false) {
            return;
        }
        let (stage, particles) = stage();
        let mut line = Line::new();
        line.push(self.program);
        line.push(": error: out of memory: an allocation of ");
        line.number(bytes);
        line.push(" bytes failed while ");
        line.push(stage.text());
        if particles > 0 {
            line.push(" (");
            line.number(particles);
            line.push(" particles)");
        }
        line.push(" (a limit such as `ulimit -v`, or the machine's memory); no output was half-written: outputs are renamed into place only when whole\n");
        line.write_stderr();
        // SAFETY: `_exit` ends the process at once; nothing of this process runs after it
        unsafe { libc::_exit(1) }
    }
}

// SAFETY: every call is forwarded to `System` with its own arguments; the pointer it returns
// is returned unchanged (null only where `failed` returned, for a fallible reservation). The
// fault hook's null is what `System` returns for an allocation it cannot give.
unsafe impl GlobalAlloc for Backstop {
    #[inline]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if injected(layout.size()) {
            self.failed(layout.size());
            return std::ptr::null_mut();
        }
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            self.failed(layout.size());
        }
        p
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if injected(layout.size()) {
            self.failed(layout.size());
            return std::ptr::null_mut();
        }
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            self.failed(layout.size());
        }
        p
    }

    #[inline]
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    #[inline]
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if injected(new_size) {
            self.failed(new_size);
            return std::ptr::null_mut();
        }
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            self.failed(new_size);
        }
        p
    }
}

/// A message built on the stack (the allocator cannot allocate to report that it could not).
struct Line {
    buf: [u8; 512],
    len: usize,
}

impl Line {
    fn new() -> Self {
        Self {
            buf: [0; 512],
            len: 0,
        }
    }

    fn push(&mut self, s: &str) {
        let room = self.buf.len() - self.len;
        let n = s.len().min(room);
        self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
    }

    fn number(&mut self, mut v: usize) {
        let mut digits = [0u8; 20];
        let mut k = digits.len();
        loop {
            k -= 1;
            digits[k] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        // ASCII digits are UTF-8
        self.push(std::str::from_utf8(&digits[k..]).unwrap_or("?"));
    }

    /// `write(2)` to stderr until all is written or it fails.
    fn write_stderr(&self) {
        let mut at = 0;
        while at < self.len {
            // SAFETY: the pointer and length lie within `buf`
            let n = unsafe { libc::write(2, self.buf[at..].as_ptr().cast(), self.len - at) };
            if n <= 0 {
                if n < 0
                    && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted
                {
                    continue;
                }
                return;
            }
            at += n as usize;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impossible_reservation_is_an_error_naming_the_bytes_and_the_particles() {
        let mut v: Vec<u64> = vec![1, 2];
        reserve(&mut v, 10, "a test buffer", 10).unwrap();
        assert!(v.capacity() >= 10 && v == [1, 2]);
        let e = reserve(&mut v, usize::MAX / 16, "a test buffer", 7).unwrap_err();
        let msg = e.to_string();
        println!("{msg}");
        assert_eq!(e.bytes, (usize::MAX / 16) * 8);
        assert!(msg.contains(&format!("{} bytes", e.bytes)) && msg.contains("of 7 particles"));
        // the flag is down again after the reservation
        assert!(!FALLIBLE.with(|c| c.get()));
    }

    #[test]
    fn filled_and_push_allocate_fallibly() {
        let v = filled(5, 7u16, "a test buffer", 5).unwrap();
        assert_eq!(v, [7; 5]);
        assert!(filled(usize::MAX / 4, 0u32, "a test buffer", 1).is_err());
        let mut w: Vec<u8> = Vec::new();
        for k in 0..3000 {
            push(&mut w, k as u8, "a test buffer", 1).unwrap();
        }
        assert_eq!(w.len(), 3000);
    }

    #[test]
    fn the_stage_line_names_the_bytes_the_stage_and_the_particles() {
        set_stage(Stage::Writing, 778034);
        assert_eq!(stage(), (Stage::Writing, 778034));
        let mut l = Line::new();
        l.number(0);
        l.push(" ");
        l.number(usize::MAX);
        assert_eq!(&l.buf[..l.len], format!("0 {}", usize::MAX).as_bytes());
        for s in Stage::ALL {
            assert_eq!(Stage::ALL[s as usize], s);
        }
        set_stage(Stage::StartUp, 0);
    }
}
