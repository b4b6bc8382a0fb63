//! `armbench merge OUT_0 … OUT_{N-1} --out OUT [--entries ENTRIES] [--shard-key FILE]`: the
//! shard folders of a sharded batch ([`crate::shard`]) checked and joined into one output
//! folder with its leaderboard.
//!
//! A shard folder may have travelled between machines, so nothing in it is taken on trust.
//! The merge refuses, with one line naming what and where, unless the folders are exactly the
//! N shards of one batch: every folder holds a finished shard (`shard.json`, written last by
//! the shard), signed with the shard key when one is given (HMAC-SHA256, compared in constant
//! time; an unsigned shard is refused then, a signed one without the key); every entry id it
//! names is an id as the batch makes them (a plain file name: no separator, no `..`), so no
//! path it leads to leaves the output folder; all shards have the same N, scoring revision
//! (this judge's), options, scenario, traces setting and entries, each entry with the same
//! input hashes (shards judged from different copies of the entries folder disagree there);
//! every shard 0..N-1 is given once; every entry of the batch was judged by exactly one shard,
//! the one the assignment gives it; every result and traces file is the one its shard wrote
//! (SHA-256 as `shard.json` records it), records the shard's options and scenario and the
//! entry's input hashes, and its traces record the result's inputs. With `--entries`, the
//! entries folder is listed and read again: an entry added, removed or changed since the
//! shards read it is refused. The output folder must not be a shard folder or the entries
//! folder, nor lie inside or hold it, and may hold no result or traces but the batch's.
//! Nothing is written before all of that is checked.
//!
//! Then the results and traces are placed in `OUT/results` and `OUT/traces` (hard links when
//! the folders share a file system, copies otherwise; each placed atomically, and hashed again
//! where it lands before it takes its name) and `OUT/leaderboard.json` is written by the batch's
//! own writer over the entries in the batch's order, so that it is byte for byte the
//! leaderboard of the same batch on one machine. Entries that could not be judged count as
//! judged: they are on the leaderboard with their reason, as in an unsharded batch. A merge
//! can be run again; it gives the same files.

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use armbench_core::evaluation::Verdict;
use armbench_results::entry_id::is_valid_entry_id;
use armbench_results::sanitise::{self, MAX_FRAGMENT_CHARS};
use armbench_results::{
    BatchEntryDoc, OptionsDoc, ResultDoc, ResultInputs, SCORING_REVISION, SHARD_ASSIGNMENT, SHARD_SCHEMA,
    ScenarioDoc, ShardDoc, ShardEntryDoc,
};

use crate::entries::list_entries;
use crate::manifest::MANIFEST_FILE;
use crate::shard::{SHARD_FILE, Shard, ShardKey, entry_inputs, sha256_file};
use crate::store::{self, EntryFiles, LOCK_FILE, OutputLock, TEMP_PREFIX};
use crate::submission::sha256_hex;
use crate::{BatchError, LEADERBOARD_FILE, write_leaderboard};

/// Entries named in one message at most; the rest are counted.
const NAMED: usize = 10;

/// What to merge, and where to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergeOptions {
    /// The shard folders (`armbench batch … --out DIR --shard K/N`), in any order.
    pub shard_dirs: Vec<PathBuf>,
    /// Created if missing; must not be one of the shard folders.
    pub out_dir: PathBuf,
    /// The entries folder the shards judged: listed and read again, so that an entry added,
    /// removed or changed after the shards ran is refused rather than left off.
    pub entries_dir: Option<PathBuf>,
    /// The key every `shard.json` must be signed with (`armbench batch … --shard-key`).
    pub shard_key: Option<ShardKey>,
    /// Leave duplicates out of the ranking, as `armbench batch --drop-duplicates` (a ranking
    /// option: the shards do not record it, so give the merge what the batch would get).
    pub drop_duplicates: bool,
}

impl MergeOptions {
    /// Merges `shard_dirs` into `out_dir`, without an entries folder or a key, duplicates ranked.
    pub fn new(shard_dirs: Vec<PathBuf>, out_dir: impl Into<PathBuf>) -> Self {
        MergeOptions { shard_dirs, out_dir: out_dir.into(), entries_dir: None, shard_key: None, drop_duplicates: false }
    }
}

