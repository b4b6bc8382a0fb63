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

use crate::common;
use common::out_files::assert_same_files;

const PID_WAT: &str = include_str!("../../../sample-controllers/pid-wat/pid.wat");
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
    std::fs::write(shard_dir(0).join(SHARD_FILE), "{\"schema\": \"armbench-shard/v2\", \"left\": \"by an earlier run\"}\n").unwrap();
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
    // Shard 1 claims one of shard 0's entries too: the assignment gives it to shard 0.
    let root = case("claimed");
    std::fs::copy(
        shard_dir(0).join(format!("results/{first0}.json")),
        root.join(format!("1/results/{first0}.json")),
    )
    .unwrap();
    let stolen = serde_json::to_value(&doc0.entries[0]).unwrap();
    edit_doc(&root.join("1"), |d| {
        d["entries"].as_array_mut().unwrap().push(stolen.clone())
    });
    let line = refused(&both(&root));
    has(
        &line,
        &[
            &root.join("1").display().to_string(),
            &format!("(shard 1/2) claims entry {first0}, which is shard 0/2's by the assignment"),
        ],
    );
    // An entry judged twice: listed twice by its shard.
    let root = case("twice");
    edit_doc(&root.join("0"), |d| {
        d["entries"].as_array_mut().unwrap().push(stolen)
    });
    let line = refused(&both(&root));
    has(
        &line,
        &[
            &format!("entry {first0} was judged twice: by shard 0/2"),
            "and shard 0/2",
            &root.join("0").display().to_string(),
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
                d["batch_entries"].as_array_mut().unwrap().push(serde_json::json!({
                    "id": "zz-late", "manifest_sha256": null, "r1_sha256": null, "r2_sha256": null
                }))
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

/// A merge into a fresh folder of `dirs` with `extra` arguments: its exit code and the last
/// line of standard error.
fn merge_line(dirs: &[PathBuf], out: &Path, extra: &[&dyn AsRef<OsStr>]) -> (Option<i32>, String) {
    let mut args = os(&[&"merge"]);
    args.extend(dirs.iter().map(|d| d.as_os_str().to_os_string()));
    args.extend(os(&[&"--out", &out]));
    args.extend(os(extra));
    let output = run(&args);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    (output.status.code(), stderr.lines().last().unwrap_or_default().to_string())
}

/// Two shards of `entries` (with traces), in `root/0` and `root/1`, with `extra` batch options.
fn two_shards(entries: &Path, root: &Path, extra: &[&dyn AsRef<OsStr>]) -> Vec<PathBuf> {
    (0..2)
        .map(|k| {
            let dir = root.join(k.to_string());
            let mut args = os(&[&"batch", &entries, &"--out", &dir, &"--no-noise", &"--shard", &format!("{k}/2")]);
            args.extend(os(extra));
            run_ok(&args);
            dir
        })
        .collect()
}

/// Every file under `dir`, relative.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for item in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = item.path();
            if item.file_type().unwrap().is_dir() {
                stack.push(path);
            } else {
                found.push(path.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    found.sort();
    found
}

/// `shard.json` of `dir` rewritten with the entry hashes of `ids` brought up to date, as a
/// forger would after changing those files.
fn rehash(dir: &Path) {
    edit_doc(dir, |d| {
        for e in d["entries"].as_array_mut().unwrap() {
            let id = e["id"].as_str().unwrap().to_string();
            let hash = |p: PathBuf| armbench_batch::submission::sha256_hex(&std::fs::read(p).unwrap());
            e["result_sha256"] = hash(dir.join(format!("results/{id}.json"))).into();
            if !e["traces_sha256"].is_null() {
                e["traces_sha256"] = hash(dir.join(format!("traces/{id}.json"))).into();
            }
        }
    });
}

#[test]
fn a_forged_shard_json_cannot_make_the_merge_write_outside_its_output_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 2);
    let dirs = two_shards(&entries, &tmp.path().join("shards"), &[&"--no-traces"]);
    let out = tmp.path().join("site/out");
    // The forger's id leads two folders up from OUT/results, and its files are there to place.
    for dir in &dirs {
        let doc = shard_doc(dir);
        let Some(first) = doc.entries.first() else { continue };
        std::fs::copy(dir.join(format!("results/{}.json", first.id)), dir.join("pwned.json")).unwrap();
        let (id, sha) = ("../../pwned", first.result_sha256.clone());
        edit_doc(dir, |d| {
            d["entries"].as_array_mut().unwrap().push(serde_json::json!({"id": id, "result_sha256": sha, "traces_sha256": null}));
            d["batch_entries"].as_array_mut().unwrap().push(
                serde_json::json!({"id": id, "manifest_sha256": null, "r1_sha256": null, "r2_sha256": null}),
            );
        });
    }
    let before = files_under(tmp.path());
    let (code, line) = merge_line(&dirs, &out, &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("names the entry \"../../pwned\", which is not an entry id"), "{line}");
    assert!(!out.exists(), "nothing written");
    assert_eq!(files_under(tmp.path()), before, "no file written anywhere");
    assert!(!tmp.path().join("site/pwned.json").exists());
}

#[test]
fn a_shard_judged_from_another_copy_of_the_entries_folder_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 4);
    let copy = tmp.path().join("copy");
    copy_tree(&entries, &copy);
    // The same folder names, one module changed in the copy: another controller, another K.
    std::fs::write(copy.join("pid-1/c.wat"), pid("30", "2.5")).unwrap();
    let shard = |from: &Path, k: u32| {
        let dir = tmp.path().join(format!("shards/{k}"));
        run_ok(&os(&[&"batch", &from, &"--out", &dir, &"--no-noise", &"--no-traces", &"--shard", &format!("{k}/2")]));
        dir
    };
    let dirs = [shard(&entries, 0), shard(&copy, 1)];
    let (code, line) = merge_line(&dirs, &tmp.path().join("out"), &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    for part in ["shards judged from different entries folders", "read entry pid-1 as manifest", "judge every shard from one entries folder"] {
        assert!(line.contains(part), "{part:?} not in: {line}");
    }
    assert!(!tmp.path().join("out").exists());
    // The same two shards from one folder merge.
    let dirs = [dirs[0].clone(), shard(&entries, 1)];
    let (code, line) = merge_line(&dirs, &tmp.path().join("out"), &[&"--entries", &entries]);
    assert_eq!(code, Some(0), "{line}");
}

