//! The site rendered from a real, small batch: ranking order, entry pages with their plots,
//! escaping of hostile strings, offline links, errors that name the file, and the CLI.

use crate::common;

use std::path::Path;
use std::process::Command;

use armbench_leaderboard::{SiteSummary, render_site};
use common::{
    PLOT_KEYS, QUOTED_TEAM, TempBatch, XSS_NAME, XSS_REASON, XSS_TEAM, attr, documents, read,
    rows_in,
};

fn rendered(tag: &str) -> (TempBatch, SiteSummary) {
    let batch = TempBatch::new(tag);
    let summary = render_site(&batch.dir).expect("the site renders");
    (batch, summary)
}

#[test]
fn fixture_has_two_ranked_entries_and_a_cheaper_invalid_one() {
    let lb = &documents().ranked;
    let ids: Vec<&str> = lb.entries.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids.len(), 6);
    let ranked: Vec<_> = lb.entries.iter().filter(|r| r.rank.is_some()).collect();
    assert_eq!(ranked.len(), 2, "{ids:?}");
    let noisy = lb.entries.iter().find(|r| r.id == "noisy-pid").unwrap();
    assert!(!noisy.valid && noisy.rank.is_none());
    // The point of the fixture: an invalid entry with a better K_total must still come after.
    assert!(
        noisy.k_total.unwrap()
            < ranked
                .iter()
                .map(|r| r.k_total.unwrap())
                .fold(f64::INFINITY, f64::min)
    );
}

#[test]
fn index_lists_ranked_rows_by_k_total_then_the_rest() {
    let (batch, summary) = rendered("index");
    assert_eq!((summary.ranked, summary.not_ranked), (2, 4));
    assert!(
        summary.index_url().starts_with("file:///")
            && summary.index_url().ends_with("/site/index.html")
    );
    let html = read(&summary.index);
    assert!(html.contains("<table id=\"ranking\""));

    let ranked = rows_in(&html, "ranked");
    let unranked = rows_in(&html, "unranked");
    assert_eq!(ranked.len(), 2);
    assert_eq!(unranked.len(), 4);
    let k: Vec<f64> = ranked
        .iter()
        .map(|r| attr(r, "data-k-total").unwrap().parse().unwrap())
        .collect();
    assert!(k.windows(2).all(|w| w[0] <= w[1]), "{k:?}");
    let ranks: Vec<&str> = ranked
        .iter()
        .map(|r| attr(r, "data-rank").unwrap())
        .collect();
    assert_eq!(ranks, ["1", "2"]);
    // The same order as the leaderboard document, whose K_total values the rows carry exactly.
    let lb = &documents().ranked;
    common::assert_rows_in_leaderboard_order(&ranked, &unranked, lb);
    for (row, doc) in ranked.iter().zip(&lb.entries) {
        assert_eq!(
            attr(row, "data-k-total").unwrap().parse::<f64>().unwrap(),
            doc.k_total.unwrap()
        );
    }
    // Ranked rows come before the "not ranked" section.
    let ranked_at = html.find("tbody class=\"rows ranked\"").unwrap();
    let section_at = html
        .find("Not ranked: missed a requirement, disqualified")
        .unwrap();
    assert!(
        ranked_at < section_at && section_at < html.find("tbody class=\"rows unranked\"").unwrap()
    );

    // Badges: one per scope; the noisy PID fails T_NOISE on M_nom, M1 and M2, with its reasons.
    let noisy_row = &html[html.find("id=\"row-noisy-pid\"").unwrap()..];
    let noisy_row = &noisy_row[..noisy_row.find("</tr>").unwrap()];
    assert!(
        noisy_row.contains("class=\"badge fail\" data-scope=\"M_nom\""),
        "{noisy_row}"
    );
    assert!(noisy_row.contains("class=\"badge pass\" data-scope=\"M_nom, delay x4\""));
    assert!(noisy_row.contains(">✓ gain ×2.5</span>") && noisy_row.contains(">✓ delay ×4</span>"));
    assert!(noisy_row.contains("T_NOISE") && noisy_row.contains("<ul class=\"reasons\">"));
    assert!(noisy_row.contains("t_noise on M1"));
    // Fuel of native controllers.
    assert!(noisy_row.contains(">native</td>"));
    let hostile_row = &html[html.find("id=\"row-hostile\"").unwrap()..];
    let hostile_row = &hostile_row[..hostile_row.find("</tr>").unwrap()];
    // Not judged is not disqualified: no "DQ" for it.
    assert!(
        hostile_row.contains("title=\"not judged\">—</td>")
            && hostile_row.contains(">✗ not judged</span>")
    );
    // The scenario in the header; without seeds or an audit no "vs next" column, no legend.
    assert!(html.contains(
        "<p class=\"scenario\" id=\"scenario\" data-scenario=\"standard\">Judged on the standard \
         scenario (published schedule and noise)."
    ));
    assert!(!html.contains("noise spread over") && !html.contains("Audited:"));
    assert!(!html.contains("<th class=\"tie\"") && !html.contains("id=\"integrity-legend\""));
    // The rule and how it is enforced, once.
    assert_eq!(html.matches("<section id=\"integrity-rules\"").count(), 1);
    // Every name links to its entry page.
    for e in &lb.entries {
        assert!(
            html.contains(&format!("href=\"entries/{}.html\"", e.id)),
            "{}",
            e.id
        );
    }
    drop(batch);
}