/// Why a merge wrote nothing (or, for [`MergeError::Write`], did not finish writing).
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error(
        "no shard folders given: merge the N folders of `armbench batch ENTRIES --out DIR --shard K/N`"
    )]
    NoShards,
    /// A folder that is not a finished shard.
    #[error("{}: {problem}", .dir.display())]
    ShardDir { dir: PathBuf, problem: String },
    /// Two shards that are not of one batch.
    #[error(
        "shards of different batches: {} (shard {shard}) has {what} {value}, but {} (shard {first_shard}) has {first_value}; merge the shards of one batch",
        .dir.display(), .first_dir.display()
    )]
    Mixed {
        what: &'static str,
        first_dir: PathBuf,
        first_shard: Shard,
        first_value: String,
        dir: PathBuf,
        shard: Shard,
        value: String,
    },
    #[error("shard {shard} is given twice: {} and {}", .first.display(), .second.display())]
    DuplicateShard {
        shard: Shard,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("{}", missing_shards(.shards, .entries))]
    MissingShards {
        shards: Vec<Shard>,
        entries: Vec<String>,
    },
    #[error(
        "entry {id} was judged twice: by shard {first_shard} ({}) and shard {second_shard} ({})",
        .first_dir.display(), .second_dir.display()
    )]
    DuplicateEntry {
        id: String,
        first_shard: Shard,
        first_dir: PathBuf,
        second_shard: Shard,
        second_dir: PathBuf,
    },
    #[error("{} of the batch judged by no shard: {}", counted(.ids.len(), "entry", "entries"), list(.ids, NAMED))]
    MissingEntries { ids: Vec<String> },
    #[error("{} (shard {shard}) judged {}, which {} not in the batch's entries", .dir.display(), list(.ids, NAMED), if .ids.len() == 1 { "is" } else { "are" })]
    UnknownEntries {
        dir: PathBuf,
        shard: Shard,
        ids: Vec<String>,
    },
    /// Shards that read an entry from different files.
    #[error(
        "shards judged from different entries folders: {} (shard {shard}) read entry {id} as {inputs}, but {} (shard {first_shard}) as {first_inputs} (another copy of the folder, or the entry changed while the shards ran); judge every shard from one entries folder",
        .dir.display(), .first_dir.display()
    )]
    DifferentEntries {
        first_dir: PathBuf,
        first_shard: Shard,
        first_inputs: String,
        dir: PathBuf,
        shard: Shard,
        inputs: String,
        id: String,
    },
    /// A shard that claims an entry the assignment gives to another shard.
    #[error(
        "{} (shard {shard}) claims entry {id}, which is shard {owner}'s by the assignment (SHA-256 of the id modulo {}): its shard.json is not as a shard writes it",
        .dir.display(), .shard.count()
    )]
    WrongShard {
        dir: PathBuf,
        shard: Shard,
        id: String,
        owner: Shard,
    },
    /// `--entries`: the entries folder is not the one the shards judged.
    #[error("entries folder {}: {problem}", .path.display())]
    EntriesDir { path: PathBuf, problem: String },
    /// A result or traces file of a shard that is not as its shard left it.
    #[error("{}: {problem}", .path.display())]
    Entry { path: PathBuf, problem: String },
    #[error("output folder {}: {problem}", .path.display())]
    OutDir { path: PathBuf, problem: String },
    /// The checks passed, but the merged files could not all be written: run the merge again.
    #[error("{} could not be written: {source}; run the merge again", .path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl MergeError {
    /// The shards were fine; writing the merged folder failed.
    pub fn is_write_failure(&self) -> bool {
        matches!(self, MergeError::Write { .. })
    }
}

/// `1 entry`, `2 entries`.
fn counted(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// `shard 2/4 is missing (no folder given holds it): its 5 entries were not judged (a, b, …);
/// run `armbench batch ENTRIES --out DIR --shard 2/4` and merge again`.
fn missing_shards(shards: &[Shard], entries: &[String]) -> String {
    let one = shards.len() == 1;
    let named = if entries.is_empty() {
        String::new()
    } else {
        format!(" ({})", list(entries, NAMED))
    };
    format!(
        "{} {} missing (no folder given holds {}): {} {} not judged{named}; run `armbench batch ENTRIES --out DIR --shard {}` {}and merge again",
        if one { "shard" } else { "shards" },
        list(shards, usize::MAX),
        if one { "it" } else { "them" },
        if one { "its" } else { "their" },
        counted(entries.len(), "entry was", "entries were"),
        if one {
            shards[0].to_string()
        } else {
            "K/N".into()
        },
        if one { "" } else { "for each " },
    )
}

/// At most `named` items, then `and N more`.
fn list<T: fmt::Display>(items: &[T], named: usize) -> String {
    let mut text: Vec<String> = items.iter().take(named).map(|i| i.to_string()).collect();
    if items.len() > named {
        text.push(format!("and {} more", items.len() - named));
    }
    text.join(", ")
}

/// One shard folder read and checked.
#[derive(Debug, Clone, Copy)]
pub enum MergeProgress<'a> {
    /// `[2/4] shard 1/4 (DIR): 5 entries`
    Shard {
        done: usize,
        total: usize,
        dir: &'a Path,
        shard: Shard,
        entries: usize,
        /// Ids of its entries the audit flagged for review, in id order.
        flagged: &'a [&'a str],
    },
}

impl fmt::Display for MergeProgress<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MergeProgress::Shard {
                done,
                total,
                dir,
                shard,
                entries,
                flagged,
            } => {
                write!(
                    f,
                    "[{done}/{total}] shard {shard} ({}): {entries} entries",
                    dir.display()
                )?;
                match flagged {
                    [] => Ok(()),
                    ids => write!(f, ", {}", crate::flagged_list(ids)),
                }
            }
        }
    }
}

