//! `entry.json`, an entry's manifest: read, parsed and checked, with one clear line per problem
//! that names the file. Everything in an entry folder is the contestant's: sizes are capped,
//! the manifest and the module paths must stay inside the folder (also through symbolic links:
//! a link out is refused, never read), the texts that end up on the leaderboard page have no
//! control, format or other hidden characters ([`armbench_results::sanitise::hidden`]), and the
//! link is http(s) only. Whatever of the entry a message quotes is
//! [sanitised](armbench_results::sanitise::one_line).

use std::path::{Component, Path, PathBuf};

use crate::submission::{ControllerSource, ReadProblem, read_capped};
use armbench_results::{EntryManifest, SubmittedAt};
use armbench_results::sanitise::{self, Hidden, MAX_FRAGMENT_CHARS};

/// Entry text (a parser's message quoting the manifest, a folder's name) as a message quotes it.
pub(crate) fn fragment(text: &str) -> String {
    sanitise::one_line(text, MAX_FRAGMENT_CHARS)
}

/// The manifest's file name inside an entry folder.
pub const MANIFEST_FILE: &str = "entry.json";
/// Largest accepted manifest file.
pub const MAX_MANIFEST_BYTES: u64 = 64 * 1024;
/// Longest name or team, in characters (what every document and line shows whole).
pub const MAX_TEXT_CHARS: usize = sanitise::MAX_NAME_CHARS;
/// Longest `source_url`, in characters.
pub const MAX_URL_CHARS: usize = sanitise::MAX_URL_CHARS;
/// Most combining marks on one base character of a name or team. Scripts that stack marks
/// need up to three (a Hebrew letter with its dagesh, shin dot and vowel point); more is a
/// flood that paints over its neighbours (“Zalgo” text).
pub const MAX_COMBINING_MARKS: usize = 4;

/// A manifest that cannot be used: `<folder>/entry.json: <problem>`, one line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {problem}")]
pub struct ManifestError {
    /// `<folder name>/entry.json`: relative, so results never carry the judge's own paths.
    pub file: String,
    pub problem: ManifestProblem,
}

