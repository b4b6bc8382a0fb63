//! The integrity checks on the site: the scenario in the ranking's header, the audit's flag, the
//! noise spread under K_total and the ties between neighbours on the ranking; the entry page's
//! "Integrity" section (the audit's tests, the spread, the ties); the rule and how it is
//! enforced; a secret scenario's commitment.
//!
//! One evaluation is judged for real (the example PID, audited, on 3 extra seeds); the other
//! entries are copies of its document with other figures, so that one is flagged, one is tied
//! with its neighbour and one is clearly apart.

use crate::common;

use std::sync::OnceLock;

use armbench_core::noise_spread::Spread;
use armbench_core::secret::Secret;
use armbench_core::{Entry, Judge, JudgeOptions};
use armbench_leaderboard::{SiteSummary, render_site};
use armbench_results::{ResultDoc, ScenarioDoc, SpreadDoc};
use armbench_sdk::ExamplePid;
use common::{Documents, TempBatch, attr, read, rows_in};

const CLOSE_NAME: &str = "Close <b>PID</b> & co";
const HOSTILE_DETAIL: &str = "K_total far below <script>alert(4)</script> & \"co\"";
const SEEDS: usize = 3;

/// The example PID judged with the audit and a noise spread over [`SEEDS`] seeds.
fn judged() -> &'static ResultDoc {
    static DOC: OnceLock<ResultDoc> = OnceLock::new();
    DOC.get_or_init(|| {
        let judge = Judge::new(JudgeOptions {
            audit: true,
            seeds: SEEDS,
            ..Default::default()
        });
        let ev = judge.evaluate(Entry::single(&ExamplePid::new));
        // Compared with itself, as a batch compares every entry with the example PID.
        let doc = ResultDoc::new(
            common::entry("Example PID", Some("Organisers"), None, true),
            &ev,
        )
        .versus(&ev, &Judge::example_from_own(&ev));
        let audit = doc.audit.as_ref().expect("an audit");
        assert!(!audit.flagged, "the example PID is not flagged: {audit:?}");
        assert_eq!(audit.tests.len(), 2);
        assert_eq!(
            doc.noise_spread.as_ref().expect("a spread").seeds.len(),
            SEEDS
        );
        doc
    })
}

/// A copy of `base` whose K_total is `k(K_total)` and whose K_total on seed `i` is
/// `seed(i, K_total on seed i)`.
fn shifted(
    base: &ResultDoc,
    name: &str,
    k: impl Fn(f64) -> f64,
    seed: impl Fn(usize, f64) -> f64,
) -> ResultDoc {
    let mut doc = base.clone();
    doc.entry.name = name.into();
    doc.k_total = doc.k_total.map(k);
    // The comparison with the example PID the judge would have stored for that K_total.
    if let Some(v) = doc.versus_example_pid.as_mut() {
        v.delta_k_total = doc.k_total.zip(v.example_k_total).map(|(a, b)| a - b);
    }
    // Other figures, so other runs: not the base's fingerprint (which would mark a copy).
    doc.torque_fingerprint_sha256 = Some(format!("{:0>64}", name.len()));
    let spread = doc.noise_spread.as_mut().unwrap();
    for (i, v) in spread.k_total_per_seed.iter_mut().enumerate() {
        *v = v.map(|v| seed(i, v));
    }
    let values: Vec<f64> = spread.k_total_per_seed.iter().map(|v| v.unwrap()).collect();
    spread.k_total = Spread::of(&values).map(SpreadDoc::from);
    doc
}

/// The example PID; a copy 0.05 worse whose seeds scatter by ±0.3 (tied with it) and which the
/// audit flagged; a copy 20 worse still (apart from the one before).
fn results() -> Vec<(String, ResultDoc)> {
    let base = judged().clone();
    let scatter = [0.3, -0.3, 0.1];
    let mut close = shifted(
        &base,
        CLOSE_NAME,
        |k| k + 0.05,
        |i, v| v + 0.05 + scatter[i],
    );
    let audit = close.audit.as_mut().unwrap();
    audit.flagged = true;
    let noise = audit
        .tests
        .iter_mut()
        .find(|t| t.name == "noise_seeds")
        .unwrap();
    noise.passed = false;
    noise.value = Some(0.05);
    noise.detail = HOSTILE_DETAIL.into();
    let steady = [0.01, -0.02, 0.015];
    let mut far = shifted(&close, "Far PID", |k| k + 20.0, |i, v| v + 20.0 + steady[i]);
    far.audit = base.audit.clone();
    vec![
        ("example-pid".into(), base),
        ("close-pid".into(), close),
        ("far-pid".into(), far),
    ]
}