/// A merge that ran to the end.
#[derive(Debug, Clone)]
pub struct MergeSummary {
    pub shards: usize,
    pub entries: usize,
    /// Entries per verdict, in [`Verdict`] order: valid, requirement missed, disqualified, not judged.
    pub verdicts: [usize; 4],
    /// Ids of the entries the audit flagged for review, in the batch's order.
    pub flagged: Vec<String>,
    pub elapsed: Duration,
    pub leaderboard: PathBuf,
}

impl MergeSummary {
    /// Entries merged per second of the whole merge.
    pub fn entries_per_second(&self) -> f64 {
        self.entries as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

impl fmt::Display for MergeSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [valid, missed, disqualified, not_judged] = self.verdicts;
        write!(
            f,
            "merge: {} entries from {} shards in {:.2} s ({:.1} entries/s); {valid} valid, {missed} requirement missed, \
             {disqualified} disqualified, {not_judged} not judged; ",
            self.entries,
            self.shards,
            self.elapsed.as_secs_f64(),
            self.entries_per_second(),
        )?;
        let flagged: Vec<&str> = self.flagged.iter().map(String::as_str).collect();
        crate::write_flagged(f, &flagged)?;
        write!(f, "leaderboard {}", self.leaderboard.display())
    }
}

fn verdict_slot(v: Verdict) -> usize {
    match v {
        Verdict::Valid => 0,
        Verdict::RequirementMissed => 1,
        Verdict::Disqualified => 2,
        Verdict::NotJudged => 3,
    }
}

struct ShardIn {
    dir: PathBuf,
    shard: Shard,
    doc: ShardDoc,
    /// Held while merging: a batch cannot rewrite the shard meanwhile.
    _lock: Option<OutputLock>,
}

fn shard_problem(dir: &Path, problem: impl Into<String>) -> MergeError {
    MergeError::ShardDir {
        dir: dir.to_path_buf(),
        problem: problem.into(),
    }
}

fn read_shard(dir: &Path, key: Option<&ShardKey>) -> Result<ShardIn, MergeError> {
    if !dir.is_dir() {
        return Err(shard_problem(
            dir,
            if dir.exists() {
                "not a folder"
            } else {
                "no such folder (has its shard run?)"
            },
        ));
    }
    let path = dir.join(SHARD_FILE);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(shard_problem(
                dir,
                format!(
                    "has no {SHARD_FILE}: its shard has not finished (run the same `armbench batch … --shard K/N` again: it resumes), or it is not a shard's folder"
                ),
            ));
        }
        Err(e) => {
            return Err(shard_problem(
                dir,
                format!("{SHARD_FILE} cannot be read: {e}"),
            ));
        }
    };
    #[derive(serde::Deserialize)]
    struct Schema {
        schema: String,
    }
    match serde_json::from_slice::<Schema>(&bytes) {
        Ok(s) if s.schema == SHARD_SCHEMA => {}
        Ok(s) => {
            return Err(shard_problem(
                dir,
                format!(
                    "{SHARD_FILE} is {:?}, this judge reads {SHARD_SCHEMA}: run the shard again with this judge (it reuses its results)",
                    sanitise::one_line(&s.schema, MAX_FRAGMENT_CHARS)
                ),
            ));
        }
        Err(e) => {
            return Err(shard_problem(
                dir,
                format!("{SHARD_FILE} is not a shard document: {e}"),
            ));
        }
    }
    let doc: ShardDoc = serde_json::from_slice(&bytes)
        .map_err(|e| shard_problem(dir, format!("{SHARD_FILE} is not a shard document: {e}")))?;
    // The signature first: with a key, nothing else of an unsigned or altered document is read.
    match (key, &doc.hmac_sha256) {
        (Some(key), Some(_)) if key.verifies(&doc) => {}
        (Some(_), Some(_)) => {
            return Err(shard_problem(
                dir,
                format!("{SHARD_FILE}'s signature is not the shard key's: it was changed after its shard wrote it, or signed with another key"),
            ));
        }
        (Some(_), None) => {
            return Err(shard_problem(
                dir,
                format!("{SHARD_FILE} is not signed, and the merge was given a shard key: run the shard with the same --shard-key"),
            ));
        }
        (None, Some(_)) => {
            return Err(shard_problem(
                dir,
                format!("{SHARD_FILE} is signed: give the merge the shard key (--shard-key FILE) to check it"),
            ));
        }
        (None, None) => {}
    }
    if doc.assignment != SHARD_ASSIGNMENT {
        return Err(shard_problem(
            dir,
            format!(
                "{SHARD_FILE} assigns entries by {:?}, this judge by {SHARD_ASSIGNMENT:?}",
                doc.assignment
            ),
        ));
    }
    let shard = Shard::new(doc.shard_index, doc.shard_count).map_err(|e| {
        shard_problem(
            dir,
            format!(
                "{SHARD_FILE}: shard {}/{}: {e}",
                doc.shard_index, doc.shard_count
            ),
        )
    })?;
    // Ids name files: `results/<id>.json` must stay in `results/`.
    let ids = doc.batch_entries.iter().map(|e| &e.id).chain(doc.entries.iter().map(|e| &e.id));
    if let Some(bad) = ids.clone().find(|id| !is_valid_entry_id(id)) {
        return Err(shard_problem(
            dir,
            format!(
                "{SHARD_FILE} names the entry {:?}, which is not an entry id (a plain file name of letters, digits, '.', '_', '-', not starting with '.'): no batch wrote it",
                sanitise::one_line(bad, MAX_FRAGMENT_CHARS)
            ),
        ));
    }
    let mut seen = std::collections::HashSet::new();
    if let Some(twice) = doc.batch_entries.iter().find(|e| !seen.insert(e.id.to_ascii_lowercase())) {
        return Err(shard_problem(
            dir,
            format!("{SHARD_FILE} lists the entry {} twice (ignoring case) among the batch's entries: no batch wrote it", twice.id),
        ));
    }
    Ok(ShardIn {
        dir: dir.to_path_buf(),
        shard,
        doc,
        _lock: None,
    })
}

