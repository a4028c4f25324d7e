//! Reading inputs within a size cap, and writing outputs atomically.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Reads at most `cap` bytes of a regular file (following links): a FIFO, a device, a directory
/// or a larger file is an error.
///
/// # Errors
/// The message says why, without the path.
pub fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > cap {
        return Err(format!("larger than {cap} bytes ({} bytes)", meta.len()));
    }
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    file.take(cap + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > cap {
        return Err(format!("larger than {cap} bytes"));
    }
    Ok(bytes)
}

/// Set by [`stop_writes`].
static STOPPED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// From now on every write of this crate ([`write_atomic`], [`create_dir_all`]) fails: a
/// program that removes its partial outputs when it is interrupted (`mpc` on SIGTERM) calls it
/// first, so that nothing is written again behind its clean-up.
pub fn stop_writes() {
    STOPPED.store(true, std::sync::atomic::Ordering::SeqCst);
}

fn stopped() -> std::io::Result<()> {
    if STOPPED.load(std::sync::atomic::Ordering::SeqCst) {
        Err(std::io::Error::new(std::io::ErrorKind::Interrupted, "writes stopped: the program is ending"))
    } else {
        Ok(())
    }
}

/// `std::fs::create_dir_all`, unless writes are stopped ([`stop_writes`]).
///
/// # Errors
/// As `std::fs::create_dir_all`, or when writes are stopped.
pub fn create_dir_all(dir: &Path) -> std::io::Result<()> {
    stopped()?;
    std::fs::create_dir_all(dir)
}

/// Writes `bytes` to `path` atomically: into a new temporary file in the same directory
/// (`.<name>.<pid>.<n>.tmp`), synced, then renamed over `path`, so that a reader sees the old
/// file or the new one, never a part. On an error the temporary file is removed and the old
/// file is intact. A link at `path` is followed; the new file keeps the old one's permissions.
/// (The same as `mpc_codegen::write_atomic`, which this crate does not link.)
///
/// # Errors
/// Any I/O error of creating, writing, syncing or renaming the temporary file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNT: AtomicU64 = AtomicU64::new(0);
    stopped()?;
    if path.as_os_str().is_empty() {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "empty path"));
    }
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path)?,
        _ => path.to_path_buf(),
    };
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let old = std::fs::metadata(&path).ok();
    if old.as_ref().is_some_and(std::fs::Metadata::is_dir) {
        return Err(std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"));
    }
    // Never rename over a device, a FIFO or a socket (`-o /dev/null` as root would replace it).
    if old.as_ref().is_some_and(|m| !m.is_file()) {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"));
    }
    let n = COUNT.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{}.{}.{n}.tmp", name.to_string_lossy(), std::process::id()));
    let mut file = std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
    let written = file
        .write_all(bytes)
        .and_then(|()| file.sync_all())
        .and_then(|()| match &old {
            Some(m) => file.set_permissions(m.permissions()),
            None => Ok(()),
        })
        .and_then(|()| {
            drop(file);
            std::fs::rename(&tmp, &path)
        });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}
