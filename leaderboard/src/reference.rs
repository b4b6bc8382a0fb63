//! The organisers' example PID (benchmark §7), judged natively once per site build and per
//! distinct set of options the entries were judged with, so that each entry page can show,
//! set by set, how its cost differs from the example's.
//!
//! One evaluation takes about half a second. The options come from the entries' documents,
//! which are untrusted: only a few distinct option sets, each with a sensible number of
//! integration steps per sample, are judged; an entry judged otherwise (or by another scoring revision than this
//! site's) gets no comparison, and its page says why.

use armbench_core::SCORING_REVISION;
use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
use armbench_results::{EntryDoc, ModuleDoc, OptionsDoc, ResultDoc};

use crate::load::LoadedEntry;

/// At most this many distinct option sets are judged per site build.
pub const MAX_OPTION_SETS: usize = 4;

/// Sub-steps above this are not re-judged (the cost grows with them).
pub const MAX_SUBSTEPS: usize = 16;

/// The example PID's result for each option set judged.
#[derive(Debug, Clone, Default)]
pub struct References {
    judged: Vec<(OptionsDoc, ResultDoc)>,
}

/// What an entry page compares with.
#[derive(Debug, Clone, Copy)]
pub enum Comparison<'a> {
    /// The example PID judged with the entry's options.
    With(&'a ResultDoc),
    /// No comparison, and why (a sentence fragment: "the entry was judged with …").
    Skipped(&'static str),
}

/// The options the example PID is judged with for an entry judged with `o`: the same physics
/// and noise, without the entry's audit, noise spread or linear analysis (which the comparison
/// does not use). `None` on a secret scenario: the site does not have the secret.
fn judge_options(o: OptionsDoc) -> Option<JudgeOptions> {
    Some(JudgeOptions {
        noise: o.noise,
        integrator: o.integrator,
        substeps: o.substeps,
        keep_traces: false,
        noise_seed: o.noise_seed?,
        audit: false,
        seeds: 0,
        margins: false,
        fingerprint: false,
    })
}

/// The part of an entry's options the comparison depends on.
fn comparison_key(o: OptionsDoc) -> OptionsDoc {
    OptionsDoc { audit: false, seeds: 0, margins: false, ..o }
}

fn reference_entry() -> EntryDoc {
    let module = ModuleDoc {
        source: "builtin:pid".into(),
        sha256: None,
    };
    EntryDoc {
        name: "Example PID".into(),
        team: None,
        source_url: None,
        r1: module.clone(),
        r2: module,
        same_controller: true,
        manifest_sha256: None,
        submitted_at: None,
    }
}

/// Judging with these options is cheap enough and means the same scoring.
fn judgeable(doc: &ResultDoc) -> bool {
    doc.scoring_revision == SCORING_REVISION
        && (1..=MAX_SUBSTEPS).contains(&doc.options.substeps)
        && doc.options.noise_seed.is_some()
}

/// The document as an entry's is on the site: written as JSON and read back, so that the two
/// are compared figure for figure (serde_json's reading of a float it wrote can differ from
/// the float in the last bit, so the example PID's own page would otherwise show differences
/// of 1e-14).
fn as_read(doc: ResultDoc) -> ResultDoc {
    serde_json::to_string(&doc)
        .ok()
        .and_then(|text| serde_json::from_str(&text).ok())
        .unwrap_or(doc)
}

impl References {
    /// Judges the example PID once per distinct option set of the judged entries (those with
    /// runs), at most [`MAX_OPTION_SETS`] of them, in the entries' order.
    pub fn judge(entries: &[&LoadedEntry]) -> References {
        let mut wanted: Vec<OptionsDoc> = Vec::new();
        for e in entries {
            let doc = &e.result;
            let key = comparison_key(doc.options);
            if doc.runs.is_empty() || !judgeable(doc) || wanted.contains(&key) {
                continue;
            }
            if wanted.len() < MAX_OPTION_SETS {
                wanted.push(key);
            }
        }
        let judged = wanted
            .into_iter()
            .filter_map(|o| Some((o, judge_options(o)?)))
            .map(|(o, options)| {
                let judge = Judge::new(options);
                let evaluation = judge.evaluate(Entry::single(&armbench_sdk::ExamplePid::new));
                (o, as_read(ResultDoc::new(reference_entry(), &evaluation)))
            })
            .collect();
        References { judged }
    }

    /// What `doc`'s page compares with.
    pub fn for_entry(&self, doc: &ResultDoc) -> Comparison<'_> {
        if doc.scoring_revision != SCORING_REVISION {
            return Comparison::Skipped(
                "the entry was judged by another scoring revision than this site's",
            );
        }
        if !(1..=MAX_SUBSTEPS).contains(&doc.options.substeps) {
            return Comparison::Skipped(
                "the entry was judged with more integration steps per sample than this site \
                 re-judges",
            );
        }
        if doc.options.noise_seed.is_none() {
            return Comparison::Skipped(
                "the entry was judged on a secret scenario, which the site cannot re-judge the \
                 example PID on",
            );
        }
        match self.judged.iter().find(|(o, _)| *o == comparison_key(doc.options)) {
            Some((_, r)) => Comparison::With(r),
            None => Comparison::Skipped(
                "the entries were judged with too many different options to judge the example \
                 PID with each",
            ),
        }
    }
}