fn options_text(o: &OptionsDoc) -> String {
    serde_json::to_string(o).unwrap_or_else(|_| format!("{o:?}"))
}

fn scenario_text(s: &ScenarioDoc) -> String {
    match &s.commitment_sha256 {
        Some(c) => format!("{} (commitment {c})", s.kind),
        None => s.kind.clone(),
    }
}

/// The first way `b`'s list of the batch's entries differs from `a`'s.
fn entries_text(this: &[String], other: &[String]) -> String {
    let missing = other.iter().find(|id| !this.contains(id));
    let extra = this.iter().find(|id| !other.contains(id));
    match (extra, missing) {
        (Some(id), _) => format!("{} entries, among them {id}", this.len()),
        (None, Some(id)) => format!("{} entries, without {id}", this.len()),
        (None, None) => format!("{} entries in another order", this.len()),
    }
}

/// `manifest 1a2b3c4d5e6f…, r1 …, r2 …`: what a shard read an entry from.
fn inputs_text(e: &BatchEntryDoc) -> String {
    let short = |h: &Option<String>| match h {
        Some(h) => format!("{}…", sanitise::one_line(h.get(..12).unwrap_or(h), 12)),
        None => "unread".into(),
    };
    format!(
        "manifest {}, r1 {}, r2 {}",
        short(&e.manifest_sha256),
        short(&e.r1_sha256),
        short(&e.r2_sha256)
    )
}

/// Refuses `b` unless it is of the same batch as `a`.
fn check_same_batch(a: &ShardIn, b: &ShardIn) -> Result<(), MergeError> {
    let mixed = |what, first_value: String, value: String| MergeError::Mixed {
        what,
        first_dir: a.dir.clone(),
        first_shard: a.shard,
        first_value,
        dir: b.dir.clone(),
        shard: b.shard,
        value,
    };
    let (x, y) = (&a.doc, &b.doc);
    if x.shard_count != y.shard_count {
        return Err(mixed(
            "shard count",
            x.shard_count.to_string(),
            y.shard_count.to_string(),
        ));
    }
    if x.scoring_revision != y.scoring_revision {
        return Err(mixed(
            "scoring revision",
            x.scoring_revision.to_string(),
            y.scoring_revision.to_string(),
        ));
    }
    if x.options != y.options {
        return Err(mixed(
            "options",
            options_text(&x.options),
            options_text(&y.options),
        ));
    }
    if x.scenario != y.scenario {
        return Err(mixed(
            "scenario",
            scenario_text(&x.scenario),
            scenario_text(&y.scenario),
        ));
    }
    if x.traces != y.traces {
        let t = |on: bool| {
            if on {
                "traces kept"
            } else {
                "no traces (--no-traces)"
            }
            .to_string()
        };
        return Err(mixed("traces", t(x.traces), t(y.traces)));
    }
    let ids = |d: &ShardDoc| d.batch_entries.iter().map(|e| e.id.clone()).collect::<Vec<_>>();
    let (x_ids, y_ids) = (ids(x), ids(y));
    if x_ids != y_ids {
        return Err(mixed(
            "entries folder",
            entries_text(&x_ids, &y_ids),
            entries_text(&y_ids, &x_ids),
        ));
    }
    if let Some((e, f)) = x.batch_entries.iter().zip(&y.batch_entries).find(|(e, f)| e != f) {
        return Err(MergeError::DifferentEntries {
            first_dir: a.dir.clone(),
            first_shard: a.shard,
            first_inputs: inputs_text(e),
            dir: b.dir.clone(),
            shard: b.shard,
            inputs: inputs_text(f),
            id: f.id.clone(),
        });
    }
    Ok(())
}

/// `path` made absolute and canonical where it exists (for comparing folders).
fn canonical(path: &Path) -> PathBuf {
    path.canonicalize()
        .or_else(|_| std::path::absolute(path))
        .unwrap_or_else(|_| path.to_path_buf())
}

/// One entry, checked: where its files are and its result as read.
struct Checked<'a> {
    entry: &'a ShardEntryDoc,
    dir: &'a Path,
    result: ResultDoc,
}

