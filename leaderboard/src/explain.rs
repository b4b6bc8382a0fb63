//! Why an entry scores what it scores: the reasons it does not rank (at the top of its page and,
//! shorter, on the ranking), why a run or a set has no value, and the cost breakdown per set
//! with the difference from the organisers' example PID.
//!
//! The words are the judge's: a line of [`ResultDoc::reasons`] (which the batch summary and the
//! leaderboard's `reasons` use too) is shown as it is, except that the requirements a run that
//! did not complete left without a value are said once per scope, with that run's reason,
//! instead of once per requirement as "none".

use std::fmt::Write as _;

use armbench_core::criteria::Criterion;
use armbench_core::evaluation::{ControllerRole, RequirementKind, Roles, Scope, Verdict};
use armbench_core::model::{ModelId, ModelSet};
use armbench_results::{CriteriaDoc, RequirementDoc, ResultDoc, RunDoc, RunEnded, SetDoc, VersusDoc};

use crate::html::{data_num, esc, num};
use crate::reference::Comparison;

/// Where the criteria and the costs are defined (the site is offline: a path in the
/// repository, not a link).
pub const DEFINITIONS: &str = "<code>docs/benchmark.md</code> §5 (the criteria) and §6 (the costs) \
                               in the armbench repository";

/// `text` with its first letter in upper case.
pub fn capitalised(text: &str) -> String {
    let mut chars = text.chars();
    chars
        .next()
        .map(|c| c.to_uppercase().chain(chars).collect())
        .unwrap_or_default()
}

/// A requirement that has no value because a run gave none (not a stability row, which has
/// its reason in `detail`).
fn without_value(r: &RequirementDoc) -> bool {
    r.value.is_none() && !(r.name == RequirementKind::Stable && r.detail.is_some())
}

/// The run a requirement names (its worst model, run by its controller).
fn run_of(doc: &ResultDoc, model: ModelId, controller: Roles) -> Option<&RunDoc> {
    doc.runs
        .iter()
        .find(|r| r.model.0 == model && r.controller == controller)
}

/// Why a run did not complete, in the report's words: its stability sentence for a run that
/// diverged; for a controller failure, where (the fault itself is the disqualification's).
pub fn run_why(doc: &ResultDoc, r: &RunDoc) -> String {
    match r.ended {
        RunEnded::Completed => r.stability.clone(),
        RunEnded::Diverged => r.stability.clone(),
        RunEnded::ControllerFailed => {
            let named = doc.disqualified.as_ref().filter(|d| {
                d.run.is_some_and(|m| m.0 == r.model.0) && d.controller == Some(r.controller)
            });
            match named {
                Some(d) => match d.sample {
                    Some(k) => {
                        format!("the controller failed at sample {k} (the disqualification)")
                    }
                    None => "the controller failed (the disqualification)".into(),
                },
                None => "the controller failed".into(),
            }
        }
    }
}

/// Why a requirement has no value: the run it names did not complete.
pub fn requirement_no_value_why(doc: &ResultDoc, r: &RequirementDoc) -> String {
    match run_of(doc, r.model.0, r.controller) {
        Some(run) if run.ended != RunEnded::Completed => {
            format!("no value, the run did not complete: {}", run_why(doc, run))
        }
        _ => "no value".into(),
    }
}

/// One reason on a page.
#[derive(Debug, Clone, PartialEq)]
pub struct Reason {
    /// `disqualified`, `not-judged`, `requirement`, `stability`, `no-value`.
    pub kind: &'static str,
    pub text: String,
}

/// The lines of [`ResultDoc::reasons`] for the failed requirements, each with its requirement.
type Paired<'a> = Vec<(String, &'a RequirementDoc)>;

