//! One entry of a batch: its manifest and modules read, reused or judged, its files written.
//! Nothing an entry holds can stop the batch: every problem becomes that entry's verdict, and
//! a panic (which the sandbox should make impossible) is caught and becomes "internal error".

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::time::Instant;

use super::entries::EntryFolder;
use super::manifest::{ModulePath, check_manifest, read_manifest_bytes};
use super::store::{EntryFiles, InputKey, remove_if_present, write_atomic};
use super::{EntryReport, Verdict};
use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
use armbench_results::{EntryDoc, EntryManifest, ModuleDoc, OptionsDoc, ResultDoc, TracesDoc};
use armbench_sandbox::{ModuleError, WasmEngine, WasmModule};
use crate::submission::{read_module_bytes, sha256_hex};

/// What every entry of a batch shares.
pub(crate) struct Context<'a> {
    pub out_dir: &'a Path,
    pub engine: &'a WasmEngine,
    pub judge: &'a Judge,
}

impl Context<'_> {
    fn options(&self) -> JudgeOptions {
        self.judge.options()
    }

    fn options_doc(&self) -> OptionsDoc {
        let o = self.options();
        OptionsDoc { noise: o.noise, substeps: o.substeps }
    }
}

/// An entry done: its report, and its result as read back from the bytes on disk (so that the
/// leaderboard is the same whether the result was judged now or reused).
pub(crate) struct Processed {
    pub report: EntryReport,
    pub result: ResultDoc,
    pub has_traces: bool,
}

enum Outcome {
    Reused {
        result: ResultDoc,
        has_traces: bool,
    },
    /// `key` is `None` for results that must not be reused (internal errors).
    Fresh {
        result: ResultDoc,
        traces: Option<TracesDoc>,
        key: Option<InputKey>,
    },
}

/// A module file read for judging.
#[derive(Clone)]
struct ModuleBytes {
    bytes: Vec<u8>,
    sha256: String,
}

pub(crate) fn process(ctx: &Context<'_>, folder: &EntryFolder) -> std::io::Result<Processed> {
    let start = Instant::now();
    let files = EntryFiles::new(ctx.out_dir, &folder.id);
    let outcome =
        catch_unwind(AssertUnwindSafe(|| judge_entry(ctx, folder, &files))).unwrap_or_else(|panic| {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            internal_error(ctx, folder, &message)
        });
    let (result, has_traces, reused) = match outcome {
        Outcome::Reused { result, has_traces } => (result, has_traces, true),
        Outcome::Fresh { result, traces, key } => {
            let (result, has_traces) = write(ctx, folder, &files, result, traces, key)?;
            (result, has_traces, false)
        }
    };
    let report = EntryReport {
        id: folder.id.clone(),
        name: result.entry.name.clone(),
        team: result.entry.team.clone(),
        verdict: Verdict::of(&result),
        reused,
        elapsed: start.elapsed(),
    };
    Ok(Processed { report, result, has_traces })
}

/// Writes traces (or removes stale ones), the result, then the key; returns the result as
/// read back from its bytes.
fn write(
    ctx: &Context<'_>,
    folder: &EntryFolder,
    files: &EntryFiles,
    result: ResultDoc,
    traces: Option<TracesDoc>,
    mut key: Option<InputKey>,
) -> std::io::Result<(ResultDoc, bool)> {
    // A key that existed for older inputs must not outlive them if we are killed mid-write.
    remove_if_present(&files.key)?;
    let mut result_bytes = to_pretty_json(&result)?;
    let read_back: ResultDoc = match serde_json::from_slice(&result_bytes) {
        Ok(doc) => doc,
        Err(e) => {
            // A figure that JSON cannot carry (a non-finite number where one is required):
            // a judge bug, reported instead of written as a document nobody can read.
            let doc =
                match internal_error(ctx, folder, &format!("the result document does not read back: {e}")) {
                    Outcome::Fresh { result, .. } => result,
                    Outcome::Reused { .. } => unreachable!("internal errors are fresh"),
                };
            key = None;
            result_bytes = to_pretty_json(&doc)?;
            serde_json::from_slice(&result_bytes).map_err(std::io::Error::other)?
        }
    };
    let traces_bytes = match &traces {
        Some(t) => Some(serde_json::to_vec(t).map_err(std::io::Error::other)?),
        None => None,
    };
    match &traces_bytes {
        Some(bytes) => write_atomic(&files.traces, bytes)?,
        None => remove_if_present(&files.traces)?,
    }
    write_atomic(&files.result, &result_bytes)?;
    if let Some(key) = key {
        write_atomic(&files.key, key.file_text(&result_bytes, traces_bytes.as_deref()).as_bytes())?;
    }
    Ok((read_back, traces_bytes.is_some()))
}

