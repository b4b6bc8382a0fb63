//! A small batch judged for real: the example PID, a valid pair of retuned PIDs, a PID whose
//! derivative gain makes the torque too noisy (it misses T_NOISE, yet its K_total is lower than
//! the valid ones'), a relay with the wrong sign whose every run diverges, a PID that returns a
//! NaN at 15 s (disqualified), and an entry that could not be judged, with hostile strings
//! everywhere.
//! The documents are made once per test binary; each test writes its own copy to a folder.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use armbench_core::{Entry, Judge, JudgeOptions};
use armbench_results::{EntryDoc, LeaderboardDoc, ModuleDoc, OptionsDoc, ResultDoc, TracesDoc};
use armbench_sdk::{Controller, ExamplePid};

/// The example PID's structure (SPEC §7) with other gains.
#[derive(Debug, Clone, Copy)]
pub struct Gains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub ff: f64,
}

pub struct GainPid {
    g: Gains,
    error_sum: f64,
    derivative: f64,
    previous_error: f64,
}

impl GainPid {
    pub fn new(g: Gains) -> Self {
        GainPid {
            g,
            error_sum: 0.0,
            derivative: 0.0,
            previous_error: 0.0,
        }
    }
}

impl Controller for GainPid {
    fn step(&mut self, y: f64) -> f64 {
        const TS: f64 = 0.5e-3;
        let e = -y;
        self.error_sum += e;
        self.derivative = self.g.ff * self.derivative
            + (1.0 - self.g.ff) * self.g.kd * (e - self.previous_error) / TS;
        self.previous_error = e;
        self.g.kp * e + self.g.ki * TS * self.error_sum + self.derivative
    }
}

/// Full torque with the wrong sign: every run diverges (the tool runs away).
pub struct RunawayRelay;

impl Controller for RunawayRelay {
    fn step(&mut self, y: f64) -> f64 {
        20.0 * y.signum()
    }
}

/// The example PID until its 30 000th step (t = 15 s), then a NaN: the controller fails in
/// every run, and the entry is disqualified.
pub struct NanAt15s {
    pid: ExamplePid,
    steps: usize,
}

impl NanAt15s {
    pub fn new() -> Self {
        NanAt15s {
            pid: ExamplePid::new(),
            steps: 0,
        }
    }
}

impl Controller for NanAt15s {
    fn step(&mut self, y: f64) -> f64 {
        self.steps += 1;
        if self.steps == 30_000 {
            f64::NAN
        } else {
            self.pid.step(y)
        }
    }
}

pub const XSS_NAME: &str = "<script>alert(1)</script>";
pub const XSS_TEAM: &str = "<img src=x onerror=alert(2)>";
pub const QUOTED_TEAM: &str = "Team \"A&B\" <ctl>";
pub const XSS_REASON: &str = "module \"<b>evil</b>.wasm\": bad magic & <script>alert(3)</script>";

fn builtin() -> ModuleDoc {
    ModuleDoc {
        source: "builtin:pid".into(),
        sha256: None,
    }
}

pub fn entry(name: &str, team: Option<&str>, url: Option<&str>, same: bool) -> EntryDoc {
    EntryDoc {
        name: name.into(),
        team: team.map(Into::into),
        source_url: url.map(Into::into),
        r1: builtin(),
        r2: builtin(),
        same_controller: same,
        manifest_sha256: None,
        submitted_at: None,
    }
}

/// A result, with the example PID judged alongside as a batch judges it, and the traces of its
/// evaluation, which record what the result was judged from.
fn judged_with_traces(
    entry: EntryDoc,
    ev: &armbench_core::Evaluation,
    example: &armbench_core::Evaluation,
) -> (ResultDoc, Option<TracesDoc>) {
    let result = ResultDoc::new(entry, ev).versus(ev, example);
    let traces = TracesDoc::new(ev, result.inputs());
    (result, Some(traces))
}

/// The batch as JSON texts: `(id, result, traces)` and the leaderboard.
pub struct Documents {
    pub entries: Vec<(String, String, Option<String>)>,
    pub leaderboard: String,
    pub ranked: LeaderboardDoc,
}

