//! Reading a batch's output folder: the leaderboard and the result and trace files it names.
//! Everything in it is untrusted: paths must stay inside the folder, ids must be plain file
//! names, and every error names its file.

use std::collections::HashSet;
use std::path::{Component, Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use armbench_results::{
    LEADERBOARD_SCHEMA, LeaderboardDoc, LeaderboardRow, RESULT_SCHEMA, REVEAL_FILE, REVEAL_SCHEMA,
    ResultDoc, RevealDoc, TRACES_SCHEMA, TracesDoc,
};

use crate::plot::Timeline;

/// The leaderboard's file name inside the batch folder.
pub const LEADERBOARD_FILE: &str = "leaderboard.json";

/// An entry's traces document and the clock its runs are drawn on. The document is the judge's
/// own type, read as it was written: a gap (a bucket without a finite value) is `None`.
#[derive(Debug, Clone)]
pub struct Traces {
    pub doc: TracesDoc,
    /// The clock the runs are drawn on: the benchmark's, or the revealed secret scenario's.
    pub timeline: Timeline,
}

/// A revealed secret batch (`OUT/reveal.json`, written by `armbench reveal`): the secret was
/// checked against the commitment and every entry judged again bit for bit.
#[derive(Debug, Clone)]
pub struct Revealed {
    pub doc: RevealDoc,
    pub timeline: Timeline,
}

#[derive(Debug, Clone)]
pub struct LoadedEntry {
    pub row: LeaderboardRow,
    pub result: ResultDoc,
    pub traces: Option<Traces>,
    /// The batch's reveal, when its secret was revealed and this entry verified (judged again
    /// bit for bit).
    pub revealed: Option<std::sync::Arc<Revealed>>,
    /// The other entries whose name or team looks like this one's.
    pub lookalike: crate::lookalike::Lookalike,
}

#[derive(Debug, Clone)]
pub struct Batch {
    pub leaderboard: LeaderboardDoc,
    /// `OUT/reveal.json`, when the batch's secret was revealed.
    pub revealed: Option<std::sync::Arc<Revealed>>,
    /// In the leaderboard's order.
    pub entries: Vec<LoadedEntry>,
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))
}

/// An entry id is used as a file name: the batch's rule ([`armbench_results::entry_id`]).
fn check_id(id: &str) -> Result<()> {
    ensure!(
        armbench_results::entry_id::is_valid_entry_id(id),
        "entry id {:?} is not a plain file name (letters, digits, '.', '_', '-')",
        armbench_results::sanitise::one_line(id, armbench_results::sanitise::MAX_NAME_CHARS)
    );
    Ok(())
}

/// `rel` joined to `base`, refusing absolute paths and `..`.
fn inside(base: &Path, rel: &str) -> Result<PathBuf> {
    let p = Path::new(rel);
    ensure!(
        !rel.is_empty()
            && p.components()
                .all(|c| matches!(c, Component::Normal(_) | Component::CurDir)),
        "{:?} is not a relative path inside the batch folder",
        armbench_results::sanitise::one_line(rel, armbench_results::sanitise::MAX_FRAGMENT_CHARS)
    );
    Ok(base.join(p))
}

fn parse_result(path: &Path) -> Result<ResultDoc> {
    let text = read(path)?;
    let doc: ResultDoc = serde_json::from_str(&text)
        .with_context(|| format!("{}: not an armbench result document", path.display()))?;
    ensure!(
        doc.schema == RESULT_SCHEMA,
        "{}: schema {:?}, expected {RESULT_SCHEMA:?}",
        path.display(),
        doc.schema
    );
    // The pages quote the entry's texts: one line each, nothing hidden, bounded, whichever
    // judge (or hand) wrote the file.
    let mut doc = doc;
    doc.bound_entry_texts();
    Ok(doc)
}

/// A traces document as the judge writes it, with what its type cannot say: a positive bucket
/// length and, run by run, as many minima as maxima.
fn parse_traces_text(text: &str) -> Result<TracesDoc> {
    let doc: TracesDoc = serde_json::from_str(text)?;
    ensure!(
        doc.schema == TRACES_SCHEMA,
        "schema {:?}, expected {TRACES_SCHEMA:?}",
        doc.schema
    );
    ensure!(
        doc.bucket_s.is_finite() && doc.bucket_s > 0.0,
        "bucket_s: {} is not a positive time",
        doc.bucket_s
    );
    for (i, run) in doc.runs.iter().enumerate() {
        ensure!(
            run.tool_position_mm_min.len() == run.tool_position_mm_max.len()
                && run.motor_torque_nm_min.len() == run.motor_torque_nm_max.len(),
            "runs[{i}]: min and max arrays differ in length"
        );
    }
    Ok(doc)
}