/// What is wrong with a manifest.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ManifestProblem {
    #[error("missing file (every entry folder needs an entry.json manifest)")]
    Missing,
    /// The manifest is a symbolic link to a file outside its entry folder (which is not read).
    #[error("is a symbolic link that leads out of the entry folder (the file it points to was not read)")]
    ManifestLinkEscapes,
    /// The manifest has more than one hard link: it may be a file outside the entry folder.
    #[error("has {links} hard links (a file with more than one may be a file outside the entry folder, and is not read; give it as a file of its own, e.g. a copy)")]
    ManifestHardLinked { links: u64 },
    #[error("cannot read: {0}")]
    Unreadable(String),
    #[error("the manifest is {size} bytes, over the limit of {limit} bytes")]
    TooLarge { size: u64, limit: u64 },
    /// Not even JSON (serde_json's syntax message, with line and column).
    #[error("not JSON: {0}")]
    NotJson(String),
    /// JSON, but not the manifest's shape: a missing or unknown field, a wrong type.
    #[error("not a valid manifest: {0}")]
    Invalid(String),
    #[error("\"{field}\" is empty")]
    Empty { field: &'static str },
    #[error("\"{field}\" is {chars} characters long, over the limit of {limit}")]
    TooLong { field: &'static str, chars: usize, limit: usize },
    /// A character that could break a line, drive a terminal or make the text look like
    /// another entry's. (A name that differs from another only by such characters cannot get
    /// this far; names whose visible letters look alike are marked on the site.)
    #[error("\"{field}\" contains {} (U+{:04X}){}", .kind.noun(), *.character as u32, .kind.why())]
    HiddenCharacter { field: &'static str, character: char, kind: Hidden },
    /// More combining marks on one character than any script needs: they spill over the
    /// characters around it, on the ranking as anywhere.
    #[error("\"{field}\" stacks {count} combining marks on character {at} (at most {limit}): they would paint over the text around them")]
    CombiningMarks { field: &'static str, at: usize, count: usize, limit: usize },
    #[error("\"source_url\" {url:?} is not an https:// or http:// address")]
    BadUrl { url: String },
    #[error("\"submitted_at\" {value:?} is not an RFC 3339 time in UTC: {why}")]
    BadSubmittedAt { value: String, why: String },
    #[error("\"{field}\" {path:?} escapes the entry folder (give a relative path inside it, without ..)")]
    PathEscapes { field: &'static str, path: String },
    #[error("\"{field}\" {path:?} leads out of the entry folder through a symbolic link")]
    LinkEscapes { field: &'static str, path: String },
    #[error("\"{field}\": module file {path:?} is missing")]
    ModuleMissing { field: &'static str, path: String },
    #[error("\"{field}\": module file {path:?} has {links} hard links (a file with more than one may be a file outside the entry folder, and is not read; give it as a file of its own, e.g. a copy)")]
    HardLinked { field: &'static str, path: String, links: u64 },
    #[error("\"{field}\": {path:?} is not a file")]
    NotAFile { field: &'static str, path: String },
    #[error("\"{field}\": cannot read {path:?}: {message}")]
    ModuleUnreadable { field: &'static str, path: String, message: String },
}

/// A checked manifest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Manifest {
    pub doc: EntryManifest,
    /// `doc.submitted_at` read.
    pub submitted_at: Option<SubmittedAt>,
    /// The module as written in the manifest (what results show), and where it is: inside the
    /// entry folder.
    pub r1: ControllerSource,
    /// R1's again when the manifest leaves `r2` out.
    pub r2: ControllerSource,
}

/// `<folder name>/entry.json`, the name errors give the manifest of `entry_dir`.
pub fn manifest_label(entry_dir: &Path) -> String {
    let folder = entry_dir
        .file_name()
        .map_or_else(|| entry_dir.display().to_string(), |n| n.to_string_lossy().into_owned());
    format!("{}/{MANIFEST_FILE}", fragment(&folder))
}

/// Reads and checks `entry_dir/entry.json`, module files included.
pub fn load_manifest(entry_dir: &Path) -> Result<Manifest, ManifestError> {
    let bytes = read_manifest_bytes(entry_dir)?;
    check_manifest(entry_dir, &bytes)
}

/// The manifest's bytes (at most [`MAX_MANIFEST_BYTES`]). A manifest that is a symbolic link
/// is read only when it leads to a file inside its entry folder.
pub fn read_manifest_bytes(entry_dir: &Path) -> Result<Vec<u8>, ManifestError> {
    let fail = |problem| ManifestError { file: manifest_label(entry_dir), problem };
    let path = manifest_inside(entry_dir).map_err(fail)?;
    match std::fs::metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(fail(ManifestProblem::Missing)),
        Err(e) => return Err(fail(ManifestProblem::Unreadable(e.to_string()))),
        Ok(m) if !m.is_file() => return Err(fail(ManifestProblem::Unreadable("not a file".into()))),
        Ok(m) if hard_links(&m) > 1 => return Err(fail(ManifestProblem::ManifestHardLinked { links: hard_links(&m) })),
        Ok(_) => {}
    }
    read_capped(&path, MAX_MANIFEST_BYTES as usize).map_err(|e| {
        fail(match e {
            ReadProblem::TooLarge { size, limit } => ManifestProblem::TooLarge { size, limit },
            ReadProblem::Unreadable(message) => ManifestProblem::Unreadable(message),
            // The capped reader reads bytes; only a module's reading builds a document.
            ReadProblem::ControllerDocument(e) => ManifestProblem::Unreadable(e.to_string()),
        })
    })
}

/// Where `entry_dir/entry.json` is: the file itself, or the target of a symbolic link that
/// stays inside the entry folder (the rule for modules too).
fn manifest_inside(entry_dir: &Path) -> Result<PathBuf, ManifestProblem> {
    let path = entry_dir.join(MANIFEST_FILE);
    let unreadable = |e: std::io::Error| ManifestProblem::Unreadable(e.to_string());
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(ManifestProblem::Missing),
        Err(e) => Err(unreadable(e)),
        Ok(m) if !m.file_type().is_symlink() => Ok(path),
        Ok(_) => {
            let folder = entry_dir.canonicalize().map_err(unreadable)?;
            let target = match path.canonicalize() {
                Ok(target) => target,
                // A link to nothing: saying so reveals nothing outside.
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(ManifestProblem::Missing),
                Err(e) => return Err(unreadable(e)),
            };
            if target.starts_with(&folder) { Ok(target) } else { Err(ManifestProblem::ManifestLinkEscapes) }
        }
    }
}

/// Parses and checks manifest bytes; module paths are resolved against `entry_dir`.
pub fn check_manifest(entry_dir: &Path, bytes: &[u8]) -> Result<Manifest, ManifestError> {
    let fail = |problem| ManifestError { file: manifest_label(entry_dir), problem };
    // serde would take a struct from an array too ("name", "team", … by position): no.
    match serde_json::from_slice::<serde_json::Value>(bytes) {
        Ok(serde_json::Value::Object(_)) => {}
        Ok(other) => {
            let kind = match other {
                serde_json::Value::Array(_) => "an array",
                serde_json::Value::String(_) => "a string",
                serde_json::Value::Number(_) => "a number",
                serde_json::Value::Bool(_) => "a boolean",
                _ => "null",
            };
            return Err(fail(ManifestProblem::Invalid(format!("expected a JSON object, found {kind}"))));
        }
        Err(e) => return Err(fail(ManifestProblem::NotJson(fragment(&e.to_string())))),
    }
    let mut doc: EntryManifest = serde_json::from_slice(bytes).map_err(|e| {
        // The message may quote the manifest (an unknown field's name).
        let message = fragment(&e.to_string());
        fail(match e.classify() {
            serde_json::error::Category::Data => ManifestProblem::Invalid(message),
            _ => ManifestProblem::NotJson(message),
        })
    })?;
    // One name, however it was spelled: composed (NFC) before anything is checked or stored.
    doc.name = nfc(&doc.name);
    doc.team = doc.team.as_deref().map(nfc);
    check_text("name", Some(&doc.name), MAX_TEXT_CHARS).map_err(fail)?;
    check_text("team", doc.team.as_deref(), MAX_TEXT_CHARS).map_err(fail)?;
    check_marks("name", &doc.name).map_err(fail)?;
    if let Some(team) = &doc.team {
        check_marks("team", team).map_err(fail)?;
    }
    check_text("source_url", doc.source_url.as_deref(), MAX_URL_CHARS).map_err(fail)?;
    if let Some(url) = &doc.source_url {
        let lower = url.to_ascii_lowercase();
        let rest = lower.strip_prefix("https://").or_else(|| lower.strip_prefix("http://"));
        if rest.is_none_or(|r| r.is_empty() || r.contains(char::is_whitespace)) {
            return Err(fail(ManifestProblem::BadUrl { url: fragment(url) }));
        }
    }
    let submitted_at = match &doc.submitted_at {
        None => None,
        Some(text) => Some(text.parse::<SubmittedAt>().map_err(|e| {
            fail(ManifestProblem::BadSubmittedAt { value: fragment(text), why: e.to_string() })
        })?),
    };
    let r1 = module_path(entry_dir, "r1", &doc.r1).map_err(fail)?;
    let r2 = match &doc.r2 {
        Some(given) => module_path(entry_dir, "r2", given).map_err(fail)?,
        None => r1.clone(),
    };
    Ok(Manifest { doc, submitted_at, r1, r2 })
}

/// How many names the file has. A symbolic link shows where it leads and is checked to stay
/// inside the entry folder; a hard link shows nothing: the file's other name may be anywhere on
/// the same file system (an organiser's key, another entry's module), so a manifest or module
/// with more than one link is refused unread.
#[cfg(unix)]
fn hard_links(metadata: &std::fs::Metadata) -> u64 {
    std::os::unix::fs::MetadataExt::nlink(metadata)
}

#[cfg(not(unix))]
fn hard_links(_metadata: &std::fs::Metadata) -> u64 {
    1 // not told by the standard library there
}

/// `text` in Unicode Normalization Form C: `e` + U+0301 and `é` are one spelling, so two
/// entries cannot differ by it and a stored name compares equal to what people type.
pub fn nfc(text: &str) -> String {
    use unicode_normalization::UnicodeNormalization;
    text.nfc().collect()
}

/// At most [`MAX_COMBINING_MARKS`] combining marks on any one character of `text` (after NFC,
/// which has composed every mark a precomposed character stands for).
fn check_marks(field: &'static str, text: &str) -> Result<(), ManifestProblem> {
    use unicode_normalization::char::is_combining_mark;
    let (mut run, mut base) = (0, 0);
    for (i, c) in text.chars().enumerate() {
        if is_combining_mark(c) {
            run += 1;
            if run > MAX_COMBINING_MARKS {
                let count = text.chars().skip(i + 1 - run).take_while(|&c| is_combining_mark(c)).count();
                return Err(ManifestProblem::CombiningMarks { field, at: base + 1, count, limit: MAX_COMBINING_MARKS });
            }
        } else {
            (run, base) = (0, i);
        }
    }
    Ok(())
}

pub(crate) fn check_text(field: &'static str, value: Option<&str>, limit: usize) -> Result<(), ManifestProblem> {
    let Some(value) = value else { return Ok(()) };
    if value.trim().is_empty() {
        return Err(ManifestProblem::Empty { field });
    }
    let chars = value.chars().count();
    if chars > limit {
        return Err(ManifestProblem::TooLong { field, chars, limit });
    }
    no_hidden(field, value)
}

fn no_hidden(field: &'static str, value: &str) -> Result<(), ManifestProblem> {
    match sanitise::first_hidden(value) {
        Some((character, kind)) => Err(ManifestProblem::HiddenCharacter { field, character, kind }),
        None => Ok(()),
    }
}

fn module_path(entry_dir: &Path, field: &'static str, given: &str) -> Result<ControllerSource, ManifestProblem> {
    if given.is_empty() {
        return Err(ManifestProblem::Empty { field });
    }
    no_hidden(field, given)?;
    let relative = Path::new(given);
    // What documents and messages show of it: the path as given, bounded (no hidden
    // characters are left to escape).
    let shown = fragment(given);
    let plain = relative.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if !plain || relative.is_absolute() {
        return Err(ManifestProblem::PathEscapes { field, path: shown.clone() });
    }
    let path = entry_dir.join(relative);
    let metadata = match std::fs::metadata(&path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(ManifestProblem::ModuleMissing { field, path: shown.clone() });
        }
        Err(e) => {
            return Err(ManifestProblem::ModuleUnreadable {
                field,
                path: shown.clone(),
                message: e.to_string(),
            });
        }
    };
    if !metadata.is_file() {
        return Err(ManifestProblem::NotAFile { field, path: shown.clone() });
    }
    if hard_links(&metadata) > 1 {
        return Err(ManifestProblem::HardLinked { field, path: shown.clone(), links: hard_links(&metadata) });
    }
    let unreadable = |e: std::io::Error| ManifestProblem::ModuleUnreadable {
        field,
        path: shown.clone(),
        message: e.to_string(),
    };
    let folder = entry_dir.canonicalize().map_err(unreadable)?;
    let target = path.canonicalize().map_err(unreadable)?;
    if !target.starts_with(&folder) {
        return Err(ManifestProblem::LinkEscapes { field, path: shown.clone() });
    }
    Ok(ControllerSource::Module { given: shown, path })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An entry folder with a module and this manifest.
    fn checked(manifest: serde_json::Value) -> Result<Manifest, ManifestError> {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.wasm"), b"\0asm\x01\0\0\0").unwrap();
        check_manifest(dir.path(), manifest.to_string().as_bytes())
    }

    #[test]
    fn nfc_and_nfd_spellings_of_a_name_are_stored_as_one_name() {
        let composed = serde_json::json!({ "name": "Caf\u{e9} PID", "team": "\u{c5}ngstr\u{f6}m", "r1": "m.wasm" });
        let decomposed = serde_json::json!({ "name": "Cafe\u{301} PID", "team": "A\u{30a}ngstro\u{308}m", "r1": "m.wasm" });
        let (a, b) = (checked(composed).unwrap(), checked(decomposed).unwrap());
        assert_eq!(a.doc.name, "Caf\u{e9} PID");
        assert_eq!(b.doc.name, a.doc.name);
        assert_eq!(b.doc.team, a.doc.team);
    }

    #[test]
    fn a_flood_of_combining_marks_is_refused_naming_the_field_and_a_script_s_stack_is_not() {
        let zalgo = format!("PID{}", "\u{300}\u{301}\u{302}\u{303}\u{304}\u{305}");
        let e = checked(serde_json::json!({ "name": "ok", "team": zalgo, "r1": "m.wasm" })).unwrap_err();
        assert_eq!(
            e.problem,
            ManifestProblem::CombiningMarks { field: "team", at: 3, count: 6, limit: MAX_COMBINING_MARKS }
        );
        let line = e.to_string();
        assert!(line.contains("\"team\" stacks 6 combining marks on character 3") && line.lines().count() == 1, "{line}");
        // Devanagari, Vietnamese and pointed Hebrew as people write them.
        for name in ["\u{915}\u{94d}\u{937}\u{93f} PID", "Vi\u{1ec7}t PID", "Vie\u{323}\u{302}t PID", "\u{5e9}\u{5bc}\u{5c1}\u{5b8}\u{5dc}\u{5d5}\u{5b9}\u{5dd}"] {
            assert!(checked(serde_json::json!({ "name": name, "r1": "m.wasm" })).is_ok(), "{name}");
        }
    }
}