fn to_pretty_json(doc: &ResultDoc) -> std::io::Result<Vec<u8>> {
    let mut bytes = serde_json::to_vec_pretty(doc).map_err(std::io::Error::other)?;
    bytes.push(b'\n');
    Ok(bytes)
}

fn internal_error(ctx: &Context<'_>, folder: &EntryFolder, message: &str) -> Outcome {
    let message = message.split_whitespace().collect::<Vec<_>>().join(" ");
    Outcome::Fresh {
        result: ResultDoc::not_judged(
            placeholder_entry(folder, None),
            ctx.options_doc(),
            format!("internal error: {message}"),
        ),
        traces: None,
        key: None,
    }
}

/// The entry as far as it can be told when its manifest is unusable: its name and team when
/// they are fine, otherwise the folder's name.
fn placeholder_entry(folder: &EntryFolder, parsed: Option<&EntryManifest>) -> EntryDoc {
    let good = |s: &Option<String>| {
        s.as_ref()
            .filter(|s| !s.trim().is_empty() && s.chars().count() <= super::manifest::MAX_TEXT_CHARS)
            .filter(|s| !s.chars().any(char::is_control))
            .cloned()
    };
    let module =
        |given: Option<&String>| ModuleDoc { source: given.cloned().unwrap_or_default(), sha256: None };
    EntryDoc {
        name: parsed.and_then(|m| good(&Some(m.name.clone()))).unwrap_or_else(|| folder.folder_name.clone()),
        team: parsed.and_then(|m| good(&m.team)),
        source_url: None,
        r1: module(parsed.map(|m| &m.r1)),
        r2: module(parsed.map(|m| m.r2.as_ref().unwrap_or(&m.r1))),
        same_controller: parsed.is_none_or(|m| m.r2.as_ref().is_none_or(|r2| *r2 == m.r1)),
    }
}

/// Reads a module's bytes for judging; `Err` is the one-line reason it cannot be.
fn read_module(engine: &WasmEngine, module: &ModulePath) -> Result<ModuleBytes, String> {
    let limit = engine.limits().max_module_bytes;
    let size = std::fs::metadata(&module.path).map_err(|e| format!("cannot read: {e}"))?.len();
    if size > limit as u64 {
        return Err(ModuleError::TooLarge { size, limit: limit as u64 }.to_string());
    }
    let bytes = read_module_bytes(&module.path, limit).map_err(|e| match e {
        ModuleError::Io { message, .. } => format!("cannot read: {message}"),
        other => other.to_string(),
    })?;
    Ok(ModuleBytes { sha256: sha256_hex(&bytes), bytes })
}

fn reused(files: &EntryFiles, key: &InputKey) -> Option<Outcome> {
    let (bytes, has_traces) = files.reusable(key)?;
    let result: ResultDoc = serde_json::from_slice(&bytes).ok()?;
    Some(Outcome::Reused { result, has_traces })
}

/// Entry ids whose judging panics (to test the last line of defence; nothing else can panic).
#[cfg(test)]
pub(crate) static PANIC_FOR: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