#[test]
fn entry_pages_have_criteria_requirements_and_plots() {
    let (batch, summary) = rendered("entries");
    assert_eq!(summary.entry_pages.len(), 6);
    for id in ["example-pid", "tuned-pid", "noisy-pid"] {
        let page = read(&summary.site_dir.join(format!("entries/{id}.html")));
        for key in PLOT_KEYS {
            assert_eq!(
                page.matches(&format!("<svg class=\"plot\" data-plot=\"{key}\""))
                    .count(),
                1,
                "{id}: plot {key}"
            );
        }
        for needle in [
            "id=\"criteria\"",
            "M1 (max over 10)",
            "M2 (max over 10)",
            "id=\"criteria-m1\"",
            "id=\"criteria-m2\"",
            "id=\"requirements\"",
            "<th class=\"num\">T_NOISE</th>",
            "tool position z (mm)",
            "motor torque u (Nm)",
            "time t (s)",
        ] {
            assert!(page.contains(needle), "{id}: {needle}");
        }
        // Coordinates are rounded to 0.1 px, and a page stays reasonably small.
        for d in page
            .split(" d=\"")
            .skip(1)
            .map(|s| &s[..s.find('"').unwrap()])
        {
            for number in d
                .split(|c: char| !(c.is_ascii_digit() || c == '.'))
                .filter(|s| !s.is_empty())
            {
                assert!(
                    number.split('.').nth(1).is_none_or(|f| f.len() <= 1),
                    "{id}: {number}"
                );
            }
        }
        assert!(page.len() < 700_000, "{id}: {} bytes", page.len());
    }
    // Neither audited nor spread: the integrity section says so.
    let example = read(&summary.site_dir.join("entries/example-pid.html"));
    assert!(example.contains("<section id=\"integrity-section\">"));
    assert!(
        example.contains("id=\"audit-none\">Not audited") && example.contains("id=\"spread-none\"")
    );
    assert!(!example.contains("id=\"flag-notice\"") && !example.contains("class=\"ties\""));
    // R1 and R2 differ: two M_nom rows and both controllers in the M_nom plot's legend.
    let tuned = read(&summary.site_dir.join("entries/tuned-pid.html"));
    assert!(tuned.contains("<th>M_nom (R1)</th>") && tuned.contains("<th>M_nom (R2)</th>"));
    assert!(tuned.contains(&"ab".repeat(32)) && tuned.contains(&"cd".repeat(32)));
    let nom_z = &tuned[tuned.find("data-plot=\"nom-z\"").unwrap()..];
    let nom_z = &nom_z[..nom_z.find("</svg>").unwrap()];
    assert_eq!(nom_z.matches("<g class=\"band\">").count(), 2);
    assert!(nom_z.contains(">R1</text>") && nom_z.contains(">R2</text>"));
    // M1 overlays all ten models.
    let m1_u = &tuned[tuned.find("data-plot=\"m1-u\"").unwrap()..];
    assert_eq!(
        m1_u[..m1_u.find("</svg>").unwrap()]
            .matches("<g class=\"band\">")
            .count(),
        10
    );
    // The noisy PID: missed requirements listed, over-limit torque noise marked.
    let noisy = read(&summary.site_dir.join("entries/noisy-pid.html"));
    assert!(noisy.contains("id=\"missed\"") && noisy.contains("not ranked: requirement missed"));
    assert!(noisy.contains("class=\"num over\" title=\"not below the limit of 5 Nm\""));
    // The entry that could not be judged: its reason, no plots.
    let hostile = read(&summary.site_dir.join("entries/hostile.html"));
    assert!(hostile.contains("id=\"not-judged\"") && !hostile.contains("<svg"));
    assert!(hostile.contains("was not judged") && !hostile.contains("id=\"criteria\""));
    // Its verdict in the core's words: not judged (no controller, no run to name).
    assert!(hostile.contains("<div class=\"v\">not judged</div>"));
    assert!(hostile.contains("<b>Not judged</b>: module"));
    // Models under their labels, as in the requirements' "worst model".
    assert!(tuned.contains("<tr><th>M1 #10</th>") && tuned.contains("<td>M_nom, delay x4</td>"));
    drop(batch);
}

