//! The linear analysis on the site: the plant page (the paper's Figures 4–6), each identified
//! controller's Bode and Nyquist plots with its margins table, the reason of a controller that
//! is not linear, and the margin runs' torque and stability sentences.
//!
//! The shared fixture (`common`) gives the example PID and a pair R1 ≠ R2; this file judges two
//! more controllers of its own, both from `host/core/tests/it/stability_verdicts.rs`: a filtered
//! PID whose loop with gain ×2.5 only the ±20 Nm clamp holds (unstable margin runs, unstable
//! frozen-slope loops), and the example PID plus a relay (not linear).

use crate::common;

use std::path::PathBuf;
use std::sync::OnceLock;

use armbench_core::{Entry, Judge, JudgeOptions};
use armbench_leaderboard::render_site;
use armbench_results::{EntryDoc, LeaderboardDoc, ModuleDoc, ResultDoc, TracesDoc};
use armbench_sdk::{Biquad, Controller, ExamplePid, Pid, TS};
use common::{TempBatch, read};

/// The sample filtered PID as an earlier tuning left it (see `stability_verdicts.rs`).
struct ClampHeldPid {
    pid: Pid,
    notch: Biquad,
}

impl ClampHeldPid {
    fn new() -> Self {
        ClampHeldPid {
            pid: Pid::new(19.906_748_466_257_67, 54.502_5, 3.364_240_490_797_546, TS)
                .with_derivative_filter(0.007_377_761_144_914_044)
                .with_output_limits(-20.0, 20.0),
            notch: Biquad::notch_finite_depth(
                34.119_766_823_236_2,
                0.600_514_508_550_108_5 * 0.100_991_505_561_220_8,
                0.100_991_505_561_220_8,
                TS,
            ),
        }
    }
}

impl Controller for ClampHeldPid {
    fn step(&mut self, y: f64) -> f64 {
        let u = self.pid.step(-y);
        self.notch.step(u)
    }
}

/// The example PID plus a relay with a dead zone: not linear, and its ±2 Nm keeps the torque
/// swinging.
struct RelayPid {
    pid: ExamplePid,
}

impl Controller for RelayPid {
    fn step(&mut self, y: f64) -> f64 {
        let relay = if y > 1e-4 {
            -2.0
        } else if y < -1e-4 {
            2.0
        } else {
            0.0
        };
        self.pid.step(y) + relay
    }
}

const HOSTILE_REASON: &str = "probe <script>alert(9)</script> & \"quotes\"";

fn entry(name: &str) -> EntryDoc {
    let module = ModuleDoc {
        source: "builtin:test".into(),
        sha256: None,
    };
    EntryDoc {
        name: name.into(),
        team: None,
        source_url: None,
        r1: module.clone(),
        r2: module,
        same_controller: true,
        manifest_sha256: None,
        submitted_at: None,
    }
}

/// `(id, result, traces)` of this file's two entries, judged once per test binary.
fn judged() -> &'static Vec<(String, ResultDoc, TracesDoc)> {
    static DOCS: OnceLock<Vec<(String, ResultDoc, TracesDoc)>> = OnceLock::new();
    DOCS.get_or_init(|| {
        let judge = Judge::new(JudgeOptions {
            keep_traces: true,
            ..Default::default()
        });
        let mut out = Vec::new();
        // The example PID judged alongside, as a batch judges it.
        let example = judge.evaluate_example();
        let ev = judge.evaluate(Entry::single(&ClampHeldPid::new));
        let result = ResultDoc::new(entry("Clamp-held PID"), &ev).versus(&ev, &example);
        let traces = TracesDoc::new(&ev, result.inputs());
        out.push(("clamp-held".to_string(), result, traces));
        let relay = || RelayPid {
            pid: ExamplePid::new(),
        };
        let ev = judge.evaluate(Entry::single(&relay));
        let mut result = ResultDoc::new(entry("Relay PID"), &ev).versus(&ev, &example);
        // A reason is a document's string like any other: escaped on the page.
        let reason = result.controllers[0].reason.clone().unwrap_or_default();
        result.controllers[0].reason = Some(format!("{reason}; {HOSTILE_REASON}"));
        let traces = TracesDoc::new(&ev, result.inputs());
        out.push(("relay-pid".to_string(), result, traces));
        out
    })
}