#[test]
fn swapped_traces_swapped_or_forged_results_and_entries_claimed_by_the_wrong_shard_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 6);
    let dirs = two_shards(&entries, &tmp.path().join("shards"), &[]);
    let case = |name: &str| -> Vec<PathBuf> {
        (0..2)
            .map(|k| {
                let to = tmp.path().join("cases").join(name).join(k.to_string());
                copy_tree(&dirs[k], &to);
                to
            })
            .collect()
    };
    // Two judged entries of one shard.
    let (k, pair) = (0..2)
        .find_map(|k| {
            let doc = shard_doc(&dirs[k]);
            let judged: Vec<String> =
                doc.entries.iter().filter(|e| e.traces_sha256.is_some()).map(|e| e.id.clone()).collect();
            (judged.len() >= 2).then(|| (k, [judged[0].clone(), judged[1].clone()]))
        })
        .expect("a shard with two judged entries");
    let swap = |dir: &Path, sub: &str| {
        let (a, b) = (dir.join(format!("{sub}/{}.json", pair[0])), dir.join(format!("{sub}/{}.json", pair[1])));
        let tmp_name = dir.join("swap");
        std::fs::rename(&a, &tmp_name).unwrap();
        std::fs::rename(&b, &a).unwrap();
        std::fs::rename(&tmp_name, &b).unwrap();
    };
    let out = tmp.path().join("out");

    // Swapped traces: the hashes say so; brought up to date, the traces' own inputs say so.
    let both = case("traces");
    swap(&both[k], "traces");
    let (code, line) = merge_line(&both, &out, &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains(&format!("traces/{}.json: changed since shard {k}/2 finished", pair[0])), "{line}");
    rehash(&both[k]);
    let (code, line) = merge_line(&both, &out, &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("they are another entry's traces"), "{line}");

    // Swapped results, hashes brought up to date: each records another entry's inputs.
    let both = case("results");
    swap(&both[k], "results");
    rehash(&both[k]);
    let (code, line) = merge_line(&both, &out, &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("it is not this entry's result"), "{line}");

    // An entry moved to the shard the assignment does not give it.
    let both = case("claimed");
    let other = 1 - k;
    let moved = pair[0].clone();
    for sub in ["results", "traces"] {
        std::fs::rename(both[k].join(format!("{sub}/{moved}.json")), both[other].join(format!("{sub}/{moved}.json"))).unwrap();
    }
    let mut record = Value::Null;
    edit_doc(&both[k], |d| {
        let list = d["entries"].as_array_mut().unwrap();
        let at = list.iter().position(|e| e["id"] == moved.as_str()).unwrap();
        record = list.remove(at);
    });
    edit_doc(&both[other], |d| d["entries"].as_array_mut().unwrap().push(record));
    let (code, line) = merge_line(&both, &out, &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains(&format!("(shard {other}/2) claims entry {moved}, which is shard {k}/2's")), "{line}");
    assert!(!out.exists());
}

