//! Batch judging: every entry folder of a folder judged into an output folder of result files,
//! plot traces and the leaderboard (`armbench batch`).
//!
//! An entry is a folder holding a manifest, `entry.json` (see [`armbench_results::EntryManifest`]
//! and [`manifest`]), and its modules. The output folder:
//!
//! ```text
//! OUT/results/<id>.json   ResultDoc, pretty JSON (also for entries that could not be judged)
//! OUT/results/<id>.key    what the result was judged from (see store::InputKey)
//! OUT/traces/<id>.json    TracesDoc, when traces are kept and the entry was judged
//! OUT/leaderboard.json    LeaderboardDoc over every entry, written last
//! ```
//!
//! Nothing is lost and nothing is done twice: every file is written atomically, and a result
//! whose key matches (judge version, judging options, the manifest's bytes, both modules'
//! SHA-256) is reused, so a batch killed half-way and started again judges only what is
//! missing and ends with the same leaderboard, byte for byte. (An entry whose manifest or
//! module files cannot be read, and an internal error, have no key: they are looked at again
//! every time, which costs next to nothing.) A result's bytes depend only on its entry: not
//! on the thread count, the folders' locations, or the other entries.
//!
//! Entries are judged by `jobs` lanes (default: rayon's thread count), each taking the next
//! entry and evaluating it, the evaluation's runs in parallel in rayon's pool: the pool stays
//! busy, and at most `jobs` evaluations (with their traces, some 60 MB each) are in memory at
//! once. (Entries as rayon tasks themselves would nest unboundedly: a thread waiting for a
//! stolen run steals the next entry.)

mod console;
mod entries;
mod judging;
pub mod submission;
pub mod manifest;
mod store;

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

pub use console::ConsoleProgress;
pub use entries::{EntryFolder, entry_id, list_entries};
pub use manifest::{MANIFEST_FILE, Manifest, ManifestError, ManifestProblem, load_manifest};
pub use store::{InputKey, LOCK_FILE, TEMP_PREFIX, write_atomic};

use armbench_core::evaluation::{DEFAULT_SUBSTEPS, Judge, JudgeOptions};
use armbench_results::{LeaderboardDoc, ResultDoc};
use armbench_sandbox::WasmEngine;

/// The leaderboard's file name in the output folder.
pub const LEADERBOARD_FILE: &str = "leaderboard.json";

/// What to judge, where to, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOptions {
    /// Every sub-folder (but hidden ones) is an entry.
    pub entries_dir: PathBuf,
    /// Created if missing.
    pub out_dir: PathBuf,
    /// The benchmark's measurement noise (on for a competition).
    pub noise: bool,
    pub substeps: usize,
    /// Write `traces/<id>.json` for the web page's plots.
    pub keep_traces: bool,
    /// Entries judged at once; `None`: rayon's thread count.
    pub jobs: Option<usize>,
}

impl BatchOptions {
    /// The competition's settings: noise on, default sub-steps, traces kept.
    pub fn new(entries_dir: impl Into<PathBuf>, out_dir: impl Into<PathBuf>) -> Self {
        BatchOptions {
            entries_dir: entries_dir.into(),
            out_dir: out_dir.into(),
            noise: true,
            substeps: DEFAULT_SUBSTEPS,
            keep_traces: true,
            jobs: None,
        }
    }

    pub fn judge_options(&self) -> JudgeOptions {
        JudgeOptions { noise: self.noise, substeps: self.substeps, keep_traces: self.keep_traces }
    }
}

/// Why a batch could not run to the end. Entries never cause one: they get verdicts.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error("entries folder {}: {reason}", .path.display())]
    EntriesDir { path: PathBuf, reason: String },
    #[error("output folder {}: {reason}", .path.display())]
    OutDir { path: PathBuf, reason: String },
    #[error("starting the WebAssembly engine: {0}")]
    Engine(String),
    #[error(
        "{failed} of {total} entries could not be written (first: {first}); the leaderboard was not written, run the batch again to finish"
    )]
    Write { failed: usize, total: usize, first: String },
}

/// How an entry came out, in a word and a figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every requirement met: ranked by `k_total`.
    Valid { k_total: f64 },
    /// Judged to the end, a requirement missed; `reasons` as in the leaderboard.
    RequirementMissed { k_total: Option<f64>, reasons: Vec<String> },
    /// A controller failed during a run (trap, fuel, ...).
    Disqualified { reason: String },
    /// Could not be judged at all: a bad manifest, an unloadable module, an internal error.
    NotJudged { reason: String },
}

impl Verdict {
    pub fn of(result: &ResultDoc) -> Verdict {
        match (&result.disqualified, result.valid, result.k_total) {
            (None, true, Some(k_total)) => Verdict::Valid { k_total },
            (Some(d), _, _) if d.controller == "entry" => Verdict::NotJudged { reason: d.reason.clone() },
            (Some(d), _, _) => Verdict::Disqualified { reason: d.reason.clone() },
            (None, _, k_total) => Verdict::RequirementMissed { k_total, reasons: result.reasons() },
        }
    }
}

