//! Atomic file replacement with the standard library only: [`write_atomic`] writes a temporary
//! file next to the target, `fsync`s it and renames it over the target. Every writer of
//! [`crate::io`] goes through it.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::error::{HarmsegError, Result};

/// Writes a file atomically: `write` fills a new temporary file in the same directory as `path`
/// (unique name `.<file name>.<pid>.<counter>.<nanos>.tmp`, created exclusively, buffered),
/// which is then flushed, `fsync`ed and renamed over `path` (the directory is `fsync`ed too, on
/// Unix). Readers see either the old file or the complete new one. When `write` returns an error
/// (or panics), or any step fails, the temporary file is removed and `path` is left untouched.
///
/// # Errors
/// [`HarmsegError::Io`] naming `path`, with the error of `write` or of the failing step.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<()> {
    let io_err = |e: io::Error| HarmsegError::io(path, e);
    let Some(file_name) = path.file_name() else {
        return Err(io_err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the path names no file",
        )));
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let (tmp_path, file) = create_temp_file(&dir, &file_name.to_string_lossy()).map_err(io_err)?;
    // Removes the temporary file on every early return (and on a panic in `write`).
    let mut guard = TempGuard {
        path: Some(tmp_path),
    };
    let result = (|| -> io::Result<()> {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        if let Some(tmp) = guard.path.as_deref() {
            fs::rename(tmp, path)?;
        }
        Ok(())
    })();
    result.map_err(io_err)?;
    guard.path = None; // renamed: nothing to clean up
    sync_dir(&dir);
    Ok(())
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Creates a new, unique temporary file in `dir` (exclusive create, retried on a name clash).
fn create_temp_file(dir: &Path, file_name: &str) -> io::Result<(PathBuf, File)> {
    let pid = std::process::id();
    let mut last_err = None;
    for _ in 0..64 {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let nanos = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let tmp = dir.join(format!(".{file_name}.{pid}.{n}.{nanos:09}.tmp"));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_err = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last_err.unwrap_or_else(|| {
        io::Error::new(
            io::ErrorKind::AlreadyExists,
            "no unique temporary file name found",
        )
    }))
}

/// Removes the temporary file it holds when dropped.
struct TempGuard {
    path: Option<PathBuf>,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.path.take() {
            let _ = fs::remove_file(p);
        }
    }
}

/// Makes a rename durable (best effort: errors are ignored).
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    {
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
    }
}
