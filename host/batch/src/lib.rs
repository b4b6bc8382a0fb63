//! Batch judging: every entry folder of a folder judged into an output folder of result files,
//! plot traces and the leaderboard (`armbench batch`).
//!
//! An entry is a folder holding a manifest, `entry.json` (see [`armbench_results::EntryManifest`]
//! and [`manifest`]), and its modules. The output folder:
//!
//! ```text
//! OUT/results/<id>.json   ResultDoc, pretty JSON (also for entries that could not be judged)
//! OUT/traces/<id>.json    TracesDoc, when traces are kept and the entry was judged
//! OUT/leaderboard.json    LeaderboardDoc over every entry, written last
//! ```
//!
//! A sharded batch (`shard: Some(K/N)`, [`shard`]) judges the entries of shard K alone and
//! writes `OUT/shard.json` last instead of the leaderboard; [`merge`] checks N shard folders
//! and writes the leaderboard of them all, byte for byte the unsharded batch's.
//!
//! Two entries, one good and one broken, judged twice (the second time nothing is judged):
//!
//! ```
//! use armbench_batch::{BatchOptions, run_batch};
//! use armbench_core::evaluation::Verdict;
//!
//! let tmp = tempfile::tempdir()?;
//! let entries = tmp.path().join("entries");
//! for (id, module) in [("pid", include_str!("../../../sample-controllers/pid-wat/pid.wat")), ("broken", "(module")] {
//!     std::fs::create_dir_all(entries.join(id))?;
//!     std::fs::write(entries.join(id).join("c.wat"), module)?;
//!     std::fs::write(entries.join(id).join("entry.json"), format!(r#"{{"name": "{id}", "r1": "c.wat"}}"#))?;
//! }
//! let options = BatchOptions { noise: false, keep_traces: false, ..BatchOptions::new(&entries, tmp.path().join("out")) };
//! let summary = run_batch(&options, &|progress| eprintln!("{progress}"))?;
//! assert_eq!((summary.count(Verdict::Valid), summary.count(Verdict::NotJudged)), (1, 1));
//! assert!(summary.leaderboard.as_ref().is_some_and(|l| l.is_file()));
//! let again = run_batch(&options, &|_| {})?;
//! assert_eq!((again.judged(), again.reused()), (0, 2));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Nothing is lost and nothing is done twice: every file is written atomically, and a result
//! is reused when the inputs it records ([`ResultInputs`](armbench_results::ResultInputs): the scoring revision, the options
//! that change results, the SHA-256 of the manifest and of both modules) are the current ones
//! (and, when traces are kept, its traces record the same). A batch killed half-way and
//! started again judges only what is missing and ends with the same leaderboard, byte for
//! byte. Turning traces on or off changes no result, so it re-judges nothing that has traces.
//! (An entry whose manifest or module files cannot be read, and an internal error, record no
//! hashes: they are looked at again every time, which costs next to nothing.) A result's bytes
//! depend only on its entry: not on the thread count, the folders' locations, or the other
//! entries.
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
pub mod merge;
pub mod reveal;
pub mod shard;
mod store;

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

pub use console::ConsoleProgress;
pub use entries::{EntryFolder, FolderProblem, check_inside, entry_id, list_entries, unique_ids};
pub use manifest::{MANIFEST_FILE, Manifest, ManifestError, ManifestProblem, load_manifest};
pub use merge::{MergeError, MergeOptions, MergeProgress, MergeSummary, run_merge};
pub use reveal::{RevealError, RevealOptions, RevealSummary, run_reveal};
pub use shard::{SHARD_FILE, Shard, ShardError, ShardKey, ShardKeyError, entry_inputs, shard_of};
pub use store::{LOCK_FILE, TEMP_PREFIX, write_atomic};