/// A batch folder of this file's entries (cargo's scratch space, removed afterwards).
struct OwnBatch {
    dir: PathBuf,
}

impl OwnBatch {
    fn new(tag: &str) -> Self {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("leaderboard-analysis-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("results")).unwrap();
        std::fs::create_dir_all(dir.join("traces")).unwrap();
        let mut rows = Vec::new();
        for (id, result, traces) in judged() {
            std::fs::write(
                dir.join(format!("results/{id}.json")),
                serde_json::to_string(result).unwrap(),
            )
            .unwrap();
            std::fs::write(
                dir.join(format!("traces/{id}.json")),
                serde_json::to_string(traces).unwrap(),
            )
            .unwrap();
            rows.push((id.clone(), result.clone(), true));
        }
        let board = LeaderboardDoc::rank(&rows);
        std::fs::write(
            dir.join("leaderboard.json"),
            serde_json::to_string(&board).unwrap(),
        )
        .unwrap();
        OwnBatch { dir }
    }
}

impl Drop for OwnBatch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept the batch of the failed test: {}", self.dir.display());
        } else if std::env::var_os("ARMBENCH_KEEP_SITE").is_some_and(|v| v == "1") {
            eprintln!(
                "kept the batch (ARMBENCH_KEEP_SITE=1): {}",
                self.dir.display()
            );
        } else {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// The part of `html` from `start` to the next `end`.
fn between<'a>(html: &'a str, start: &str, end: &str) -> &'a str {
    let from = html
        .find(start)
        .unwrap_or_else(|| panic!("{start} not found"));
    let rest = &html[from..];
    &rest[..rest.find(end).unwrap_or(rest.len())]
}

/// The text of a table cell (`<td …>TEXT</td>`), `n`-th after the row's `<th>`.
fn cells(row: &str) -> Vec<String> {
    row.split("<td")
        .skip(1)
        .map(|c| {
            let c = &c[c.find('>').unwrap() + 1..];
            c[..c.find("</td>").unwrap()].to_string()
        })
        .collect()
}

#[test]
fn the_plant_page_has_the_three_spectra_and_every_entry_page_links_to_it() {
    let batch = TempBatch::new("plant");
    let summary = render_site(&batch.dir).unwrap();
    assert!(summary.plant_page.ends_with("site/plant.html"));
    let plant = read(&summary.plant_page);
    for key in ["spectrum-m-nom", "spectrum-m1", "spectrum-m2"] {
        assert_eq!(
            plant
                .matches(&format!("<svg class=\"fplot\" data-plot=\"{key}\""))
                .count(),
            1,
            "{key}"
        );
    }
    // Fig. 4: M_nom at k_low = 100/6 and k_high = 100; Figs. 5 and 6: ten models, two panels.
    let fig4 = between(&plant, "data-plot=\"spectrum-m-nom\"", "</svg>");
    assert!(fig4.contains("least stiff: 16.7 Nm/rad") && fig4.contains("stiffest: 100.0 Nm/rad"));
    assert_eq!(fig4.matches("<g class=\"curve\">").count(), 2);
    for key in ["spectrum-m1", "spectrum-m2"] {
        let fig = between(&plant, &format!("data-plot=\"{key}\""), "</svg>");
        assert_eq!(fig.matches("<g class=\"curve\">").count(), 20, "{key}");
        assert!(fig.contains("least stiff slope of each model") && fig.contains("stiffest slope"));
    }
    assert!(plant.contains("|s² Qm / U| (dB)") && plant.contains("dB re 1 (rad/s²)/Nm"));
    assert!(plant.contains(">1<") && plant.contains(">100<") && plant.contains("frequency f (Hz)"));
    // Thinned: a curve is a few hundred points at most.
    for d in plant.split("<path d=\"").skip(1) {
        let d = &d[..d.find('"').unwrap()];
        assert!(
            d.split(' ').count() < 400,
            "{} points",
            d.split(' ').count()
        );
    }
    assert!(plant.len() < 150_000, "{} bytes", plant.len());
    assert!(plant.contains("script-src 'none'") && !plant.contains("<script"));
    // Linked from the index and from every entry page, the one that was not judged too.
    assert!(read(&summary.index).contains("href=\"plant.html\""));
    for page in &summary.entry_pages {
        assert!(
            read(page).contains("<a class=\"plant-link\" href=\"../plant.html\">"),
            "{}",
            page.display()
        );
    }
    drop(batch);
}