pub fn documents() -> &'static Documents {
    static DOCS: OnceLock<Documents> = OnceLock::new();
    DOCS.get_or_init(|| {
        let judge = Judge::new(JudgeOptions {
            keep_traces: true,
            ..Default::default()
        });
        let mut judged: Vec<(String, ResultDoc, Option<TracesDoc>)> = Vec::new();

        let ev = judge.evaluate(Entry::single(&ExamplePid::new));
        // The batch's example PID: the same controller, options and scenario, the same bits.
        let example = Judge::example_from_own(&ev);
        let (result, traces) = judged_with_traces(
            entry(
                "Example PID",
                Some("Organisers"),
                Some("https://example.org/armbench/pid"),
                true,
            ),
            &ev,
            &example,
        );
        judged.push(("example-pid".into(), result, traces));

        let r1 = Gains {
            kp: 12.0,
            ki: 40.0,
            kd: 1.3,
            ff: 0.6,
        };
        let r2 = Gains {
            kp: 14.0,
            ki: 30.0,
            kd: 1.2,
            ff: 0.5,
        };
        let (f1, f2) = (move || GainPid::new(r1), move || GainPid::new(r2));
        let ev = judge.evaluate(Entry::pair(&f1, &f2));
        let mut doc = entry(
            "Tuned PID pair",
            Some(QUOTED_TEAM),
            Some("https://example.org/x?a=1&b=<2>"),
            false,
        );
        doc.r1 = ModuleDoc {
            source: "entries/tuned/r1.wasm".into(),
            sha256: Some("ab".repeat(32)),
        };
        doc.r2 = ModuleDoc {
            source: "entries/tuned/r2.wasm".into(),
            sha256: Some("cd".repeat(32)),
        };
        let (result, traces) = judged_with_traces(doc, &ev, &example);
        judged.push(("tuned-pid".into(), result, traces));

        let noisy = Gains {
            kp: 12.0,
            ki: 30.0,
            kd: 2.5,
            ff: 0.5,
        };
        let f = move || GainPid::new(noisy);
        let ev = judge.evaluate(Entry::single(&f));
        let (result, traces) = judged_with_traces(
            entry(
                "Noisy PID (KD = 2.5)",
                None,
                Some("javascript:alert(1)"),
                true,
            ),
            &ev,
            &example,
        );
        judged.push(("noisy-pid".into(), result, traces));

        let ev = judge.evaluate(Entry::single(&|| RunawayRelay));
        let (result, traces) = judged_with_traces(entry("Runaway relay", None, None, true), &ev, &example);
        judged.push(("diverged".into(), result, traces));

        let ev = judge.evaluate(Entry::single(&NanAt15s::new));
        let (result, traces) = judged_with_traces(entry("NaN at 15 s", None, None, true), &ev, &example);
        judged.push(("failing-pid".into(), result, traces));

        judged.push((
            "hostile".into(),
            ResultDoc::not_judged(
                entry(XSS_NAME, Some(XSS_TEAM), Some("JaVaScRiPt:alert(1)"), true),
                OptionsDoc::from(judge.options()),
                armbench_results::ScenarioDoc::standard(),
                XSS_REASON.into(),
            ),
            None,
        ));

        Documents::of(&judged)
    })
}

impl Documents {
    /// The documents of judged entries `(id, result, traces)`, ranked as a batch ranks them.
    pub fn of(judged: &[(String, ResultDoc, Option<TracesDoc>)]) -> Documents {
        let for_rank: Vec<(String, ResultDoc, bool)> = judged
            .iter()
            .map(|(id, r, t)| (id.clone(), r.clone(), t.is_some()))
            .collect();
        let ranked = LeaderboardDoc::rank(&for_rank);
        Documents {
            entries: judged
                .iter()
                .map(|(id, r, t)| {
                    (
                        id.clone(),
                        serde_json::to_string(r).expect("a result serialises"),
                        t.as_ref()
                            .map(|t| serde_json::to_string(t).expect("traces serialise")),
                    )
                })
                .collect(),
            leaderboard: serde_json::to_string_pretty(&ranked).expect("a leaderboard serialises"),
            ranked,
        }
    }
}

/// A batch folder of the documents under cargo's scratch space; removed when dropped, unless
/// the test failed or `ARMBENCH_KEEP_SITE=1` is set (then kept, and its path printed, for a
/// look).
pub struct TempBatch {
    pub dir: PathBuf,
}

impl TempBatch {
    pub fn new(tag: &str) -> TempBatch {
        TempBatch::of(tag, documents())
    }

    /// A batch folder of other documents than the shared fixture's.
    pub fn of(tag: &str, docs: &Documents) -> TempBatch {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("leaderboard-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("results")).expect("results folder");
        std::fs::create_dir_all(dir.join("traces")).expect("traces folder");
        for (id, result, traces) in &docs.entries {
            std::fs::write(dir.join(format!("results/{id}.json")), result).expect("write result");
            if let Some(t) = traces {
                std::fs::write(dir.join(format!("traces/{id}.json")), t).expect("write traces");
            }
        }
        std::fs::write(dir.join("leaderboard.json"), &docs.leaderboard).expect("write leaderboard");
        TempBatch { dir }
    }

    pub fn path(&self, rel: &str) -> PathBuf {
        self.dir.join(rel)
    }
}

impl Drop for TempBatch {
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

/// The value of `name="…"` in a tag's text.
pub fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    Some(&tag[start..start + tag[start..].find('"')?])
}

/// Asserts that the page lists the rows (ranked, then the rest) in the leaderboard's order.
#[allow(dead_code)] // each test file uses its own part of this module
pub fn assert_rows_in_leaderboard_order(
    ranked: &[String],
    unranked: &[String],
    lb: &LeaderboardDoc,
) {
    let ids: Vec<&str> = ranked
        .iter()
        .chain(unranked)
        .map(|r| attr(r, "data-id").unwrap())
        .collect();
    let expected: Vec<&str> = lb.entries.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids, expected);
}

/// The opening tags of the rows of `<tbody class="…">` sections whose class contains `class`,
/// in document order.
pub fn rows_in(html: &str, class: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find("<tbody class=\"") {
        let body = &rest[i..];
        let end = body.find("</tbody>").expect("a closed tbody");
        let open = &body[..body.find('>').expect("a tag")];
        if attr(open, "class").is_some_and(|c| c.split(' ').any(|x| x == class)) {
            let mut rows = &body[..end];
            while let Some(j) = rows.find("<tr") {
                let tag_end = rows[j..].find('>').expect("a tag") + j;
                out.push(rows[j..=tag_end].to_string());
                rows = &rows[tag_end..];
            }
        }
        rest = &body[end..];
    }
    out
}

pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The `data-plot` keys every judged entry's page carries.
#[allow(dead_code)] // each test file uses its own part of this module
pub const PLOT_KEYS: [&str; 8] = [
    "nom-z",
    "nom-u",
    "m1-z",
    "m1-u",
    "m2-z",
    "m2-u",
    "margins-z",
    "margins-u",
];