use armbench_core::evaluation::{DEFAULT_SUBSTEPS, Integrator, Judge, JudgeOptions, Verdict};
use armbench_core::secret::Scenario;
use armbench_results::sanitise::{self, MAX_NAME_CHARS, MAX_REASON_CHARS};
use armbench_results::{LeaderboardDoc, RankOptions, ResultDoc};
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
    /// How the plant is integrated (exact per spring segment for a competition).
    pub integrator: Integrator,
    /// RK4 sub-steps per sample, with `Integrator::Rk4`.
    pub substeps: usize,
    /// Write `traces/<id>.json` for the web page's plots. Never on a secret scenario: the
    /// traces would show its timeline (and the site's plots are on the benchmark's 0–55 s).
    pub keep_traces: bool,
    /// The measurement noise's seed (the benchmark's is [`armbench_core::noise::BENCHMARK_SEED`]);
    /// a secret scenario brings its own.
    pub noise_seed: u64,
    /// `None`: the standard scenario; or the organisers' secret scenario for official judging.
    pub secret: Option<Scenario>,
    /// Audit every entry for knowledge of the schedule or the noise.
    pub audit: bool,
    /// Judge every entry's costs on this many more noise seeds (the same for all), to mark ties.
    pub seeds: usize,
    /// The linear analysis of every entry's controllers ([`JudgeOptions::margins`]); a result
    /// judged without it is never reused for a batch with it, nor the other way round.
    pub margins: bool,
    /// Entries judged at once; `None`: rayon's thread count.
    pub jobs: Option<usize>,
    /// Judge only this shard's entries and write `shard.json` instead of the leaderboard.
    pub shard: Option<Shard>,
    /// Sign the shard's `shard.json` with this key (the merge checks it with the same key).
    pub shard_key: Option<ShardKey>,
    /// Leave duplicates (R1 and R2 byte for byte an earlier-submitted entry's) out of the
    /// ranking; off by default: they rank, marked, after their original when tied with it.
    /// How the leaderboard ranks, not how entries are judged: results are reused either way.
    pub drop_duplicates: bool,
}

impl BatchOptions {
    /// The competition's settings: noise on, the default integrator, traces kept.
    pub fn new(entries_dir: impl Into<PathBuf>, out_dir: impl Into<PathBuf>) -> Self {
        BatchOptions {
            entries_dir: entries_dir.into(),
            out_dir: out_dir.into(),
            noise: true,
            integrator: Integrator::default(),
            substeps: DEFAULT_SUBSTEPS,
            keep_traces: true,
            noise_seed: armbench_core::noise::BENCHMARK_SEED,
            secret: None,
            audit: false,
            seeds: 0,
            margins: true,
            jobs: None,
            shard: None,
            shard_key: None,
            drop_duplicates: false,
        }
    }

    /// The scenario every entry is judged on.
    pub fn scenario(&self) -> Scenario {
        self.secret.clone().unwrap_or_else(|| Scenario::standard(self.noise_seed))
    }

    /// How the leaderboard ranks.
    pub fn rank_options(&self) -> RankOptions {
        RankOptions { drop_duplicates: self.drop_duplicates }
    }

    pub fn judge_options(&self) -> JudgeOptions {
        JudgeOptions {
            noise: self.noise,
            integrator: self.integrator,
            substeps: self.substeps,
            keep_traces: self.keep_traces && self.secret.is_none(),
            noise_seed: self.noise_seed,
            audit: self.audit,
            seeds: self.seeds,
            margins: self.margins,
            // A ranking marks copies by it, whatever else is skipped.
            fingerprint: true,
        }
    }
}