impl fmt::Display for Verdict {
    /// `K_total 182.6 (valid)`, `K_total 173.0 (requirement missed: …)`, `not judged: …`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Verdict::Valid { k_total } => write!(f, "K_total {k_total:.1} (valid)"),
            Verdict::RequirementMissed { k_total, reasons } => {
                match k_total {
                    Some(k) => write!(f, "K_total {k:.1} (requirement missed")?,
                    None => write!(f, "no K_total (requirement missed")?,
                }
                if let Some(first) = reasons.first() {
                    write!(f, ": {first}")?;
                    if reasons.len() > 1 {
                        write!(f, "; {} more", reasons.len() - 1)?;
                    }
                }
                write!(f, ")")
            }
            Verdict::Disqualified { reason } => write!(f, "disqualified: {reason}"),
            Verdict::NotJudged { reason } => write!(f, "not judged: {reason}"),
        }
    }
}

/// One entry done.
#[derive(Debug, Clone, PartialEq)]
pub struct EntryReport {
    pub id: String,
    pub name: String,
    pub team: Option<String>,
    pub verdict: Verdict,
    /// Its stored result was reused, not judged again.
    pub reused: bool,
    pub elapsed: Duration,
}

impl EntryReport {
    /// `team/name`, or the name alone.
    pub fn label(&self) -> String {
        match &self.team {
            Some(team) => format!("{team}/{}", self.name),
            None => self.name.clone(),
        }
    }
}

/// What [`run_batch`] reports as it goes.
#[derive(Debug, Clone, Copy)]
pub enum Progress<'a> {
    /// The entries are found; none is done yet.
    Started { total: usize },
    /// One more entry done (`done` of `total`, counted in the order they finish).
    Entry { done: usize, total: usize, report: &'a EntryReport },
}

impl fmt::Display for Progress<'_> {
    /// `[3/20] team-x/name: K_total 182.6 (valid)`, with ` [reused]` for a reused result.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Progress::Started { total } => write!(f, "judging {total} entries"),
            Progress::Entry { done, total, report } => {
                write!(f, "[{done}/{total}] {}: {}", report.label(), report.verdict)?;
                if report.reused {
                    write!(f, " [reused]")?;
                }
                Ok(())
            }
        }
    }
}

/// A batch that ran to the end.
#[derive(Debug, Clone)]
pub struct BatchSummary {
    /// Every entry, in id order.
    pub reports: Vec<EntryReport>,
    pub elapsed: Duration,
    pub leaderboard: PathBuf,
}

impl BatchSummary {
    pub fn entries(&self) -> usize {
        self.reports.len()
    }
    /// Judged in this batch (whatever the verdict).
    pub fn judged(&self) -> usize {
        self.reports.iter().filter(|r| !r.reused).count()
    }
    /// Reused from an earlier batch.
    pub fn reused(&self) -> usize {
        self.reports.iter().filter(|r| r.reused).count()
    }
    fn count(&self, f: impl Fn(&Verdict) -> bool) -> usize {
        self.reports.iter().filter(|r| f(&r.verdict)).count()
    }
    pub fn valid(&self) -> usize {
        self.count(|v| matches!(v, Verdict::Valid { .. }))
    }
    pub fn requirement_missed(&self) -> usize {
        self.count(|v| matches!(v, Verdict::RequirementMissed { .. }))
    }
    pub fn disqualified(&self) -> usize {
        self.count(|v| matches!(v, Verdict::Disqualified { .. }))
    }
    pub fn not_judged(&self) -> usize {
        self.count(|v| matches!(v, Verdict::NotJudged { .. }))
    }
    /// Entries judged in this batch per second of the whole batch.
    pub fn entries_per_second(&self) -> f64 {
        self.judged() as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

impl fmt::Display for BatchSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "batch: {} entries, {} judged, {} reused, in {:.1} s ({:.2} entries/s judged); \
             {} valid, {} requirement missed, {} disqualified, {} not judged; leaderboard {}",
            self.entries(),
            self.judged(),
            self.reused(),
            self.elapsed.as_secs_f64(),
            self.entries_per_second(),
            self.valid(),
            self.requirement_missed(),
            self.disqualified(),
            self.not_judged(),
            self.leaderboard.display()
        )
    }
}

fn out_error(path: &Path, e: impl fmt::Display) -> BatchError {
    BatchError::OutDir { path: path.to_path_buf(), reason: e.to_string() }
}