#[test]
fn an_entry_judged_without_traces_has_tables_but_no_plots() {
    let batch = TempBatch::new("no-traces");
    let lb_path = batch.path("leaderboard.json");
    let mut lb: armbench_results::LeaderboardDoc = serde_json::from_str(&read(&lb_path)).unwrap();
    lb.entries
        .iter_mut()
        .find(|r| r.id == "noisy-pid")
        .unwrap()
        .traces_file = None;
    std::fs::write(&lb_path, serde_json::to_string(&lb).unwrap()).unwrap();
    let summary = render_site(&batch.dir).unwrap();
    let page = read(&summary.site_dir.join("entries/noisy-pid.html"));
    assert!(page.contains("No traces were kept") && !page.contains("<svg class=\"plot\""));
    // The loop analysis needs the result document only: its plots are there.
    assert!(
        page.contains("data-plot=\"bode-r1-r2\"") && page.contains("data-plot=\"nyquist-r1-r2\"")
    );
    // And the margin runs' stability sentences, without their plots.
    assert!(page.contains("<li class=\"stable\" data-run=\"nom.gain_x2.5\">"));
    assert!(page.contains("id=\"criteria\"") && page.contains("id=\"requirements\""));
    drop(batch);
}

#[test]
fn hostile_strings_are_escaped_and_only_http_links_are_linked() {
    let (batch, summary) = rendered("escape");
    let index = read(&summary.index);
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;")
    };
    for page in std::iter::once(&summary.index).chain(&summary.entry_pages) {
        let html = read(page);
        for raw in [
            XSS_NAME,
            XSS_TEAM,
            "<b>evil</b>",
            "<script>alert(3)",
            "<ctl>",
            "b=<2>",
        ] {
            assert!(!html.contains(raw), "{}: unescaped {raw}", page.display());
        }
        assert!(
            !html.to_ascii_lowercase().contains("href=\"javascript:"),
            "{}",
            page.display()
        );
        // No script but the index's own sort, and nothing loaded from anywhere.
        let scripts = html.matches("<script").count();
        assert_eq!(
            scripts,
            usize::from(*page == summary.index),
            "{}",
            page.display()
        );
        assert!(!html.contains(" src=\""), "{}", page.display());
        for (i, _) in html.match_indices("href=\"http") {
            let before = &html[html[..i].rfind('<').unwrap()..i];
            assert!(
                before.starts_with("<a class=\"source\""),
                "{}: {before}",
                page.display()
            );
        }
        assert!(html.contains("Content-Security-Policy\" content=\"default-src 'none';"));
    }
    assert!(index.contains(&esc(XSS_NAME)) && index.contains(&esc(XSS_TEAM)));
    assert!(index.contains(&esc(QUOTED_TEAM)));
    let hostile = read(&summary.site_dir.join("entries/hostile.html"));
    assert!(hostile.contains(&format!("<h1>{}</h1>", esc(XSS_NAME))));
    assert!(hostile.contains(&esc(XSS_REASON).replace('\'', "&#39;")));
    assert!(hostile.contains("<span class=\"unsafe-url\">JaVaScRiPt:alert(1)</span>"));
    let tuned = read(&summary.site_dir.join("entries/tuned-pid.html"));
    assert!(tuned.contains(
        "<a class=\"source\" href=\"https://example.org/x?a=1&amp;b=&lt;2&gt;\" rel=\"nofollow noopener noreferrer\">"
    ));
    drop(batch);
}

/// Every relative link and the style sheet resolve to files: the site works from disk.
#[test]
fn every_relative_link_resolves_offline() {
    let (batch, summary) = rendered("links");
    let css = read(&summary.site_dir.join("style.css"));
    assert!(css.contains("svg.plot") && !css.contains("@import") && !css.contains("url("));
    for page in std::iter::once(&summary.index).chain(&summary.entry_pages) {
        let html = read(page);
        let dir = page.parent().unwrap();
        for part in html.split("href=\"").skip(1) {
            let target = &part[..part.find('"').unwrap()];
            if target.starts_with("http://") || target.starts_with("https://") {
                continue;
            }
            let (path, anchor) = target.split_once('#').unwrap_or((target, ""));
            // An anchor alone (`#integrity-section`) is on the page itself.
            let file = if path.is_empty() {
                page.clone()
            } else {
                dir.join(path)
            };
            assert!(
                file.is_file(),
                "{}: {target} does not resolve",
                page.display()
            );
            if !anchor.is_empty() {
                assert!(
                    read(&file).contains(&format!(" id=\"{anchor}\"")),
                    "{}: {target}: no such anchor",
                    page.display()
                );
            }
        }
    }
    drop(batch);
}

