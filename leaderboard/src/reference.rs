//! The comparison with the organisers' example PID (benchmark §7), as the judge stored it in
//! each result (`versus_example_pid`): the batch judges the example once, on the same scenario
//! and with the same options as its entries, so the comparison holds on a secret scenario too
//! and the site judges nothing.

use armbench_results::{ResultDoc, VersusDoc};

/// What an entry page compares with.
#[derive(Debug, Clone, Copy)]
pub enum Comparison<'a> {
    /// The example PID judged alongside the entry.
    With(&'a VersusDoc),
    /// No comparison, and why (a sentence fragment: "the entry was judged …").
    Skipped(&'static str),
}

impl<'a> Comparison<'a> {
    /// What `doc`'s page compares with: the document's own comparison, or why it has none.
    pub fn of(doc: &'a ResultDoc) -> Self {
        match &doc.versus_example_pid {
            Some(versus) => Comparison::With(versus),
            // The judge compares only an entry with scores (`VersusDoc::of`).
            None if doc.k_nom.is_none() => Comparison::Skipped("the entry has no scores to compare"),
            // Cost-only judging (`armbench judge --fast`) leaves the linear analysis and the
            // example PID out, and says so by its options.
            None if !doc.options.margins => Comparison::Skipped(
                "the entry was judged cost-only, without the example PID alongside",
            ),
            None => Comparison::Skipped(
                "the judge that wrote this result did not judge the example PID alongside it",
            ),
        }
    }
}
