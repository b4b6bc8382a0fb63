//! `armbench batch`: entry folders with manifests judged into results, traces and a
//! leaderboard; bad manifests and hostile modules get their reasons without stopping the
//! others; a batch killed half-way resumes without judging anything twice and ends with the
//! same leaderboard, byte for byte.
//!
//! The controllers are the example PID in WebAssembly text (`sample-controllers/pid-wat`)
//! with other gains substituted, and a few hostile modules written here.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

use armbench_batch::{BatchOptions, ManifestProblem, Progress, load_manifest, run_batch};
use armbench_batch::submission::ControllerSource;
use armbench_core::evaluation::Verdict;
use armbench_results::{LeaderboardDoc, ResultDoc};

use crate::common;
use common::out_files::assert_same_files;

const PID_WAT: &str = include_str!("../../../sample-controllers/pid-wat/pid.wat");

/// The example PID with other gains (the WAT spells the defaults `12`, `30` and `1.2`).
fn pid(kp: &str, ki: &str, kd: &str) -> String {
    let mut wat = PID_WAT.to_string();
    for (default, value) in [("12", kp), ("30", ki), ("1.2", kd)] {
        let from = format!("(f64.const {default})");
        assert_eq!(wat.matches(&from).count(), 1, "{from} should occur once in pid.wat");
        wat = wat.replace(&from, &format!("(f64.const {value})"));
    }
    wat
}

const TRAP_WAT: &str = r#"(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64) (unreachable)))"#;

const LOOP_WAT: &str = r#"(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64) (loop $forever (br $forever)) (f64.const 0)))"#;

const IMPORT_WAT: &str = r#"(module
  (import "env" "print" (func $print (param f64)))
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param $y f64) (result f64) (call $print (local.get $y)) (f64.const 0)))"#;

/// Bytes that are neither WebAssembly nor text (not UTF-8), from a fixed generator.
fn random_bytes() -> Vec<u8> {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8 | 0x80
        })
        .collect()
}

/// Writes an entry folder: its manifest (verbatim) and files.
fn entry(root: &Path, folder: &str, manifest: &str, files: &[(&str, &[u8])]) {
    let dir = root.join(folder);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("entry.json"), manifest).unwrap();
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
}