/// The verdict's line of [`ResultDoc::reasons`] and the others paired with the failed
/// requirements; `None` if they do not pair up (then the lines are shown as they are).
fn paired_requirement_lines(doc: &ResultDoc) -> (Option<String>, Option<Paired<'_>>) {
    let mut lines = doc.reasons();
    // Cause first, as the document's reasons are.
    let failed: Vec<&RequirementDoc> = doc.failed_requirements_by_cause();
    let verdict_line = (doc.disqualified.is_some() && !lines.is_empty()).then(|| lines.remove(0));
    if lines.len() != failed.len() {
        return (verdict_line, None);
    }
    (verdict_line, Some(lines.into_iter().zip(failed).collect()))
}

/// Why the entry does not rank: the verdict's line (disqualified, not judged), then one line
/// per missed requirement, those without a value (a run did not complete) once per controller
/// and scope with the run's reason. Empty when the entry is valid.
pub fn reasons(doc: &ResultDoc) -> Vec<Reason> {
    let mut out = Vec::new();
    let (verdict_line, paired) = paired_requirement_lines(doc);
    if let Some(line) = verdict_line {
        let kind = if doc.verdict == Verdict::NotJudged {
            "not-judged"
        } else {
            "disqualified"
        };
        out.push(Reason { kind, text: line });
    }
    let Some(paired) = paired else {
        // Lines the pages cannot pair with requirements: as the judge wrote them.
        let skip = usize::from(doc.disqualified.is_some());
        out.extend(doc.reasons().into_iter().skip(skip).map(|text| Reason {
            kind: "requirement",
            text,
        }));
        return out;
    };
    // (controller, scope) groups of requirements without a value, in order of appearance.
    let mut groups: Vec<(Roles, Scope, usize)> = Vec::new();
    for (line, r) in &paired {
        if without_value(r) {
            if groups
                .iter()
                .any(|(c, s, _)| *c == r.controller && *s == r.scope)
            {
                continue;
            }
            groups.push((r.controller, r.scope, out.len()));
            out.push(Reason {
                kind: "no-value",
                text: String::new(),
            });
            continue;
        }
        let kind = if r.name == RequirementKind::Stable {
            "stability"
        } else {
            "requirement"
        };
        out.push(Reason {
            kind,
            text: line.clone(),
        });
    }
    for (controller, scope, at) in groups {
        let members: Vec<&RequirementDoc> = paired
            .iter()
            .map(|(_, r)| *r)
            .filter(|r| without_value(r) && r.controller == controller && r.scope == scope)
            .collect();
        let keys: Vec<&str> = members.iter().map(|r| r.name.key()).collect();
        let first = members[0];
        out[at].text = format!(
            "{controller} {} on {scope} ({}): {}",
            keys.join(", "),
            first.model.0,
            requirement_no_value_why(doc, first)
        );
    }
    out
}

