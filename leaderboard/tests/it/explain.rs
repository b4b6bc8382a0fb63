//! Pages that explain a score: why an entry does not rank, at the top of its page; the reason a
//! run that diverged gives instead of rows of "no value"; the cost breakdown per set with the
//! difference from the example PID (as the result stores it); and the verdict's words, "not judged"
//! and "disqualified", the same on the ranking, the entry page and in `ResultDoc::reasons`.

use crate::common;

use armbench_core::criteria::Criterion;
use armbench_leaderboard::{SiteSummary, render_site};
use armbench_results::ResultDoc;
use common::{TempBatch, attr, read};

fn rendered(tag: &str) -> (TempBatch, SiteSummary) {
    let batch = TempBatch::new(tag);
    let summary = render_site(&batch.dir).expect("the site renders");
    (batch, summary)
}

fn page(summary: &SiteSummary, id: &str) -> String {
    read(&summary.site_dir.join(format!("entries/{id}.html")))
}

fn result(id: &str) -> ResultDoc {
    let (_, text, _) = common::documents()
        .entries
        .iter()
        .find(|(i, _, _)| i == id)
        .unwrap_or_else(|| panic!("{id} is not in the fixture"));
    serde_json::from_str(text).unwrap()
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// The part of `html` from `start` to the next `end` (inclusive of neither's end).
fn between<'a>(html: &'a str, start: &str, end: &str) -> &'a str {
    let from = html
        .find(start)
        .unwrap_or_else(|| panic!("{start} not found"));
    let rest = &html[from..];
    &rest[..rest.find(end).unwrap_or(rest.len())]
}

/// The `<tr …>` row of the ranking with this id, to its `</tr>`.
fn index_row<'a>(index: &'a str, id: &str) -> &'a str {
    between(index, &format!("id=\"row-{id}\""), "</tr>")
}

#[test]
fn an_invalid_entrys_page_shows_its_reasons_before_the_first_table() {
    let (batch, summary) = rendered("why-first");
    for id in ["noisy-pid", "diverged", "failing-pid", "hostile"] {
        let html = page(&summary, id);
        let why = html
            .find("<section id=\"why\"")
            .unwrap_or_else(|| panic!("{id}: no why section"));
        // Before any table, and visible: not inside a collapsed section.
        if let Some(table) = html.find("<table") {
            assert!(why < table, "{id}: the reasons come after a table");
        }
        assert!(!html[..why].contains("<details"), "{id}");
        let section = between(&html, "<section id=\"why\"", "</section>");
        assert!(!section.contains("<details"), "{id}");
        // Every reason the judge gives is there, in its words (a requirement without a value
        // is said once per scope instead, tested below).
        let doc = result(id);
        assert!(!doc.reasons().is_empty(), "{id}");
        for (line, r) in doc
            .reasons()
            .iter()
            .skip(usize::from(doc.disqualified.is_some()))
            .zip(doc.failed_requirements_by_cause())
        {
            if r.value.is_some() || r.detail.is_some() {
                assert!(section.contains(&esc(line)), "{id}: {line}");
            }
        }
        if let Some(d) = &doc.disqualified {
            assert!(section.contains(&esc(&d.reason)), "{id}: {}", d.reason);
        }
    }
    // The noisy PID misses T_NOISE with a figure: its lines name the figure and the limit.
    let noisy = page(&summary, "noisy-pid");
    let missed = between(&noisy, "<div class=\"alert bad\" id=\"missed\">", "</div>");
    assert!(
        missed.contains("t_noise on M1") && missed.contains("not below 5"),
        "{missed}"
    );
    // A valid entry has no such section.
    assert!(!page(&summary, "example-pid").contains("id=\"why\""));
    drop(batch);
}