/// An entry whose one module `controller.wat` serves as R1 and R2.
fn single(root: &Path, folder: &str, wat: &str) {
    let manifest = format!(r#"{{"name": "{folder}", "team": "tests", "r1": "controller.wat"}}"#);
    entry(root, folder, &manifest, &[("controller.wat", wat.as_bytes())]);
}

fn read_leaderboard(out: &Path) -> LeaderboardDoc {
    serde_json::from_slice(&std::fs::read(out.join("leaderboard.json")).unwrap()).unwrap()
}

/// The valid part of a leaderboard is ranked 1, 2, … by K_total ascending; the rest has no rank.
fn assert_ranked(board: &LeaderboardDoc, valid: usize) {
    for (i, row) in board.entries.iter().enumerate() {
        if i < valid {
            assert!(row.valid, "{}: row {i} should be valid", row.id);
            assert_eq!(row.rank, Some(i + 1), "{}", row.id);
            assert!(row.reasons.is_empty(), "{}: {:?}", row.id, row.reasons);
        } else {
            assert!(!row.valid, "{}: row {i} should not be valid", row.id);
            assert_eq!(row.rank, None, "{}", row.id);
            assert!(!row.reasons.is_empty(), "{} should say why it does not rank", row.id);
        }
        for reason in &row.reasons {
            assert!(!reason.contains('\n'), "{}: reason should be one line: {reason:?}", row.id);
        }
    }
    let ks: Vec<f64> = board.entries[..valid].iter().map(|r| r.k_total.unwrap()).collect();
    assert!(ks.windows(2).all(|w| w[0] < w[1]), "valid entries by K_total ascending: {ks:?}");
}

#[test]
fn a_batch_ranks_the_valid_entries_and_gives_every_other_one_its_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let out = tmp.path().join("out");

    // Valid PIDs, every one with another K_total.
    let valid = [
        ("v-pid", "12", "30", "1.2"),
        ("v-kp8", "8", "30", "1.2"),
        ("v-kp10", "10", "30", "1.2"),
        ("v-kp14", "14", "30", "1.2"),
        ("v-ki20", "12", "20", "1.2"),
        ("v-ki40", "12", "40", "1.2"),
        ("v-ki50", "12", "50", "1.2"),
        ("v-kd10", "12", "30", "1.0"),
        ("v-kd14", "12", "30", "1.4"),
        ("v-kd16", "12", "30", "1.6"),
    ];
    for (folder, kp, ki, kd) in valid {
        single(&entries, folder, &pid(kp, ki, kd));
    }
    // R1 ≠ R2: a livelier R1 for M_nom, the example PID as R2.
    let r1 = pid("12", "30", "1.6");
    let r2 = pid("12", "30", "1.2");
    entry(
        &entries,
        "v-pair",
        r#"{"name": "pair", "team": "tests", "r1": "r1.wat", "r2": "r2.wat", "source_url": "https://example.org/pair"}"#,
        &[("r1.wat", r1.as_bytes()), ("r2.wat", r2.as_bytes())],
    );
    // Two files with the same bytes: one controller (its shared runs done once).
    let twin = pid("13", "35", "1.3");
    entry(
        &entries,
        "v-twins",
        r#"{"name": "twins", "r1": "a.wat", "r2": "b.wat"}"#,
        &[("a.wat", twin.as_bytes()), ("b.wat", twin.as_bytes())],
    );

    // Judged to the end, a requirement missed.
    single(&entries, "x-sluggish", &pid("3", "5", "0.3")); // settles too slowly
    single(&entries, "x-noisy", &pid("12", "30", "2.5")); // lower K_total, but T_NOISE over 5 Nm
    single(&entries, "x-unstable", &pid("-12", "30", "1.2")); // diverges
    // Hostile or broken.
    single(&entries, "z-trap", TRAP_WAT);
    single(&entries, "z-loop", LOOP_WAT);
    single(&entries, "z-import", IMPORT_WAT);
    entry(
        &entries,
        "z-random",
        r#"{"name": "random", "r1": "controller.wasm"}"#,
        &[("controller.wasm", &random_bytes())],
    );
    entry(&entries, "z-missing", r#"{"name": "missing", "r1": "controller.wasm"}"#, &[]);
    entry(
        &entries,
        "z-malformed",
        r#"{"name": "malformed", "r1": "controller.wat""#,
        &[("controller.wat", PID_WAT.as_bytes())],
    );
    entry(
        &entries,
        "z-r2-trap",
        r#"{"name": "r2 traps", "r1": "r1.wat", "r2": "r2.wat"}"#,
        &[("r1.wat", PID_WAT.as_bytes()), ("r2.wat", TRAP_WAT.as_bytes())],
    );
    // Not entries: a file and a hidden folder.
    std::fs::write(entries.join("README.md"), "not an entry").unwrap();
    std::fs::create_dir_all(entries.join(".git")).unwrap();

    let lines = std::sync::Mutex::new(Vec::new());
    let t = Instant::now();
    let summary = run_batch(&BatchOptions::new(&entries, &out), &|p| {
        if let Progress::Entry { .. } = p {
            lines.lock().unwrap().push(p.to_string());
        }
    })
    .expect("the batch runs to the end");
    eprintln!("{summary} (test: {:.1} s)", t.elapsed().as_secs_f64());

    assert_eq!(summary.entries(), 22);
    assert_eq!((summary.judged(), summary.reused()), (22, 0));
    assert_eq!(summary.count(Verdict::Valid), 12);
    assert_eq!(summary.count(Verdict::RequirementMissed), 3);
    assert_eq!(summary.count(Verdict::Disqualified), 3, "trap, loop and the trapping R2");
    assert_eq!(summary.count(Verdict::NotJudged), 4, "import, random, missing, malformed");
    let lines = lines.into_inner().unwrap();
    assert_eq!(lines.len(), 22);
    assert!(lines.iter().any(|l| l.ends_with("] tests/v-pid: K_total 182.6 (valid)")), "{lines:#?}");
    assert!(lines.iter().any(|l| l.contains("[22/22] ")), "{lines:#?}");

    let board = read_leaderboard(&out);
    assert_ranked(&board, 12);
    let rows: BTreeMap<&str, _> = board.entries.iter().map(|r| (r.id.as_str(), r)).collect();
    let valid_ids: Vec<&str> = board.entries[..12].iter().map(|r| r.id.as_str()).collect();
    for id in valid.map(|v| v.0).iter().chain(&["v-pair", "v-twins"]) {
        assert!(valid_ids.contains(id), "{id} should rank: {valid_ids:?}");
    }
    let k_pid = rows["v-pid"].k_total.unwrap();
    assert!((k_pid - 182.6).abs() < 0.05, "the example PID's K_total: {k_pid}");
    // Lower than the example PID's, but it misses T_NOISE: no rank.
    assert!(rows["x-noisy"].k_total.unwrap() < k_pid);

    let reasons = |id: &str| rows[id].reasons.join(" | ");
    let expect = |id: &str, parts: &[&str]| {
        let r = reasons(id);
        for part in parts {
            assert!(r.contains(part), "{id}: expected {part:?} in {r:?}");
        }
    };
    expect("x-sluggish", &["ts1 on M_nom", "not below 3"]);
    assert!(
        rows["x-noisy"].reasons.iter().all(|r| r.contains("t_noise") && r.contains("not below 5")),
        "{}",
        reasons("x-noisy")
    );
    expect("x-unstable", &["R1=R2 unstable on M_nom (M_nom): diverged"]);
    assert_eq!(rows["x-unstable"].k_total, None);
    expect("z-trap", &["disqualified: R1=R2 on", "trapped"]);
    expect("z-loop", &["disqualified: R1=R2 on", "ran out of fuel in step"]);
    expect("z-r2-trap", &["disqualified: R2 on", "trapped"]);
    expect("z-import", &["not judged: R1=R2 controller.wat: imports are not allowed: env.print"]);
    expect("z-random", &["R1=R2 controller.wasm: not a WebAssembly module"]);
    expect("z-missing", &[r#"z-missing/entry.json: "r1": module file "controller.wasm" is missing"#]);
    expect("z-malformed", &["z-malformed/entry.json: not JSON: EOF while parsing"]);
    for id in ["z-trap", "z-loop", "z-r2-trap", "z-import", "z-random", "z-missing", "z-malformed"] {
        assert!(rows[id].disqualified, "{id}");
    }
    // A name that cannot be read from a bad manifest is the folder's.
    assert_eq!(rows["z-malformed"].name, "z-malformed");
    assert_eq!(rows["z-missing"].name, "missing");

    // Every row's files exist; traces for every entry that was simulated.
    for row in &board.entries {
        let result: ResultDoc =
            serde_json::from_slice(&std::fs::read(out.join(&row.result_file)).unwrap()).unwrap();
        assert_eq!(result.entry.name, row.name);
        let simulated = !result.runs.is_empty();
        assert_eq!(row.traces_file.is_some(), simulated, "{}", row.id);
        // Every scored entry is compared with the example PID judged alike.
        assert_eq!(result.versus_example_pid.is_some(), result.k_nom.is_some(), "{}", row.id);
        if let (Some(k), Some(versus)) = (result.k_total, &result.versus_example_pid) {
            let example = versus.example_k_total.unwrap();
            assert!((k - example - versus.delta_k_total.unwrap()).abs() < 1e-9, "{}", row.id);
        }
        if let Some(traces) = &row.traces_file {
            assert!(out.join(traces).is_file(), "{traces}");
        }
    }
    let result = |id: &str| -> ResultDoc {
        serde_json::from_slice(&std::fs::read(out.join(format!("results/{id}.json"))).unwrap()).unwrap()
    };
    let pair = result("v-pair");
    assert!(!pair.entry.same_controller && pair.entry.r1.sha256 != pair.entry.r2.sha256);
    assert!(pair.sets.r2_nom.is_some(), "R2 of a pair is judged on M_nom too");
    assert_eq!(rows["v-pair"].source_url.as_deref(), Some("https://example.org/pair"));
    let twins = result("v-twins");
    assert!(twins.entry.same_controller && twins.entry.r1.sha256 == twins.entry.r2.sha256);
    assert_eq!(twins.runs.len(), result("v-pid").runs.len());
    assert!(!out.join("results/README.md.json").exists() && !out.join("results/.git.json").exists());
}

#[test]
fn each_bad_manifest_gets_its_own_one_line_error() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let wat = PID_WAT.as_bytes();
    std::fs::write(root.join("outside.wat"), wat).unwrap();
    let long_name = format!(r#"{{"name": "{}", "r1": "c.wat"}}"#, "n".repeat(101));
    const LONG_NAME: &str = "(long name)";
    let cases: &[(&str, Option<&str>, &str)] = &[
        ("no-manifest", None, "missing file"),
        ("not-json", Some("name = pid"), "not JSON: expected ident at line 1 column 2"),
        ("truncated", Some(r#"{"name": "pid", "r1": "c.wat""#), "not JSON: EOF while parsing an object"),
        (
            "not-an-object",
            Some(r#"["pid", "c.wat"]"#),
            "not a valid manifest: expected a JSON object, found an array",
        ),
        ("no-name", Some(r#"{"team": "t", "r1": "c.wat"}"#), "not a valid manifest: missing field `name`"),
        ("empty-name", Some(r#"{"name": "", "r1": "c.wat"}"#), r#""name" is empty"#),
        ("blank-team", Some(r#"{"name": "pid", "team": "  ", "r1": "c.wat"}"#), r#""team" is empty"#),
        (
            "newline-name",
            Some(r#"{"name": "pid\nrank 1", "r1": "c.wat"}"#),
            r#""name" contains a control character"#,
        ),
        ("long-name", Some(LONG_NAME), r#""name" is 101 characters long"#),
        (
            "unknown-field",
            Some(r#"{"name": "pid", "r1": "c.wat", "colour": "red"}"#),
            "unknown field `colour`, expected one of `name`, `team`, `r1`, `r2`, `source_url`",
        ),
        ("no-r1", Some(r#"{"name": "pid"}"#), "missing field `r1`"),
        ("r1-number", Some(r#"{"name": "pid", "r1": 7}"#), "invalid type: integer `7`, expected a string"),
        ("empty-r1", Some(r#"{"name": "pid", "r1": ""}"#), r#""r1" is empty"#),
        (
            "dotdot",
            Some(r#"{"name": "pid", "r1": "../outside.wat"}"#),
            r#""r1" "../outside.wat" escapes the entry folder"#,
        ),
        (
            "absolute",
            Some(r#"{"name": "pid", "r1": "/etc/passwd"}"#),
            r#""r1" "/etc/passwd" escapes the entry folder"#,
        ),
        (
            "r2-dotdot",
            Some(r#"{"name": "pid", "r1": "c.wat", "r2": "sub/../../outside.wat"}"#),
            r#""r2" "sub/../../outside.wat" escapes"#,
        ),
        (
            "link-out",
            Some(r#"{"name": "pid", "r1": "link.wat"}"#),
            r#""r1" "link.wat" leads out of the entry folder through a symbolic link"#,
        ),
        (
            "r1-missing",
            Some(r#"{"name": "pid", "r1": "nope.wat"}"#),
            r#""r1": module file "nope.wat" is missing"#,
        ),
        (
            "r2-missing",
            Some(r#"{"name": "pid", "r1": "c.wat", "r2": "nope.wat"}"#),
            r#""r2": module file "nope.wat" is missing"#,
        ),
        ("r1-folder", Some(r#"{"name": "pid", "r1": "sub"}"#), r#""r1": "sub" is not a file"#),
        (
            "bad-url",
            Some(r#"{"name": "pid", "r1": "c.wat", "source_url": "javascript:alert(1)"}"#),
            r#""source_url" "javascript:alert(1)" is not an https:// or http:// address"#,
        ),
    ];
    let mut messages = Vec::new();
    for (folder, manifest, expected) in cases {
        let dir = root.join(folder);
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("c.wat"), wat).unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(root.join("outside.wat"), dir.join("link.wat")).unwrap();
        if let Some(m) = manifest {
            let m = if *m == LONG_NAME { long_name.as_str() } else { m };
            std::fs::write(dir.join("entry.json"), m).unwrap();
        }
        let error = match load_manifest(&dir) {
            Ok(m) => panic!("{folder}: should be refused, got {m:?}"),
            Err(e) => e.to_string(),
        };
        assert!(!error.contains('\n'), "{folder}: one line: {error:?}");
        assert!(error.starts_with(&format!("{folder}/entry.json: ")), "{folder}: names the file: {error}");
        assert!(error.contains(expected), "{folder}: expected {expected:?} in {error:?}");
        messages.push(error);
    }
    let distinct: std::collections::HashSet<_> =
        messages.iter().map(|m| m.split_once(": ").unwrap().1).collect();
    assert_eq!(distinct.len(), messages.len(), "every case has its own message: {messages:#?}");

    // A good one: r2 left out is r1; a link inside the folder is fine.
    let dir = root.join("good");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("c.wat"), wat).unwrap();
    std::fs::write(
        dir.join("entry.json"),
        r#"{"name": "PID", "team": "t", "r1": "./c.wat", "source_url": "https://example.org/x"}"#,
    )
    .unwrap();
    let m = load_manifest(&dir).unwrap();
    assert!(matches!(&m.r1, ControllerSource::Module { given, .. } if given == "./c.wat"), "{:?}", m.r1);
    assert_eq!(m.r2, m.r1);
    assert_eq!(m.doc.team.as_deref(), Some("t"));
    let too_big = root.join("too-big");
    std::fs::create_dir_all(&too_big).unwrap();
    std::fs::write(too_big.join("entry.json"), vec![b' '; 65 * 1024]).unwrap();
    let e = load_manifest(&too_big).unwrap_err();
    assert!(matches!(e.problem, ManifestProblem::TooLarge { .. }), "{e}");
}

fn armbench(args: &[&std::ffi::OsStr]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_armbench"));
    cmd.args(args);
    cmd
}

fn run_ok(args: &[&std::ffi::OsStr]) -> String {
    let output = armbench(args).output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "{args:?}: {}\n{stdout}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}


/// The results a later batch may reuse: written, and recording every input's hash.
fn reusable_results(out: &Path) -> Vec<PathBuf> {
    let Ok(items) = std::fs::read_dir(out.join("results")) else { return Vec::new() };
    let mut done: Vec<PathBuf> = items
        .filter_map(|i| i.ok())
        .map(|i| i.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .filter(|p| {
            let doc: Option<ResultDoc> = std::fs::read(p).ok().and_then(|b| serde_json::from_slice(&b).ok());
            doc.is_some_and(|d| d.inputs().complete())
        })
        .collect();
    done.sort();
    done
}

#[test]
fn a_batch_killed_half_way_resumes_without_judging_twice_and_ends_with_the_same_leaderboard() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let kds = ["0.9", "1.0", "1.1", "1.2", "1.3", "1.4", "1.5", "1.6"];
    for (i, kd) in kds.iter().enumerate() {
        single(&entries, &format!("pid-{i}"), &pid("12", "30", kd));
    }
    single(&entries, "noisy", &pid("12", "30", "2.5"));
    single(&entries, "import", IMPORT_WAT);
    entry(&entries, "random", r#"{"name": "random", "r1": "m.wasm"}"#, &[("m.wasm", &random_bytes())]);
    entry(&entries, "bad manifest", r#"{"name": "x", "r1": "m.wasm", "extra": 1}"#, &[]);
    entry(&entries, "later", r#"{"name": "later", "r1": "m.wat"}"#, &[]); // its module comes later
    let total = 13;
    // Entries whose manifest is unusable record no hashes: they are checked again every time.
    let keyless = 2;
    let e = entries.as_os_str();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let os = |s: &'static str| std::ffi::OsStr::new(s);

    // Uninterrupted.
    let summary = run_ok(&[os("batch"), e, os("--out"), a.as_os_str()]);
    assert!(summary.contains(&format!("{total} entries, {total} judged, 0 reused")), "{summary}");

    // Killed (SIGKILL: no chance to clean up) once some but not all entries are done.
    let mut child = armbench(&[os("batch"), e, os("--out"), b.as_os_str(), os("--jobs"), os("1")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while reusable_results(&b).len() < 4 {
        assert!(child.try_wait().unwrap().is_none(), "the batch ended before it could be killed");
        assert!(Instant::now() < deadline, "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done_before = reusable_results(&b);
    assert!(done_before.len() < total, "killed half-way: {} of {total} done", done_before.len());
    assert!(!b.join("leaderboard.json").exists());
    let stamp = |result: &Path| {
        (std::fs::read(result).unwrap(), std::fs::metadata(result).unwrap().modified().unwrap())
    };
    let before: Vec<(Vec<u8>, SystemTime)> = done_before.iter().map(|k| stamp(k)).collect();

    // Resumed: only what is missing is judged.
    let summary = run_ok(&[os("batch"), e, os("--out"), b.as_os_str()]);
    let reused = done_before.len();
    assert!(
        summary.contains(&format!("{total} entries, {} judged, {reused} reused", total - reused)),
        "{reused} done before the kill: {summary}"
    );
    for (result, old) in done_before.iter().zip(&before) {
        assert_eq!(&stamp(result), old, "{} was not rewritten", result.display());
    }
    // The uninterrupted and the resumed batch: the same files, no temporary ones left.
    assert_same_files(&a, &b);
    assert_ranked(&read_leaderboard(&b), kds.len());

    // Nothing changed: nothing judged again but the keyless entries.
    let summary = run_ok(&[os("batch"), e, os("--out"), b.as_os_str()]);
    assert!(
        summary.contains(&format!("{total} entries, {keyless} judged, {} reused", total - keyless)),
        "{summary}"
    );
    // Traces off changes no result: nothing is judged again, the traces are gone.
    let c = tmp.path().join("c");
    run_ok(&[os("batch"), e, os("--out"), c.as_os_str()]);
    let summary = run_ok(&[os("batch"), e, os("--out"), c.as_os_str(), os("--no-traces")]);
    assert!(
        summary.contains(&format!("{total} entries, {keyless} judged, {} reused", total - keyless)),
        "{summary}"
    );
    assert_eq!(std::fs::read_dir(c.join("traces")).unwrap().count(), 0);
    assert!(read_leaderboard(&c).entries.iter().all(|r| r.traces_file.is_none()));
    // The key files an older version kept beside each result are cleared away.
    std::fs::write(c.join("results/pid-0.key"), "armbench-batch-key/v1\n").unwrap();
    run_ok(&[os("batch"), e, os("--out"), c.as_os_str(), os("--no-traces")]);
    assert!(!c.join("results/pid-0.key").exists());
    // A changed manifest, and a module that was missing is there: those are judged again.
    std::fs::write(entries.join("later/m.wat"), IMPORT_WAT).unwrap();
    let manifest = entries.join("pid-3/entry.json");
    std::fs::write(
        &manifest,
        std::fs::read_to_string(&manifest).unwrap().replace("\"tests\"", "\"renamed\""),
    )
    .unwrap();
    let summary = run_ok(&[os("batch"), e, os("--out"), b.as_os_str()]);
    assert!(
        summary.contains(&format!("{} judged, {} reused", keyless + 1, total - keyless - 1)),
        "{summary}"
    );
    let board = read_leaderboard(&b);
    assert!(board.entries.iter().any(|r| r.id == "pid-3" && r.team.as_deref() == Some("renamed")));
    let later = board.entries.iter().find(|r| r.id == "later").unwrap();
    assert!(later.reasons[0].contains("R1=R2 m.wat: imports are not allowed"), "{:?}", later.reasons);
}

#[test]
fn bad_arguments_exit_with_2() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("no-such-folder");
    let out = tmp.path().join("out");
    let output =
        armbench(&[std::ffi::OsStr::new("batch"), missing.as_os_str(), "--out".as_ref(), out.as_os_str()])
            .output()
            .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("entries folder") && stderr.contains("no-such-folder"), "{stderr}");
    let output = armbench(&[std::ffi::OsStr::new("batch"), tmp.path().as_os_str()]).output().unwrap();
    assert_eq!(output.status.code(), Some(2), "--out is required");
    // An empty entries folder is a batch of nothing: it runs to the end.
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let stdout = run_ok(&["batch".as_ref(), empty.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(stdout.contains("0 entries"), "{stdout}");
    assert!(read_leaderboard(&out).entries.is_empty());
}

#[test]
fn a_result_judged_without_margins_is_judged_again_for_a_batch_with_them() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    single(&entries, "pid", PID_WAT);
    let out = tmp.path().join("out");
    let batch = |margins: bool| {
        let options = BatchOptions { noise: false, keep_traces: false, margins, ..BatchOptions::new(&entries, &out) };
        let summary = run_batch(&options, &|_| {}).expect("the batch runs to the end");
        let result: ResultDoc = serde_json::from_slice(&std::fs::read(out.join("results/pid.json")).unwrap()).unwrap();
        ((summary.judged(), summary.reused()), result)
    };
    let (counts, fast) = batch(false);
    assert_eq!(counts, (1, 0));
    assert!(!fast.options.margins && fast.margins.is_empty());
    let (counts, full) = batch(true);
    assert_eq!(counts, (1, 0), "judged again: the stored result has no margins");
    assert!(full.options.margins && !full.margins.is_empty());
    assert_eq!((full.k_total, full.verdict), (fast.k_total, fast.verdict));
    let (counts, _) = batch(true);
    assert_eq!(counts, (0, 1), "a result with margins is reused for a batch with them");
    let (counts, _) = batch(false);
    assert_eq!(counts, (1, 0), "and not for one without");
}

#[test]
fn an_entry_may_hand_in_a_controller_document_which_is_judged_as_its_built_module() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let design = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/examples/designed-pid.json")).unwrap();
    entry(&entries, "document", r#"{"name": "document", "r1": "controller.json"}"#, &[("controller.json", &design)]);
    let module = armbench_codegen::build(std::str::from_utf8(&design).unwrap()).unwrap();
    entry(&entries, "module", r#"{"name": "module", "r1": "controller.wasm"}"#, &[("controller.wasm", &module)]);
    entry(&entries, "not-a-document", r#"{"name": "not", "r1": "controller.json"}"#, &[("controller.json", b"{\"a\": 1}")]);
    let out = tmp.path().join("out");
    let options = BatchOptions { noise: false, keep_traces: false, margins: false, ..BatchOptions::new(&entries, &out) };
    let summary = run_batch(&options, &|_| {}).expect("the batch runs to the end");
    assert_eq!(summary.judged(), 3, "{summary}");
    let result = |id: &str| -> ResultDoc { serde_json::from_slice(&std::fs::read(out.join(format!("results/{id}.json"))).unwrap()).unwrap() };
    let (document, built) = (result("document"), result("module"));
    assert_eq!(document.entry.r1.source, "controller.json");
    assert_eq!(document.entry.r1.sha256.as_deref(), Some(armbench_batch::submission::sha256_hex(&module).as_str()));
    assert_eq!((document.verdict, document.k_total), (built.verdict, built.k_total));
    assert_eq!(document.verdict, Verdict::Valid);
    let refused = result("not-a-document");
    assert_eq!(refused.verdict, Verdict::NotJudged);
    let reason = &refused.disqualified.as_ref().unwrap().reason;
    assert!(reason.contains("controller.json") && reason.contains("controller document: a: unknown field"), "{reason}");
    // Run again: the document's result is reused, as a module's is (its built module's hash).
    let again = run_batch(&options, &|_| {}).expect("the batch runs to the end");
    assert_eq!((again.judged(), again.reused()), (1, 2), "{again}");
}

#[test]
fn reveal_refuses_a_wrong_secret_with_its_exit_code_and_publishes_the_right_one() {
    let tmp = tempfile::tempdir().unwrap();
    let (entries, out) = (tmp.path().join("entries"), tmp.path().join("out"));
    single(&entries, "pid", PID_WAT);
    let (secret, wrong) = (tmp.path().join("secret.txt"), tmp.path().join("wrong.txt"));
    std::fs::write(&secret, "reveal-cli-test-9f2c71d0a4e85b36").unwrap();
    std::fs::write(&wrong, "another-secret-0c4a9e7713d52f68b").unwrap();
    let os = |p: &Path| p.as_os_str().to_owned();
    let (entries_arg, out_arg, secret_arg) = (os(&entries), os(&out), os(&secret));
    run_ok(&["batch".as_ref(), entries_arg.as_ref(), "--out".as_ref(), out_arg.as_ref(), "--secret-file".as_ref(), secret_arg.as_ref()]);
    let before = std::fs::read(out.join("leaderboard.json")).unwrap();

    let reveal = |file: &Path| {
        let file = os(file);
        armbench(&["reveal".as_ref(), out_arg.as_ref(), "--secret-file".as_ref(), file.as_ref(), "--entries".as_ref(), entries_arg.as_ref()])
            .output()
            .unwrap()
    };
    let refused = reveal(&wrong);
    assert_eq!(refused.status.code(), Some(armbench::exit_code::REVEAL_REFUSED));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("wrong.txt") && err.contains("commitment") && err.trim().lines().count() == 1, "{err}");
    assert_eq!(std::fs::read(out.join("leaderboard.json")).unwrap(), before, "nothing was written");
    assert!(!out.join("reveal.json").exists());

    let revealed = reveal(&secret);
    assert!(revealed.status.success(), "{}", String::from_utf8_lossy(&revealed.stderr));
    assert!(out.join("reveal.json").is_file() && out.join("traces").join("pid.json").is_file());
}