/// Reads a file of a shard folder that must be a regular file of its own (a symbolic link
/// there could make the merge read, and place, a file from anywhere).
fn read_regular(path: &Path, shard: Shard) -> Result<Vec<u8>, MergeError> {
    let problem = |problem: String| MergeError::Entry { path: path.to_path_buf(), problem };
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => {}
        Ok(_) => return Err(problem("is not a regular file (a shard writes its files itself, never links)".into())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(problem(format!("missing (shard {shard} recorded it); run the shard again")));
        }
        Err(e) => return Err(problem(format!("cannot be read ({e}); run shard {shard} again"))),
    }
    std::fs::read(path).map_err(|e| problem(format!("cannot be read ({e}); run shard {shard} again")))
}

/// `changed since shard K/N finished …`.
fn changed(path: &Path, shard: Shard) -> MergeError {
    MergeError::Entry {
        path: path.to_path_buf(),
        problem: format!(
            "changed since shard {shard} finished (its SHA-256 is not the one {SHARD_FILE} records); run the shard again"
        ),
    }
}

/// The hashes of what `inputs` says it was judged from, where they are known.
fn recorded_inputs(id: &str, inputs: &ResultInputs) -> BatchEntryDoc {
    BatchEntryDoc {
        id: id.to_string(),
        manifest_sha256: inputs.manifest_sha256.clone(),
        r1_sha256: inputs.r1_sha256.clone(),
        r2_sha256: inputs.r2_sha256.clone(),
    }
}

/// Reads and checks the result and traces of `entry` in `shard`'s folder against what the
/// shard recorded of it (`read_as`: its input hashes).
fn check_entry<'a>(
    shard: &'a ShardIn,
    entry: &'a ShardEntryDoc,
    read_as: &BatchEntryDoc,
) -> Result<Checked<'a>, MergeError> {
    let files = EntryFiles::new(&shard.dir, &entry.id);
    let problem = |path: &Path, problem: String| MergeError::Entry {
        path: path.to_path_buf(),
        problem,
    };
    let bytes = read_regular(&files.result, shard.shard)?;
    if sha256_hex(&bytes) != entry.result_sha256 {
        return Err(changed(&files.result, shard.shard));
    }
    let result: ResultDoc = serde_json::from_slice(&bytes)
        .map_err(|e| problem(&files.result, format!("not a result document: {e}")))?;
    let doc = &shard.doc;
    let inputs = result.inputs();
    // A result judged from hashed inputs names them: they must be the ones its shard read
    // for this id (a result of another entry placed under this id has other ones).
    let judged_from = recorded_inputs(&entry.id, &inputs);
    let differs = if result.scoring_revision != doc.scoring_revision {
        Some(format!(
            "scoring revision {}, its shard {}",
            result.scoring_revision, doc.scoring_revision
        ))
    } else if result.options != doc.options {
        Some(format!(
            "options {}, its shard {}",
            options_text(&result.options),
            options_text(&doc.options)
        ))
    } else if result.scenario != doc.scenario {
        Some(format!(
            "scenario {}, its shard {}",
            scenario_text(&result.scenario),
            scenario_text(&doc.scenario)
        ))
    } else if !inputs.complete() && read_as.manifest_sha256.is_some() && read_as.r1_sha256.is_some() && read_as.r2_sha256.is_some() {
        // The shard read and hashed the entry, so a result without its hashes is no verdict on
        // it but the judge's internal error: published, it would say "not judged" of an entry
        // nobody judged.
        Some(format!(
            "no verdict on entry {}: an internal error of the judge (its shard exited 6; run shard {} again, it judges that entry alone)",
            entry.id, shard.shard
        ))
    } else if inputs.complete() && judged_from != *read_as {
        Some(format!(
            "inputs {}, but its shard read entry {} as {}: it is not this entry's result",
            inputs_text(&judged_from),
            entry.id,
            inputs_text(read_as)
        ))
    } else {
        None
    };
    if let Some(d) = differs {
        return Err(problem(&files.result, format!("records {d}")));
    }
    match &entry.traces_sha256 {
        Some(sha256) => {
            if !doc.traces {
                return Err(problem(&files.traces, format!("recorded, but shard {} kept no traces", shard.shard)));
            }
            let bytes = read_regular(&files.traces, shard.shard)?;
            if sha256_hex(&bytes) != *sha256 {
                return Err(changed(&files.traces, shard.shard));
            }
            // Only the inputs are needed; the signals are skipped.
            #[derive(serde::Deserialize)]
            struct TracesInputs {
                inputs: ResultInputs,
            }
            let traces: TracesInputs = serde_json::from_slice(&bytes)
                .map_err(|e| problem(&files.traces, format!("not a traces document: {e}")))?;
            if traces.inputs != inputs {
                return Err(problem(
                    &files.traces,
                    format!(
                        "records other inputs than results/{}.json ({}): they are another entry's traces",
                        entry.id,
                        inputs_text(&recorded_inputs(&entry.id, &traces.inputs))
                    ),
                ));
            }
        }
        None => {}
    }
    Ok(Checked {
        entry,
        dir: &shard.dir,
        result,
    })
}