#[test]
fn a_diverged_entrys_page_shows_the_divergence_reason() {
    let (batch, summary) = rendered("diverged");
    let html = page(&summary, "diverged");
    let doc = result("diverged");
    let first_table = html.find("<table").unwrap();
    let why = between(&html, "<section id=\"why\"", "</section>");
    assert!(html.find("<section id=\"why\"").unwrap() < first_table);
    // Every run that did not complete, with its reason.
    let incomplete = between(why, "id=\"incomplete\"", "</div>");
    assert!(
        incomplete.contains("Runs that did not complete: 23 of 23"),
        "{incomplete}"
    );
    // One line per run, or one for several runs with the very same reason:
    // `R1=R2 on M1 #2: diverged: …` or `R1=R2, 2 runs (M1 #1; M1 #3): diverged: …`.
    let lines: Vec<&str> = incomplete
        .split("<li>")
        .skip(1)
        .map(|l| &l[..l.find("</li>").unwrap()])
        .collect();
    for r in &doc.runs {
        assert!(r.stability.starts_with("diverged: "), "{}", r.stability);
        let (model, why) = (esc(&r.model.0.to_string()), esc(&r.stability));
        let single = format!("{} on {model}: {why}", r.controller);
        let in_group = |l: &&str| {
            l.ends_with(&format!("): {why}"))
                && l.split_once(" runs (").is_some_and(|(_, rest)| {
                    rest[..rest.find("): ").unwrap()]
                        .split("; ")
                        .any(|m| m == model)
                })
        };
        assert_eq!(
            lines
                .iter()
                .filter(|l| **l == single || in_group(l))
                .count(),
            1,
            "{single}: {lines:?}"
        );
    }
    // No rows of "none": the requirements a run left without a value are said once per scope,
    // with the reason of the run.
    let missed = between(why, "id=\"missed\"", "</div>");
    assert!(!missed.contains("none not below"), "{missed}");
    let no_value: Vec<&str> = missed.split("<li class=\"no-value\">").skip(1).collect();
    assert_eq!(no_value.len(), 3, "one line per set: {missed}");
    let nominal = doc
        .runs
        .iter()
        .find(|r| r.model.0.to_string() == "M_nom")
        .unwrap();
    assert!(
        no_value[0].starts_with(&esc(&format!(
            "R1=R2 ts1, ts2, ts3, ts4, t_noise on M_nom (M_nom): no value, the run did not \
             complete: {}",
            nominal.stability
        ))),
        "{}",
        no_value[0]
    );
    assert!(missed.matches("<li").count() <= 8, "{missed}");
    // The tables below say why a row is empty instead of fifteen dashes.
    let criteria = between(&html, "id=\"criteria\"", "</table>");
    assert_eq!(
        criteria
            .matches("<td class=\"not-scored\" colspan=\"15\">")
            .count(),
        3
    );
    assert!(criteria.contains(
        "not scored: 10 of 10 runs did not complete (the first, M1 #1: diverged: the tool passed"
    ));
    assert!(criteria.contains(&format!("not scored: {}", esc(&nominal.stability))));
    let m1 = between(&html, "id=\"criteria-m1\"", "</table>");
    assert_eq!(
        m1.matches("<td class=\"not-scored\"").count(),
        11,
        "ten models and the max"
    );
    let requirements = between(&html, "id=\"requirements\"", "</table>");
    assert!(
        !requirements.contains("<td class=\"why\"></td></tr>"),
        "every missed row says why"
    );
    assert!(requirements.contains("no value, the run did not complete: diverged: the tool passed"));
    // The breakdown has nothing to break down, and says why.
    let breakdown = between(&html, "<section id=\"breakdown-section\">", "</section>");
    assert!(!breakdown.contains("<table"));
    assert_eq!(breakdown.matches("<p class=\"not-scored\"").count(), 3);
    // The ranking says it in a few lines too, not in twenty.
    let index = read(&summary.index);
    let row = index_row(&index, "diverged");
    let reasons = between(row, "<ul class=\"reasons\">", "</ul>");
    assert_eq!(reasons.matches("<li").count(), 5, "{reasons}");
    assert!(reasons.contains("diverged: the tool passed") && !reasons.contains("none not below"));
    assert!(
        reasons.contains("<li class=\"more\">and 4 more: see the entry&#39;s page</li>"),
        "{reasons}"
    );
    drop(batch);
}

/// `(data-v of every share cell, of every contribution, of K, of the K difference)` of a set's
/// breakdown table.
fn breakdown(html: &str, set: &str) -> (Vec<f64>, Vec<f64>, f64, Option<f64>) {
    let table = between(
        html,
        &format!("<table class=\"breakdown\" id=\"breakdown-{set}\""),
        "</table>",
    );
    let values = |class: &str| -> Vec<f64> {
        table
            .split(&format!("<td class=\"{class}\""))
            .skip(1)
            .map(|c| attr(&format!(" {c}"), "data-v").unwrap().parse().unwrap())
            .collect()
    };
    let k = values("num k")[0];
    let diff = table
        .split("<td class=\"num diff ")
        .skip(1)
        .find(|c| c[..c.find('"').unwrap()].contains("k-diff"))
        .map(|c| attr(&format!(" {c}"), "data-v").unwrap().parse().unwrap());
    (values("num share"), values("num contribution"), k, diff)
}