/// The runs that did not complete, one line each in the report's words (`R1=R2 on M1 #3:
/// diverged: …`); runs with the very same reason are said together.
pub fn incomplete_runs(doc: &ResultDoc) -> Vec<String> {
    let mut groups: Vec<(Roles, String, Vec<ModelId>)> = Vec::new();
    for r in doc.runs.iter().filter(|r| r.ended != RunEnded::Completed) {
        let why = run_why(doc, r);
        match groups
            .iter_mut()
            .find(|(c, w, _)| *c == r.controller && *w == why)
        {
            Some(g) => g.2.push(r.model.0),
            None => groups.push((r.controller, why, vec![r.model.0])),
        }
    }
    groups
        .into_iter()
        .map(|(controller, why, models)| match models.as_slice() {
            [one] => format!("{controller} on {one}: {why}"),
            many => format!(
                "{controller}, {} runs ({}): {why}",
                many.len(),
                many.iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
        })
        .collect()
}

/// The runs that make a set's score.
pub fn set_runs(doc: &ResultDoc, set: ModelSet, r2_nominal: bool) -> Vec<&RunDoc> {
    doc.runs
        .iter()
        .filter(|r| match set {
            ModelSet::Nominal => {
                r.model.0 == ModelId::Nominal
                    && if r2_nominal {
                        r.controller == Roles::Only(ControllerRole::R2)
                    } else {
                        r.controller != Roles::Only(ControllerRole::R2)
                    }
            }
            ModelSet::M1 => matches!(r.model.0, ModelId::M1(_)),
            ModelSet::M2 => matches!(r.model.0, ModelId::M2(_)),
        })
        .collect()
}

/// Why a set has no score: how many of its runs did not complete, and the first one's reason.
pub fn not_scored_why(doc: &ResultDoc, set: ModelSet, r2_nominal: bool) -> String {
    let runs = set_runs(doc, set, r2_nominal);
    let incomplete: Vec<&&RunDoc> = runs
        .iter()
        .filter(|r| r.ended != RunEnded::Completed)
        .collect();
    match incomplete.first() {
        None => "not scored".into(),
        Some(first) if runs.len() == 1 => format!("not scored: {}", run_why(doc, first)),
        Some(first) => format!(
            "not scored: {} of {} runs did not complete (the first, {}: {})",
            incomplete.len(),
            runs.len(),
            first.model.0,
            run_why(doc, first)
        ),
    }
}

/// The top of an entry page that is not valid: why, before any table, never collapsed.
pub fn why_section(doc: &ResultDoc) -> String {
    if doc.verdict == Verdict::Valid {
        return String::new();
    }
    let reasons = reasons(doc);
    let incomplete = incomplete_runs(doc);
    let mut s = format!(
        "<section id=\"why\" class=\"why\" data-verdict=\"{}\"><h2>Why this entry is not ranked: {}</h2>\n",
        esc(doc.verdict.key()),
        esc(doc.verdict.label())
    );
    if let Some(d) = &doc.disqualified {
        // The verdict's own word and the judge's one line (it names controller, run, sample).
        let id = if doc.verdict == Verdict::NotJudged {
            "not-judged"
        } else {
            "disqualified"
        };
        let _ = writeln!(
            s,
            "<div class=\"alert bad\" id=\"{id}\"><b>{}</b>: {}</div>",
            esc(&capitalised(doc.verdict.label())),
            esc(&d.reason)
        );
    }
    let requirements: Vec<&Reason> = reasons
        .iter()
        .filter(|r| r.kind != "disqualified" && r.kind != "not-judged")
        .collect();
    if !requirements.is_empty() {
        let missed = doc.requirements.iter().filter(|r| !r.passed).count();
        let _ = write!(
            s,
            "<div class=\"alert bad\" id=\"missed\"><b>Requirements missed: {missed} of {}</b><ul>",
            doc.requirements.len()
        );
        for r in requirements {
            let _ = write!(s, "<li class=\"{}\">{}</li>", r.kind, esc(&r.text));
        }
        s.push_str("</ul></div>\n");
    }
    if !incomplete.is_empty() {
        let count = doc
            .runs
            .iter()
            .filter(|r| r.ended != RunEnded::Completed)
            .count();
        let _ = write!(
            s,
            "<div class=\"alert bad\" id=\"incomplete\"><b>Runs that did not complete: {count} of \
             {}</b> (their criteria, and the sets they belong to, have no value)<ul>",
            doc.runs.len()
        );
        for line in incomplete {
            let _ = write!(s, "<li>{}</li>", esc(&line));
        }
        s.push_str("</ul></div>\n");
    }
    s.push_str("</section>\n");
    s
}

/// The ranking's short list for an entry that does not rank: for a disqualified or not judged
/// entry its verdict's line (what follows from it is on its page), else its missed
/// requirements as on its page, at most [`INDEX_REASONS`] lines.
pub fn index_reasons(doc: &ResultDoc) -> Vec<Reason> {
    let all = reasons(doc);
    if doc.disqualified.is_some() {
        let mut first: Vec<Reason> = all.into_iter().take(1).collect();
        let missed = doc.requirements.iter().filter(|r| !r.passed).count();
        if missed > 0 {
            first.push(Reason {
                kind: "more",
                text: format!("and so {missed} requirement(s) missed: see the entry's page"),
            });
        }
        return first;
    }
    if all.len() > INDEX_REASONS {
        let more = all.len() - (INDEX_REASONS - 1);
        let mut shown: Vec<Reason> = all.into_iter().take(INDEX_REASONS - 1).collect();
        shown.push(Reason {
            kind: "more",
            text: format!("and {more} more: see the entry's page"),
        });
        return shown;
    }
    all
}

/// At most this many lines per entry on the ranking.
const INDEX_REASONS: usize = 5;

// ---- cost breakdown ----

/// One set of the breakdown.
struct BreakdownSet<'a> {
    key: &'static str,
    label: &'static str,
    k_name: &'static str,
    set: &'a SetDoc,
    /// The example PID's set compared with.
    reference: Option<ExampleSet>,
    model_set: ModelSet,
    r2_nominal: bool,
}

