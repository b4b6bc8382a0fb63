//! `armbench reveal`: the last step of official judging on a secret scenario.
//!
//! A secret batch keeps no traces (they would show the scenario's timeline before the deadline)
//! and records only the secret's commitment. After the deadline the organisers publish the
//! secret, and the reveal
//!
//! 1. checks it against the commitment the batch's leaderboard and every result recorded (a
//!    wrong secret is refused before anything is written);
//! 2. judges every judged entry again on the now-known scenario, from the very manifest and
//!    modules its result records (by SHA-256), keeping the traces, and checks that K_total, the
//!    verdict and the torque fingerprint are bit for bit the recorded ones (the judge is
//!    deterministic: a difference is a judge bug, and the reveal refuses, naming every entry
//!    that differs, and writes nothing);
//! 3. writes `traces/<id>.json` for each, `leaderboard.json` again by the batch's own writer
//!    (the same rows, now naming their traces) and, last, `reveal.json`
//!    ([`armbench_results::RevealDoc`]: the commitment, the scenario's pauses and noise seed,
//!    what was verified per entry and the fuel over every call of `step`, which the results
//!    count at the benchmark's samples only), from which the site draws the runs on their own
//!    clock.
//!
//! Results are never rewritten: their bytes stay those the secret batch wrote. The replay judges
//! without the audit, the noise spread and the linear analysis, which do not change a run, a K
//! or a verdict and are already in the results.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use armbench_core::evaluation::{DEFAULT_SUBSTEPS, Integrator, Judge, JudgeOptions, Verdict};
use armbench_core::secret::{Scenario, Secret};
use armbench_results::{
    LEADERBOARD_SCHEMA, LeaderboardDoc, REVEAL_FILE, RankOptions, ResultDoc, RevealDoc, RevealedEntryDoc,
};
use armbench_sandbox::WasmEngine;

use crate::entries::list_entries;
use crate::judging::{self, Context};
use crate::store::{self, EntryFiles, OutputLock, write_atomic};
use crate::{LEADERBOARD_FILE, write_leaderboard};

/// What to reveal.
#[derive(Debug, Clone)]
pub struct RevealOptions {
    /// The secret batch's output folder (its `leaderboard.json` and `results/`).
    pub out_dir: PathBuf,
    /// The entries folder the batch was judged from.
    pub entries_dir: PathBuf,
    /// The published secret.
    pub secret: Secret,
    /// Where the secret was read from, for the messages.
    pub secret_file: PathBuf,
}

/// Why a reveal did not finish.
#[derive(Debug, thiserror::Error)]
pub enum RevealError {
    /// Nothing was written: the secret is not the batch's, the folder is not a secret batch's,
    /// an entry changed or is missing, or the replay did not reproduce a recorded figure.
    #[error("{0}; nothing was written")]
    Refused(String),
    /// Everything was verified, but a file could not be written (run it again).
    #[error("{} could not be written: {source}; run the reveal again", .path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl RevealError {
    pub fn is_write_failure(&self) -> bool {
        matches!(self, RevealError::Write { .. })
    }
}

/// A reveal that ran to the end.
#[derive(Debug, Clone)]
pub struct RevealSummary {
    pub entries: usize,
    /// Entries judged again (every one that was judged), each bit for bit its result.
    pub rejudged: usize,
    pub commitment_sha256: String,
    pub reveal_file: PathBuf,
    pub elapsed: Duration,
}

impl std::fmt::Display for RevealSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "reveal: the secret matches the commitment {}; {} of {} entries judged again on the revealed scenario, every K_total, verdict and torque fingerprint bit for bit the recorded one, in {:.1} s; {}",
            self.commitment_sha256,
            self.rejudged,
            self.entries,
            self.elapsed.as_secs_f64(),
            self.reveal_file.display()
        )
    }
}