#[test]
fn the_breakdown_shares_sum_to_100_percent_and_the_example_pid_differs_from_itself_by_zero() {
    let (batch, summary) = rendered("breakdown");
    for id in ["example-pid", "tuned-pid", "noisy-pid"] {
        let html = page(&summary, id);
        let sets: &[&str] = if id == "tuned-pid" {
            &["nom", "r2-nom", "m1", "m2"]
        } else {
            &["nom", "m1", "m2"]
        };
        for set in sets {
            let (shares, contributions, k, _) = breakdown(&html, set);
            assert_eq!(shares.len(), 15, "{id} {set}");
            let total: f64 = shares.iter().sum();
            assert!(
                (total * 100.0 - 100.0).abs() <= 0.1,
                "{id} {set}: shares sum to {total}"
            );
            let sum: f64 = contributions.iter().sum();
            assert!((sum - k).abs() <= 1e-6 * k, "{id} {set}: {sum} vs K {k}");
            // The three biggest shares stand out.
            let table = between(&html, &format!("id=\"breakdown-{set}\""), "</table>");
            assert_eq!(table.matches(" class=\"big\"").count(), 3, "{id} {set}");
        }
        // Definitions named by their place in the repository (the site is offline).
        assert!(html.contains("<code>docs/benchmark.md</code> §5"), "{id}");
        // Before the responses, after the criteria.
        let at = html.find("id=\"breakdown-section\"").unwrap();
        assert!(html.find("id=\"criteria-section\"").unwrap() < at);
        assert!(at < html.find("id=\"plots-section\"").unwrap());
    }
    // The example PID the judge judged alongside is the entry itself.
    let pid = page(&summary, "example-pid");
    assert!(pid.contains("id=\"comparison\""));
    for set in ["nom", "m1", "m2"] {
        let (_, _, _, diff) = breakdown(&pid, set);
        assert_eq!(diff, Some(0.0), "example PID, {set}");
        let table = between(&pid, &format!("id=\"breakdown-{set}\""), "</table>");
        assert!(table.contains("k-diff\" data-v=\"0\">0.00</td>"), "{table}");
        assert!(
            !table.contains("class=\"num diff better") && !table.contains("class=\"num diff worse")
        );
    }
    assert!(pid.contains("<span class=\"diff-total same\" data-v=\"0\">0.00</span>"));
    // Another controller differs, with the sign of entry minus example: its K_total is lower.
    let tuned = page(&summary, "tuned-pid");
    let doc = result("tuned-pid");
    let example = result("example-pid");
    for (set, k, k_example) in [
        ("nom", doc.sets.nom.k, example.sets.nom.k),
        ("m1", doc.sets.m1.k, example.sets.m1.k),
        ("m2", doc.sets.m2.k, example.sets.m2.k),
    ] {
        let (_, _, _, diff) = breakdown(&tuned, set);
        let expected = k.unwrap() - k_example.unwrap();
        assert!(expected != 0.0);
        assert!(
            (diff.unwrap() - expected).abs() < 1e-9,
            "{set}: {diff:?} vs {expected}"
        );
    }
    drop(batch);
}

