//! Finding a batch's entries: every sub-folder of the entries folder, in a fixed order, each
//! with an id that is safe as a file name and unique.

use std::collections::HashMap;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use crate::submission::sha256_hex;

/// Longest id made from a folder name, before a disambiguating suffix.
pub const MAX_ID_BASE_CHARS: usize = 120;

/// One entry folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EntryFolder {
    /// Unique in the batch (also ignoring case), letters, digits, `.`, `_`, `-`, not starting
    /// with `.`: names `results/<id>.json` and `traces/<id>.json`.
    pub id: String,
    /// The folder's name as it is (lossily UTF-8), for messages.
    pub folder_name: String,
    pub path: PathBuf,
}

use armbench_results::entry_id::{is_entry_id_char as allowed, is_valid_entry_id};

fn name_hash(name: &OsStr) -> String {
    sha256_hex(name.as_encoded_bytes())[..8].to_string()
}

/// The id of a folder name alone: the name itself when it is already a plain file name (the
/// usual case), otherwise its disallowed characters replaced by `_`, cut to
/// `MAX_ID_BASE_CHARS` (120), plus `-` and 8 hex digits of the name's SHA-256 so that two names
/// that sanitise alike still differ. It does not depend on the other entries.
pub fn entry_id(name: &OsStr) -> String {
    let raw = name.to_string_lossy();
    let mut id: String = raw.chars().map(|c| if allowed(c) { c } else { '_' }).collect();
    if id.starts_with('.') {
        id.replace_range(..1, "_");
    }
    id.truncate(MAX_ID_BASE_CHARS); // ASCII only by now
    if id != raw.as_ref() || id.is_empty() {
        id = format!("{id}-{}", name_hash(name));
    }
    debug_assert!(is_valid_entry_id(&id), "{id:?} breaks the entry-id rule the site reads ids with");
    id
}

/// Why an entry folder is not read: it is a symbolic link out of the entries folder. One
/// line, naming the folder (as the entries folder lists it), never what it points to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FolderProblem {
    #[error(
        "{folder}: the entry folder is a symbolic link that leads out of the entries folder (nothing in it was read)"
    )]
    LinkEscapes { folder: String },
    #[error("{folder}: cannot resolve the entry folder: {message}")]
    Unresolvable { folder: String, message: String },
}

/// Whether `folder` stays inside `entries_dir` (canonical): an entry folder that is a symbolic
/// link must lead to a folder strictly inside it, the rule `entry.json` and the modules follow
/// inside an entry folder. Reads nothing in the folder.
pub fn check_inside(entries_dir: &Path, folder: &EntryFolder) -> Result<(), FolderProblem> {
    let name = || crate::manifest::fragment(&folder.folder_name);
    let target = folder
        .path
        .canonicalize()
        .map_err(|e| FolderProblem::Unresolvable { folder: name(), message: e.to_string() })?;
    if target != entries_dir && target.starts_with(entries_dir) {
        Ok(())
    } else {
        Err(FolderProblem::LinkEscapes { folder: name() })
    }
}

/// Every sub-folder of `entries_dir` except hidden ones (`.git`, …) and `skip` (the output
/// folder, if it is inside), sorted by name, symbolic links to folders included (entries that
/// [`check_inside`] refuses when they lead out), with unique ids: names that differ only in case
/// (distinct folders on a case-sensitive file system, one file on others) get the hash suffix.
pub fn list_entries(entries_dir: &Path, skip: Option<&Path>) -> std::io::Result<Vec<EntryFolder>> {
    let mut folders = Vec::new();
    for item in std::fs::read_dir(entries_dir)? {
        let item = item?;
        let name = item.file_name();
        if name.as_encoded_bytes().starts_with(b".") {
            continue;
        }
        let path = item.path();
        if !path.is_dir() {
            continue; // a README or the like
        }
        if let Some(skip) = skip
            && path.canonicalize().is_ok_and(|p| p == skip)
        {
            continue;
        }
        folders.push((name, path));
    }
    folders.sort();
    let mut out: Vec<EntryFolder> = folders
        .iter()
        .map(|(name, path)| EntryFolder {
            id: entry_id(name),
            folder_name: name.to_string_lossy().into_owned(),
            path: path.clone(),
        })
        .collect();
    let mut count: HashMap<String, usize> = HashMap::new();
    for e in &out {
        *count.entry(e.id.to_ascii_lowercase()).or_default() += 1;
    }
    for (e, (name, _)) in out.iter_mut().zip(&folders) {
        if count[&e.id.to_ascii_lowercase()] > 1 {
            e.id = format!("{}-{}", e.id, name_hash(name));
        }
    }
    let mut seen = std::collections::HashSet::new();
    for e in &out {
        if !seen.insert(e.id.to_ascii_lowercase()) {
            return Err(std::io::Error::other(format!(
                "two entry folders map to the id {:?}; rename one of them",
                e.id
            )));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_names_are_their_own_ids() {
        for name in ["pid", "team-x_v2.1", "A9"] {
            assert_eq!(entry_id(OsStr::new(name)), name);
        }
    }

    #[test]
    fn other_names_are_sanitised_and_told_apart() {
        let a = entry_id(OsStr::new("team x/ü"));
        let b = entry_id(OsStr::new("team x/ä"));
        assert!(a.starts_with("team_x__-") && b.starts_with("team_x__-"), "{a} {b}");
        assert_ne!(a, b);
        assert!(entry_id(OsStr::new(".hidden")).starts_with("_hidden-"));
        let long = "x".repeat(300);
        assert_eq!(entry_id(OsStr::new(&long)).len(), MAX_ID_BASE_CHARS + 9);
        for id in [a, b] {
            assert!(is_valid_entry_id(&id), "{id}");
        }
    }
}
