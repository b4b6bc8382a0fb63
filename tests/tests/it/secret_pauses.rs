//! What a secret batch publishes before the reveal tells nothing of its pauses
//! (docs/integrity.md, "What a secret result records"): the results, `leaderboard.json` and the
//! site are the same, byte for byte, for two schedules whose pauses add up to different
//! lengths; and the reveal publishes what they withheld.
//!
//! The two schedules differ only in the pause before the first event, and the batch is judged
//! without noise: the loops are at rest at zero while it lasts (no disturbance, no noise, every
//! controller's state zero), so every run after it is the same run moved in time, and every
//! figure that does not depend on the pauses is the same to the bit. Whatever differs between
//! the two batches is a figure that tells the pause.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use armbench::batch::{BatchOptions, run_batch};
use armbench::schedule::{Pause, Schedule};
use armbench::secret::{Scenario, Secret};
use armbench_e2e::sample_module;

const SECRET: &str = "pause-length-secret-5c2e9a7b13d4f608";

/// Returns 0 for ever: the arm is left to the disturbances, and its torque is one a reader can
/// predict at every sample, pauses included.
const ZERO_WAT: &str = r#"(module
  (func (export "armbench_abi_version") (result i32) i32.const 1)
  (func (export "step") (param $y f64) (result f64) f64.const 0))"#;

/// A proportional controller that traps at the first sample its measurement moves: a failure
/// whose sample is the first event's, pauses before it included.
const TRAP_WAT: &str = r#"(module
  (func (export "armbench_abi_version") (result i32) i32.const 1)
  (func (export "step") (param $y f64) (result f64)
    (if (f64.gt (f64.abs (local.get $y)) (f64.const 1e-7)) (then unreachable))
    (f64.mul (f64.const -12) (local.get $y))))"#;

fn entries_dir(root: &Path) -> PathBuf {
    let entries = root.join("entries");
    let pid = std::fs::read_to_string(sample_module("pid.wat")).unwrap();
    for (id, text) in [("pid", pid.as_str()), ("zero", ZERO_WAT), ("trap", TRAP_WAT)] {
        let dir = entries.join(id);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("controller.wat"), text).unwrap();
        let manifest = serde_json::json!({ "name": id, "r1": "controller.wat" });
        std::fs::write(dir.join("entry.json"), manifest.to_string()).unwrap();
    }
    entries
}

/// The secret's scenario with its first pause `delta` samples longer or shorter (still one a
/// secret can draw).
fn with_other_first_pause(scenario: &Scenario, delta: usize) -> Scenario {
    let mut pauses: Vec<Pause> = scenario.schedule.pauses().to_vec();
    assert_eq!(pauses[0].before, 0, "the first pause precedes the start");
    let p = &mut pauses[0];
    p.samples = if p.samples + delta <= 2000 { p.samples + delta } else { p.samples - delta };
    Scenario { schedule: Schedule::with_pauses(pauses).unwrap(), ..scenario.clone() }
}

fn batch(entries: &Path, out: &Path, scenario: Scenario) {
    let options = BatchOptions {
        secret: Some(scenario),
        noise: false,
        margins: false,
        ..BatchOptions::new(entries, out)
    };
    let summary = run_batch(&options, &|_| {}).unwrap();
    assert_eq!(summary.judged(), 3, "{summary}");
    armbench_leaderboard::render_site(out).unwrap();
}

/// The published files under `dir` (documents and pages), by path relative to it.
fn published(dir: &Path) -> BTreeMap<PathBuf, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for item in std::fs::read_dir(&d).unwrap() {
            let path = item.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|x| x == "json" || x == "html" || x == "js" || x == "svg") {
                let text = std::fs::read_to_string(&path).unwrap();
                out.insert(path.strip_prefix(dir).unwrap().to_path_buf(), text);
            }
        }
    }
    out
}

/// The first line on which two texts differ, both ways, for the message.
fn first_difference(a: &str, b: &str) -> String {
    let (mut la, mut lb) = (a.lines(), b.lines());
    loop {
        match (la.next(), lb.next()) {
            (Some(x), Some(y)) if x == y => continue,
            (x, y) => {
                let cut = |s: Option<&str>| s.unwrap_or("(end)").chars().take(400).collect::<String>();
                return format!("{}\n  against\n{}", cut(x), cut(y));
            }
        }
    }
}