fn refused(message: impl Into<String>) -> RevealError {
    RevealError::Refused(message.into())
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T, RevealError> {
    let bytes = std::fs::read(path).map_err(|e| refused(format!("{}: cannot read: {e}", path.display())))?;
    serde_json::from_slice(&bytes).map_err(|e| refused(format!("{}: not {what}: {e}", path.display())))
}

/// The options the batch judged with (from a result), for the replay: the same runs, costs and
/// verdicts, traces kept, without what does not change them.
fn replay_options(result: &ResultDoc) -> JudgeOptions {
    let o = &result.options;
    JudgeOptions {
        noise: o.noise,
        integrator: o.integrator,
        substeps: match o.integrator {
            Integrator::Rk4 => o.substeps,
            Integrator::Exact => DEFAULT_SUBSTEPS,
        },
        keep_traces: true,
        audit: false,
        seeds: 0,
        margins: false,
        fingerprint: true,
        ..JudgeOptions::default()
    }
}

fn bits(k: Option<f64>) -> String {
    match k {
        Some(k) => format!("{k} (bits {:#018x})", k.to_bits()),
        None => "none".into(),
    }
}

/// Reveals the secret batch in `options.out_dir` (see the module docs), calling `progress` with
/// one line per entry verified.
pub fn run_reveal(options: &RevealOptions, progress: &dyn Fn(&str)) -> Result<RevealSummary, RevealError> {
    let start = Instant::now();
    let out = &options.out_dir;
    let board_path = out.join(LEADERBOARD_FILE);
    let board: LeaderboardDoc = read_json(&board_path, "an armbench leaderboard")?;
    if board.schema != LEADERBOARD_SCHEMA {
        return Err(refused(format!("{}: schema {:?}, expected {LEADERBOARD_SCHEMA:?}", board_path.display(), board.schema)));
    }
    // 1. The secret against the commitment.
    let Some(commitment) = board.scenario.commitment_sha256.clone().filter(|_| board.scenario.kind == "secret") else {
        return Err(refused(format!(
            "{}: the batch was judged on the {} scenario, not a secret one: there is nothing to reveal",
            board_path.display(),
            board.scenario.kind
        )));
    };
    let given = options.secret.commitment_sha256();
    if given != commitment {
        return Err(refused(format!(
            "secret file {}: its SHA-256 is {given}, but {} records the commitment {commitment}: it is not the secret this batch was judged on",
            options.secret_file.display(),
            board_path.display()
        )));
    }
    let scenario = Scenario::secret(&options.secret);
    // Held from the first read of the results to the last write: a batch or merge writing to
    // the folder meanwhile would make the checks stale. The lock file is the batch's own.
    let _lock = OutputLock::acquire(out)
        .map_err(|source| RevealError::Write { path: out.to_path_buf(), source })?
        .ok_or_else(|| refused(format!("{}: a batch is writing to it", out.display())))?;

    // Every result: of this secret and this scoring revision.
    let mut results = Vec::with_capacity(board.entries.len());
    for row in &board.entries {
        if !armbench_results::entry_id::is_valid_entry_id(&row.id) {
            return Err(refused(format!("{}: entry id {:?} is not an entry id", board_path.display(), row.id)));
        }
        let path = EntryFiles::new(out, &row.id).result;
        let result: ResultDoc = read_json(&path, "an armbench result document")?;
        if result.scenario.commitment_sha256.as_deref() != Some(commitment.as_str()) {
            return Err(refused(format!(
                "{}: judged on another scenario ({} {}) than the leaderboard's (secret {commitment})",
                path.display(),
                result.scenario.kind,
                result.scenario.commitment_sha256.as_deref().unwrap_or("without a commitment")
            )));
        }
        if result.verdict != Verdict::NotJudged && result.scoring_revision != armbench_core::SCORING_REVISION {
            return Err(refused(format!(
                "{}: judged with scoring revision {}, this judge's is {}: it cannot replay the batch bit for bit (use the judge that judged it)",
                path.display(),
                result.scoring_revision,
                armbench_core::SCORING_REVISION
            )));
        }
        results.push(result);
    }

    // 2. The replay.
    let entries_error = |e: std::io::Error| refused(format!("entries folder {}: {e}", options.entries_dir.display()));
    let entries_dir = options.entries_dir.canonicalize().map_err(entries_error)?;
    let out_canonical = out.canonicalize().map_err(|e| refused(format!("{}: {e}", out.display())))?;
    let folders = list_entries(&entries_dir, Some(&out_canonical)).map_err(entries_error)?;
    let engine = WasmEngine::new().map_err(|e| refused(format!("starting the WebAssembly engine: {e:#}")))?;
    let judged: Vec<&ResultDoc> = results.iter().filter(|r| r.verdict != Verdict::NotJudged).collect();
    let batch_options = judged.first().map(|r| replay_options(r)).unwrap_or_default();
    let judge = Judge::on(batch_options, scenario.clone());
    // No result is written, so no comparison with the example PID is judged.
    let ctx = Context { entries_dir: &entries_dir, out_dir: out, engine: &engine, judge: &judge, example: None };

    let mut problems = Vec::new();
    let mut traces = Vec::new();
    let mut revealed = Vec::with_capacity(results.len());
    let total = results.len();
    for (i, (row, recorded)) in board.entries.iter().zip(&results).enumerate() {
        if recorded.verdict == Verdict::NotJudged {
            progress(&format!("[{}/{total}] {}: not judged, nothing to replay", i + 1, row.id));
            revealed.push(RevealedEntryDoc {
                id: row.id.clone(),
                rejudged: false,
                k_total: None,
                traces_file: None,
                fuel_every_call: None,
            });
            continue;
        }
        if replay_options(recorded) != batch_options {
            problems.push(format!("{}: judged with other options than the batch's first entry", row.id));
            continue;
        }
        let Some(folder) = folders.iter().find(|f| f.id == row.id) else {
            problems.push(format!("{}: no such entry in {}", row.id, options.entries_dir.display()));
            continue;
        };
        let replayed = match judging::replay(&ctx, folder, recorded) {
            Ok(r) => r,
            Err(why) => {
                problems.push(format!("{}: {why}", row.id));
                continue;
            }
        };
        let again = &replayed.result;
        let same_k = recorded.k_total.map(f64::to_bits) == again.k_total.map(f64::to_bits);
        let same = same_k
            && recorded.verdict == again.verdict
            && recorded.torque_fingerprint_sha256 == again.torque_fingerprint_sha256;
        if !same {
            problems.push(format!(
                "{}: the replay on the revealed scenario is not the recorded result (K_total {} recorded, {} replayed; verdict {} / {}; torque fingerprint {} / {}): the judge is not deterministic, which is a bug to report",
                row.id,
                bits(recorded.k_total),
                bits(again.k_total),
                recorded.verdict.key(),
                again.verdict.key(),
                recorded.torque_fingerprint_sha256.as_deref().unwrap_or("none"),
                again.torque_fingerprint_sha256.as_deref().unwrap_or("none"),
            ));
            continue;
        }
        progress(&format!("[{}/{total}] {}: K_total {} replayed bit for bit", i + 1, row.id, bits(recorded.k_total)));
        let bytes = serde_json::to_vec(&replayed.traces).map_err(|e| refused(format!("{}: traces: {e}", row.id)))?;
        let has_traces = !replayed.traces.runs.is_empty();
        let traces_file = has_traces.then(|| format!("traces/{}.json", row.id));
        if has_traces {
            traces.push((EntryFiles::new(out, &row.id).traces, bytes));
        }
        revealed.push(RevealedEntryDoc {
            id: row.id.clone(),
            rejudged: true,
            k_total: recorded.k_total,
            traces_file,
            fuel_every_call: Some(replayed.fuel_every_call),
        });
    }
    if !problems.is_empty() {
        // One line of bounded length: every problem goes to the progress lines, the first few
        // into the refusal.
        const NAMED: usize = 3;
        use armbench_results::sanitise::{MAX_REASON_CHARS, one_line};
        let problems: Vec<String> = problems.iter().map(|p| one_line(p, MAX_REASON_CHARS)).collect();
        for p in &problems {
            progress(&format!("not verified: {p}"));
        }
        let more = problems.len().saturating_sub(NAMED);
        return Err(refused(format!(
            "{} of {total} entries could not be verified: {}{}",
            problems.len(),
            problems[..problems.len().min(NAMED)].join("; "),
            if more > 0 { format!("; and {more} more (listed above)") } else { String::new() }
        )));
    }

    // 3. Everything holds: the files.
    let write_error = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RevealError::Write { path, source }
    };
    let traces_dir = out.join("traces");
    std::fs::create_dir_all(&traces_dir).map_err(write_error(&traces_dir))?;
    for (path, bytes) in &traces {
        write_atomic(path, bytes).map_err(write_error(path))?;
    }
    // The rows in the batch's order (the entries folder's: ids sorted as the batch lists them).
    let mut ranked: Vec<(String, ResultDoc, bool)> = board
        .entries
        .iter()
        .zip(results)
        .zip(&revealed)
        .map(|((row, result), r)| (row.id.clone(), result, r.traces_file.is_some()))
        .collect();
    let order = |id: &str| folders.iter().position(|f| f.id == id).unwrap_or(usize::MAX);
    ranked.sort_by_key(|(id, _, _)| order(id));
    store::check_own_or_absent(&board_path).map_err(write_error(&board_path))?;
    write_leaderboard(out, &ranked, RankOptions { drop_duplicates: board.duplicates_dropped })
        .map_err(|e| RevealError::Write { path: board_path.clone(), source: std::io::Error::other(e.to_string()) })?;
    let doc = RevealDoc::new(&scenario, revealed);
    let reveal_file = out.join(REVEAL_FILE);
    let mut bytes = serde_json::to_vec_pretty(&doc).map_err(|e| refused(format!("reveal document: {e}")))?;
    bytes.push(b'\n');
    write_atomic(&reveal_file, &bytes).map_err(write_error(&reveal_file))?;
    Ok(RevealSummary {
        entries: total,
        rejudged: doc.entries.iter().filter(|e| e.rejudged).count(),
        commitment_sha256: commitment,
        reveal_file,
        elapsed: start.elapsed(),
    })
}