/// Places `src` at `dest` atomically: a hard link (no copy, the same bytes) when both are on one
/// file system, a copy otherwise; either is hashed where it lands and must be `sha256` before
/// it takes its name (a file swapped after the checks is not placed). Nothing to do when
/// `dest` is `src` already.
fn place(src: &Path, dest: &Path, sha256: &str) -> Result<(), MergeError> {
    let write_error = |source| MergeError::Write { path: dest.to_path_buf(), source };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(a), Ok(b)) = (std::fs::symlink_metadata(src), std::fs::symlink_metadata(dest))
            && (a.dev(), a.ino()) == (b.dev(), b.ino())
            && sha256_file(dest).map_err(write_error)? == sha256
        {
            return Ok(());
        }
    }
    let dir = dest.parent().unwrap_or(Path::new("."));
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!("{TEMP_PREFIX}merge-{}-{name}", std::process::id()));
    let _ = std::fs::remove_file(&tmp);
    if std::fs::hard_link(src, &tmp).is_err() {
        std::fs::copy(src, &tmp).map_err(write_error)?;
        std::fs::File::open(&tmp).and_then(|f| f.sync_all()).map_err(write_error)?;
    }
    let landed = std::fs::symlink_metadata(&tmp).map_err(write_error)?;
    if !landed.file_type().is_file() || sha256_file(&tmp).map_err(write_error)? != sha256 {
        let _ = std::fs::remove_file(&tmp);
        return Err(MergeError::Entry {
            path: src.to_path_buf(),
            problem: format!("changed while it was merged (its SHA-256 is not the one {SHARD_FILE} records); not placed, run the merge again"),
        });
    }
    std::fs::rename(&tmp, dest).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        write_error(e)
    })
}

/// Refuses an output folder that holds a result or traces file of no entry of the batch, or
/// anything else armbench does not write there: the merged folder is the batch's alone.
fn check_only_batch_files(out: &Path, in_batch: &std::collections::HashSet<&str>) -> Result<(), MergeError> {
    for sub in ["results", "traces"] {
        let dir = out.join(sub);
        let items = match std::fs::read_dir(&dir) {
            Ok(items) => items,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(MergeError::Write { path: dir, source: e }),
        };
        for item in items {
            let item = item.map_err(|e| MergeError::Write { path: dir.clone(), source: e })?;
            let name = item.file_name();
            let name = name.to_string_lossy();
            if name.starts_with(TEMP_PREFIX) || name == LOCK_FILE {
                continue; // a killed merge's, removed before writing
            }
            let of_batch = name.strip_suffix(".json").is_some_and(|id| in_batch.contains(id));
            if !of_batch {
                return Err(MergeError::OutDir {
                    path: item.path(),
                    problem: "is not a file of an entry of this batch; the merged folder holds one batch's results alone: move it away, or merge into another folder".into(),
                });
            }
        }
    }
    Ok(())
}

/// Without the entries folder: refuses an output folder that is or lies inside a folder
/// holding an entry folder of the batch (`<id>/entry.json`): the merge would write into the
/// entries folder. (With `--entries` the check is exact, and also refuses a folder around it.)
fn check_not_in_entries(out: &Path, batch_entries: &[BatchEntryDoc]) -> Result<(), MergeError> {
    let Ok(resolved) = crate::resolve(out) else { return Ok(()) };
    for folder in resolved.ancestors() {
        if let Some(e) = batch_entries.iter().find(|e| folder.join(&e.id).join(MANIFEST_FILE).is_file()) {
            return Err(MergeError::OutDir {
                path: out.to_path_buf(),
                problem: format!(
                    "is or lies inside an entries folder ({} holds the entry {} of the batch); give one outside it",
                    folder.display(),
                    e.id
                ),
            });
        }
    }
    Ok(())
}

/// `--entries`: the entries folder listed and read again must be the one the shards read.
fn check_entries_folder(
    entries: &Path,
    out: &Path,
    batch_entries: &[BatchEntryDoc],
) -> Result<(), MergeError> {
    let fail = |problem: String| MergeError::EntriesDir { path: entries.to_path_buf(), problem };
    let entries_dir = entries.canonicalize().map_err(|e| fail(format!("cannot be read: {e}")))?;
    crate::check_out_dir(out, &entries_dir).map_err(|e| MergeError::OutDir {
        path: out.to_path_buf(),
        problem: match e {
            BatchError::OutDir { source, .. } => source.to_string(),
            other => other.to_string(),
        },
    })?;
    let out_canonical = canonical(out);
    let listed = list_entries(&entries_dir, Some(&out_canonical)).map_err(|e| fail(format!("cannot be listed: {e}")))?;
    let recorded: HashMap<&str, &BatchEntryDoc> = batch_entries.iter().map(|e| (e.id.as_str(), e)).collect();
    let new: Vec<String> = listed.iter().filter(|f| !recorded.contains_key(f.id.as_str())).map(|f| f.id.clone()).collect();
    if !new.is_empty() {
        return Err(fail(format!(
            "{} judged by no shard (added after the shards ran): {}; run every shard again (each judges only what is new to it) and merge again",
            counted(new.len(), "entry was", "entries were"),
            list(&new, NAMED)
        )));
    }
    let now: std::collections::HashSet<&str> = listed.iter().map(|f| f.id.as_str()).collect();
    let gone: Vec<String> = batch_entries.iter().filter(|e| !now.contains(e.id.as_str())).map(|e| e.id.clone()).collect();
    if !gone.is_empty() {
        return Err(fail(format!(
            "{} judged by the shards no longer in it: {}; run every shard again and merge again",
            counted(gone.len(), "entry", "entries"),
            list(&gone, NAMED)
        )));
    }
    let limit = armbench_sandbox::SandboxLimits::ABI_V1.max_module_bytes;
    for folder in &listed {
        let read = entry_inputs(&entries_dir, folder, limit);
        let shards_read = recorded[folder.id.as_str()];
        if read != *shards_read {
            return Err(fail(format!(
                "entry {} changed since the shards read it: it is {}, the shards read {}; run every shard again and merge again",
                folder.id,
                inputs_text(&read),
                inputs_text(shards_read)
            )));
        }
    }
    Ok(())
}

