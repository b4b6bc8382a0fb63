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
    sha256_hex(name.as_encoded_bytes())[..SUFFIX_STEP].to_string()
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
/// [`check_inside`] refuses when they lead out), with unique ids (see [`unique_ids`]).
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
    let names: Vec<&OsStr> = folders.iter().map(|(name, _)| name.as_os_str()).collect();
    let ids = unique_ids(&names);
    Ok(folders
        .iter()
        .zip(ids)
        .map(|((name, path), id)| EntryFolder { id, folder_name: name.to_string_lossy().into_owned(), path: path.clone() })
        .collect())
}

/// Hex digits of a name's SHA-256 a colliding id takes per level: 8, then 16, … up to all 64.
const SUFFIX_STEP: usize = 8;
const MAX_LEVEL: usize = 64 / SUFFIX_STEP;

/// The ids of folders `names` (distinct names): each its [`entry_id`], except where ids are
/// equal ignoring case (distinct folders on a case-sensitive file system, one file name on
/// others: `x` and `X`, or a sanitised name and a folder named like it). Every id of such a
/// group gets `-` and the first 8 hex digits of its own name's SHA-256, and the group is looked
/// at again with every id: one that still collides (`x` became `x-2d711642`, and a folder has
/// that name) gets 16 digits instead of 8, and so on up to the whole hash. An id depends on its
/// name and on the names it collides with, never on other entries; distinct names always end
/// distinct (two ids of a full hash are equal only for equal names).
pub fn unique_ids(names: &[&OsStr]) -> Vec<String> {
    let bases: Vec<String> = names.iter().map(|n| entry_id(n)).collect();
    let hashes: Vec<String> = names.iter().map(|n| sha256_hex(n.as_encoded_bytes())).collect();
    let mut levels = vec![0usize; names.len()];
    let id = |i: usize, level: usize| match level {
        0 => bases[i].clone(),
        l => format!("{}-{}", bases[i], &hashes[i][..l * SUFFIX_STEP]),
    };
    loop {
        let ids: Vec<String> = (0..names.len()).map(|i| id(i, levels[i])).collect();
        let mut groups: HashMap<String, Vec<usize>> = HashMap::new();
        for (i, id) in ids.iter().enumerate() {
            groups.entry(id.to_ascii_lowercase()).or_default().push(i);
        }
        let mut raised = false;
        for members in groups.values().filter(|m| m.len() > 1) {
            // Two members at the whole hash are one name; someone below it can always move.
            for &i in members {
                if levels[i] < MAX_LEVEL {
                    levels[i] += 1;
                    raised = true;
                }
            }
        }
        if !raised {
            debug_assert!(ids.iter().all(|id| is_valid_entry_id(id)), "{ids:?}");
            return ids;
        }
    }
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

    fn ids(names: &[&str]) -> Vec<String> {
        unique_ids(&names.iter().map(OsStr::new).collect::<Vec<_>>())
    }

    #[test]
    fn names_equal_but_for_case_get_their_hash_suffix_and_the_rest_keep_their_names() {
        // printf x | sha256sum: 2d711642…; printf X | sha256sum: 4b68ab38…
        assert_eq!(ids(&["X", "other", "x"]), ["X-4b68ab38", "other", "x-2d711642"]);
    }

    /// `x` and `X` collide; `x`'s suffixed id is the name of a third folder: all three get
    /// distinct ids, the same whatever order they come in, and a fourth folder changes none.
    #[test]
    fn a_suffixed_id_that_is_another_folder_s_name_takes_a_longer_suffix() {
        let three = ids(&["X", "x", "x-2d711642"]);
        assert_eq!(three, ["X-4b68ab38", "x-2d711642b726b044", "x-2d711642-b88fcf70"], "{three:?}");
        let mut lower: Vec<String> = three.iter().map(|i| i.to_ascii_lowercase()).collect();
        lower.dedup();
        assert_eq!(lower.len(), 3);
        assert_eq!(ids(&["x-2d711642", "x", "X"]), [three[2].clone(), three[1].clone(), three[0].clone()]);
        assert_eq!(ids(&["X", "x", "x-2d711642", "y"])[..3], three[..]);
        for id in &three {
            assert!(is_valid_entry_id(id), "{id}");
        }
    }

    /// However the folders are named after each other's suffixes, the ids end distinct.
    #[test]
    fn chains_of_colliding_names_end_distinct() {
        let h = |s: &str| sha256_hex(s.as_bytes());
        let x16 = format!("x-{}", &h("x")[..16]);
        let x64 = format!("x-{}", h("x"));
        let names = ["x", "X", "x-2d711642", x16.as_str(), x64.as_str()];
        let got = ids(&names);
        let mut lower: Vec<String> = got.iter().map(|i| i.to_ascii_lowercase()).collect();
        lower.sort();
        lower.dedup();
        assert_eq!(lower.len(), names.len(), "{got:?}");
        assert!(got.iter().all(|id| is_valid_entry_id(id)), "{got:?}");
    }
}
