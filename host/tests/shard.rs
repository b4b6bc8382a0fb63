//! Sharded batches: `armbench batch … --shard K/N` and `armbench merge` give the leaderboard,
//! results and traces of the unsharded batch byte for byte, also when a shard was killed
//! half-way and run again; the merge refuses, with one line naming what and where, a missing or
//! unfinished shard, a shard given twice, an entry missing or judged twice, a result changed
//! since its shard finished, and shards of different batches (scoring revision, options,
//! scenario, entries folder).
//!
//! The controllers are the example PID in WebAssembly text with other gains, judged without
//! noise to keep the test quick; the 22-entry runs are `scripts/test-slurm.sh` and
//! `scripts/test-kubernetes.sh`.

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use armbench_batch::{SHARD_FILE, shard_of};
use armbench_results::{ResultDoc, SCORING_REVISION, ShardDoc};
use serde_json::Value;

#[allow(dead_code)]
mod common {
    pub mod out_files;
}
use common::out_files::assert_same_files;

const PID_WAT: &str = include_str!("../../sample-controllers/pid-wat/pid.wat");
/// `armbench::exit_code::MERGE_REFUSED`.
const MERGE_REFUSED: i32 = armbench::exit_code::MERGE_REFUSED;

/// The example PID with another proportional and derivative gain.
fn pid(kp: &str, kd: &str) -> String {
    PID_WAT
        .replace("(f64.const 12)", &format!("(f64.const {kp})"))
        .replace("(f64.const 1.2)", &format!("(f64.const {kd})"))
}

fn entry(root: &Path, folder: &str, manifest: &str, files: &[(&str, &str)]) {
    let dir = root.join(folder);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("entry.json"), manifest).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
}

/// `pids` PIDs with distinct gains, one module that does not compile, one refused manifest.
fn entries(root: &Path, pids: usize) -> PathBuf {
    let dir = root.join("entries");
    for i in 0..pids {
        let (kp, kd) = (
            format!("{}", 10.0 + 0.5 * i as f64),
            format!("{}", 1.0 + 0.05 * i as f64),
        );
        let manifest = format!(
            r#"{{"name": "PID {i}", "team": "team {}", "r1": "c.wat"}}"#,
            i % 3
        );
        entry(
            &dir,
            &format!("pid-{i}"),
            &manifest,
            &[("c.wat", &pid(&kp, &kd))],
        );
    }
    entry(
        &dir,
        "broken",
        r#"{"name": "broken", "r1": "m.wat"}"#,
        &[("m.wat", "(module")],
    );
    entry(
        &dir,
        "bad manifest",
        r#"{"name": "bad", "r1": "m.wat", "extra": 1}"#,
        &[],
    );
    dir
}

fn armbench<S: AsRef<OsStr>>(args: &[S]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_armbench"));
    cmd.args(args);
    cmd
}

fn run<S: AsRef<OsStr>>(args: &[S]) -> Output {
    armbench(args).output().unwrap()
}

/// Runs `armbench ARGS`, which must succeed: its standard output.
fn run_ok<S: AsRef<OsStr> + std::fmt::Debug>(args: &[S]) -> String {
    let output = run(args);
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "{args:?}: {}\n{stdout}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}

fn os(parts: &[&dyn AsRef<OsStr>]) -> Vec<OsString> {
    parts.iter().map(|p| p.as_ref().to_os_string()).collect()
}


fn shard_doc(dir: &Path) -> ShardDoc {
    serde_json::from_slice(&std::fs::read(dir.join(SHARD_FILE)).unwrap()).unwrap()
}

/// The results a rerun may reuse: written, and recording every input's hash.
fn reusable_results(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("results")).map_or(0, |items| {
        items
            .filter_map(|i| i.ok())
            .filter(|i| i.path().extension().is_some_and(|e| e == "json"))
            .filter(|i| {
                let doc: Option<ResultDoc> = std::fs::read(i.path())
                    .ok()
                    .and_then(|b| serde_json::from_slice(&b).ok());
                doc.is_some_and(|d| d.inputs().complete())
            })
            .count()
    })
}