#[test]
fn with_a_shard_key_a_forged_result_with_updated_hashes_is_refused_and_the_signed_shards_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 3);
    let key = tmp.path().join("shard.key");
    std::fs::write(&key, "9c4e1f7a2b3d5e6f8091a2b3c4d5e6f7\n").unwrap();
    let dirs = two_shards(&entries, &tmp.path().join("shards"), &[&"--no-traces", &"--shard-key", &key]);
    let out = tmp.path().join("out");
    assert!(shard_doc(&dirs[0]).hmac_sha256.is_some_and(|t| t.len() == 64));

    // Without the key the merge does not take a signed shard.
    let (code, line) = merge_line(&dirs, &out, &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("shard.json is signed: give the merge the shard key"), "{line}");

    // A better K_total written into a result and its hash updated: the signature no longer holds.
    let forged: Vec<PathBuf> = (0..2)
        .map(|k| {
            let to = tmp.path().join(format!("forged/{k}"));
            copy_tree(&dirs[k], &to);
            to
        })
        .collect();
    let (victim, id) = forged
        .iter()
        .find_map(|d| shard_doc(d).entries.iter().find(|e| e.id.starts_with("pid-")).map(|e| (d.clone(), e.id.clone())))
        .unwrap();
    let result = victim.join(format!("results/{id}.json"));
    let text = std::fs::read_to_string(&result).unwrap();
    let better = text.replacen("\"k_total\": 1", "\"k_total\": 0", 1);
    assert_ne!(better, text, "a K_total to improve");
    std::fs::write(&result, better).unwrap();
    rehash(&victim);
    let (code, line) = merge_line(&forged, &out, &[&"--shard-key", &key]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("shard.json's signature is not the shard key's"), "{line}");

    // A key that is not the shards', and unsigned shards when a key is given.
    let other = tmp.path().join("other.key");
    std::fs::write(&other, "0f1e2d3c4b5a69788796a5b4c3d2e1f0").unwrap();
    let (code, line) = merge_line(&dirs, &out, &[&"--shard-key", &other]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("signature is not the shard key's"), "{line}");
    let unsigned = two_shards(&entries, &tmp.path().join("unsigned"), &[&"--no-traces"]);
    let (code, line) = merge_line(&unsigned, &out, &[&"--shard-key", &key]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("shard.json is not signed"), "{line}");

    // A weak key is refused with one line, before anything is judged or merged.
    let weak = tmp.path().join("weak.key");
    std::fs::write(&weak, "a".repeat(32)).unwrap();
    let (code, line) = merge_line(&dirs, &out, &[&"--shard-key", &weak]);
    assert_eq!(code, Some(2), "{line}");
    assert!(line.contains("weak.key: its entropy is estimated at 0 bits"), "{line}");

    assert!(!out.exists());
    let (code, line) = merge_line(&dirs, &out, &[&"--shard-key", &key]);
    assert_eq!(code, Some(0), "{line}");
}