/// Judges every entry of `options.entries_dir` into `options.out_dir` (see the module docs),
/// calling `progress` as entries finish (from several threads, one call at a time).
pub fn run_batch(
    options: &BatchOptions,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<BatchSummary, BatchError> {
    let start = Instant::now();
    let entries_error = |reason: String| BatchError::EntriesDir { path: options.entries_dir.clone(), reason };
    let entries_dir = options.entries_dir.canonicalize().map_err(|e| entries_error(e.to_string()))?;
    if !entries_dir.is_dir() {
        return Err(entries_error("not a folder".into()));
    }
    let out = &options.out_dir;
    for dir in [out.clone(), out.join("results"), out.join("traces")] {
        std::fs::create_dir_all(&dir).map_err(|e| out_error(&dir, e))?;
    }
    let out_canonical = out.canonicalize().map_err(|e| out_error(out, e))?;
    if out_canonical == entries_dir {
        return Err(out_error(out, "is the entries folder; give another one"));
    }
    let _lock = store::OutputLock::acquire(out)
        .map_err(|e| out_error(out, format!("cannot lock: {e}")))?
        .ok_or_else(|| out_error(out, "another batch is writing to it"))?;
    for dir in [out.join("results"), out.join("traces"), out.clone()] {
        store::remove_stale_temps(&dir).map_err(|e| out_error(&dir, e))?;
    }
    let folders =
        list_entries(&entries_dir, Some(&out_canonical)).map_err(|e| entries_error(e.to_string()))?;
    let total = folders.len();

    let engine = WasmEngine::new().map_err(|e| BatchError::Engine(format!("{e:#}")))?;
    let judge = Judge::new(options.judge_options());
    let ctx = judging::Context { out_dir: out, engine: &engine, judge: &judge };

    progress(Progress::Started { total });
    let next = AtomicUsize::new(0);
    let done: Mutex<usize> = Mutex::new(0);
    let slots: Vec<Mutex<Option<std::io::Result<judging::Processed>>>> =
        (0..total).map(|_| Mutex::new(None)).collect();
    let lanes = options.jobs.unwrap_or_else(rayon::current_num_threads).clamp(1, total.max(1));
    std::thread::scope(|scope| {
        for _ in 0..lanes {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(folder) = folders.get(i) else { break };
                    let processed = judging::process(&ctx, folder);
                    {
                        let mut done = done.lock().unwrap_or_else(|p| p.into_inner());
                        *done += 1;
                        if let Ok(p) = &processed {
                            progress(Progress::Entry { done: *done, total, report: &p.report });
                        }
                    }
                    *slots[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(processed);
                }
            });
        }
    });

    let mut reports = Vec::with_capacity(total);
    let mut ranked = Vec::with_capacity(total);
    let mut failures = Vec::new();
    for (folder, slot) in folders.iter().zip(slots) {
        match slot.into_inner().unwrap_or_else(|p| p.into_inner()) {
            Some(Ok(p)) => {
                ranked.push((folder.id.clone(), p.result, p.has_traces));
                reports.push(p.report);
            }
            Some(Err(e)) => failures.push(format!("{}: {e}", folder.id)),
            None => failures.push(format!("{}: not processed", folder.id)),
        }
    }
    if let Some(first) = failures.first() {
        return Err(BatchError::Write { failed: failures.len(), total, first: first.clone() });
    }
    let leaderboard = LeaderboardDoc::rank(&ranked);
    let mut bytes = serde_json::to_vec_pretty(&leaderboard).map_err(|e| out_error(out, e))?;
    bytes.push(b'\n');
    let leaderboard_path = out.join(LEADERBOARD_FILE);
    write_atomic(&leaderboard_path, &bytes).map_err(|e| out_error(&leaderboard_path, e))?;
    Ok(BatchSummary { reports, elapsed: start.elapsed(), leaderboard: leaderboard_path })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_while_judging_is_that_entry_s_internal_error_and_is_judged_again_next_time() {
        let tmp = tempfile::tempdir().unwrap();
        let entries = tmp.path().join("entries");
        for name in ["panics-0a1b", "fine"] {
            std::fs::create_dir_all(entries.join(name)).unwrap();
            std::fs::write(entries.join(name).join("m.wasm"), b"\xffnot wasm").unwrap();
            std::fs::write(entries.join(name).join(MANIFEST_FILE), r#"{"name": "n", "r1": "m.wasm"}"#)
                .unwrap();
        }
        judging::PANIC_FOR.lock().unwrap().push("panics-0a1b".into());
        let options = BatchOptions::new(&entries, tmp.path().join("out"));
        let summary = run_batch(&options, &|_| {}).expect("the batch goes on");
        let verdict = |id: &str| summary.reports.iter().find(|r| r.id == id).unwrap().verdict.clone();
        assert_eq!(
            verdict("panics-0a1b"),
            Verdict::NotJudged { reason: "internal error: injected for panics-0a1b".into() }
        );
        assert!(
            matches!(verdict("fine"), Verdict::NotJudged { reason } if reason.contains("not a WebAssembly module"))
        );
        let results = tmp.path().join("out/results");
        assert!(results.join("panics-0a1b.json").is_file() && !results.join("panics-0a1b.key").exists());
        let board: LeaderboardDoc =
            serde_json::from_slice(&std::fs::read(&summary.leaderboard).unwrap()).unwrap();
        assert_eq!(board.entries.len(), 2);

        judging::PANIC_FOR.lock().unwrap().clear();
        let again = run_batch(&options, &|_| {}).unwrap();
        assert_eq!((again.judged(), again.reused()), (1, 1), "the internal error is not reused");
    }
}
