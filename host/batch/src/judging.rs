//! One entry of a batch: its manifest and modules read, reused or judged, its files written.
//! Nothing an entry holds can stop the batch: every problem becomes that entry's verdict, and
//! a panic (which the sandbox should make impossible) is caught and becomes "internal error".

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::time::Instant;

use super::entries::{EntryFolder, check_inside};
use super::manifest::{check_manifest, fragment, read_manifest_bytes};
use super::store::{EntryFiles, remove_own_document, write_atomic};
use super::EntryReport;
use crate::submission::{ReadEntry, Retried, sha256_hex};
use armbench_core::evaluation::{Evaluation, Judge, Verdict};
use armbench_results::sanitise::{self, MAX_NAME_CHARS, MAX_REASON_CHARS};
use armbench_results::{
    EntryDoc, EntryManifest, FuelByController, FuelDoc, ModuleDoc, OptionsDoc, ResultDoc, ResultInputs, ScenarioDoc, TracesDoc,
};
use armbench_sandbox::WasmEngine;

/// What every entry of a batch shares.
pub(crate) struct Context<'a> {
    /// Canonical: entry folders must stay inside it.
    pub entries_dir: &'a Path,
    pub out_dir: &'a Path,
    pub engine: &'a WasmEngine,
    pub judge: &'a Judge,
    /// The example PID judged alike, once per batch, for every result's `versus_example_pid`;
    /// `None` where no result is written (a reveal's replay).
    pub example: Option<&'a Evaluation>,
}

impl Context<'_> {
    fn options_doc(&self) -> OptionsDoc {
        OptionsDoc::of(self.judge.options(), &self.judge.scenario().kind)
    }

    fn scenario_doc(&self) -> ScenarioDoc {
        ScenarioDoc::of(&self.judge.scenario().kind)
    }

    fn keep_traces(&self) -> bool {
        self.judge.options().keep_traces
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
    Reused { result: ResultDoc, has_traces: bool },
    /// The traces boxed: the variants stay about the same size.
    Fresh { result: ResultDoc, traces: Option<Box<TracesDoc>> },
    /// The judge failed, not the entry: a result without hashes (never reused) and no traces.
    Internal { result: ResultDoc },
}

pub(crate) fn process(ctx: &Context<'_>, folder: &EntryFolder) -> std::io::Result<Processed> {
    let start = Instant::now();
    let files = EntryFiles::new(ctx.out_dir, &folder.id);
    let mut retried = Vec::new();
    let outcome =
        catch_unwind(AssertUnwindSafe(|| judge_entry(ctx, folder, &files, &mut retried))).unwrap_or_else(|panic| {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            internal_error(ctx, folder, &message)
        });
    let (result, has_traces, reused, internal) = match outcome {
        Outcome::Reused { result, has_traces } => (result, has_traces, true, false),
        Outcome::Fresh { result, traces } => {
            let (result, has_traces, internal) = write(ctx, folder, &files, result, traces)?;
            (result, has_traces, false, internal)
        }
        Outcome::Internal { result } => {
            let (result, has_traces, _) = write(ctx, folder, &files, result, None)?;
            (result, has_traces, false, true)
        }
    };
    let mut report = EntryReport::new(folder.id.clone(), &result, reused, start.elapsed());
    report.internal_error = internal;
    report.compile_retries = retried.iter().map(|r| r.to_string()).collect();
    Ok(Processed { report, result, has_traces })
}