#[test]
fn the_merge_keeps_out_of_the_entries_folder_refuses_foreign_results_and_entries_no_shard_judged() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 3);
    let dirs = two_shards(&entries, &tmp.path().join("shards"), &[&"--no-traces"]);
    let listing = files_under(&entries);

    // OUT the entries folder, inside it, or (with --entries) around it.
    for (out, with_entries) in [(entries.clone(), false), (entries.join("merged"), false), (entries.clone(), true), (tmp.path().to_path_buf(), true)] {
        let extra: Vec<&dyn AsRef<OsStr>> = if with_entries { vec![&"--entries" as &dyn AsRef<OsStr>, &entries] } else { vec![] };
        let (code, line) = merge_line(&dirs, &out, &extra);
        assert_eq!(code, Some(MERGE_REFUSED), "{out:?}: {line}");
        assert!(line.contains("entries folder"), "{line}");
    }
    assert_eq!(files_under(&entries), listing, "nothing written into the entries folder");

    // A result of an entry that is not in the batch, left in OUT by an earlier batch.
    let out = tmp.path().join("out");
    std::fs::create_dir_all(out.join("results")).unwrap();
    let first = shard_doc(&dirs[0]).entries.first().or(shard_doc(&dirs[1]).entries.first()).unwrap().id.clone();
    let src = dirs.iter().map(|d| d.join(format!("results/{first}.json"))).find(|p| p.exists()).unwrap();
    std::fs::copy(src, out.join("results/withdrawn.json")).unwrap();
    let (code, line) = merge_line(&dirs, &out, &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("results/withdrawn.json: is not a file of an entry of this batch"), "{line}");
    assert!(!out.join("leaderboard.json").exists());
    std::fs::remove_file(out.join("results/withdrawn.json")).unwrap();

    // An entry added after every shard ran: with --entries, refused by name.
    entry(&entries, "pid-late", r#"{"name": "late", "r1": "c.wat"}"#, &[("c.wat", pid("11", "1.1").as_str())]);
    let (code, line) = merge_line(&dirs, &out, &[&"--entries", &entries]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("1 entry was judged by no shard (added after the shards ran): pid-late"), "{line}");
    std::fs::remove_dir_all(entries.join("pid-late")).unwrap();
    // An entry changed after the shards read it.
    std::fs::write(entries.join("pid-0/c.wat"), pid("13", "1.3")).unwrap();
    let (code, line) = merge_line(&dirs, &out, &[&"--entries", &entries]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains("entry pid-0 changed since the shards read it"), "{line}");
    assert!(!out.join("leaderboard.json").exists());
    // As the shards read it, the folder and its merge agree.
    std::fs::write(entries.join("pid-0/c.wat"), pid("10", "1")).unwrap();
    let (code, line) = merge_line(&dirs, &out, &[&"--entries", &entries]);
    assert_eq!(code, Some(0), "{line}");
}

/// A shard whose entry met an internal error of the judge (no verdict: its result records no
/// input hashes, though the shard read them) exits 6; merged by hand anyway, it would publish
/// "not judged" for an entry nobody judged, so the merge refuses it.
#[test]
fn a_shard_with_an_internal_error_is_refused_by_the_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = entries(tmp.path(), 4);
    let dirs = two_shards(&entries, &tmp.path().join("shards"), &[&"--no-traces"]);
    // A PID, judged (the folders' refused manifest has no hashes to lose).
    let id = shard_doc(&dirs[0]).entries.iter().find(|e| e.id.starts_with("pid-")).unwrap().id.clone();
    let result = dirs[0].join(format!("results/{id}.json"));
    let mut doc: Value = serde_json::from_slice(&std::fs::read(&result).unwrap()).unwrap();
    // What an internal error writes: the entry's inputs unknown.
    fn forget_hashes(v: &mut Value) {
        if let Some(object) = v.as_object_mut() {
            for (key, value) in object.iter_mut() {
                if key.ends_with("sha256") {
                    *value = Value::Null;
                } else {
                    forget_hashes(value);
                }
            }
        }
    }
    forget_hashes(&mut doc["entry"]);
    std::fs::write(&result, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    rehash(&dirs[0]);
    let (code, line) = merge_line(&dirs, &tmp.path().join("out"), &[]);
    assert_eq!(code, Some(MERGE_REFUSED), "{line}");
    assert!(line.contains(&format!("no verdict on entry {id}: an internal error of the judge")), "{line}");
    assert!(!tmp.path().join("out").exists());
}