#[test]
fn a_sharded_batch_merges_into_the_unsharded_leaderboard_byte_for_byte_also_after_a_killed_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 8);
    let total = 10;
    let whole = tmp.path().join("whole");
    run_ok(&os(&[&"batch", &entries, &"--out", &whole, &"--no-noise"]));

    let n = 3u32;
    let shard_dir = |k: u32| tmp.path().join(format!("shards/{k}"));
    // Shard 0 killed (SIGKILL) once it has written a result, then run again: it resumes. Its
    // folder holds the shard.json of an earlier run, which the new run removes before it
    // touches an entry: a killed shard must never look finished.
    std::fs::create_dir_all(shard_dir(0)).unwrap();
    std::fs::write(shard_dir(0).join(SHARD_FILE), "{\"left\": \"by an earlier run\"}\n").unwrap();
    let mut child = armbench(&os(&[
        &"batch",
        &entries,
        &"--out",
        &shard_dir(0),
        &"--no-noise",
        &"--shard",
        &"0/3",
        &"--jobs",
        &"1",
    ]))
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while reusable_results(&shard_dir(0)) < 1 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "shard 0 ended before it could be killed"
        );
        assert!(Instant::now() < deadline, "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !shard_dir(0).join(SHARD_FILE).exists(),
        "a killed shard has no shard.json, not even an earlier run's"
    );
    let killed_after = reusable_results(&shard_dir(0));

    let mut judged = 0;
    for k in 0..n {
        let output = run(&os(&[
            &"batch",
            &entries,
            &"--out",
            &shard_dir(k),
            &"--no-noise",
            &"--shard",
            &format!("{k}/{n}"),
        ]));
        let (stdout, stderr) = (
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr),
        );
        assert!(output.status.success(), "{stdout}\n{stderr}");
        let doc = shard_doc(&shard_dir(k));
        let mine = doc.entries.len();
        assert!(
            stdout.starts_with(&format!("batch shard {k}/{n}: {mine} of {total} entries, ")),
            "{stdout}"
        );
        assert!(
            stdout.contains("entries/s judged") && stdout.contains("armbench merge"),
            "{stdout}"
        );
        // Plain progress lines for a scheduler's log: the shard, then one line per entry.
        assert!(
            stderr.starts_with(&format!("armbench batch: shard {k}/{n} of ")),
            "{stderr}"
        );
        assert!(
            stderr.contains(&format!("judging {mine} entries")),
            "{stderr}"
        );
        assert_eq!(
            stderr.lines().filter(|l| l.starts_with('[')).count(),
            mine,
            "{stderr}"
        );
        if k == 0 {
            assert!(
                stdout.contains(&format!("{} reused", killed_after)),
                "resumed after {killed_after}: {stdout}"
            );
        }
        judged += mine;
        assert!(
            !shard_dir(k).join("leaderboard.json").exists(),
            "a shard writes no leaderboard"
        );
        assert_eq!(
            (doc.shard_index, doc.shard_count, doc.scoring_revision),
            (k, n, SCORING_REVISION)
        );
        assert_eq!(doc.batch_entries.len(), total);
        for e in &doc.entries {
            assert_eq!(shard_of(&e.id, n), k, "{} is in shard {k}", e.id);
        }
    }
    assert_eq!(judged, total, "every entry in exactly one shard");

    let merged = tmp.path().join("merged");
    let dirs: Vec<PathBuf> = (0..n).rev().map(shard_dir).collect(); // any order
    let mut args = os(&[&"merge"]);
    args.extend(dirs.iter().map(|d| d.as_os_str().to_os_string()));
    args.extend(os(&[&"--out", &merged]));
    let output = run(&args);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr),
    );
    assert!(output.status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout.starts_with(&format!("merge: {total} entries from {n} shards in ")),
        "{stdout}"
    );
    assert!(
        stdout.contains(
            " entries/s); 8 valid, 0 requirement missed, 0 disqualified, 2 not judged; leaderboard "
        ),
        "{stdout}"
    );
    assert_eq!(
        stderr.lines().filter(|l| l.contains(" shard ")).count(),
        n as usize,
        "a line per shard: {stderr}"
    );
    assert_same_files(&whole, &merged);
    assert!(!merged.join(SHARD_FILE).exists());

    // Again: the same files (nothing to place, the leaderboard rewritten alike).
    run_ok(&args);
    assert_same_files(&whole, &merged);
    // The site builds from it as from a batch.
    let board: Value =
        serde_json::from_slice(&std::fs::read(merged.join("leaderboard.json")).unwrap()).unwrap();
    let rows = board["entries"].as_array().unwrap();
    assert_eq!(rows.len(), total);
    for row in rows {
        let result: ResultDoc = serde_json::from_slice(
            &std::fs::read(merged.join(row["result_file"].as_str().unwrap())).unwrap(),
        )
        .unwrap();
        assert_eq!(result.entry.name, row["name"].as_str().unwrap());
        if let Some(traces) = row["traces_file"].as_str() {
            assert!(merged.join(traces).is_file(), "{traces}");
        }
    }
}

/// Copies a folder tree (the shard folders, to break them one way at a time).
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for item in std::fs::read_dir(from).unwrap() {
        let item = item.unwrap();
        let target = to.join(item.file_name());
        if item.file_type().unwrap().is_dir() {
            copy_tree(&item.path(), &target);
        } else {
            std::fs::copy(item.path(), &target).unwrap();
        }
    }
}