fn judge_entry(ctx: &Context<'_>, folder: &EntryFolder, files: &EntryFiles) -> Outcome {
    #[cfg(test)]
    if PANIC_FOR.lock().unwrap().contains(&folder.id) {
        panic!("injected for {}", folder.id);
    }
    let options = ctx.options();
    let manifest_bytes = read_manifest_bytes(&folder.path);
    let manifest_sha = manifest_bytes.as_ref().ok().map(|b| sha256_hex(b));
    let checked = match &manifest_bytes {
        Ok(bytes) => check_manifest(&folder.path, bytes),
        Err(e) => Err(e.clone()),
    };
    let manifest = match checked {
        Ok(m) => m,
        Err(e) => {
            // Not reused: the reason may depend on more than the manifest's bytes (a module
            // file that is missing now may be there next time), and checking again is cheap.
            let parsed = manifest_bytes.ok().and_then(|b| serde_json::from_slice::<EntryManifest>(&b).ok());
            return Outcome::Fresh {
                result: ResultDoc::not_judged(
                    placeholder_entry(folder, parsed.as_ref()),
                    ctx.options_doc(),
                    e.to_string(),
                ),
                traces: None,
                key: None,
            };
        }
    };

    let r1 = read_module(ctx.engine, &manifest.r1);
    let same_file = manifest.r2.path == manifest.r1.path;
    let r2 = if same_file { r1.clone() } else { read_module(ctx.engine, &manifest.r2) };
    let sha = |m: &Result<ModuleBytes, String>| m.as_ref().ok().map(|m| m.sha256.clone());
    let key = InputKey { options, manifest: manifest_sha, r1: sha(&r1), r2: sha(&r2) };
    // Reused only when every input is hashed: an unreadable module is looked at again.
    let hashed = r1.is_ok() && r2.is_ok();
    if hashed && let Some(outcome) = reused(files, &key) {
        return outcome;
    }

    let same = same_file || (key.r1.is_some() && key.r1 == key.r2);
    let doc = &manifest.doc;
    let entry_doc = EntryDoc {
        name: doc.name.clone(),
        team: doc.team.clone(),
        source_url: doc.source_url.clone(),
        r1: ModuleDoc { source: manifest.r1.given.clone(), sha256: key.r1.clone() },
        r2: ModuleDoc { source: manifest.r2.given.clone(), sha256: key.r2.clone() },
        same_controller: same,
    };
    let not_judged = |entry_doc: EntryDoc, reason: String| Outcome::Fresh {
        result: ResultDoc::not_judged(entry_doc, ctx.options_doc(), reason),
        traces: None,
        key: hashed.then(|| key.clone()),
    };
    let load = |role: &str, path: &ModulePath, bytes: &Result<ModuleBytes, String>| {
        let bytes = bytes.as_ref().map_err(|reason| format!("{role} {}: {reason}", path.given))?;
        WasmModule::from_bytes(ctx.engine, &bytes.bytes).map_err(|e| format!("{role} {}: {e}", path.given))
    };
    let r1_module = match load(if same { "R1=R2" } else { "R1" }, &manifest.r1, &r1) {
        Ok(m) => m,
        Err(reason) => return not_judged(entry_doc, reason),
    };
    let r2_module = if same {
        None
    } else {
        match load("R2", &manifest.r2, &r2) {
            Ok(m) => Some(m),
            Err(reason) => return not_judged(entry_doc, reason),
        }
    };
    let entry = match &r2_module {
        None => Entry::single(&r1_module),
        Some(r2) => Entry::pair(&r1_module, r2),
    };
    let evaluation = ctx.judge.evaluate(entry);
    Outcome::Fresh {
        result: ResultDoc::new(entry_doc, &evaluation),
        traces: options.keep_traces.then(|| TracesDoc::new(&evaluation)),
        key: Some(key),
    }
}
