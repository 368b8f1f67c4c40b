//! The output file of a function object, written in whole rows.

use crate::error::Result;
use crate::io::IoError;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A function object's output file, written in whole rows: rows collect in memory and reach
/// the file at each write time (or every MiB), and a write that fails (a full disk, a size
/// limit) is cut back to the last whole row. A new run writes to `.NAME.tmp` and renames it
/// onto `NAME` at its first write time, so a run that fails before that keeps the previous
/// run's history; a run that ends or is killed later loses at most the rows since its last
/// write time, as its time folders do. A rank of a decomposed run other than the first samples
/// into a file that keeps nothing ([`RecordFile::create_or_discard`]): it takes part in the
/// collective sampling, the first rank writes.
pub(super) struct RecordFile {
    pub(super) path: PathBuf,
    tmp: PathBuf,
    file: Option<fs::File>,
    rows: Vec<u8>,
    written: u64,
    published: bool,
}

impl RecordFile {
    pub(super) fn create(path: &Path) -> Result<Self> {
        let tmp = crate::io::temp_path(path);
        let file = fs::File::create(&tmp).map_err(|e| IoError::os(&tmp, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            file: Some(file),
            rows: Vec::new(),
            written: 0,
            published: false,
        })
    }

    /// `create` when `writes`, else a file that keeps nothing and touches no disk.
    pub(super) fn create_or_discard(path: &Path, writes: bool) -> Result<Self> {
        if writes {
            return Self::create(path);
        }
        Ok(Self {
            path: path.to_path_buf(),
            tmp: PathBuf::new(),
            file: None,
            rows: Vec::new(),
            written: 0,
            published: true,
        })
    }

    /// Moves the collected rows to the file; the first call also publishes it.
    pub(super) fn commit(&mut self) -> std::io::Result<()> {
        let Some(file) = self.file.as_mut() else {
            self.rows.clear();
            return Ok(());
        };
        if !self.rows.is_empty() {
            if let Err(e) = file.write_all(&self.rows) {
                // a partial row would read as a corrupt record: cut back to the last whole one
                let _ = file.set_len(self.written);
                return Err(e);
            }
            self.written += self.rows.len() as u64;
            self.rows.clear();
        }
        if !self.published {
            file.sync_all()?;
            crate::io::rename(&self.tmp, &self.path)?;
            self.published = true;
        }
        Ok(())
    }

    /// Commits once the rows collected pass a MiB (a long interval between write times).
    pub(super) fn commit_if_large(&mut self) -> std::io::Result<()> {
        if self.file.is_none() {
            self.rows.clear();
        } else if self.published && self.rows.len() > 1 << 20 {
            self.commit()?;
        }
        Ok(())
    }
}

impl Write for RecordFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.rows.extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.commit()
    }
}

impl Drop for RecordFile {
    fn drop(&mut self) {
        if !self.published {
            // the run failed before its first write time: the previous history stays
            let _ = fs::remove_file(&self.tmp);
        }
    }
}
