//! The output folder: atomic writes, and the lock that keeps two batches apart.
//!
//! Every file is written to a temporary file in its own folder, flushed to disk, renamed over
//! its name and the folder flushed: a reader (or a batch started after a crash) sees the old
//! file or the new one, never half of one. An entry's old result is removed first and its new
//! one written last, after the traces: a result that exists is complete, and its traces record
//! the same inputs, so an entry killed half-way is simply judged again.
//!
//! The output folder may hold the organisers' own files (a key, a secret, notes): a batch or a
//! merge removes or replaces only files it wrote itself. Its temporary files are known by their
//! name ([`TEMP_PREFIX`]); its documents (results, traces, leaderboard, `shard.json`) by their
//! `schema` field, which is always `armbench-…` ([`is_own_document`]); the key files of
//! earlier versions by their name in `results/` (`<id>.key`) and their first line. A file of
//! another kind where a document goes is left alone and the write refused.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};


/// Prefix of the temporary files; leftovers of a killed batch are removed at the next start.
pub const TEMP_PREFIX: &str = ".armbench-tmp-";
/// The lock file in the output folder.
pub const LOCK_FILE: &str = ".armbench-batch.lock";
/// What earlier versions kept beside each result (`results/<id>.key`); removed when found.
const LEGACY_KEY_EXTENSION: &str = "key";
/// The first line of those key files.
const LEGACY_KEY_MARK: &[u8] = b"armbench-batch-key/";
/// How the `schema` of every document this judge writes starts.
const DOCUMENT_MARK: &str = "armbench-";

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

/// The first `limit` bytes of a regular file (never through a symbolic link); `None` when
/// there is nothing there or it is not a regular file.
fn first_bytes(path: &Path, limit: usize) -> std::io::Result<Option<Vec<u8>>> {
    use std::io::Read;
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
        Ok(m) if !m.file_type().is_file() => return Ok(None),
        Ok(_) => {}
    }
    let mut bytes = Vec::with_capacity(limit);
    File::open(path)?.take(limit as u64).read_to_end(&mut bytes)?;
    Ok(Some(bytes))
}

/// Whether `path` is a document this judge wrote: a regular file holding a JSON object whose
/// `schema` is an armbench one (`armbench-result/v6`, …), whatever the order of its fields.
pub fn is_own_document(path: &Path) -> std::io::Result<bool> {
    #[derive(serde::Deserialize)]
    struct Schema {
        schema: String,
    }
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(e),
        Ok(m) if !m.file_type().is_file() => return Ok(false),
        Ok(_) => {}
    }
    // Not JSON fails at its first bytes; the signals of a traces file are skipped, not kept.
    let reader = std::io::BufReader::new(File::open(path)?);
    Ok(serde_json::from_reader::<_, Schema>(reader).is_ok_and(|s| s.schema.starts_with(DOCUMENT_MARK)))
}

/// Refuses to go on when `path` holds something that is not one of this judge's documents.
pub fn check_own_or_absent(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
        Ok(_) if is_own_document(path)? => Ok(()),
        Ok(_) => Err(std::io::Error::other(
            "not a file armbench wrote (not a JSON document with an armbench schema), so it was left alone: move it away or give another output folder",
        )),
    }
}

/// Removes `path` if it is one of this judge's documents; nothing there is fine; anything else
/// is left alone and refused.
pub fn remove_own_document(path: &Path) -> std::io::Result<()> {
    check_own_or_absent(path)?;
    remove_if_present(path)
}

/// Deletes what a killed batch or merge left in the output folder `out`: its temporary files
/// in `out`, `out/results` and `out/traces`, and the key files earlier versions kept beside
/// each result (their results no longer parse as the current schema, so they are judged
/// again). Nothing else, whatever its name.
pub fn remove_leftovers(out: &Path) -> std::io::Result<()> {
    let results = out.join("results");
    for dir in [results.clone(), out.join("traces"), out.to_path_buf()] {
        for item in std::fs::read_dir(&dir)? {
            let item = item?;
            let name = item.file_name();
            let path = item.path();
            let temp = name.as_encoded_bytes().starts_with(TEMP_PREFIX.as_bytes());
            let legacy_key = dir == results
                && path.extension().is_some_and(|e| e == LEGACY_KEY_EXTENSION)
                && path.file_stem().and_then(|s| s.to_str()).is_some_and(armbench_results::entry_id::is_valid_entry_id)
                && first_bytes(&path, LEGACY_KEY_MARK.len())?.is_some_and(|b| b == LEGACY_KEY_MARK);
            if temp || legacy_key {
                remove_if_present(&path)?;
            }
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