/// `OUT/reveal.json` when there is one: of this batch's secret (the leaderboard's commitment),
/// with a timeline the core accepts.
fn load_reveal(out_dir: &Path, leaderboard: &LeaderboardDoc) -> Result<Option<Revealed>> {
    let path = out_dir.join(REVEAL_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let text = read(&path)?;
    let doc: RevealDoc = serde_json::from_str(&text)
        .with_context(|| format!("{}: not an armbench reveal document", path.display()))?;
    ensure!(
        doc.schema == REVEAL_SCHEMA,
        "{}: schema {:?}, expected {REVEAL_SCHEMA:?}",
        path.display(),
        doc.schema
    );
    ensure!(
        leaderboard.scenario.kind == "secret"
            && leaderboard.scenario.commitment_sha256.as_deref() == Some(doc.commitment_sha256.as_str()),
        "{}: reveals the secret of commitment {}, but the leaderboard's scenario is {} {}: it is another batch's",
        path.display(),
        doc.commitment_sha256,
        leaderboard.scenario.kind,
        leaderboard.scenario.commitment_sha256.as_deref().unwrap_or("without a commitment")
    );
    let schedule = doc
        .schedule()
        .map_err(|why| anyhow::anyhow!("{}: pauses: {why}", path.display()))?;
    Ok(Some(Revealed { timeline: Timeline::of(&schedule), doc }))
}

fn parse_traces(path: &Path) -> Result<Traces> {
    let text = read(path)?;
    let doc = parse_traces_text(&text)
        .with_context(|| format!("{}: not an armbench traces document", path.display()))?;
    Ok(Traces { doc, timeline: Timeline::standard() })
}

/// Reads `OUT/leaderboard.json` and every result and traces file it names.
pub fn load_batch(out_dir: &Path) -> Result<Batch> {
    ensure!(out_dir.is_dir(), "{}: not a folder", out_dir.display());
    let path = out_dir.join(LEADERBOARD_FILE);
    let text = read(&path)?;
    let mut leaderboard: LeaderboardDoc = serde_json::from_str(&text)
        .with_context(|| format!("{}: not an armbench leaderboard", path.display()))?;
    leaderboard.entries.iter_mut().for_each(LeaderboardRow::bound_entry_texts);
    ensure!(
        leaderboard.schema == LEADERBOARD_SCHEMA,
        "{}: schema {:?}, expected {LEADERBOARD_SCHEMA:?}",
        path.display(),
        leaderboard.schema
    );
    let revealed = load_reveal(out_dir, &leaderboard)?.map(std::sync::Arc::new);
    let mut seen = HashSet::new();
    let mut entries = Vec::with_capacity(leaderboard.entries.len());
    let mut lookalikes = crate::lookalike::marks_of(&leaderboard.entries).into_iter();
    for (i, row) in leaderboard.entries.iter().enumerate() {
        let at = || format!("{}: entries[{i}]", path.display());
        check_id(&row.id).with_context(at)?;
        if !seen.insert(row.id.to_ascii_lowercase()) {
            bail!("{}: entry id {:?} appears twice", at(), row.id);
        }
        let result_path =
            inside(out_dir, &row.result_file).with_context(|| format!("{}: result_file", at()))?;
        let result = parse_result(&result_path)?;
        // An entry the reveal verified; its runs are drawn on the revealed clock.
        let verified = revealed
            .as_ref()
            // What the reveal recorded of the entry must be what is here: its K_total, bit for
            // bit, and its traces file.
            .filter(|r| {
                r.doc.entries.iter().any(|v| {
                    v.id == row.id
                        && v.rejudged
                        && v.k_total.map(f64::to_bits) == result.k_total.map(f64::to_bits)
                        && v.traces_file == row.traces_file
                })
            })
            .filter(|_| result.scenario == leaderboard.scenario)
            .cloned();
        let traces = match &row.traces_file {
            Some(rel) => {
                let p = inside(out_dir, rel).with_context(|| format!("{}: traces_file", at()))?;
                let mut traces = parse_traces(&p)?;
                if result.scenario.kind != "standard" {
                    // Runs of a secret scenario are drawn on its clock only once it is revealed.
                    let Some(r) = &verified else {
                        bail!(
                            "{}: traces of a secret scenario that was not revealed (no {REVEAL_FILE} verifies entry {:?}): run `armbench reveal` first",
                            p.display(),
                            row.id
                        );
                    };
                    traces.timeline = r.timeline.clone();
                }
                Some(traces)
            }
            None => None,
        };
        entries.push(LoadedEntry {
            row: row.clone(),
            result,
            traces,
            revealed: verified,
            lookalike: lookalikes.next().unwrap_or_default(),
        });
    }
    Ok(Batch {
        leaderboard,
        revealed,
        entries,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use armbench_core::evaluation::Roles;
    use armbench_core::model::ModelId;

    #[test]
    fn ids_must_be_plain_file_names() {
        for good in ["pid", "team-a_v2.1", "X9"] {
            assert!(check_id(good).is_ok(), "{good}");
        }
        for bad in ["", "..", ".hidden", "a/b", "a\\b", "<x>", "a b", "é"] {
            assert!(check_id(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn files_must_stay_inside_the_folder() {
        let base = Path::new("/out");
        assert_eq!(
            inside(base, "results/a.json").unwrap(),
            Path::new("/out/results/a.json")
        );
        for bad in ["/etc/passwd", "../x.json", "results/../../x", ""] {
            assert!(inside(base, bad).is_err(), "{bad}");
        }
    }

    /// A traces document as the judge writes it, of one run whose second buckets are gaps.
    fn written_traces() -> String {
        use armbench_core::evaluation::JudgeOptions;
        use armbench_results::keyed::ModelKey;
        use armbench_results::{OptionsDoc, ResultInputs, RunTraceDoc, ScenarioDoc};
        let inputs = ResultInputs {
            scoring_revision: armbench_core::SCORING_REVISION,
            options: OptionsDoc::from(JudgeOptions::default()),
            scenario: ScenarioDoc::standard(),
            manifest_sha256: None,
            r1_sha256: None,
            r2_sha256: None,
        };
        let doc = TracesDoc {
            schema: TRACES_SCHEMA.into(),
            inputs,
            bucket_s: 0.05,
            runs: vec![RunTraceDoc {
                model: ModelKey(ModelId::M1(9)),
                controller: Roles::Both,
                tool_position_mm_min: vec![Some(0.0), None],
                tool_position_mm_max: vec![Some(1.0), None],
                motor_torque_nm_min: vec![],
                motor_torque_nm_max: vec![],
            }],
        };
        serde_json::to_string(&doc).unwrap()
    }

    #[test]
    fn traces_read_null_as_a_gap_and_refuse_what_the_judge_does_not_write() {
        let good = written_traces();
        // A gap is written as JSON writes a non-finite number, and read back as one.
        assert!(good.contains("\"tool_position_mm_max\":[1.0,null]"), "{good}");
        let t = parse_traces_text(&good).unwrap();
        assert_eq!(t.runs[0].tool_position_mm_min, vec![Some(0.0), None]);
        assert_eq!((t.runs[0].model.0, t.runs[0].controller), (ModelId::M1(9), Roles::Both));
        let refused = |bad: String| format!("{:#}", parse_traces_text(&bad).unwrap_err());
        let err = refused(good.replace("[1.0,null]", "[1.0,\"x\"]"));
        assert!(err.contains("expected f64") && err.contains("column"), "{err}");
        let err = refused(good.replace(TRACES_SCHEMA, "armbench-traces/v0"));
        assert!(err.contains("schema"), "{err}");
        let err = refused(good.replace("\"bucket_s\":0.05", "\"bucket_s\":0.0"));
        assert!(err.contains("bucket_s"), "{err}");
        let err = refused(good.replace("[1.0,null]", "[1.0]"));
        assert!(err.contains("runs[0]") && err.contains("differ in length"), "{err}");
        let err = refused(good.replace("\"bucket_s\":0.05,", ""));
        assert!(err.contains("missing field `bucket_s`"), "{err}");
        // Words the core does not know are refused, naming them.
        for (from, to, what) in [("m1.10", "m1.11", "a model key"), ("R1=R2", "R3", "a controller role")] {
            let err = refused(good.replace(&format!("\"{from}\""), &format!("\"{to}\"")));
            assert!(err.contains(&format!("\"{to}\" is not {what}")), "{err}");
        }
    }
}
