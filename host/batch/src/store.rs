//! The output folder: atomic writes, and the lock that keeps two batches apart.
//!
//! Every file is written to a temporary file in its own folder, flushed to disk, renamed over
//! its name and the folder flushed: a reader (or a batch started after a crash) sees the old
//! file or the new one, never half of one. An entry's old result is removed first and its new
//! one written last, after the traces: a result that exists is complete, and its traces record
//! the same inputs, so an entry killed half-way is simply judged again.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};


/// Prefix of the temporary files; leftovers of a killed batch are removed at the next start.
pub const TEMP_PREFIX: &str = ".armbench-tmp-";
/// The lock file in the output folder.
pub const LOCK_FILE: &str = ".armbench-batch.lock";
/// What earlier versions kept beside each result (`results/<id>.key`); removed when found.
const LEGACY_KEY_EXTENSION: &str = "key";

/// Writes `bytes` to `path` atomically and durably (see the module docs).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX);
    // Readable by all, as a file written the ordinary way would be (tempfile's default is
    // owner-only, which a web server running as another user could not serve).
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o644));
    let mut tmp = builder.tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    sync_dir(dir)
}

/// Removes a file if it is there, durably.
pub fn remove_if_present(path: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => sync_dir(path.parent().unwrap_or(Path::new("."))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

#[cfg(unix)]
pub(crate) fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

#[cfg(not(unix))]
pub(crate) fn sync_dir(_dir: &Path) -> std::io::Result<()> {
    Ok(()) // folders cannot be opened for syncing there; the rename is still atomic
}

/// Deletes temporary files a killed batch left in `dir`, and the key files of earlier
/// versions (their results no longer parse as the current schema, so they are judged again).
pub fn remove_stale_temps(dir: &Path) -> std::io::Result<()> {
    for item in std::fs::read_dir(dir)? {
        let item = item?;
        let path = item.path();
        let temp = item.file_name().as_encoded_bytes().starts_with(TEMP_PREFIX.as_bytes());
        let legacy_key = path.extension().is_some_and(|e| e == LEGACY_KEY_EXTENSION) && path.is_file();
        if temp || legacy_key {
            remove_if_present(&path)?;
        }
    }
    Ok(())
}

/// Held for the whole batch: a second batch on the same output folder is refused instead of
/// racing the first. The operating system drops the lock when the process ends, however.
pub struct OutputLock {
    _file: File,
}

impl OutputLock {
    /// `Ok(None)` when another process holds it.
    pub fn acquire(out_dir: &Path) -> std::io::Result<Option<OutputLock>> {
        let file = File::options().create(true).truncate(false).write(true).open(out_dir.join(LOCK_FILE))?;
        match file.try_lock() {
            Ok(()) => Ok(Some(OutputLock { _file: file })),
            Err(std::fs::TryLockError::WouldBlock) => Ok(None),
            Err(std::fs::TryLockError::Error(e)) => Err(e),
        }
    }
}

/// The files of one entry.
#[derive(Debug, Clone)]
pub struct EntryFiles {
    pub result: PathBuf,
    pub traces: PathBuf,
}

impl EntryFiles {
    pub fn new(out_dir: &Path, id: &str) -> Self {
        EntryFiles {
            result: out_dir.join("results").join(format!("{id}.json")),
            traces: out_dir.join("traces").join(format!("{id}.json")),
        }
    }
}