/// Merges the shard folders of `options` into its output folder (see the module docs), calling
/// `progress` after each shard is checked.
pub fn run_merge(
    options: &MergeOptions,
    progress: &dyn Fn(MergeProgress<'_>),
) -> Result<MergeSummary, MergeError> {
    let start = Instant::now();
    if options.shard_dirs.is_empty() {
        return Err(MergeError::NoShards);
    }
    let out = &options.out_dir;
    let out_canonical = canonical(out);
    for dir in &options.shard_dirs {
        if canonical(dir) == out_canonical {
            return Err(MergeError::OutDir {
                path: out.clone(),
                problem: format!("is the shard folder {}; give another one", dir.display()),
            });
        }
    }

    // Every shard document, and that they are one batch.
    let mut shards: Vec<ShardIn> = Vec::with_capacity(options.shard_dirs.len());
    for dir in &options.shard_dirs {
        let shard = read_shard(dir, options.shard_key.as_ref())?;
        if let Some(first) = shards.first() {
            check_same_batch(first, &shard)?;
        }
        if let Some(twin) = shards.iter().find(|s| s.shard == shard.shard) {
            return Err(MergeError::DuplicateShard {
                shard: shard.shard,
                first: twin.dir.clone(),
                second: shard.dir,
            });
        }
        shards.push(shard);
    }
    let count = shards[0].shard.count();
    if shards[0].doc.scoring_revision != SCORING_REVISION {
        return Err(shard_problem(
            &shards[0].dir,
            format!(
                "judged with scoring revision {}, this judge's is {SCORING_REVISION}: judge the shards again with this judge",
                shards[0].doc.scoring_revision
            ),
        ));
    }
    let batch_entries = shards[0].doc.batch_entries.clone();

    // Every entry judged exactly once, by its own shard.
    let mut by_id: HashMap<&str, (usize, &ShardEntryDoc)> = HashMap::new();
    for (i, shard) in shards.iter().enumerate() {
        for entry in &shard.doc.entries {
            if !shard.shard.holds(&entry.id) {
                return Err(MergeError::WrongShard {
                    dir: shard.dir.clone(),
                    shard: shard.shard,
                    id: entry.id.clone(),
                    owner: Shard::new(crate::shard_of(&entry.id, count), count).expect("shard_of < count"),
                });
            }
            if let Some((j, _)) = by_id.insert(&entry.id, (i, entry)) {
                return Err(MergeError::DuplicateEntry {
                    id: entry.id.clone(),
                    first_shard: shards[j].shard,
                    first_dir: shards[j].dir.clone(),
                    second_shard: shard.shard,
                    second_dir: shard.dir.clone(),
                });
            }
        }
    }
    let present: std::collections::HashSet<u32> = shards.iter().map(|s| s.shard.index()).collect();
    let missing: Vec<Shard> = (0..count)
        .filter(|k| !present.contains(k))
        .map(|k| Shard::new(k, count).expect("k < count"))
        .collect();
    if !missing.is_empty() {
        let entries: Vec<String> = batch_entries
            .iter()
            .map(|e| &e.id)
            .filter(|id| missing.iter().any(|s| s.holds(id)) && !by_id.contains_key(id.as_str()))
            .cloned()
            .collect();
        return Err(MergeError::MissingShards {
            shards: missing,
            entries,
        });
    }
    let in_batch: std::collections::HashSet<&str> =
        batch_entries.iter().map(|e| e.id.as_str()).collect();
    for shard in &shards {
        let unknown: Vec<String> = shard
            .doc
            .entries
            .iter()
            .filter(|e| !in_batch.contains(e.id.as_str()))
            .map(|e| e.id.clone())
            .collect();
        if !unknown.is_empty() {
            return Err(MergeError::UnknownEntries {
                dir: shard.dir.clone(),
                shard: shard.shard,
                ids: unknown,
            });
        }
    }
    let unjudged: Vec<String> = batch_entries
        .iter()
        .filter(|e| !by_id.contains_key(e.id.as_str()))
        .map(|e| e.id.clone())
        .collect();
    if !unjudged.is_empty() {
        return Err(MergeError::MissingEntries { ids: unjudged });
    }

    // The output folder is apart from the entries folder, which is the one the shards read.
    match &options.entries_dir {
        Some(entries) => check_entries_folder(entries, out, &batch_entries)?,
        None => check_not_in_entries(out, &batch_entries)?,
    }

    // No batch may rewrite a shard while it is merged. Best effort: a shard folder on a
    // read-only volume cannot be locked, and needs no lock.
    for shard in &mut shards {
        match OutputLock::acquire(&shard.dir) {
            Ok(Some(lock)) => shard._lock = Some(lock),
            Ok(None) => {
                return Err(shard_problem(
                    &shard.dir,
                    "a batch is writing to it; merge once it has finished",
                ));
            }
            Err(_) => {}
        }
    }

    // Every result and traces file as its shard wrote it.
    let read_as: HashMap<&str, &BatchEntryDoc> = batch_entries.iter().map(|e| (e.id.as_str(), e)).collect();
    let mut checked: BTreeMap<&str, Checked<'_>> = BTreeMap::new();
    let total = shards.len();
    // In shard order, for the progress lines.
    let mut order: Vec<usize> = (0..shards.len()).collect();
    order.sort_by_key(|&i| shards[i].shard.index());
    for (done, &i) in order.iter().enumerate() {
        let shard = &shards[i];
        let mut flagged: Vec<&str> = Vec::new();
        for entry in &shard.doc.entries {
            let c = check_entry(shard, entry, read_as[entry.id.as_str()])?;
            if c.result.audit.as_ref().is_some_and(|a| a.flagged) {
                flagged.push(&entry.id);
            }
            checked.insert(&entry.id, c);
        }
        progress(MergeProgress::Shard {
            done: done + 1,
            total,
            dir: &shard.dir,
            shard: shard.shard,
            entries: shard.doc.entries.len(),
            flagged: &flagged,
        });
    }

    // What the output folder holds already is this batch's or armbench's, or it is refused.
    check_only_batch_files(out, &in_batch)?;
    let (shard_file, leaderboard_file) = (out.join(SHARD_FILE), out.join(LEADERBOARD_FILE));
    for path in [&shard_file, &leaderboard_file] {
        store::check_own_or_absent(path).map_err(|e| MergeError::OutDir { path: path.clone(), problem: e.to_string() })?;
    }

    // Only now is anything written.
    let out_error = |problem: String| MergeError::OutDir {
        path: out.clone(),
        problem,
    };
    let write_error = |path: &Path, source| MergeError::Write {
        path: path.to_path_buf(),
        source,
    };
    for dir in [out.clone(), out.join("results"), out.join("traces")] {
        std::fs::create_dir_all(&dir).map_err(|e| write_error(&dir, e))?;
    }
    let _lock = OutputLock::acquire(out)
        .map_err(|e| out_error(format!("cannot lock: {e}")))?
        .ok_or_else(|| out_error("a batch or merge is writing to it".into()))?;
    store::remove_leftovers(out).map_err(|e| write_error(out, e))?;
    // A merged folder is never taken for a shard.
    store::remove_own_document(&shard_file).map_err(|e| write_error(&shard_file, e))?;
    let mut ranked = Vec::with_capacity(batch_entries.len());
    let mut verdicts = [0usize; 4];
    let mut flagged = Vec::new();
    for BatchEntryDoc { id, .. } in &batch_entries {
        let c = checked
            .remove(id.as_str())
            .expect("every entry was checked");
        let (from, to) = (EntryFiles::new(c.dir, id), EntryFiles::new(out, id));
        match &c.entry.traces_sha256 {
            Some(sha256) => place(&from.traces, &to.traces, sha256)?,
            None => store::remove_own_document(&to.traces).map_err(|e| write_error(&to.traces, e))?,
        }
        place(&from.result, &to.result, &c.entry.result_sha256)?;
        verdicts[verdict_slot(c.result.verdict)] += 1;
        if c.result.audit.as_ref().is_some_and(|a| a.flagged) {
            flagged.push(id.clone());
        }
        ranked.push((id.clone(), c.result, c.entry.traces_sha256.is_some()));
    }
    for dir in [out.join("traces"), out.join("results")] {
        store::sync_dir(&dir).map_err(|e| write_error(&dir, e))?;
    }
    let rank = armbench_results::RankOptions { drop_duplicates: options.drop_duplicates };
    let leaderboard = write_leaderboard(out, &ranked, rank).map_err(|e| match e {
        BatchError::Leaderboard { path, source } => MergeError::Write { path, source },
        other => MergeError::Write {
            path: out.join(LEADERBOARD_FILE),
            source: std::io::Error::other(other.to_string()),
        },
    })?;
    Ok(MergeSummary {
        shards: total,
        entries: batch_entries.len(),
        verdicts,
        flagged,
        elapsed: start.elapsed(),
        leaderboard,
    })
}