#[test]
fn the_example_pid_page_has_its_bode_and_nyquist_plots_and_spec_margins() {
    let batch = TempBatch::new("pid-analysis");
    let summary = render_site(&batch.dir).unwrap();
    let page = read(&summary.site_dir.join("entries/example-pid.html"));
    let section = between(&page, "<section id=\"analysis-section\">", "</section>");
    assert!(section.contains("<h3>Controller R1=R2"));
    for key in ["bode-r1-r2", "nyquist-r1-r2"] {
        assert_eq!(
            section.matches(&format!("data-plot=\"{key}\"")).count(),
            1,
            "{key}"
        );
    }
    let bode = between(section, "data-plot=\"bode-r1-r2\"", "</svg>");
    assert!(bode.contains("|K| (dB re 1 Nm/rad)") && bode.contains("arg K (°)"));
    let nyquist = between(section, "data-plot=\"nyquist-r1-r2\"", "</svg>");
    assert!(nyquist.contains("the critical point −1") && nyquist.contains("class=\"unit\""));
    assert_eq!(nyquist.matches("class=\"mark pm\"").count(), 2);
    assert_eq!(nyquist.matches("class=\"mark gm\"").count(), 2);
    // SPEC §9: 6.19 and 6.11, 53.6° and 60.1°, 4.99 ms and 5.06 ms. The document's figures
    // are 6.1153 and 53.652°, which round to 6.12 and 53.7°.
    for figure in [
        "GM 6.19",
        "GM 6.12",
        "PM 53.7°",
        "PM 60.1°",
        "DM 4.99 ms",
        "DM 5.06 ms",
    ] {
        assert!(nyquist.contains(figure), "{figure}");
    }
    // The table: M_nom per slope, the margin runs and every model of M1 and M2 at its worst.
    let table = between(
        section,
        "<table class=\"margins\" id=\"margins-r1-r2\">",
        "</table>",
    );
    let least = between(table, "data-model=\"M_nom\" data-slope=\"16.66", "</tr>");
    let c = cells(least);
    assert_eq!(c[0], "16.7");
    assert!(c[1].contains("stable"));
    assert_eq!(
        (c[2].as_str(), c[3].as_str(), c[4].as_str()),
        ("6.19", "53.7°", "4.99 ms")
    );
    let stiffest = between(table, "data-model=\"M_nom\" data-slope=\"100\"", "</tr>");
    let c = cells(stiffest);
    assert_eq!(
        (c[2].as_str(), c[3].as_str(), c[4].as_str()),
        ("6.12", "60.1°", "5.06 ms")
    );
    assert_eq!(table.matches("data-model=\"M_nom\"").count(), 5);
    for model in [
        "M_nom, loop gain x2.5",
        "M_nom, delay x4",
        "M1 #1",
        "M1 #10",
        "M2 #1",
        "M2 #10",
    ] {
        assert_eq!(
            table
                .matches(&format!("data-model=\"{model}\" data-slope=\"worst\""))
                .count(),
            1,
            "{model}"
        );
    }
    // With 2.5 times the gain the margin is 6.1153 / 2.5, at its worst slope, the stiffest.
    let gain = between(table, "data-model=\"M_nom, loop gain x2.5\"", "</tr>");
    assert_eq!(cells(gain)[2], "2.45", "{gain}");
    assert!(
        gain.contains("title=\"at k = 100.0 Nm/rad\">2.45<"),
        "{gain}"
    );
    assert!(!table.contains("UNSTABLE") && !section.contains("frozen-unstable"));
    // The margin runs' torque is plotted, and their stability sentences are beside the plots.
    let plots = between(&page, "<section id=\"plots-section\">", "</section>");
    assert!(plots.contains("data-plot=\"margins-u\""));
    let notes = between(plots, "<ul class=\"stability\">", "</ul>");
    assert_eq!(notes.matches("<li class=\"stable\"").count(), 2, "{notes}");
    assert!(
        notes.contains("data-run=\"nom.gain_x2.5\"") && notes.contains("data-run=\"nom.delay_x4\"")
    );
    drop(batch);
}