fn documents(results: Vec<(String, ResultDoc)>) -> Documents {
    let judged: Vec<_> = results.into_iter().map(|(id, r)| (id, r, None)).collect();
    Documents::of(&judged)
}

fn rendered(tag: &str, docs: &Documents) -> (TempBatch, SiteSummary) {
    let batch = TempBatch::of(tag, docs);
    let summary = render_site(&batch.dir).expect("the site renders");
    (batch, summary)
}

fn page(summary: &SiteSummary, id: &str) -> String {
    read(&summary.site_dir.join(format!("entries/{id}.html")))
}

/// The part of `html` from `start` to the next `end`.
fn between<'a>(html: &'a str, start: &str, end: &str) -> &'a str {
    let from = html
        .find(start)
        .unwrap_or_else(|| panic!("{start} not found"));
    let rest = &html[from..];
    &rest[..rest.find(end).unwrap_or(rest.len())]
}

fn index_row<'a>(index: &'a str, id: &str) -> &'a str {
    between(index, &format!("id=\"row-{id}\""), "</tr>")
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

fn assert_escaped_and_linked(summary: &SiteSummary) {
    for path in std::iter::once(&summary.index).chain(&summary.entry_pages) {
        let html = read(path);
        for raw in ["<script>alert(4)", "<b>PID</b>"] {
            assert!(!html.contains(raw), "{}: unescaped {raw}", path.display());
        }
        assert_eq!(
            html.matches("<script").count(),
            usize::from(*path == summary.index),
            "{}",
            path.display()
        );
        assert!(!html.contains(" style=\""), "{}", path.display());
        let dir = path.parent().unwrap();
        for part in html.split("href=\"").skip(1) {
            let target = &part[..part.find('"').unwrap()];
            let (file, anchor) = target.split_once('#').unwrap_or((target, ""));
            let file = if file.is_empty() {
                path.clone()
            } else {
                dir.join(file)
            };
            assert!(
                file.is_file(),
                "{}: {target} does not resolve",
                path.display()
            );
            if !anchor.is_empty() {
                assert!(
                    read(&file).contains(&format!(" id=\"{anchor}\"")),
                    "{}: {target}: no such anchor",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn the_ranking_marks_ties_flags_and_spreads() {
    let docs = documents(results());
    let lb = &docs.ranked;
    let ids: Vec<&str> = lb.entries.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids, ["example-pid", "close-pid", "far-pid"]);
    let tie = |id: &str| {
        lb.entries
            .iter()
            .find(|r| r.id == id)
            .unwrap()
            .tie_with_next
            .clone()
    };
    assert!(tie("example-pid").unwrap().tied);
    assert!(!tie("close-pid").unwrap().tied);
    assert!(tie("far-pid").is_none());

    let (batch, summary) = rendered("integrity-index", &docs);
    let index = read(&summary.index);
    // The header: the scenario and the seeds, and the audit's count.
    let header = between(&index, "<p class=\"scenario\"", "</p>");
    assert!(
        header.contains("standard scenario (published schedule and noise)")
            && header.contains("noise spread over 3 seeds")
            && header.contains("Audited: 3 entries, 1 flagged for review."),
        "{header}"
    );
    // The flag: on the flagged entry only, with what it means.
    let close = index_row(&index, "close-pid");
    assert!(
        close.contains("data-audit=\"flagged\"") && close.contains("⚑ flagged for review"),
        "{close}"
    );
    assert!(close.contains("A flag is not a verdict"));
    for id in ["example-pid", "far-pid"] {
        assert!(
            !index_row(&index, id).contains("data-audit=\"flagged\""),
            "{id}"
        );
    }
    // The tie: the example PID is tied with #2, which is ahead of #3; the last has none.
    let example = index_row(&index, "example-pid");
    let cell = between(example, "<td class=\"tie", "</td>");
    assert!(
        cell.contains("data-tied=\"true\"")
            && cell.contains("data-next=\"close-pid\"")
            && cell.contains("⇅ tied with #2")
            && cell.contains("Δ −"),
        "{cell}"
    );
    assert!(cell.contains("could reverse their order"));
    let cell = between(close, "<td class=\"tie", "</td>");
    assert!(
        cell.contains("data-tied=\"false\"") && cell.contains("ahead of #3"),
        "{cell}"
    );
    assert!(index_row(&index, "far-pid").contains("<td class=\"tie\"></td>"));
    // K_total's spread under its value, mean ± std as in the leaderboard.
    for row in &lb.entries {
        let s = row.noise_spread.unwrap();
        let html = index_row(&index, &row.id);
        let spread = between(html, "<small class=\"spread\"", "</small>");
        assert_eq!(
            attr(spread, "data-mean").unwrap().parse::<f64>().unwrap(),
            s.mean
        );
        assert!(
            spread.contains(&format!(">{:.2} ± {:.2}", s.mean, s.std)),
            "{spread}"
        );
        assert!(spread.contains("95 % interval for one more seed"));
    }
    // Every row has as many cells as the head has columns (the sort script indexes cells).
    let head = between(&index, "<thead>", "</thead>");
    let columns = head.matches("<th ").count() + head.matches("<th>").count();
    assert_eq!(columns, 11);
    for row in &lb.entries {
        assert_eq!(
            index_row(&index, &row.id).matches("<td").count(),
            columns,
            "{}",
            row.id
        );
    }
    assert_eq!(rows_in(&index, "ranked").len(), 3);
    // The legend and the rule, with how it is enforced.
    let legend = between(&index, "id=\"integrity-legend\"", "</p>");
    assert!(legend.contains("not a verdict") && legend.contains("tied"));
    let rules = between(&index, "<section id=\"integrity-rules\"", "</section>");
    for needle in [
        "No knowledge of deterministic nature about the noise and disturbances can be used in \
         the controller.",
        "secret scenario",
        "SHA-256",
        "re-judge",
        "flagged for the organisers to review",
        "not a verdict",
        "tied",
        "<code>docs/integrity.md</code>",
    ] {
        assert!(rules.contains(needle), "{needle}: {rules}");
    }
    assert_escaped_and_linked(&summary);
    assert!(index.contains(&esc(CLOSE_NAME)));
    drop(batch);
}

#[test]
fn an_entry_page_has_the_audit_the_spread_and_the_ties() {
    let docs = documents(results());
    let (batch, summary) = rendered("integrity-entry", &docs);

    let close = page(&summary, "close-pid");
    // Flagged: a notice at the top, before the criteria.
    let notice = close.find("id=\"flag-notice\"").expect("a flag notice");
    assert!(notice < close.find("id=\"criteria\"").unwrap());
    let section = between(&close, "<section id=\"integrity-section\">", "</section>");
    assert!(
        section.contains("Judged on the standard scenario (published schedule and noise).")
            && section.contains("Noise seed 2004, the benchmark&#39;s own."),
        "{section}"
    );
    // The audit's tests, in words, with percentages and the (escaped) detail.
    let audit = between(section, "<table class=\"audit\"", "</table>");
    assert_eq!(audit.matches("<tr class=").count(), 2, "{audit}");
    let schedule = between(audit, "data-test=\"schedule_paired\"", "</tr>");
    assert!(
        schedule.contains("Schedule with pauses") && schedule.contains("✓ passed"),
        "{schedule}"
    );
    // The limit is the entry's own: the larger of 1 % and 8 spreads of its K over the seeds.
    assert!(schedule.contains("≤ 2.07 %") && schedule.contains("8 × its spread over the seeds"), "{schedule}");
    let noise = between(audit, "data-test=\"noise_seeds\"", "</tr>");
    assert!(
        noise.contains("Other noise seeds")
            && noise.contains("✗ failed")
            && noise.contains(">5.00 %</td>"),
        "{noise}"
    );
    assert!(noise.contains(&esc(HOSTILE_DETAIL)), "{noise}");
    let verdict = between(section, "<p class=\"audit-verdict flagged\">", "</p>");
    assert!(
        verdict.contains("⚑ flagged") && verdict.contains("not a verdict"),
        "{verdict}"
    );
    assert!(section.contains("drawn from the public key"));
    // The spread: K_total, K_nom, K1 and K2 with mean, std, range and interval.
    let spread = between(section, "<table class=\"spread\"", "</table>");
    let doc = &results()[1].1;
    let n = doc.noise_spread.as_ref().unwrap();
    assert_eq!(
        between(spread, "<tbody>", "</tbody>")
            .matches("<tr><th>")
            .count(),
        4,
        "{spread}"
    );
    for (label, s) in [
        ("K<sub>total</sub>", n.k_total.unwrap()),
        ("K<sub>nom</sub>", n.k_nom.unwrap()),
        ("K<sub>1</sub>", n.k1.unwrap()),
        ("K<sub>2</sub>", n.k2.unwrap()),
    ] {
        let row = between(spread, &format!("<tr><th>{label}</th>"), "</tr>");
        for v in [s.mean, s.std, s.min, s.max, s.interval[0], s.interval[1]] {
            assert!(row.contains(&format!("{v:.2}")), "{label}: {v} in {row}");
        }
    }
    assert!(section.contains("95 % interval, one more seed"));
    assert!(section.contains("id=\"per-seed\""));
    // The neighbours: tied with the entry above, apart from the next.
    let previous = between(section, "id=\"tie-previous\"", "</li>");
    assert!(
        previous.contains("data-tied=\"true\"")
            && previous.contains("#1 <a href=\"example-pid.html\">Example PID</a>"),
        "{previous}"
    );
    let next = between(section, "id=\"tie-next\"", "</li>");
    assert!(
        next.contains("data-tied=\"false\"") && next.contains("href=\"far-pid.html\""),
        "{next}"
    );
    assert!(section.contains("href=\"../index.html#integrity-rules\""));

    // The example PID: not flagged, its audit passed, tied with the next entry.
    let example = page(&summary, "example-pid");
    assert!(!example.contains("id=\"flag-notice\""));
    let section = between(&example, "<section id=\"integrity-section\">", "</section>");
    assert!(section.contains("✓ not flagged") && !section.contains("✗ failed"));
    assert!(!section.contains("id=\"tie-previous\""));
    assert!(between(section, "id=\"tie-next\"", "</li>").contains("data-tied=\"true\""));
    assert_escaped_and_linked(&summary);
    drop(batch);
}

#[test]
fn a_secret_scenario_shows_its_commitment() {
    let secret = Secret::new("0123456789abcdef, a test secret").unwrap();
    let commitment = secret.commitment_sha256();
    let scenario = ScenarioDoc {
        kind: "secret".into(),
        commitment_sha256: Some(commitment.clone()),
    };
    let results: Vec<(String, ResultDoc)> = results()
        .into_iter()
        .map(|(id, mut r)| {
            r.scenario = scenario.clone();
            r.options.noise_seed = None;
            r.audit.as_mut().unwrap().key = "secret".into();
            (id, r)
        })
        .collect();
    let docs = documents(results);
    assert_eq!(docs.ranked.scenario, scenario);
    let (batch, summary) = rendered("integrity-secret", &docs);
    let index = read(&summary.index);
    let header = between(&index, "<p class=\"scenario\"", "</p>");
    let shown =
        format!("secret scenario, commitment <code class=\"commitment\">{commitment}</code>");
    assert!(
        header.contains(&shown) && header.contains("noise spread over 3 seeds"),
        "{header}"
    );
    assert!(!index.contains("standard scenario (published"));
    let example = page(&summary, "example-pid");
    let section = between(&example, "<section id=\"integrity-section\">", "</section>");
    assert!(section.contains(&shown), "{section}");
    assert!(
        section.contains("are not recorded")
            && section.contains("drawn from the organisers&#39; secret"),
        "{section}"
    );
    // The batch judges the example PID on the secret alongside its entries: the page shows
    // the comparison it stored, which the site could not have judged without the secret.
    assert!(example.contains("id=\"comparison\"") && !example.contains("id=\"no-comparison\""));
    assert_escaped_and_linked(&summary);
    drop(batch);
}

#[test]
fn an_entry_that_is_not_valid_is_reported_but_not_shown_as_flagged() {
    // A loop that misses a requirement (a limit cycle, say) may move with the audit's pauses
    // for reasons of its own: it is not ranked, so the ranking does not accuse it.
    let mut results = results();
    let close = &mut results[1].1;
    close.valid = false;
    close.verdict = armbench_core::evaluation::Verdict::RequirementMissed;
    let docs = documents(results);
    let (_batch, summary) = rendered("integrity-invalid-flag", &docs);
    let index = read(&summary.index);
    assert!(!index.contains("data-audit=\"flagged\""), "{}", index_row(&index, "close-pid"));
    assert!(between(&index, "<p class=\"scenario\"", "</p>").contains("Audited: 3 entries, 0 flagged for review."));
    let page = page(&summary, "close-pid");
    assert!(!page.contains("id=\"flag-notice\""));
    // Its page still reports the audit's figures.
    assert!(page.contains("Other noise seeds"), "the audit's tests are on the entry page");
    // The leaderboard document keeps what the audit found.
    let row = docs.ranked.entries.iter().find(|r| r.id == "close-pid").unwrap();
    assert_eq!(row.audit_flagged, Some(true));
}