/// The example PID's figures of one set, as the entry's document stores them.
#[derive(Clone, Copy)]
struct ExampleSet {
    /// Its K_nom, K1 or K2.
    k: Option<f64>,
    /// Its contributions `0.702 · α · value`.
    contributions: Option<CriteriaDoc>,
    /// The entry's contributions minus these, as the judge subtracted them; `None` where the
    /// judge did not compare (R2's nominal run, which is compared with the example's M_nom
    /// here, not in the document).
    delta: Option<CriteriaDoc>,
}

impl ExampleSet {
    fn nominal(v: &VersusDoc, with_delta: bool) -> Self {
        ExampleSet {
            k: v.example_k_nom,
            contributions: v.example_contributions.nom,
            delta: v.delta_contributions.nom.filter(|_| with_delta),
        }
    }

    fn m1(v: &VersusDoc) -> Self {
        ExampleSet { k: v.example_k1, contributions: v.example_contributions.m1, delta: v.delta_contributions.m1 }
    }

    fn m2(v: &VersusDoc) -> Self {
        ExampleSet { k: v.example_k2, contributions: v.example_contributions.m2, delta: v.delta_contributions.m2 }
    }
}

/// Values, contributions and shares of a set, from the document (or, for a document written
/// without them, computed from its criteria the judge's way).
fn breakdown_of(set: &SetDoc) -> Option<[(f64, f64, f64); Criterion::COUNT]> {
    let c = set.criteria.as_ref()?;
    let contributions = set
        .contributions
        .unwrap_or_else(|| c.0.contributions().into());
    let shares = set.shares.unwrap_or_else(|| c.0.shares().into());
    let mut out = [(0.0, 0.0, 0.0); Criterion::COUNT];
    for (i, crit) in Criterion::ALL.iter().enumerate() {
        out[i] = (c[*crit], contributions[*crit], shares[*crit]);
    }
    Some(out)
}

/// A difference, entry minus example, as shown (two decimals, a real minus sign) and its class:
/// negative is better.
fn diff_text(d: f64) -> (String, &'static str) {
    if d.abs() < 0.005 {
        ("0.00".to_string(), "same")
    } else if d < 0.0 {
        (format!("−{:.2}", -d), "better")
    } else {
        (format!("+{d:.2}"), "worse")
    }
}

/// A difference's table cell.
fn diff_cell(d: Option<f64>, class: &str) -> String {
    match d {
        Some(d) if d.is_finite() => {
            let (text, sign) = diff_text(d);
            format!(
                "<td class=\"num diff {sign} {class}\" data-v=\"{}\">{text}</td>",
                data_num(Some(d))
            )
        }
        _ => format!("<td class=\"num diff {class}\" data-v=\"\">—</td>"),
    }
}