#[test]
fn a_pair_shows_both_controllers_r1_on_m_nom_only() {
    let batch = TempBatch::new("pair-analysis");
    let summary = render_site(&batch.dir).unwrap();
    let page = read(&summary.site_dir.join("entries/tuned-pid.html"));
    let section = between(&page, "<section id=\"analysis-section\">", "</section>");
    for key in ["bode-r1", "nyquist-r1", "bode-r2", "nyquist-r2"] {
        assert!(section.contains(&format!("data-plot=\"{key}\"")), "{key}");
    }
    let r1 = between(section, "id=\"margins-r1\"", "</table>");
    assert!(r1.contains("data-model=\"M_nom, delay x4\"") && !r1.contains("data-model=\"M1 #1\""));
    let r2 = between(section, "id=\"margins-r2\"", "</table>");
    assert!(r2.contains("data-model=\"M1 #1\"") && r2.contains("data-model=\"M2 #10\""));
    // A page that was never judged has no analysis (and no plot).
    let hostile = read(&summary.site_dir.join("entries/hostile.html"));
    assert!(!hostile.contains("analysis-section") && !hostile.contains("<svg"));
    drop(batch);
}

#[test]
fn unstable_margin_runs_and_frozen_slope_loops_stand_out() {
    let batch = OwnBatch::new("clamp");
    let summary = render_site(&batch.dir).unwrap();
    let page = read(&summary.site_dir.join("entries/clamp-held.html"));
    // The margin runs: torque plotted, the unstable run's reason in red with its badge.
    let plots = between(&page, "<section id=\"plots-section\">", "</section>");
    assert!(plots.contains("data-plot=\"margins-u\"") && plots.contains("data-plot=\"margins-z\""));
    let gain = between(
        plots,
        "<li class=\"unstable\" data-run=\"nom.gain_x2.5\">",
        "</li>",
    );
    assert!(gain.contains("✗ UNSTABLE"), "{gain}");
    assert!(
        gain.contains("torque limit cycle held by the ±20 Nm clamp, 40.00 Nm"),
        "{gain}"
    );
    // The linear analysis: the frozen loop with gain ×2.5 is unstable, and says so.
    let section = between(&page, "<section id=\"analysis-section\">", "</section>");
    assert!(
        section.contains("id=\"frozen-unstable-r1-r2\""),
        "{section}"
    );
    let table = between(section, "id=\"margins-r1-r2\"", "</table>");
    let row = between(table, "data-model=\"M_nom, loop gain x2.5\"", "</tr>");
    assert!(
        row.starts_with("data-model") && row.contains("✗ UNSTABLE"),
        "{row}"
    );
    assert!(table.contains("<tr class=\"fail\" data-model=\"M_nom, loop gain x2.5\""));
    drop(batch);
}

#[test]
fn a_controller_that_is_not_linear_shows_its_reason_instead_of_plots() {
    let batch = OwnBatch::new("relay");
    let summary = render_site(&batch.dir).unwrap();
    let page = read(&summary.site_dir.join("entries/relay-pid.html"));
    let section = between(&page, "<section id=\"analysis-section\">", "</section>");
    let alert = between(
        section,
        "<div class=\"alert warn not-linear\" id=\"not-linear-r1-r2\">",
        "</div>",
    );
    assert!(alert.contains("<b>Not linear</b>"), "{alert}");
    let (_, result, _) = &judged()[1];
    let reason = result.controllers[0].reason.as_deref().unwrap();
    let judge_reason = reason.split("; probe").next().unwrap();
    assert!(!judge_reason.is_empty());
    let escaped = judge_reason
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;");
    assert!(alert.contains(&escaped), "{alert}");
    // Escaped, like every string of a document.
    assert!(!page.contains("<script>alert(9)"));
    assert!(alert.contains("probe &lt;script&gt;alert(9)&lt;/script&gt; &amp; &quot;quotes&quot;"));
    assert!(!section.contains("<svg") && !section.contains("<table"));
    // Its runs' torque keeps swinging: unstable runs stand out in the plots section too.
    let plots = between(&page, "<section id=\"plots-section\">", "</section>");
    assert!(
        plots.contains("<li class=\"unstable\""),
        "relay runs should be unstable"
    );
    drop(batch);
}