/// Why a batch could not run to the end. Entries never cause one: they get verdicts.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error("entries folder {}: {source}", .path.display())]
    EntriesDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("output folder {}: {source}", .path.display())]
    OutDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("starting the WebAssembly engine: {0:#}")]
    Engine(#[source] anyhow::Error),
    /// Entries were judged, but their files or the leaderboard could not be written.
    #[error(
        "{failed} of {total} entries could not be written (first: {first}); the leaderboard was not written, run the batch again to finish"
    )]
    Write { failed: usize, total: usize, first: String },
    #[error("the leaderboard {} could not be written: {source}", .path.display())]
    Leaderboard {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A shard's entries were written, but not its `shard.json`: run the shard again to finish.
    #[error("the shard file {} could not be written: {source}; run the shard again to finish it", .path.display())]
    ShardFile {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// One entry done.
#[derive(Debug, Clone, PartialEq)]
pub struct EntryReport {
    pub id: String,
    pub name: String,
    pub team: Option<String>,
    pub verdict: Verdict,
    pub k_total: Option<f64>,
    /// Why it does not rank (empty when valid), as in the leaderboard.
    pub reasons: Vec<String>,
    /// Why it was disqualified or not judged, as the result document says.
    pub disqualified_reason: Option<String>,
    /// Its stored result was reused, not judged again.
    pub reused: bool,
    /// The audit flagged it for the organisers to review (never part of the verdict).
    pub audit_flagged: bool,
    /// The judge failed, not the entry (its compile workers failed twice, say): its result
    /// records no verdict and no hashes, and the next batch judges it again.
    pub internal_error: bool,
    /// Failures of the judge's machine that a compile worker's retry got past, each one line
    /// ([`submission::Retried`]); never part of the result.
    pub compile_retries: Vec<String>,
    pub elapsed: Duration,
}

impl EntryReport {
    /// The entry's texts [sanitised](sanitise::one_line), a stored result's too: the report's
    /// lines go to a terminal.
    pub fn new(id: String, result: &ResultDoc, reused: bool, elapsed: Duration) -> Self {
        EntryReport {
            id,
            name: sanitise::one_line(&result.entry.name, MAX_NAME_CHARS),
            team: result.entry.team.as_deref().map(|t| sanitise::one_line(t, MAX_NAME_CHARS)),
            verdict: result.verdict,
            k_total: result.k_total,
            reasons: result.reasons(),
            disqualified_reason: result.disqualified.as_ref().map(|d| sanitise::one_line(&d.reason, MAX_REASON_CHARS)),
            reused,
            audit_flagged: result.audit.as_ref().is_some_and(|a| a.flagged),
            internal_error: false,
            compile_retries: Vec::new(),
            elapsed,
        }
    }

    /// `team/name`, or the name alone.
    pub fn label(&self) -> String {
        match &self.team {
            Some(team) => format!("{team}/{}", self.name),
            None => self.name.clone(),
        }
    }
}

impl fmt::Display for EntryReport {
    /// `K_total 182.6 (valid)`, `K_total 173.0 (requirement missed: …)`, `not judged: …`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.verdict {
            Verdict::Valid => match self.k_total {
                Some(k) => write!(f, "K_total {k:.1} (valid)"),
                None => write!(f, "valid"),
            },
            Verdict::RequirementMissed => {
                match self.k_total {
                    Some(k) => write!(f, "K_total {k:.1} (requirement missed")?,
                    None => write!(f, "no K_total (requirement missed")?,
                }
                if let Some(first) = self.reasons.first() {
                    write!(f, ": {first}")?;
                    if self.reasons.len() > 1 {
                        write!(f, "; {} more", self.reasons.len() - 1)?;
                    }
                }
                write!(f, ")")
            }
            Verdict::Disqualified | Verdict::NotJudged => {
                write!(f, "{}: {}", self.verdict.label(), self.disqualified_reason.as_deref().unwrap_or_default())
            }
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
    /// `[3/20] team-x/name: K_total 182.6 (valid)`, with ` [flagged by the audit for review]`
    /// for a flagged entry, ` [reused]` for a reused result and ` [compile worker retried after:
    /// R1 c.wat: …]` for a compile worker's failure that a retry got past.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Progress::Started { total } => write!(f, "judging {total} entries"),
            Progress::Entry { done, total, report } => {
                write!(f, "[{done}/{total}] {}: {report}", report.label())?;
                if report.audit_flagged {
                    write!(f, " {AUDIT_FLAG_MARK}")?;
                }
                if report.reused {
                    write!(f, " [reused]")?;
                }
                if !report.compile_retries.is_empty() {
                    write!(f, " [{RETRY_MARK} {}]", report.compile_retries.join("; "))?;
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
    /// `leaderboard.json`; `None` for a shard, which writes its `shard.json` instead.
    pub leaderboard: Option<PathBuf>,
    /// The shard judged and its `shard.json`, for a sharded batch.
    pub shard: Option<(Shard, PathBuf)>,
    /// Entries in the entries folder (all shards').
    pub batch_entries: usize,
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
    /// Entries with this verdict.
    pub fn count(&self, verdict: Verdict) -> usize {
        self.reports.iter().filter(|r| r.verdict == verdict).count()
    }
    /// Ids of the entries the audit flagged, in id order.
    pub fn flagged(&self) -> Vec<&str> {
        self.reports.iter().filter(|r| r.audit_flagged).map(|r| r.id.as_str()).collect()
    }
    /// Ids of the entries the judge failed on (no verdict recorded: the next batch judges them
    /// again), in id order.
    pub fn internal_errors(&self) -> Vec<&str> {
        self.reports.iter().filter(|r| r.internal_error).map(|r| r.id.as_str()).collect()
    }
    /// Entries judged in this batch per second of the whole batch.
    pub fn entries_per_second(&self) -> f64 {
        self.judged() as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

impl fmt::Display for BatchSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.shard {
            Some((shard, _)) => write!(f, "batch shard {shard}: {} of {} entries", self.entries(), self.batch_entries)?,
            None => write!(f, "batch: {} entries", self.entries())?,
        }
        write!(
            f,
            ", {} judged, {} reused, in {:.1} s ({:.2} entries/s judged); \
             {} valid, {} requirement missed, {} disqualified, {} not judged; ",
            self.judged(),
            self.reused(),
            self.elapsed.as_secs_f64(),
            self.entries_per_second(),
            self.count(Verdict::Valid),
            self.count(Verdict::RequirementMissed),
            self.count(Verdict::Disqualified),
            self.count(Verdict::NotJudged),
        )?;
        write_flagged(f, &self.flagged())?;
        let internal = self.internal_errors();
        if !internal.is_empty() {
            let errors = if internal.len() == 1 { "error" } else { "errors" };
            write!(
                f,
                "{} internal {errors} of the judge, recorded without a verdict and judged again when the batch is run again ({}); ",
                internal.len(),
                named(&internal)
            )?;
        }
        match (&self.leaderboard, &self.shard) {
            (Some(path), _) => write!(f, "leaderboard {}", path.display()),
            (None, Some((shard, path))) => write!(
                f,
                "shard file {} (no leaderboard: `armbench merge` the {} shard folders)",
                path.display(),
                shard.count()
            ),
            (None, None) => write!(f, "no leaderboard"),
        }
    }
}

/// What an entry's progress line ends with when the audit flagged it.
pub const AUDIT_FLAG_MARK: &str = "[flagged by the audit for review]";

/// What opens the note on an entry's progress line when a compile worker had to be retried.
pub const RETRY_MARK: &str = "compile worker retried after:";

/// Ids named in a summary's list of flagged entries at most; the rest are counted.
const FLAGGED_NAMED: usize = 10;

/// `2 flagged by the audit for review (a, b)`: the ids named up to a bound, the rest counted.
pub(crate) fn flagged_list(ids: &[&str]) -> String {
    format!("{} flagged by the audit for review ({})", ids.len(), named(ids))
}

/// `a, b, c and 2 more`: ids named up to a bound, the rest counted.
fn named(ids: &[&str]) -> String {
    let named = ids.iter().take(FLAGGED_NAMED).copied().collect::<Vec<_>>().join(", ");
    let more = ids.len().saturating_sub(FLAGGED_NAMED);
    let more = if more > 0 { format!(" and {more} more") } else { String::new() };
    format!("{named}{more}")
}

/// [`flagged_list`] and `; `, or nothing when none is flagged: the summary lines of a batch and
/// a merge.
pub(crate) fn write_flagged(f: &mut fmt::Formatter<'_>, ids: &[&str]) -> fmt::Result {
    if ids.is_empty() {
        return Ok(());
    }
    write!(f, "{}; ", flagged_list(ids))
}

fn out_error(path: &Path, source: std::io::Error) -> BatchError {
    BatchError::OutDir { path: path.to_path_buf(), source }
}

fn out_problem(path: &Path, problem: &str) -> BatchError {
    out_error(path, std::io::Error::other(problem.to_string()))
}

/// `path` made absolute with every symbolic link resolved, also when its last components do
/// not exist yet: its nearest existing ancestor canonicalised, the rest appended (`..` taken
/// lexically, which is what it will mean once the missing folders are created).
pub(crate) fn resolve(path: &Path) -> std::io::Result<PathBuf> {
    let absolute = std::path::absolute(path)?;
    let mut missing = Vec::new();
    let mut existing = absolute.as_path();
    let mut resolved = loop {
        match existing.canonicalize() {
            Ok(p) => break p,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let (Some(parent), Some(last)) = (existing.parent(), existing.components().next_back()) else {
                    return Err(e);
                };
                missing.push(last);
                existing = parent;
            }
            Err(e) => return Err(e),
        }
    };
    for component in missing.into_iter().rev() {
        match component {
            std::path::Component::ParentDir => {
                resolved.pop();
            }
            std::path::Component::CurDir => {}
            other => resolved.push(other),
        }
    }
    Ok(resolved)
}

/// Refuses an output folder that is the entries folder (canonical), inside it (its folders
/// would be listed as entries, or it would write into an entry) or around it.
pub(crate) fn check_out_dir(out: &Path, entries_dir: &Path) -> Result<(), BatchError> {
    let resolved = resolve(out).map_err(|e| out_error(out, e))?;
    if resolved == entries_dir {
        Err(out_problem(out, "is the entries folder; give another one"))
    } else if resolved.starts_with(entries_dir) {
        Err(out_problem(out, "is inside the entries folder; give one outside it"))
    } else if entries_dir.starts_with(&resolved) {
        Err(out_problem(out, "holds the entries folder; give one outside it"))
    } else {
        Ok(())
    }
}

/// Judges every entry of `options.entries_dir` into `options.out_dir` (see the module docs),
/// calling `progress` as entries finish (from several threads, one call at a time).
pub fn run_batch(
    options: &BatchOptions,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<BatchSummary, BatchError> {
    let start = Instant::now();
    let entries_error = |source| BatchError::EntriesDir { path: options.entries_dir.clone(), source };
    let entries_dir = options.entries_dir.canonicalize().map_err(entries_error)?;
    if !entries_dir.is_dir() {
        return Err(entries_error(std::io::Error::other("not a folder")));
    }
    let out = &options.out_dir;
    // Before anything is created: a refused folder is left as it was.
    check_out_dir(out, &entries_dir)?;
    for dir in [out.clone(), out.join("results"), out.join("traces")] {
        std::fs::create_dir_all(&dir).map_err(|e| out_error(&dir, e))?;
    }
    let out_canonical = out.canonicalize().map_err(|e| out_error(out, e))?;
    let _lock = store::OutputLock::acquire(out)
        .map_err(|e| out_problem(out, &format!("cannot lock: {e}")))?
        .ok_or_else(|| out_problem(out, "another batch is writing to it"))?;
    store::remove_leftovers(out).map_err(|e| out_error(out, e))?;
    // The leaderboard is replaced at the end: only if it is one this judge wrote.
    let leaderboard_path = out.join(LEADERBOARD_FILE);
    store::check_own_or_absent(&leaderboard_path).map_err(|e| out_error(&leaderboard_path, e))?;
    // A shard's document vouches for a finished shard: gone until this one has finished. A
    // shard writes no leaderboard, and leaves none of an earlier batch that would not be its.
    let mut stale = vec![out.join(SHARD_FILE)];
    if options.shard.is_some() {
        stale.push(leaderboard_path);
    }
    for path in stale {
        store::remove_own_document(&path).map_err(|e| out_error(&path, e))?;
    }
    let listed = list_entries(&entries_dir, Some(&out_canonical)).map_err(entries_error)?;
    let engine = WasmEngine::new().map_err(BatchError::Engine)?;
    let batch_total = listed.len();
    // A shard records what every entry of the batch was read from, before judging, so that
    // the merge can tell shards judged from different copies of the entries folder apart.
    let batch_entries: Vec<armbench_results::BatchEntryDoc> = match options.shard {
        Some(_) => {
            use rayon::prelude::*;
            let limit = engine.limits().max_module_bytes;
            listed.par_iter().map(|f| entry_inputs(&entries_dir, f, limit)).collect()
        }
        None => Vec::new(),
    };
    let folders: Vec<EntryFolder> = match options.shard {
        Some(shard) => listed.into_iter().filter(|f| shard.holds(&f.id)).collect(),
        None => listed,
    };
    let total = folders.len();

    let judge = Judge::on(options.judge_options(), options.scenario());
    // The example PID on the same scenario and options (no audit or spread, which the
    // comparison does not use): one native evaluation per batch.
    let example = judge.evaluate_example();
    let ctx = judging::Context { entries_dir: &entries_dir, out_dir: out, engine: &engine, judge: &judge, example: Some(&example) };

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
    let (leaderboard, shard) = match options.shard {
        None => (Some(write_leaderboard(out, &ranked, options.rank_options())?), None),
        Some(shard) => {
            let entries: Vec<(String, bool)> = ranked.iter().map(|(id, _, traces)| (id.clone(), *traces)).collect();
            let path = out.join(SHARD_FILE);
            let shard_error = |source| BatchError::ShardFile { path: path.clone(), source };
            let doc = shard::shard_doc(shard, out, options, batch_entries, &entries).map_err(shard_error)?;
            shard::write_shard_doc(out, &doc).map_err(shard_error)?;
            (None, Some((shard, path)))
        }
    };
    Ok(BatchSummary { reports, elapsed: start.elapsed(), leaderboard, shard, batch_entries: batch_total })
}

/// Ranks `results` (`(id, result, has_traces)`, in the entries folder's order) and writes
/// `out_dir/leaderboard.json` atomically: the one leaderboard writer of a batch and a merge.
pub fn write_leaderboard(
    out_dir: &Path,
    results: &[(String, ResultDoc, bool)],
    rank: RankOptions,
) -> Result<PathBuf, BatchError> {
    let leaderboard = LeaderboardDoc::rank_with(results, rank);
    let leaderboard_path = out_dir.join(LEADERBOARD_FILE);
    let leaderboard_error = |source| BatchError::Leaderboard { path: leaderboard_path.clone(), source };
    let mut bytes = serde_json::to_vec_pretty(&leaderboard).map_err(|e| leaderboard_error(e.into()))?;
    bytes.push(b'\n');
    write_atomic(&leaderboard_path, &bytes).map_err(leaderboard_error)?;
    Ok(leaderboard_path)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A valid result with K_total 182.6, flagged by the audit or not.
    fn audited(flagged: bool) -> ResultDoc {
        let entry = armbench_results::EntryDoc {
            name: "PID".into(),
            team: Some("team".into()),
            source_url: None,
            r1: armbench_results::ModuleDoc { source: "pid.wasm".into(), sha256: None },
            r2: armbench_results::ModuleDoc { source: "pid.wasm".into(), sha256: None },
            same_controller: true,
            manifest_sha256: None,
            submitted_at: None,
        };
        let options = armbench_results::OptionsDoc::from(armbench_core::evaluation::JudgeOptions::default());
        let mut r = ResultDoc::not_judged(entry, options, armbench_results::ScenarioDoc::standard(), String::new());
        r.verdict = Verdict::Valid;
        r.valid = true;
        r.disqualified = None;
        r.k_total = Some(182.6);
        r.audit = Some(armbench_results::AuditDoc { flagged, key: "public".into(), tests: Vec::new() });
        r
    }

    #[test]
    fn the_merge_s_lines_name_the_entries_the_audit_flagged() {
        let shard: Shard = "1/4".parse().unwrap();
        let line = |flagged: &[&str]| {
            merge::MergeProgress::Shard { done: 2, total: 4, dir: Path::new("S/1"), shard, entries: 5, flagged }.to_string()
        };
        assert_eq!(line(&[]), "[2/4] shard 1/4 (S/1): 5 entries");
        assert_eq!(
            line(&["cheat-a", "cheat-b"]),
            "[2/4] shard 1/4 (S/1): 5 entries, 2 flagged by the audit for review (cheat-a, cheat-b)"
        );
        let summary = |flagged: Vec<String>| {
            merge::MergeSummary {
                shards: 4,
                entries: 22,
                verdicts: [20, 1, 1, 0],
                flagged,
                elapsed: Duration::from_secs(1),
                leaderboard: PathBuf::from("OUT/leaderboard.json"),
            }
            .to_string()
        };
        let flagged = summary(vec!["cheat-a".into()]);
        assert!(
            flagged.ends_with("0 not judged; 1 flagged by the audit for review (cheat-a); leaderboard OUT/leaderboard.json"),
            "{flagged}"
        );
        assert!(summary(Vec::new()).ends_with("0 not judged; leaderboard OUT/leaderboard.json"));
    }

    #[test]
    fn the_progress_lines_and_the_summary_name_the_entries_the_audit_flagged() {
        let report = |id: &str, flagged| EntryReport::new(id.into(), &audited(flagged), false, Duration::ZERO);
        let (flagged, honest) = (report("cheat", true), report("honest", false));
        let line = |r: &EntryReport| console::line(Progress::Entry { done: 1, total: 2, report: r });
        assert_eq!(line(&flagged), "[1/2] team/PID: K_total 182.6 (valid) [flagged by the audit for review]");
        assert_eq!(line(&honest), "[1/2] team/PID: K_total 182.6 (valid)");
        let summary = |reports| BatchSummary {
            reports,
            elapsed: Duration::from_secs(1),
            leaderboard: None,
            shard: None,
            batch_entries: 2,
        };
        let both = summary(vec![flagged.clone(), honest.clone()]).to_string();
        assert!(both.contains("; 1 flagged by the audit for review (cheat); "), "{both}");
        let none = summary(vec![honest]).to_string();
        assert!(!none.contains("flagged"), "{none}");
        let many: Vec<EntryReport> = (0..12).map(|i| report(&format!("c{i:02}"), true)).collect();
        let many = summary(many).to_string();
        assert!(many.contains("12 flagged by the audit for review (c00, c01, c02, c03, c04, c05, c06, c07, c08, c09 and 2 more)"), "{many}");
    }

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
        let report = |id: &str| summary.reports.iter().find(|r| r.id == id).unwrap().clone();
        assert_eq!(report("panics-0a1b").verdict, Verdict::NotJudged);
        assert_eq!(report("panics-0a1b").to_string(), "not judged: internal error: injected for panics-0a1b");
        assert_eq!(report("fine").verdict, Verdict::NotJudged);
        assert!(report("fine").to_string().contains("not a WebAssembly module"), "{}", report("fine"));
        let results = tmp.path().join("out/results");
        let stored: ResultDoc =
            serde_json::from_slice(&std::fs::read(results.join("panics-0a1b.json")).unwrap()).unwrap();
        assert!(!stored.inputs().complete(), "an internal error records no hashes");
        let board: LeaderboardDoc =
            serde_json::from_slice(&std::fs::read(summary.leaderboard.as_ref().unwrap()).unwrap()).unwrap();
        assert_eq!(board.entries.len(), 2);

        judging::PANIC_FOR.lock().unwrap().clear();
        let again = run_batch(&options, &|_| {}).unwrap();
        assert_eq!((again.judged(), again.reused()), (1, 1), "the internal error is not reused");
    }
}
