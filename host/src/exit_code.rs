//! The `armbench` CLI's exit codes, and the one place that maps verdicts and errors to them.

use armbench_core::evaluation::Verdict;

/// Judged, and every requirement met (for `batch`: the batch ran to the end and every file
/// was written, whatever the entries' verdicts).
pub const VALID: i32 = 0;
/// Judged to the end, but a requirement was missed (the entry has no valid K_total).
pub const REQUIREMENT_MISSED: i32 = 1;
/// Not judged: an unusable module (unreadable, invalid, hostile), a controller disqualified
/// mid-run, or bad arguments.
pub const NOT_JUDGED: i32 = 2;
/// Judged, but the output could not be written (a traces file, the batch's results or its
/// leaderboard): the verdict exists, the files do not. Run again once the cause is fixed.
pub const OUTPUT_NOT_WRITTEN: i32 = 3;
/// `armbench merge` refused its shard folders: a shard missing, unfinished or given twice, an
/// entry missing or judged twice, or shards of different batches (scoring revision, options,
/// scenario, entries). Nothing was written; the message names what and where.
pub const MERGE_REFUSED: i32 = 4;

/// `armbench reveal` refused: the secret is not the batch's (its SHA-256 is not the recorded
/// commitment), the folder is not a secret batch's, an entry changed or is missing, or a replay
/// did not reproduce its recorded figures bit for bit. Nothing was written.
pub const REVEAL_REFUSED: i32 = 5;

/// The judge failed, not the entry: its machine could not compile or run a module within the
/// ABI's limits (a compile worker killed from outside, as by the OOM killer, or stalled, twice
/// in a row; memory the operating system refused). No verdict was recorded for it: `armbench
/// judge` printed none (nor `inspect`), and `armbench batch` judged and wrote every other entry,
/// recorded this one's result without a verdict or hashes and judges it again when run again.
/// Run it again once the machine has the memory and time.
pub const INTERNAL_ERROR: i32 = 6;

/// The exit code of `armbench judge` for a verdict.
pub fn of_verdict(verdict: Verdict) -> i32 {
    match verdict {
        Verdict::Valid => VALID,
        Verdict::RequirementMissed => REQUIREMENT_MISSED,
        Verdict::Disqualified | Verdict::NotJudged => NOT_JUDGED,
    }
}

/// The exit code of `armbench batch` for a batch that ran to the end: [`INTERNAL_ERROR`] when
/// any entry met one (the summary names them), whatever the other entries' verdicts.
pub fn of_batch(summary: &armbench_batch::BatchSummary) -> i32 {
    if summary.internal_errors().is_empty() { VALID } else { INTERNAL_ERROR }
}

/// Output that could not be written after judging: the CLI's error type for
/// [`OUTPUT_NOT_WRITTEN`].
#[derive(Debug, thiserror::Error)]
#[error("judged, but {what} could not be written: {source}")]
pub struct OutputNotWritten {
    /// `the traces to t.json`, `the result`, ...
    pub what: String,
    #[source]
    pub source: anyhow::Error,
}

/// The exit code for a command that failed with `error`.
pub fn of_error(error: &anyhow::Error) -> i32 {
    let output_failed = error.chain().any(|cause| {
        cause.downcast_ref::<OutputNotWritten>().is_some()
            || matches!(
                cause.downcast_ref::<armbench_batch::BatchError>(),
                Some(
                    armbench_batch::BatchError::Write { .. }
                        | armbench_batch::BatchError::Leaderboard { .. }
                        | armbench_batch::BatchError::ShardFile { .. }
                )
            )
    });
    let merge = error.chain().find_map(|cause| cause.downcast_ref::<armbench_batch::MergeError>());
    let reveal = error.chain().find_map(|cause| cause.downcast_ref::<armbench_batch::RevealError>());
    let judge_failed = error.chain().any(|cause| {
        cause.downcast_ref::<armbench_sandbox::HostError>().is_some()
            || cause.downcast_ref::<armbench_batch::submission::LoadError>().is_some_and(|e| e.is_host_failure())
    });
    if judge_failed {
        INTERNAL_ERROR
    } else if output_failed || merge.is_some_and(|m| m.is_write_failure()) || reveal.is_some_and(|r| r.is_write_failure()) {
        OUTPUT_NOT_WRITTEN
    } else if merge.is_some() {
        MERGE_REFUSED
    } else if reveal.is_some() {
        REVEAL_REFUSED
    } else {
        NOT_JUDGED
    }
}