/// Writes the traces (or removes stale ones), then the result; returns the result as read back
/// from its bytes, and whether it had to be replaced by an internal error. The result is
/// written last: one that exists vouches for its traces, which carry the same inputs.
fn write(
    ctx: &Context<'_>,
    folder: &EntryFolder,
    files: &EntryFiles,
    result: ResultDoc,
    traces: Option<Box<TracesDoc>>,
) -> std::io::Result<(ResultDoc, bool, bool)> {
    // A result of older inputs must not outlive them if we are killed mid-write.
    remove_own_document(&files.result)?;
    let mut result_bytes = to_pretty_json(&result)?;
    let mut traces = traces;
    let mut internal = false;
    let read_back: ResultDoc = match serde_json::from_slice(&result_bytes) {
        Ok(doc) => doc,
        Err(e) => {
            // A figure that JSON cannot carry (a non-finite number where one is required):
            // a judge bug, reported instead of written as a document nobody can read.
            let doc = match internal_error(ctx, folder, &format!("the result document does not read back: {e}")) {
                Outcome::Internal { result } => result,
                Outcome::Fresh { .. } | Outcome::Reused { .. } => unreachable!("an internal error is an internal error"),
            };
            traces = None;
            internal = true;
            result_bytes = to_pretty_json(&doc)?;
            serde_json::from_slice(&result_bytes).map_err(std::io::Error::other)?
        }
    };
    match &traces {
        Some(t) => write_atomic(&files.traces, &serde_json::to_vec(t).map_err(std::io::Error::other)?)?,
        None => remove_own_document(&files.traces)?,
    }
    write_atomic(&files.result, &result_bytes)?;
    Ok((read_back, traces.is_some(), internal))
}