/// A share as a small bar (an SVG rectangle: no inline style, which the CSP refuses).
fn share_bar(share: f64) -> String {
    let w = (share.clamp(0.0, 1.0) * 60.0 * 10.0).round() / 10.0;
    format!(
        "<svg class=\"share-bar\" viewBox=\"0 0 60 8\" width=\"60\" height=\"8\" aria-hidden=\"true\">\
         <rect class=\"track\" width=\"60\" height=\"8\"/><rect class=\"fill\" width=\"{w}\" height=\"8\"/></svg>"
    )
}

fn breakdown_table(doc: &ResultDoc, b: &BreakdownSet<'_>) -> String {
    let mut s = format!(
        "<div class=\"breakdown-box\"><h3>{} <small>{} = {}</small></h3>",
        esc(b.label),
        b.k_name,
        num(b.set.k, 2)
    );
    let Some(rows) = breakdown_of(b.set) else {
        let _ = write!(
            s,
            "<p class=\"not-scored\" data-set=\"{}\">{}</p></div>",
            b.key,
            esc(&not_scored_why(doc, b.model_set, b.r2_nominal))
        );
        return s;
    };
    // The three biggest shares stand out.
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&i, &j| rows[j].2.total_cmp(&rows[i].2));
    let big: Vec<usize> = order
        .into_iter()
        .take(3)
        .filter(|&i| rows[i].2 > 0.0)
        .collect();
    let _ = write!(
        s,
        "<div class=\"table-scroll\"><table class=\"breakdown\" id=\"breakdown-{}\" data-set=\"{}\">\
         <thead><tr><th>criterion</th><th class=\"num\">α</th><th class=\"num\">value</th>\
         <th class=\"num\" title=\"0.702 · α · value\">0.702·α·value</th>\
         <th class=\"num\">share of {}</th>{}</tr></thead><tbody>",
        b.key,
        b.key,
        b.k_name,
        if b.reference.is_some() {
            "<th class=\"num\">example PID</th><th class=\"num\" title=\"this entry minus the \
             example PID: negative is better\">difference</th>"
        } else {
            ""
        }
    );
    for (i, crit) in Criterion::ALL.iter().enumerate() {
        let (value, contribution, share) = rows[i];
        let _ = write!(
            s,
            "<tr data-criterion=\"{}\"{}><th>{} <small>{}</small></th><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td class=\"num contribution\" data-v=\"{}\">{}</td>\
             <td class=\"num share\" data-v=\"{}\">{} {:.1} %</td>",
            crit.key(),
            if big.contains(&i) {
                " class=\"big\""
            } else {
                ""
            },
            crit.heading(),
            esc(crit.unit()),
            crit.weight(),
            num(Some(value), 3),
            data_num(Some(contribution)),
            num(Some(contribution), 2),
            data_num(Some(share)),
            share_bar(share),
            share * 100.0
        );
        if let Some(r) = b.reference {
            let theirs = r.contributions.map(|c| c[*crit]);
            let _ = write!(
                s,
                "<td class=\"num ref\" data-v=\"{}\">{}</td>",
                data_num(theirs),
                num(theirs, 2)
            );
            let d = r.delta.map(|d| d[*crit]).or_else(|| theirs.map(|t| contribution - t));
            s.push_str(&diff_cell(d, ""));
        }
        s.push_str("</tr>");
    }
    let share_sum: f64 = rows.iter().map(|r| r.2).sum();
    let _ = write!(
        s,
        "</tbody><tfoot><tr class=\"k\"><th>{}</th><td></td><td></td>\
         <td class=\"num k\" data-v=\"{}\">{}</td><td class=\"num\">{:.1} %</td>",
        b.k_name,
        data_num(b.set.k),
        num(b.set.k, 2),
        share_sum * 100.0
    );
    if let Some(r) = b.reference {
        let _ = write!(
            s,
            "<td class=\"num ref k\" data-v=\"{}\">{}</td>",
            data_num(r.k),
            num(r.k, 2)
        );
        let d = b.set.k.zip(r.k).map(|(a, b)| a - b);
        s.push_str(&diff_cell(d, "k-diff"));
    }
    s.push_str("</tr></tfoot></table></div></div>");
    s
}

