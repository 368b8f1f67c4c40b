//! Reading and writing: OpenFOAM time folders (lagrangian fields), VTK XML series, PLY meshes
//! and particle files from other tools. Every file is written under a temporary name, flushed
//! to the disk (`fsync`) and renamed, and the folder holding the new name is flushed too, so an
//! interrupted run, a full disk or a power loss never leaves a half-written output behind: a
//! reader finds the old file or the new one, whole.

pub mod foam_fields;
pub mod obj;
pub mod particle_files;
pub mod ply;
pub mod series;
pub mod time_folder;
pub mod vtk;

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An I/O failure with the path it concerns.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused a read or write.
    #[error("{path}: {source}")]
    Os {
        /// File or folder concerned.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: io::Error,
    },
    /// A file exists but its content is not what was expected.
    #[error("{path}:{line}: {msg}")]
    Format {
        /// File concerned.
        path: PathBuf,
        /// 1-based line (0 when unknown).
        line: usize,
        /// What was expected and what was found.
        msg: String,
    },
    /// A buffer for reading the file could not be allocated.
    #[error("{path}: {source}")]
    Memory {
        /// File concerned.
        path: PathBuf,
        /// The buffer, its bytes and the particles.
        #[source]
        source: crate::memory::AllocError,
    },
    /// The VTK writer rejected the data.
    #[error("{path}: VTK writer: {msg}")]
    Vtk {
        /// File concerned.
        path: PathBuf,
        /// Writer message.
        msg: String,
    },
}

impl IoError {
    /// Wraps an OS error with its path.
    pub fn os(path: &Path, source: io::Error) -> Self {
        IoError::Os {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// The canonical order of the particles in every output file: ascending id. `order[k]` is the
/// index of the particle listed `k`-th. A decomposed run writes the same order
/// ([`crate::parallel::output`]), so its files are the serial run's byte for byte.
pub fn id_order(ids: &[u32]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..ids.len() as u32).collect();
    order.sort_unstable_by_key(|&i| ids[i as usize]);
    order
}

/// The temporary name used while `path` is being written: `.name.tmp` beside it.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes through a closure into a buffered temporary file, then renames it onto `path`.
pub fn write_atomic_with(
    path: &Path,
    f: impl FnOnce(&mut io::BufWriter<fs::File>) -> io::Result<()>,
) -> Result<(), IoError> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            fs::create_dir_all(dir).map_err(|e| IoError::os(dir, e))?;
        }
    }
    // the process id in the temporary name: two processes writing the same file (sph-surface
    // jobs on overlapping -time ranges) each rename their own whole file, and the last one
    // stays, rather than one renaming the other's half-written file away
    let tmp = {
        let t = temp_path(path);
        let name = t.file_name().map(|n| n.to_string_lossy().into_owned());
        let name = name.unwrap_or_default();
        let stem = name.strip_suffix(".tmp").unwrap_or(&name);
        t.with_file_name(format!("{stem}.{}.tmp", std::process::id()))
    };
    let result = (|| {
        let file = fs::File::create(&tmp)?;
        // held while the file is written, so that a cleaner tells a live writer's temporary
        // from one a dead process left (remove_stale_temporaries); best effort: a file system
        // without locks writes the same
        let _ = file.lock();
        let mut w = io::BufWriter::with_capacity(1 << 20, file);
        f(&mut w)?;
        w.flush()?;
        // the data must be on the disk before the rename makes it visible, else a power loss
        // can leave the new name with no content
        w.get_ref().sync_all()?;
        Ok::<_, io::Error>(())
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(IoError::os(path, e));
    }
    rename(&tmp, path).map_err(|e| IoError::os(path, e))?;
    sync_parent(path)
}