fn to_pretty_json(doc: &ResultDoc) -> std::io::Result<Vec<u8>> {
    let mut bytes = serde_json::to_vec_pretty(doc).map_err(std::io::Error::other)?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// A result that must never be reused: its inputs are unknown (no hashes).
fn internal_error(ctx: &Context<'_>, folder: &EntryFolder, message: &str) -> Outcome {
    Outcome::Internal {
        result: ResultDoc::not_judged(
            placeholder_entry(folder, None),
            ctx.options_doc(),
            ctx.scenario_doc(),
            format!("internal error: {}", sanitise::one_line(message, MAX_REASON_CHARS)),
        ),
    }
}

/// The entry as far as it can be told when its manifest is unusable: its name and team when
/// they are fine, otherwise the folder's name.
fn placeholder_entry(folder: &EntryFolder, parsed: Option<&EntryManifest>) -> EntryDoc {
    let good = |s: Option<&String>| {
        s.map(|s| super::manifest::nfc(s))
            .filter(|s| super::manifest::check_text("name", Some(s), super::manifest::MAX_TEXT_CHARS).is_ok())
    };
    let module = |given: Option<&String>| ModuleDoc { source: given.map(|g| fragment(g)).unwrap_or_default(), sha256: None };
    EntryDoc {
        name: parsed
            .and_then(|m| good(Some(&m.name)))
            .unwrap_or_else(|| sanitise::one_line(&folder.folder_name, MAX_NAME_CHARS)),
        team: parsed.and_then(|m| good(m.team.as_ref())),
        source_url: None,
        r1: module(parsed.map(|m| &m.r1)),
        r2: module(parsed.map(|m| m.r2.as_ref().unwrap_or(&m.r1))),
        same_controller: parsed.is_none_or(|m| m.r2.as_ref().is_none_or(|r2| *r2 == m.r1)),
        manifest_sha256: None,
        submitted_at: None,
    }
}

/// The stored result (and whether it has traces) when it was judged from exactly `inputs` and,
/// if traces are wanted, its traces are there and were judged from the same inputs.
fn reusable(ctx: &Context<'_>, files: &EntryFiles, inputs: &ResultInputs) -> Option<Outcome> {
    let result: ResultDoc = serde_json::from_slice(&std::fs::read(&files.result).ok()?).ok()?;
    if result.inputs() != *inputs || !texts_sanitised(&result) || !has_fingerprint(&result) {
        return None;
    }
    // An entry that was not judged has no traces to keep.
    let has_traces = if ctx.keep_traces() && result.verdict != Verdict::NotJudged {
        // Only the inputs are needed: the signals (a megabyte of numbers) are skipped, not parsed.
        #[derive(serde::Deserialize)]
        struct TracesInputs {
            inputs: ResultInputs,
        }
        let traces: TracesInputs = serde_json::from_slice(&std::fs::read(&files.traces).ok()?).ok()?;
        if traces.inputs != *inputs {
            return None;
        }
        true
    } else {
        remove_own_document(&files.traces).ok()?;
        false
    };
    Some(Outcome::Reused { result, has_traces })
}

/// Whether a stored result judged to the end carries its torque fingerprint: one written before
/// fingerprints were recorded is judged again, so that identical results are found among all.
fn has_fingerprint(result: &ResultDoc) -> bool {
    result.torque_fingerprint_sha256.is_some()
        || matches!(result.verdict, Verdict::Disqualified | Verdict::NotJudged)
}

/// Whether the entry's texts in a stored result are as this judge writes them: a result
/// written before they were sanitised, or before names were stored in NFC, is judged again
/// rather than shown.
fn texts_sanitised(result: &ResultDoc) -> bool {
    let entry = &result.entry;
    let fits = sanitise::is_one_line;
    let name_fits = |n: &str| fits(n, MAX_NAME_CHARS) && super::manifest::nfc(n) == n;
    name_fits(&entry.name)
        && entry.team.as_deref().is_none_or(name_fits)
        && entry.source_url.as_deref().is_none_or(|u| fits(u, super::manifest::MAX_URL_CHARS))
        && fits(&entry.r1.source, sanitise::MAX_FRAGMENT_CHARS)
        && fits(&entry.r2.source, sanitise::MAX_FRAGMENT_CHARS)
        && result.disqualified.as_ref().is_none_or(|d| fits(&d.reason, MAX_REASON_CHARS))
        && result.controllers.iter().all(|c| c.reason.as_deref().is_none_or(|r| fits(r, MAX_REASON_CHARS)))
}

/// Entry ids whose judging panics (to test the last line of defence; nothing else can panic).
#[cfg(test)]
pub(crate) static PANIC_FOR: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// `retried`: the compile workers' failures that a retry got past, for the entry's line.
fn judge_entry(ctx: &Context<'_>, folder: &EntryFolder, files: &EntryFiles, retried: &mut Vec<Retried>) -> Outcome {
    #[cfg(test)]
    if PANIC_FOR.lock().unwrap().contains(&folder.id) {
        panic!("injected for {}", folder.id);
    }
    // A folder that is a link out of the entries folder: not a byte of it is read.
    if let Err(e) = check_inside(ctx.entries_dir, folder) {
        let result =
            ResultDoc::not_judged(placeholder_entry(folder, None), ctx.options_doc(), ctx.scenario_doc(), e.to_string());
        return Outcome::Fresh { result, traces: None };
    }
    let manifest_bytes = read_manifest_bytes(&folder.path);
    let checked = match &manifest_bytes {
        Ok(bytes) => check_manifest(&folder.path, bytes),
        Err(e) => Err(e.clone()),
    };
    let manifest = match checked {
        Ok(m) => m,
        Err(e) => {
            // Not reusable (no hashes): the reason may depend on more than the manifest's
            // bytes (a module file missing now may be there next time), and checking is cheap.
            let parsed = manifest_bytes.ok().and_then(|b| serde_json::from_slice::<EntryManifest>(&b).ok());
            let result =
                ResultDoc::not_judged(placeholder_entry(folder, parsed.as_ref()), ctx.options_doc(), ctx.scenario_doc(), e.to_string());
            return Outcome::Fresh { result, traces: None };
        }
    };
    let manifest_sha256 = manifest_bytes.as_deref().map(sha256_hex).ok();

    let doc = &manifest.doc;
    let entry_doc = |r1: ModuleDoc, r2: ModuleDoc, same_controller: bool| EntryDoc {
        name: doc.name.clone(),
        team: doc.team.clone(),
        source_url: doc.source_url.clone(),
        r1,
        r2,
        same_controller,
        manifest_sha256: None,
        submitted_at: manifest.submitted_at.clone(),
    };
    let read = match ReadEntry::read(&manifest.r1, &manifest.r2, ctx.engine.limits().max_module_bytes) {
        Ok(read) => read,
        Err(e) => {
            // Not reusable either: a module that cannot be read has no hash.
            let given = |s: &crate::submission::ControllerSource| ModuleDoc { source: s.given(), sha256: None };
            let same = manifest.r1 == manifest.r2;
            let result = ResultDoc::not_judged(
                entry_doc(given(&manifest.r1), given(&manifest.r2), same),
                ctx.options_doc(),
                ctx.scenario_doc(),
                e.to_string(),
            );
            return Outcome::Fresh { result, traces: None };
        }
    };
    let (r1_doc, r2_doc) = read.docs();
    let mut entry = entry_doc(r1_doc, r2_doc, read.same_controller());
    entry.manifest_sha256 = manifest_sha256;
    let inputs = ResultInputs::of(&entry, ctx.options_doc(), ctx.scenario_doc());
    if let Some(outcome) = reusable(ctx, files, &inputs) {
        return outcome;
    }
    let loaded = match read.compile_noting_retries(ctx.engine, retried) {
        Ok(loaded) => loaded,
        // The judge's own failure: not the entry's verdict, and nothing is written to reuse.
        Err(e) if e.is_host_failure() => return internal_error(ctx, folder, &e.to_string()),
        // Reusable: the reason follows from the hashed bytes alone.
        Err(e) => {
            return Outcome::Fresh { result: ResultDoc::not_judged(entry, ctx.options_doc(), ctx.scenario_doc(), e.to_string()), traces: None };
        }
    };
    let evaluation = ctx.judge.evaluate(loaded.entry());
    if let Some(host) = loaded.host_failure() {
        return internal_error(ctx, folder, &host.to_string());
    }
    let traces = ctx.keep_traces().then(|| Box::new(TracesDoc::new(&evaluation, inputs)));
    let result = ResultDoc::new(entry, &evaluation);
    let result = match ctx.example {
        Some(example) => result.versus(&evaluation, example),
        None => result,
    };
    Outcome::Fresh { result, traces }
}

/// An entry of a revealed batch judged again on the now-known scenario, to keep its traces.
pub(crate) struct Replayed {
    /// The replay's result (with the judge's own options: no audit, spread or analysis).
    pub result: ResultDoc,
    pub traces: TracesDoc,
    /// The fuel over every call of `step`, the pauses' included (the result counts it at the
    /// benchmark's samples only).
    pub fuel_every_call: FuelByController,
}

/// Judges `folder` again, for the reveal: its manifest and modules must be the ones `recorded`
/// was judged from (the same SHA-256 of each), otherwise the reason in words. The caller
/// compares the figures with the recorded ones.
pub(crate) fn replay(ctx: &Context<'_>, folder: &EntryFolder, recorded: &ResultDoc) -> Result<Replayed, String> {
    check_inside(ctx.entries_dir, folder).map_err(|e| e.to_string())?;
    let bytes = read_manifest_bytes(&folder.path).map_err(|e| e.to_string())?;
    let manifest = check_manifest(&folder.path, &bytes).map_err(|e| e.to_string())?;
    let read = ReadEntry::read(&manifest.r1, &manifest.r2, ctx.engine.limits().max_module_bytes)
        .map_err(|e| e.to_string())?;
    let (r1, r2) = read.docs();
    let recorded_inputs = recorded.inputs();
    let mut entry = recorded.entry.clone();
    // What the entry folder holds now, against what the result was judged from.
    let now = (Some(sha256_hex(&bytes)), r1.sha256.clone(), r2.sha256.clone());
    let then = (entry.manifest_sha256.clone(), entry.r1.sha256.clone(), entry.r2.sha256.clone());
    if !recorded_inputs.complete() || now != then {
        return Err(format!(
            "its manifest or modules are not the ones its result was judged from (SHA-256 now: manifest {}, r1 {}, r2 {}; recorded: manifest {}, r1 {}, r2 {})",
            show(&now.0), show(&now.1), show(&now.2), show(&then.0), show(&then.1), show(&then.2)
        ));
    }
    entry.r1 = r1;
    entry.r2 = r2;
    let loaded = read.compile(ctx.engine).map_err(|e| e.to_string())?;
    let evaluation = ctx.judge.evaluate(loaded.entry());
    if let Some(host) = loaded.host_failure() {
        return Err(format!("internal error: {host}"));
    }
    let traces = TracesDoc::new(&evaluation, recorded_inputs);
    let fuel_every_call = FuelByController {
        r1: evaluation.fuel_r1.map(FuelDoc::every_call),
        r2: evaluation.fuel_r2.map(FuelDoc::every_call),
    };
    Ok(Replayed { result: ResultDoc::new(entry, &evaluation), traces, fuel_every_call })
}

fn show(hash: &Option<String>) -> String {
    hash.as_deref().map(|h| h.chars().take(12).collect::<String>()).unwrap_or_else(|| "none".into())
}
