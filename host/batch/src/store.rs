//! The output folder: atomic writes, the lock that keeps two batches apart, and the reuse key.
//!
//! Every file is written to a temporary file in its own folder, flushed to disk, renamed over
//! its name and the folder flushed: a reader (or a batch started after a crash) sees the old
//! file or the new one, never half of one. An entry's files are written in the order traces,
//! result, key; the key names the SHA-256 of the other two, so a key that exists and matches
//! vouches for complete files, and an entry killed before its key was written is judged again.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use armbench_core::evaluation::JudgeOptions;
use armbench_results::JUDGE_VERSION;
use crate::submission::sha256_hex;

/// Prefix of the temporary files; leftovers of a killed batch are removed at the next start.
pub const TEMP_PREFIX: &str = ".armbench-tmp-";
/// The lock file in the output folder.
pub const LOCK_FILE: &str = ".armbench-batch.lock";
/// First line of a key file.
pub const KEY_SCHEMA: &str = "armbench-batch-key/v1";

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
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> std::io::Result<()> {
    Ok(()) // folders cannot be opened for syncing there; the rename is still atomic
}

/// Deletes temporary files a killed batch left in `dir`.
pub fn remove_stale_temps(dir: &Path) -> std::io::Result<()> {
    for item in std::fs::read_dir(dir)? {
        let item = item?;
        if item.file_name().as_encoded_bytes().starts_with(TEMP_PREFIX.as_bytes()) {
            remove_if_present(&item.path())?;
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

/// What a result depends on. Anything else (thread count, the folder's location, which other
/// entries there are or were done) does not change a result's bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct InputKey {
    pub options: JudgeOptions,
    /// SHA-256 of `entry.json`'s bytes; `None` when there is none.
    pub manifest: Option<String>,
    /// SHA-256 of each module's bytes, when the manifest named a readable one.
    pub r1: Option<String>,
    pub r2: Option<String>,
}

impl InputKey {
    fn text(&self) -> String {
        let or_dash = |s: &Option<String>| s.clone().unwrap_or_else(|| "-".into());
        format!(
            "{KEY_SCHEMA}\njudge_version {JUDGE_VERSION}\noptions {:?}\nmanifest {}\nr1 {}\nr2 {}\n",
            // Debug spells every field, so a new judging option is part of the key at once.
            self.options,
            or_dash(&self.manifest),
            or_dash(&self.r1),
            or_dash(&self.r2),
        )
    }

    /// The key file's text once the result (and traces) are written.
    pub fn file_text(&self, result: &[u8], traces: Option<&[u8]>) -> String {
        format!(
            "{}result {}\ntraces {}\n",
            self.text(),
            sha256_hex(result),
            traces.map_or_else(|| "-".into(), sha256_hex)
        )
    }
}

/// The files of one entry.
#[derive(Debug, Clone)]
pub struct EntryFiles {
    pub result: PathBuf,
    pub traces: PathBuf,
    pub key: PathBuf,
}

impl EntryFiles {
    pub fn new(out_dir: &Path, id: &str) -> Self {
        EntryFiles {
            result: out_dir.join("results").join(format!("{id}.json")),
            traces: out_dir.join("traces").join(format!("{id}.json")),
            key: out_dir.join("results").join(format!("{id}.key")),
        }
    }

    /// The stored result's bytes and whether it has traces, when its key file matches `key`
    /// and the files it vouches for are still the ones written.
    pub fn reusable(&self, key: &InputKey) -> Option<(Vec<u8>, bool)> {
        let text = std::fs::read_to_string(&self.key).ok()?;
        let rest = text.strip_prefix(&key.text())?;
        let mut lines = rest.lines();
        let result_sha = lines.next()?.strip_prefix("result ")?;
        let traces_sha = lines.next()?.strip_prefix("traces ")?;
        if lines.next().is_some() {
            return None;
        }
        let result = std::fs::read(&self.result).ok()?;
        if sha256_hex(&result) != result_sha {
            return None;
        }
        let has_traces = traces_sha != "-";
        if has_traces && sha256_hex(&std::fs::read(&self.traces).ok()?) != traces_sha {
            return None;
        }
        Some((result, has_traces))
    }
}