/// Every rename that publishes an output goes through here: it is the commit point of each
/// write, so this is where the crash tests interrupt a run. With the environment variable
/// `SPHWATER_FAULT_KILL_AFTER_RENAME=N` the process aborts (no destructor runs, no buffer is
/// flushed, as under SIGKILL) right after its N-th rename. Unset, the check is one load of a
/// cached value.
pub fn rename(from: &Path, to: &Path) -> io::Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::OnceLock;
    static KILL_AFTER: OnceLock<Option<u64>> = OnceLock::new();
    static COUNT: AtomicU64 = AtomicU64::new(0);
    fs::rename(from, to)?;
    let kill_after = KILL_AFTER.get_or_init(|| {
        std::env::var("SPHWATER_FAULT_KILL_AFTER_RENAME")
            .ok()
            .and_then(|v| v.parse().ok())
    });
    if let Some(n) = *kill_after {
        if COUNT.fetch_add(1, Ordering::SeqCst) + 1 == n {
            eprintln!("fault injection: abort after rename {n} ({})", to.display());
            std::process::abort();
        }
    }
    Ok(())
}

/// Flushes the folder holding `path` to the disk, so that a rename into it survives a power
/// loss (POSIX keeps the name in the folder, not in the file).
pub fn sync_parent(path: &Path) -> Result<(), IoError> {
    match path.parent() {
        Some(dir) => sync_dir(if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        }),
        None => Ok(()),
    }
}

/// Flushes a folder's entries to the disk.
pub fn sync_dir(dir: &Path) -> Result<(), IoError> {
    // opening a folder read-only and calling fsync is how POSIX flushes it; systems that do
    // not allow it (some network file systems) answer EINVAL, which is not a write failure
    match fs::File::open(dir).and_then(|d| d.sync_all()) {
        Err(e) if e.kind() == io::ErrorKind::InvalidInput => Ok(()),
        r => r.map_err(|e| IoError::os(dir, e)),
    }
}

/// Refuses to read `path` unless it is a regular file: a FIFO would block the read, and a
/// device such as `/dev/zero` (through a link) never ends it.
pub fn require_regular_file(path: &Path) -> Result<(), IoError> {
    use std::os::unix::fs::FileTypeExt;
    let meta = fs::metadata(path).map_err(|e| IoError::os(path, e))?;
    let t = meta.file_type();
    let kind = if t.is_file() {
        return Ok(());
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_dir() {
        "a folder"
    } else {
        "not a plain file"
    };
    Err(IoError::Format {
        path: path.to_path_buf(),
        line: 0,
        msg: format!("is {kind}: expected a field file (a regular file)"),
    })
}

/// Removes the temporaries in `dir` that writers of `prefix`'s files left when they died
/// (`.PREFIX….PID.tmp`, written by [`write_atomic_with`]): one whose process is gone (no
/// process `PID` on this machine), last written more than a minute ago and whose lock nobody
/// holds. A live writer, here or on another machine sharing the folder, holds the lock of its
/// temporary while it writes; the minute covers the moment between its creating the file and
/// locking it (and clocks that differ between machines). A file where locks are not supported
/// is left alone. Returns the names removed.
pub fn remove_stale_temporaries(dir: &Path, prefix: &str) -> Vec<String> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    let me = std::process::id();
    let mut removed = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name
            .strip_prefix('.')
            .filter(|n| n.starts_with(prefix))
            .and_then(|n| n.strip_suffix(".tmp"))
            .and_then(|n| n.rsplit_once('.'))
            .and_then(|(_, pid)| pid.parse::<u32>().ok())
        else {
            continue;
        };
        let recent = e
            .metadata()
            .and_then(|m| m.modified())
            .map(|t| t.elapsed().map_or(true, |age| age.as_secs() < 60))
            .unwrap_or(true);
        if pid == me || recent || process_alive(pid) {
            continue;
        }
        let stale = fs::File::open(e.path()).is_ok_and(|f| f.try_lock().is_ok());
        if stale && fs::remove_file(e.path()).is_ok() {
            removed.push(name);
        }
    }
    removed.sort();
    removed
}

/// Whether a process `pid` runs on this machine (`kill(pid, 0)`: no signal is sent).
fn process_alive(pid: u32) -> bool {
    let Ok(pid) = i32::try_from(pid) else {
        return false;
    };
    // SAFETY: signal 0 only checks that the process exists and may be signalled
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}
