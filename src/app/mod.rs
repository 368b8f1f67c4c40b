//! The two pipelines as library functions, so tests call exactly what the binaries call.

mod engine;
pub mod progress;
mod settle;
mod solid_frames;
pub mod solve;
mod start;
mod summary;
pub mod surface;

pub use solve::{run_solve, run_solve_decomposed, SolveOptions, SolveSummary};
pub use summary::SettlingStats;
pub use surface::{run_reindex, run_surface, SurfaceOptions, SurfaceSummary, TimeSelect};

/// OpenFOAM's utilities spell their long options with one dash (`-case`, `-latestTime`):
/// each argument that is one dash and one of `long` names becomes its two-dash form, so both
/// spellings reach the argument parser alike. Short flags (`-q`) and values pass unchanged.
pub fn openfoam_args(
    args: impl IntoIterator<Item = std::ffi::OsString>,
    long: &[&str],
) -> Vec<std::ffi::OsString> {
    args.into_iter()
        .map(|a| match a.to_str().and_then(|s| s.strip_prefix('-')) {
            Some(name) if !name.starts_with('-') && long.contains(&name) => {
                format!("--{name}").into()
            }
            _ => a,
        })
        .collect()
}

/// The case folder from the positional argument or `-case` (OpenFOAM), `.` when neither.
pub fn case_dir(
    positional: Option<std::path::PathBuf>,
    option: Option<std::path::PathBuf>,
) -> crate::error::Result<std::path::PathBuf> {
    match (positional, option) {
        (Some(a), Some(b)) if a != b => Err(crate::error::Error::Usage(format!(
            "two case folders given: {} and -case {}",
            a.display(),
            b.display()
        ))),
        (Some(a), _) | (None, Some(a)) => Ok(a),
        (None, None) => Ok(".".into()),
    }
}

/// The complete time folders of the case in `dir`, one name per line, as `foamListTimes`
/// prints them.
pub fn list_times(dir: &std::path::Path) -> crate::error::Result<String> {
    let case = crate::case::Case::open(dir)?;
    let folders = crate::io::time_folder::time_folders(dir, &case.sph.cloud)?;
    Ok(folders.iter().map(|(_, n)| format!("{n}\n")).collect())
}

/// Runs `f` on a rayon pool of `threads` threads (all cores when `None`). Serial and parallel
/// runs share one code path; only the pool size differs.
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> T {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n.max(1));
    }
    match b.build() {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}

/// Handles SIGXFSZ, which a file-size limit (`ulimit -f`) sends a process whose write passes
/// it and whose default action ends the process without a word (status 153), leaving a torn
/// file. Handled, the write fails with EFBIG instead and the run stops with the I/O error that
/// names the file, its outputs cut back to whole rows and folders, as on a full disk.
pub fn catch_file_size_limit() -> std::io::Result<()> {
    let seen = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGXFSZ, seen).map(|_| ())
}

/// A closed stdout or stderr pipe (`sph-solve CASE | head -1`) ends the process as it ends any
/// Unix tool: silently, by SIGPIPE (status 141 in a shell). Rust starts a program with SIGPIPE
/// ignored, so a print to a closed pipe fails with EPIPE, and the print macros panic on it.
/// Ended there, a run leaves what a kill leaves: whole files under their names, temporaries
/// the next start removes.
pub fn end_on_closed_pipe() {
    // SAFETY: setting a signal's disposition to its default installs no handler
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