/// Rewrites `dir/shard.json` through `edit` (its JSON).
fn edit_doc(dir: &Path, edit: impl FnOnce(&mut Value)) {
    let path = dir.join(SHARD_FILE);
    let mut doc: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    edit(&mut doc);
    std::fs::write(&path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
}

#[test]
fn the_merge_refuses_anything_but_every_shard_of_one_batch_once_in_one_line_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 3);
    let shard_dir = |k: u32| tmp.path().join(format!("shards/{k}"));
    for k in 0..2 {
        run_ok(&os(&[
            &"batch",
            &entries,
            &"--out",
            &shard_dir(k),
            &"--no-noise",
            &"--no-traces",
            &"--shard",
            &format!("{k}/2"),
        ]));
    }
    let (doc0, doc1) = (shard_doc(&shard_dir(0)), shard_doc(&shard_dir(1)));
    assert!(
        !doc0.entries.is_empty() && !doc1.entries.is_empty(),
        "both shards hold entries: {doc0:?} {doc1:?}"
    );
    let ids = |d: &ShardDoc| d.entries.iter().map(|e| e.id.clone()).collect::<Vec<_>>();
    let (first0, first1) = (doc0.entries[0].id.clone(), doc1.entries[0].id.clone());

    let case = |name: &str| {
        let root = tmp.path().join("cases").join(name);
        for k in 0..2 {
            copy_tree(&shard_dir(k), &root.join(k.to_string()));
        }
        root
    };
    // Merges `dirs` into a fresh folder, which must be refused: the one line of standard error.
    let refused = |dirs: &[PathBuf]| {
        let out = tmp.path().join("refused-out");
        let mut args = os(&[&"merge"]);
        args.extend(dirs.iter().map(|d| d.as_os_str().to_os_string()));
        args.extend(os(&[&"--out", &out]));
        let output = run(&args);
        let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
        assert_eq!(
            output.status.code(),
            Some(MERGE_REFUSED),
            "{dirs:?}: {stderr}"
        );
        assert!(output.stdout.is_empty());
        assert!(!out.exists(), "a refused merge writes nothing");
        // Progress lines of the shards checked before, then the one line of the refusal.
        let lines: Vec<&str> = stderr.lines().collect();
        let (last, before) = lines.split_last().expect("a message");
        assert!(
            before.iter().all(|l| l.starts_with('[')),
            "one line: {stderr}"
        );
        assert!(last.starts_with("armbench: "), "{stderr}");
        last.to_string()
    };
    let both = |root: &Path| vec![root.join("0"), root.join("1")];
    let has = |line: &str, parts: &[&str]| {
        for part in parts {
            assert!(line.contains(part), "{part:?} not in: {line}");
        }
    };

    // A shard missing: named, with its entries.
    let line = refused(&[shard_dir(0)]);
    has(
        &line,
        &[
            "shard 1/2 missing",
            &format!(
                "{} not judged",
                if doc1.entries.len() == 1 {
                    "1 entry was".to_string()
                } else {
                    format!("{} entries were", doc1.entries.len())
                }
            ),
        ],
    );
    for id in ids(&doc1) {
        has(&line, &[&id]);
    }
    has(&line, &["--shard 1/2"]);
    // A shard given twice.
    let line = refused(&[shard_dir(0), shard_dir(1), shard_dir(0)]);
    has(&line, &["shard 0/2 is given twice"]);
    // An unfinished (or killed) shard: no shard.json.
    let root = case("unfinished");
    std::fs::remove_file(root.join("1").join(SHARD_FILE)).unwrap();
    let line = refused(&both(&root));
    has(
        &line,
        &[
            &root.join("1").display().to_string(),
            "has no shard.json",
            "run the same `armbench batch",
        ],
    );
    // Not a folder at all.
    let line = refused(&[shard_dir(0), tmp.path().join("nowhere")]);
    has(&line, &["nowhere: no such folder"]);
    // An entry judged twice: shard 1 claims one of shard 0's too.
    let root = case("twice");
    std::fs::copy(
        shard_dir(0).join(format!("results/{first0}.json")),
        root.join(format!("1/results/{first0}.json")),
    )
    .unwrap();
    let stolen = serde_json::to_value(&doc0.entries[0]).unwrap();
    edit_doc(&root.join("1"), |d| {
        d["entries"].as_array_mut().unwrap().push(stolen)
    });
    let line = refused(&both(&root));
    has(
        &line,
        &[
            &format!("entry {first0} was judged twice: by shard 0/2"),
            "and shard 1/2",
            &root.join("1").display().to_string(),
        ],
    );
    // An entry judged by no shard.
    let root = case("unjudged");
    edit_doc(&root.join("1"), |d| {
        d["entries"].as_array_mut().unwrap().remove(0);
    });
    let line = refused(&both(&root));
    has(
        &line,
        &["1 entry of the batch judged by no shard: ", &first1],
    );
    // A result changed after its shard finished.
    let root = case("changed");
    let result = root.join(format!("1/results/{first1}.json"));
    let text = std::fs::read_to_string(&result).unwrap();
    std::fs::write(&result, text.replacen("\"team", "\"Team", 1) + " ").unwrap();
    let line = refused(&both(&root));
    has(
        &line,
        &[
            &result.display().to_string(),
            "changed since shard 1/2 finished",
        ],
    );

    // Shards of different batches: each difference named with both values and both folders.
    let mixes: [(&str, Box<dyn Fn(&mut Value)>, &[&str]); 5] = [
        (
            "count",
            Box::new(|d| d["shard_count"] = 3.into()),
            &["has shard count 3", "has 2"],
        ),
        (
            "revision",
            Box::new(|d| d["scoring_revision"] = (SCORING_REVISION - 1).into()),
            &["scoring revision", &format!("{}", SCORING_REVISION - 1)],
        ),
        (
            "options",
            Box::new(|d| d["options"]["noise"] = true.into()),
            &["has options {\"noise\":true", "{\"noise\":false"],
        ),
        (
            "scenario",
            Box::new(|d| {
                d["scenario"] =
                    serde_json::json!({"kind": "secret", "commitment_sha256": "ab".repeat(32)})
            }),
            &["has scenario secret (commitment abab", "has standard"],
        ),
        (
            "entries",
            Box::new(|d| {
                d["batch_entries"]
                    .as_array_mut()
                    .unwrap()
                    .push("zz-late".into())
            }),
            &["has entries folder", "among them zz-late"],
        ),
    ];
    for (name, edit, parts) in mixes {
        let root = case(name);
        edit_doc(&root.join("1"), edit);
        let line = refused(&both(&root));
        has(
            &line,
            &[
                "shards of different batches",
                &root.join("0").display().to_string(),
                &root.join("1").display().to_string(),
            ],
        );
        has(&line, parts);
    }
    // Both of another revision than this judge's: refused too.
    let root = case("old");
    for k in ["0", "1"] {
        edit_doc(&root.join(k), |d| {
            d["scoring_revision"] = (SCORING_REVISION - 1).into()
        });
    }
    let line = refused(&both(&root));
    has(
        &line,
        &[&format!(
            "scoring revision {}, this judge's is {SCORING_REVISION}",
            SCORING_REVISION - 1
        )],
    );
    // The output folder is a shard's.
    let output = run(&os(&[
        &"merge",
        &shard_dir(0),
        &shard_dir(1),
        &"--out",
        &shard_dir(1),
    ]));
    assert_eq!(output.status.code(), Some(MERGE_REFUSED));
    has(
        &String::from_utf8_lossy(&output.stderr),
        &["is the shard folder"],
    );
    assert!(!shard_dir(1).join("leaderboard.json").exists());

    // Checked, but the output cannot be written: exit code 3, run it again.
    let blocked = tmp.path().join("blocked");
    std::fs::create_dir_all(&blocked).unwrap();
    std::fs::write(
        blocked.join("results"),
        "a file where the results folder goes",
    )
    .unwrap();
    let output = run(&os(&[
        &"merge",
        &shard_dir(0),
        &shard_dir(1),
        &"--out",
        &blocked,
    ]));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        output.status.code(),
        Some(armbench::exit_code::OUTPUT_NOT_WRITTEN),
        "{stderr}"
    );
    has(&stderr, &["could not be written", "run the merge again"]);

    // And the unbroken shards merge.
    let out = tmp.path().join("merged");
    run_ok(&os(&[
        &"merge",
        &shard_dir(0),
        &shard_dir(1),
        &"--out",
        &out,
    ]));
    assert!(out.join("leaderboard.json").is_file());
}

#[test]
fn a_bad_shard_argument_is_refused_with_exit_code_2() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 1);
    for (bad, why) in [
        ("2/2", "shard indices of 2 shards go from 0 to 1"),
        ("1", "is not K/N"),
        ("0/0", "N must be at least 1"),
    ] {
        let output = run(&os(&[
            &"batch",
            &entries,
            &"--out",
            &tmp.path().join("out"),
            &"--shard",
            &bad,
        ]));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{bad}: {stderr}");
        assert!(stderr.contains(why), "{bad}: {stderr}");
    }
}