/// Per set, each criterion's weight, value, contribution 0.702·α·value and share of K, the
/// biggest shares highlighted, next to the example PID's contributions and the difference.
pub fn breakdown_section(doc: &ResultDoc, comparison: Comparison<'_>) -> String {
    let reference = match comparison {
        Comparison::With(r) => Some(r),
        Comparison::Skipped(_) => None,
    };
    let two = doc.sets.r2_nom.is_some();
    let mut sets = vec![BreakdownSet {
        key: "nom",
        label: if two { "M_nom (R1)" } else { "M_nom" },
        k_name: "K_nom",
        set: &doc.sets.nom,
        reference: reference.map(|r| ExampleSet::nominal(r, true)),
        model_set: ModelSet::Nominal,
        r2_nominal: false,
    }];
    if let Some(r2) = &doc.sets.r2_nom {
        sets.push(BreakdownSet {
            key: "r2-nom",
            label: "M_nom (R2; a requirement, not in K_total)",
            k_name: "K",
            set: r2,
            reference: reference.map(|r| ExampleSet::nominal(r, false)),
            model_set: ModelSet::Nominal,
            r2_nominal: true,
        });
    }
    sets.push(BreakdownSet {
        key: "m1",
        label: "M1 (max over 10)",
        k_name: "K1",
        set: &doc.sets.m1,
        reference: reference.map(ExampleSet::m1),
        model_set: ModelSet::M1,
        r2_nominal: false,
    });
    sets.push(BreakdownSet {
        key: "m2",
        label: "M2 (max over 10)",
        k_name: "K2",
        set: &doc.sets.m2,
        reference: reference.map(ExampleSet::m2),
        model_set: ModelSet::M2,
        r2_nominal: false,
    });
    let mut s = format!(
        "<p class=\"note\">What each criterion costs: its contribution 0.702 · α · value to the \
         set's K (they add up to K) and its share of K; the three biggest shares of each set are \
         highlighted. For M1 and M2 the value is the worst over the ten models. Definitions: {DEFINITIONS}.</p>"
    );
    match comparison {
        Comparison::With(r) => {
            let o = doc.options;
            let d = r.delta_k_total;
            let (d_text, d_class) = d
                .filter(|d| d.is_finite())
                .map_or(("—".to_string(), "none"), diff_text);
            let _ = write!(
                s,
                "<p class=\"note\" id=\"comparison\">Compared with the organisers' example PID \
                 (<code>docs/benchmark.md</code> §7), judged by the judge alongside this entry, on the \
                 same scenario and with the same options (noise {}, integrator {}, {} step(s) per \
                 sample): difference = this entry − the \
                 example; <b>negative is better</b> than the example.{} K<sub>total</sub>: {} against \
                 the example's {}, difference <span class=\"diff-total {d_class}\" data-v=\"{}\">{d_text}</span>.</p>",
                if o.noise { "on" } else { "off" },
                esc(o.integrator.key()),
                o.substeps,
                if two {
                    " M_nom (R2) is compared with the example on M_nom."
                } else {
                    ""
                },
                num(doc.k_total, 2),
                num(r.example_k_total, 2),
                data_num(d),
            );
        }
        Comparison::Skipped(why) => {
            let _ = write!(
                s,
                "<p class=\"note\" id=\"no-comparison\">No comparison with the example PID: {}.</p>",
                esc(why)
            );
        }
    }
    s.push_str("<div class=\"breakdowns\">");
    for b in &sets {
        s.push_str(&breakdown_table(doc, b));
    }
    s.push_str("</div>");
    s
}