#[test]
fn a_secret_batch_publishes_nothing_that_depends_on_the_length_of_its_pauses() {
    let root = std::env::temp_dir().join(format!("armbench-secret-pauses-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let entries = entries_dir(&root);
    let secret = Scenario::secret(&Secret::new(SECRET).unwrap());
    let other = with_other_first_pause(&secret, 777);
    assert_ne!(secret.schedule.pause_samples(), other.schedule.pause_samples());
    let (out_a, out_b) = (root.join("out-a"), root.join("out-b"));
    batch(&entries, &out_a, secret.clone());
    batch(&entries, &out_b, other);

    let (a, b) = (published(&out_a), published(&out_b));
    assert!(a.contains_key(Path::new("leaderboard.json")) && a.contains_key(Path::new("results/pid.json")));
    assert!(a.keys().any(|p| p.starts_with("site")), "the site was rendered");
    assert!(!a.keys().any(|p| p.starts_with("traces")), "a secret batch keeps no traces");
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "the same files");
    // The entries did what the comparison needs: one stable, one failing at a sample, one that
    // never pushes back.
    let pid: serde_json::Value = serde_json::from_str(&a[Path::new("results/pid.json")]).unwrap();
    assert_eq!(pid["verdict"], "valid", "{}", pid["verdict"]);
    assert!(pid["fuel"]["r1"]["steps"].as_u64().is_some_and(|n| n > 0));
    let trap: serde_json::Value = serde_json::from_str(&a[Path::new("results/trap.json")]).unwrap();
    assert!(trap["disqualified"]["sample"].as_u64().is_some(), "{}", trap["disqualified"]);
    let mut differing = Vec::new();
    for (path, text) in &a {
        if text != &b[path] {
            differing.push(format!("{}: {}", path.display(), first_difference(text, &b[path])));
        }
    }
    assert!(
        differing.is_empty(),
        "{} published file(s) differ with the length of the pauses:\n{}",
        differing.len(),
        differing.join("\n")
    );
    std::fs::remove_dir_all(&root).unwrap();
}

/// The reveal publishes what the results withheld: the fuel over every call of `step`, whose
/// count is the results' plus the pauses' samples of every run, in `reveal.json` and on the
/// entry's page.
#[test]
fn the_reveal_publishes_the_fuel_over_every_call_that_the_results_count_without_the_pauses() {
    use armbench::batch::{RevealOptions, run_reveal};
    let root = std::env::temp_dir().join(format!("armbench-secret-pauses-reveal-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let entries = entries_dir(&root);
    let secret = Secret::new(SECRET).unwrap();
    let scenario = Scenario::secret(&secret);
    let out = root.join("out");
    batch(&entries, &out, scenario.clone());
    let result: armbench::output::ResultDoc =
        serde_json::from_slice(&std::fs::read(out.join("results/pid.json")).unwrap()).unwrap();
    // R1=R2: 23 runs, noise-free (no companion), every one complete.
    let runs = result.runs.len() as u64;
    assert_eq!(runs, 23);
    let counted = result.fuel.r1.expect("a module's fuel");
    assert_eq!(counted.steps, runs * 110_001, "at the benchmark's samples");

    let key = root.join("secret.key");
    std::fs::write(&key, format!("{SECRET}\n")).unwrap();
    let options = RevealOptions { out_dir: out.clone(), entries_dir: entries, secret, secret_file: key };
    run_reveal(&options, &|_| {}).unwrap();
    let doc: armbench::output::RevealDoc = serde_json::from_slice(&std::fs::read(out.join("reveal.json")).unwrap()).unwrap();
    let pid = doc.entries.iter().find(|e| e.id == "pid").unwrap();
    let every = pid.fuel_every_call.expect("the reveal records the fuel of a judged entry").r1.unwrap();
    let pauses = scenario.schedule.pause_samples() as u64;
    assert_eq!(every.steps, counted.steps + runs * pauses, "every call, the pauses' included");
    assert_eq!(every.max_per_step, counted.max_per_step);
    let not_judged = doc.entries.iter().filter(|e| !e.rejudged);
    assert!(not_judged.clone().all(|e| e.fuel_every_call.is_none()));

    armbench_leaderboard::render_site(&out).unwrap();
    let page = std::fs::read_to_string(out.join("site/entries/pid.html")).unwrap();
    let grouped = |n: u64| {
        let digits = n.to_string();
        let mut s = String::new();
        for (i, d) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i) % 3 == 0 {
                s.push('\u{2009}');
            }
            s.push(d);
        }
        s
    };
    assert!(page.contains("Fuel per call of step over every call"), "the page gives the revealed fuel");
    assert!(page.contains(&format!("over {} calls", grouped(every.steps))), "the page gives the revealed count");
    std::fs::remove_dir_all(&root).unwrap();
}
