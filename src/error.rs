//! Typed errors, one variant per pipeline stage. Every variant's message already names the
//! file (and line) concerned; the binaries print it and exit with status 1.

use std::path::PathBuf;

/// Any failure of `sph-solve` or `sph-surface`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading a case dictionary: the set-up, surfaceDict, uniform/time.
    #[error("case: {0}")]
    Case(#[from] crate::case::CaseError),
    /// Reading or writing files.
    #[error("io: {0}")]
    Io(#[from] crate::io::IoError),
    /// The time integration became unstable.
    #[error("solver: {0}")]
    Solver(#[from] crate::solver::SolverError),
    /// A restart state does not fit the case.
    #[error("restart: {path}: {msg}")]
    Restart {
        /// Time folder.
        path: PathBuf,
        /// What does not fit.
        msg: String,
    },
    /// A big per-particle buffer could not be allocated (its size and the particle count).
    #[error("memory: {0}")]
    Memory(#[from] crate::memory::AllocError),
    /// Seeding produced no particle or otherwise the set-up cannot run.
    #[error("setup: {0}")]
    Setup(String),
    /// Surface reconstruction of one frame failed; `frame` is its time folder or particle
    /// file, which the reconstruction's own error does not know.
    #[error("surface: {}: {source}", frame.display())]
    Surface {
        /// Where the frame's particles were read from.
        frame: PathBuf,
        /// What the reconstruction refused.
        #[source]
        source: crate::surface::SurfaceError,
    },
    /// A particle file of another tool (`sph-surface --particles`) could not be read.
    #[error("surface: {0}")]
    ParticleFile(#[from] crate::io::particle_files::ParticleFileError),
    /// Stopped by a signal after writing a last time folder.
    #[error("stopped by signal {signal} at t = {time} s, step {step}; the last time folder is {folder}: restart with startFrom latestTime")]
    Interrupted {
        /// The signal number (2 SIGINT, 15 SIGTERM).
        signal: i32,
        /// Simulated time reached \[s\].
        time: f64,
        /// Step reached.
        step: u64,
        /// The time folder written at the stop.
        folder: String,
    },
    /// Stopped by a signal during the settling stage, before the start: nothing written.
    #[error("stopped by signal {signal} while settling, at pseudo-step {steps} before the start; nothing was written: run again to settle from the seeding")]
    InterruptedSettling {
        /// The signal number (2 SIGINT, 15 SIGTERM).
        signal: i32,
        /// Pseudo-steps taken.
        steps: u64,
    },
    /// A decomposed run (`-parallel`) cannot go on: what it does not support, or another
    /// rank's failure.
    #[error("parallel: {0}")]
    Parallel(#[from] crate::parallel::distributed::DecomposeError),
    /// Bad command-line arguments.
    #[error("usage: {0}")]
    Usage(String),
}

/// A dictionary read outside [`crate::case::Case::open`] fails as the case set-up does, so
/// that every dictionary error reads the same.
impl From<crate::case::foam::FoamError> for Error {
    fn from(e: crate::case::foam::FoamError) -> Self {
        Error::Case(e.into())
    }
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