#[test]
fn the_comparison_is_the_documents_own_and_a_result_without_one_says_why() {
    let batch = TempBatch::new("no-comparison");
    let edit = |id: &str, change: &dyn Fn(&mut ResultDoc)| {
        let path = batch.path(&format!("results/{id}.json"));
        let mut doc: ResultDoc = serde_json::from_str(&read(&path)).unwrap();
        change(&mut doc);
        std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    };
    // Figures no judging of the example PID gives: the page shows what the document says.
    edit("tuned-pid", &|doc| {
        let v = doc.versus_example_pid.as_mut().expect("judged alongside the example");
        v.example_k_total = Some(1234.5);
        v.delta_k_total = Some(-1111.25);
        v.example_contributions.m1.as_mut().unwrap().0[Criterion::E1] = 77.75;
        v.delta_contributions.m1.as_mut().unwrap().0[Criterion::E1] = -66.5;
    });
    // Judged by a judge that did not compare, and judged cost-only.
    edit("noisy-pid", &|doc| doc.versus_example_pid = None);
    edit("example-pid", &|doc| {
        doc.versus_example_pid = None;
        doc.options.margins = false;
    });
    let summary = render_site(&batch.dir).unwrap();
    let tuned = page(&summary, "tuned-pid");
    let note = between(&tuned, "id=\"comparison\"", "</p>");
    assert!(note.contains("the example's 1234.50"), "{note}");
    assert!(note.contains("data-v=\"-1111.25\">−1111.25</span>"), "{note}");
    let row = between(
        &between(&tuned, "id=\"breakdown-m1\"", "</table>"),
        "data-criterion=\"e1\"",
        "</tr>",
    );
    assert!(row.contains("data-v=\"77.75\">77.75</td>") && row.contains("data-v=\"-66.5\">−66.50</td>"), "{row}");
    for (id, why) in [
        ("noisy-pid", "did not judge the example PID alongside it"),
        ("example-pid", "judged cost-only"),
        ("failing-pid", "has no scores to compare"),
    ] {
        let html = page(&summary, id);
        let note = between(&html, "id=\"no-comparison\"", "</p>");
        assert!(note.contains(why), "{id}: {note}");
        if let Some(at) = html.find("id=\"breakdown-nom\"") {
            let table = &html[at..at + html[at..].find("</table>").unwrap()];
            assert!(!table.contains("example PID") && !table.contains("class=\"num diff"), "{id}");
        }
    }
    drop(batch);
}

#[test]
fn not_judged_and_disqualified_are_told_apart_on_the_index_and_the_entry_page() {
    let (batch, summary) = rendered("wording");
    let index = read(&summary.index);
    let hostile = result("hostile");
    let failing = result("failing-pid");
    assert_eq!(hostile.verdict.key(), "not_judged");
    assert_eq!(failing.verdict.key(), "disqualified");

    // The ranking: the verdict's word in the badge and the first reason, the one of
    // `ResultDoc::reasons` (and the batch summary); "DQ" only for the disqualified.
    let row = index_row(&index, "hostile");
    assert!(
        row.contains(">✗ not judged</span>") && !row.contains(">DQ<"),
        "{row}"
    );
    assert!(!row.to_ascii_lowercase().contains("disqualified"), "{row}");
    assert!(row.contains(&format!(
        "<li class=\"not-judged\">{}</li>",
        esc(&hostile.reasons()[0])
    )));
    assert!(hostile.reasons()[0].starts_with("not judged: "));
    let row = index_row(&index, "failing-pid");
    assert!(
        row.contains(">DQ</td>") && row.contains(">✗ disqualified</span>"),
        "{row}"
    );
    assert!(!row.contains("not judged"), "{row}");
    assert!(failing.reasons()[0].starts_with("disqualified: "));
    assert!(row.contains(&format!(
        "<li class=\"disqualified\">{}</li>",
        esc(&failing.reasons()[0])
    )));

    // The entry pages: status card, heading and the alert in the same words.
    let page_h = page(&summary, "hostile");
    assert!(page_h.contains("<div class=\"v\">not judged</div>"));
    assert!(page_h.contains("Why this entry is not ranked: not judged</h2>"));
    assert!(page_h.contains("<b>Not judged</b>: "));
    let why = between(&page_h, "<section id=\"why\"", "</section>");
    assert!(!why.to_ascii_lowercase().contains("disqualified"), "{why}");
    let page_f = page(&summary, "failing-pid");
    assert!(page_f.contains("<div class=\"v\">disqualified</div>"));
    assert!(page_f.contains("Why this entry is not ranked: disqualified</h2>"));
    assert!(page_f.contains(&format!(
        "<b>Disqualified</b>: {}",
        esc(&failing.disqualified.as_ref().unwrap().reason)
    )));
    let why = between(&page_f, "<section id=\"why\"", "</section>");
    assert!(!why.to_ascii_lowercase().contains("not judged"), "{why}");
    assert!(!page_f.contains(">not judged<") && !page_f.contains("id=\"not-judged\""));
    // Its runs: the controller failed in all of them, said once, the first where it was named.
    let incomplete = between(&page_f, "id=\"incomplete\"", "</div>");
    assert!(
        incomplete.contains(
            "R1=R2 on M_nom: the controller failed at sample 29999 (the disqualification)"
        ),
        "{incomplete}"
    );
    assert!(incomplete.contains("R1=R2, 22 runs ("), "{incomplete}");
    drop(batch);
}
