//! Copies in a real batch (docs/organisers.md, "Ranking, ties and copies"): the sample filtered
//! PID sent in twice, the copy a day later under an id that sorts first and a name that sorts
//! first, ranks right after the original and is its `duplicate_of`; the hand-written WAT PID
//! and the SDK's sample PID, other bytes but the same torque in every run, are marked
//! `identical_results_to` the earlier one; `--drop-duplicates` takes the copy out of the
//! ranking; a bad `submitted_at` is refused with one line. Noise-free, for speed: the marks
//! do not depend on the noise.

use std::path::Path;

use armbench::batch::{BatchOptions, run_batch};
use armbench::evaluation::Verdict;
use armbench::output::{LeaderboardDoc, LeaderboardRow, ResultDoc};
use armbench_e2e::sample_module;

fn entry(entries: &Path, id: &str, name: &str, module: &str, submitted_at: Option<&str>) {
    let dir = entries.join(id);
    std::fs::create_dir_all(&dir).unwrap();
    let source = sample_module(module);
    let file = source.file_name().unwrap().to_str().unwrap();
    std::fs::copy(&source, dir.join(file)).unwrap();
    let mut manifest = serde_json::json!({ "name": name, "r1": file });
    if let Some(at) = submitted_at {
        manifest["submitted_at"] = at.into();
    }
    std::fs::write(dir.join("entry.json"), manifest.to_string()).unwrap();
}

fn board(out: &Path) -> LeaderboardDoc {
    serde_json::from_slice(&std::fs::read(out.join("leaderboard.json")).unwrap()).unwrap()
}

fn row<'a>(board: &'a LeaderboardDoc, id: &str) -> &'a LeaderboardRow {
    board.entries.iter().find(|r| r.id == id).unwrap_or_else(|| panic!("no row {id}"))
}

#[test]
fn a_later_copy_ranks_after_its_original_and_identical_runs_are_marked() {
    let root = std::env::temp_dir().join(format!("armbench-copies-batch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let entries = root.join("entries");
    entry(&entries, "original", "Original Authors", "sample_filtered_pid.wasm", Some("2026-03-01T09:00:00Z"));
    entry(&entries, "aa-copy", "A stolen copy", "sample_filtered_pid.wasm", Some("2026-03-02T09:00:00Z"));
    entry(&entries, "wat-pid", "WAT example PID", "pid.wat", Some("2026-02-01T00:00:00Z"));
    entry(&entries, "sdk-pid", "SDK sample PID", "sample_pid.wasm", Some("2026-02-01T00:00:00.5Z"));
    entry(&entries, "bad-time", "Bad time", "pid.wat", Some("2026-02-30T00:00:00Z"));
    let out = root.join("out");
    let options = BatchOptions { noise: false, keep_traces: false, ..BatchOptions::new(&entries, &out) };
    let summary = run_batch(&options, &|_| {}).unwrap();
    assert_eq!(summary.count(Verdict::Valid), 4, "{summary}");

    let b = board(&out);
    let ids: Vec<&str> = b.entries.iter().map(|r| r.id.as_str()).collect();
    let at = |id: &str| ids.iter().position(|i| *i == id).unwrap();
    assert_eq!(at("aa-copy"), at("original") + 1, "{ids:?}");
    assert_eq!(row(&b, "aa-copy").rank, row(&b, "original").rank.map(|r| r + 1));
    assert_eq!(row(&b, "aa-copy").duplicate_of.as_deref(), Some("original"));
    assert_eq!(row(&b, "original").duplicate_of, None);
    assert_eq!(row(&b, "aa-copy").submitted_at.as_ref().map(|t| t.as_str()), Some("2026-03-02T09:00:00Z"));
    // Other bytes, the same torque in every run, bit for bit.
    assert_ne!(row(&b, "sdk-pid").r1_sha256, row(&b, "wat-pid").r1_sha256);
    assert_eq!(row(&b, "sdk-pid").identical_results_to.as_deref(), Some("wat-pid"));
    assert_eq!(row(&b, "sdk-pid").duplicate_of, None);
    assert_eq!(row(&b, "wat-pid").identical_results_to, None);
    assert_eq!(at("sdk-pid"), at("wat-pid") + 1, "{ids:?}");
    // The filtered PID's runs are its own.
    assert_eq!(row(&b, "original").identical_results_to, None);
    let result = |id: &str| -> ResultDoc {
        serde_json::from_slice(&std::fs::read(out.join(format!("results/{id}.json"))).unwrap()).unwrap()
    };
    let fingerprint = |id: &str| result(id).torque_fingerprint_sha256.unwrap();
    assert_eq!(fingerprint("wat-pid"), fingerprint("sdk-pid"));
    assert_ne!(fingerprint("wat-pid"), fingerprint("original"));
    assert_eq!(fingerprint("wat-pid").len(), 64);

    // A bad time: not judged, with one line naming the field and the reason.
    let bad = row(&b, "bad-time");
    assert_eq!(bad.verdict, Verdict::NotJudged);
    assert_eq!(
        bad.reasons,
        ["not judged: bad-time/entry.json: \"submitted_at\" \"2026-02-30T00:00:00Z\" is not an RFC 3339 time in UTC: day 30 is not in February 2026"]
    );

    // The organisers' option, on the stored results (nothing judged again).
    let dropped = BatchOptions { drop_duplicates: true, ..options.clone() };
    let again = run_batch(&dropped, &|_| {}).unwrap();
    assert_eq!(again.judged(), 1, "only the refused manifest is looked at again: {again}");
    let d = board(&out);
    assert!(d.duplicates_dropped);
    let copy = row(&d, "aa-copy");
    assert_eq!((copy.rank, copy.valid), (None, true));
    assert!(copy.reasons[0].starts_with("duplicate of original"), "{:?}", copy.reasons);
    let ranked: Vec<&str> = d.entries.iter().filter(|r| r.rank.is_some()).map(|r| r.id.as_str()).collect();
    assert_eq!(ranked.len(), 3, "{ranked:?}");
    assert!(!ranked.contains(&"aa-copy"));
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_stored_result_without_a_fingerprint_is_judged_again() {
    let root = std::env::temp_dir().join(format!("armbench-copies-reuse-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let entries = root.join("entries");
    entry(&entries, "wat-pid", "WAT example PID", "pid.wat", None);
    let out = root.join("out");
    let options = BatchOptions { noise: false, keep_traces: false, ..BatchOptions::new(&entries, &out) };
    assert_eq!(run_batch(&options, &|_| {}).unwrap().judged(), 1);
    assert_eq!(run_batch(&options, &|_| {}).unwrap().reused(), 1);
    // As an older judge wrote it: no fingerprint.
    let path = out.join("results/wat-pid.json");
    let mut stored: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    stored.as_object_mut().unwrap().remove("torque_fingerprint_sha256");
    std::fs::write(&path, serde_json::to_vec_pretty(&stored).unwrap()).unwrap();
    let again = run_batch(&options, &|_| {}).unwrap();
    assert_eq!((again.judged(), again.reused()), (1, 0), "{again}");
    let result: ResultDoc = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    assert!(result.torque_fingerprint_sha256.is_some());
    std::fs::remove_dir_all(&root).unwrap();
}