#[test]
fn rerendering_replaces_pages_of_entries_that_left() {
    let (batch, _) = rendered("rerender");
    let stale = batch.path("site/entries/gone.html");
    std::fs::write(&stale, "old").unwrap();
    let summary = render_site(&batch.dir).unwrap();
    assert!(!stale.exists());
    assert_eq!(summary.entry_pages.len(), 6);
    drop(batch);
}

/// The command's error names what a document holds, and a document can hold anything: the line
/// stays one escaped line of bounded length.
#[test]
fn the_command_s_error_is_one_bounded_escaped_line_whatever_a_document_quotes() {
    let batch = TempBatch::new("hostile-error");
    let lb_path = batch.path("leaderboard.json");
    let hostile = format!("../\u{202e}{}\u{2028}", "x".repeat(100_000));
    let evil = read(&lb_path).replacen("\"results/example-pid.json\"", &serde_json::to_string(&hostile).unwrap(), 1);
    std::fs::write(&lb_path, evil).unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_armbench-leaderboard"))
        .arg(&batch.dir)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr:.300}");
    assert!(stderr.chars().count() < 2_100, "{} characters", stderr.chars().count());
    assert!(!stderr.contains(['\u{202e}', '\u{2028}']), "raw bidi or line separator: {stderr:.300}");
    assert!(stderr.contains("not a relative path inside"), "{stderr:.300}");
}

fn error_of(dir: &Path) -> String {
    format!("{:#}", render_site(dir).expect_err("bad input must fail"))
}

#[test]
fn bad_input_fails_with_the_file_and_the_reason() {
    let batch = TempBatch::new("errors");
    let missing = batch.path("nope");
    assert!(error_of(&missing).contains("nope: not a folder"));

    let results = batch.path("results/example-pid.json");
    let good = read(&results);
    std::fs::write(&results, "{\"schema\": 3}").unwrap();
    let e = error_of(&batch.dir);
    assert!(
        e.contains("results/example-pid.json: not an armbench result document"),
        "{e}"
    );
    std::fs::remove_file(&results).unwrap();
    let e = error_of(&batch.dir);
    assert!(e.contains("results/example-pid.json: cannot read"), "{e}");
    std::fs::write(&results, &good).unwrap();

    let traces = batch.path("traces/noisy-pid.json");
    std::fs::write(&traces, "[]").unwrap();
    let e = error_of(&batch.dir);
    assert!(
        e.contains("traces/noisy-pid.json: not an armbench traces document"),
        "{e}"
    );
    std::fs::remove_file(&traces).unwrap();

    let lb_path = batch.path("leaderboard.json");
    let lb = read(&lb_path);
    let evil = lb.replacen("\"results/example-pid.json\"", "\"../../etc/passwd\"", 1);
    std::fs::write(&lb_path, evil).unwrap();
    let e = error_of(&batch.dir);
    assert!(
        e.contains("leaderboard.json: entries[") && e.contains("not a relative path inside"),
        "{e}"
    );
    let evil = lb.replacen("\"id\": \"example-pid\"", "\"id\": \"../x\"", 1);
    std::fs::write(&lb_path, evil).unwrap();
    assert!(error_of(&batch.dir).contains("is not a plain file name"));
    std::fs::write(&lb_path, "{").unwrap();
    let e = error_of(&batch.dir);
    assert!(
        e.contains("leaderboard.json: not an armbench leaderboard") && !e.contains('\n'),
        "{e}"
    );
    drop(batch);
}

#[test]
fn cli_prints_where_to_open_the_site_and_exits_2_on_bad_input() {
    let batch = TempBatch::new("cli");
    let exe = env!("CARGO_BIN_EXE_armbench-leaderboard");
    let out = Command::new(exe).arg(&batch.dir).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let url = stdout
        .lines()
        .find_map(|l| l.strip_prefix("open "))
        .expect("an open line");
    assert!(
        url.starts_with("file:///") && url.ends_with("/site/index.html"),
        "{stdout}"
    );
    assert!(batch.path("site/index.html").is_file());

    std::fs::write(batch.path("leaderboard.json"), "not json").unwrap();
    let out = Command::new(exe).arg(&batch.dir).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("leaderboard.json: not an armbench leaderboard"),
        "{stderr}"
    );

    let out = Command::new(exe).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    drop(batch);
}

/// A result written by an older judge, or by hand, whose texts quote a hostile module whole: a
/// controller's reason of 90 kB behind a bidi override and a line separator.
#[test]
fn a_stored_reason_of_any_length_reaches_the_entry_page_escaped_and_bounded() {
    use armbench_results::sanitise::MAX_REASON_CHARS;
    let docs = documents();
    let hostile = format!("trapped in `\u{202e}\u{2028}{}`", "F".repeat(90_000));
    let entries = docs
        .entries
        .iter()
        .map(|(id, result, traces)| {
            let mut v: serde_json::Value = serde_json::from_str(result).unwrap();
            if id == "tuned-pid" {
                for c in v["controllers"].as_array_mut().unwrap() {
                    c["identification"] = "failed".into();
                    c["linear"] = false.into();
                    c["state_space"] = serde_json::Value::Null;
                    c["reason"] = hostile.clone().into();
                }
                v["entry"]["team"] = format!("Team\u{2066}{}", "T".repeat(5_000)).into();
            }
            (id.clone(), v.to_string(), traces.clone())
        })
        .collect();
    let docs = common::Documents { entries, leaderboard: docs.leaderboard.clone(), ranked: docs.ranked.clone() };
    let batch = TempBatch::of("long-reason", &docs);
    let summary = render_site(&batch.dir).expect("the site renders");
    let page = read(&summary.site_dir.join("entries/tuned-pid.html"));
    assert!(!page.contains('\u{202e}') && !page.contains('\u{2028}') && !page.contains('\u{2066}'));
    assert!(page.contains("\\u{202e}\\u{2028}FFFF"), "the escape shows what was there");
    let longest_f_run = page.split(|c| c != 'F').map(str::len).max().unwrap();
    assert!(longest_f_run < MAX_REASON_CHARS, "a reason of {longest_f_run} characters");
    assert!(!page.contains(&"T".repeat(200)), "the team is cut to a name's length");
    for page in std::iter::once(&summary.index).chain(&summary.entry_pages) {
        let html = read(page);
        assert!(!html.contains(['\u{202e}', '\u{2028}', '\u{2066}']), "{}", page.display());
    }
    drop(batch);
}

/// Two entries whose names look the same (a Cyrillic а for a Latin a) are marked on the
/// ranking and on both pages; an entry whose name looks like no other is not.
#[test]
fn confusable_names_are_marked_on_the_ranking_and_on_their_pages() {
    let docs = documents();
    let lookalike = "Ex\u{430}mple PID";
    let rename = |text: &str, json_path: &[&str]| {
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        let mut at = &mut v;
        for key in json_path {
            at = &mut at[*key];
        }
        *at = lookalike.into();
        v
    };
    let entries = docs
        .entries
        .iter()
        .map(|(id, result, traces)| {
            let result = if id == "noisy-pid" { rename(result, &["entry", "name"]).to_string() } else { result.clone() };
            (id.clone(), result, traces.clone())
        })
        .collect();
    let mut board: serde_json::Value = serde_json::from_str(&docs.leaderboard).unwrap();
    for row in board["entries"].as_array_mut().unwrap() {
        if row["id"] == "noisy-pid" {
            row["name"] = lookalike.into();
        }
    }
    let docs = common::Documents { entries, leaderboard: board.to_string(), ranked: docs.ranked.clone() };
    let batch = TempBatch::of("lookalike", &docs);
    let summary = render_site(&batch.dir).expect("the site renders");
    let index = read(&summary.index);
    let row_of = |id: &str| {
        let start = index.find(&format!("<tr id=\"row-{id}\"")).unwrap_or_else(|| panic!("no row {id}"));
        index[start..start + index[start..].find("</tr>").unwrap()].to_string()
    };
    for (id, other) in [("noisy-pid", "example-pid"), ("example-pid", "noisy-pid")] {
        let row = row_of(id);
        assert!(row.contains("class=\"badge lookalike\""), "{id}: {row}");
        assert!(row.contains(&format!("href=\"entries/{other}.html\"")), "{id} names {other}: {row}");
        let page = read(&summary.site_dir.join(format!("entries/{id}.html")));
        assert!(page.contains("id=\"lookalike\"") && page.contains(&format!("href=\"{other}.html\"")), "{id}");
    }
    assert!(row_of("noisy-pid").contains("mixes scripts"), "Latin with a Cyrillic а");
    assert!(!row_of("tuned-pid").contains("lookalike"));
    assert!(!read(&summary.site_dir.join("entries/tuned-pid.html")).contains("id=\"lookalike\""));
    drop(batch);
}
