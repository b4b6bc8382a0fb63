//! A 20-entry batch judged officially (docs/integrity.md): on a secret scenario, with the
//! audit and a noise spread over the same seeds for every entry. The leaderboard marks which
//! neighbours are tied and which entries are flagged, and the site shows both.
//!
//! The entries are five WebAssembly modules (two samples, an honest start-up ramp, two
//! rule-breakers), each sent in four times under four names: the copies of one module get the
//! same figures on every seed, the clearest tie there is. (The fixtures that spend 700–1100
//! fuel units a step, the LQG and the noise canceller, are judged natively in
//! `integrity.rs`: here they would make the batch ten times slower and show nothing new.)

use std::path::{Path, PathBuf};

use armbench::batch::{BatchOptions, run_batch};
use armbench::output::LeaderboardDoc;
use armbench::secret::{Scenario, Secret};
use armbench_e2e::{fixture_module, sample_module};

const SEEDS: usize = 3;
/// The fixtures sent in: an honest time-varying controller and two rule-breakers.
const FIXTURES: [&str; 3] = ["startup_ramp", "quiet_in_t_noise", "schedule_feedforward"];
const SECRET: &str = "batch-integrity-secret-0f1e2d3c4b5a";

fn entries_dir(root: &Path) -> PathBuf {
    let entries = root.join("entries");
    let mut modules: Vec<(String, PathBuf)> = ["sample_pid.wasm", "sample_filtered_pid.wasm"]
        .into_iter()
        .map(|f| (f.split('.').next().unwrap().to_string(), sample_module(f)))
        .collect();
    modules.extend(FIXTURES.iter().map(|&m| (m.to_string(), fixture_module(m))));
    for (name, module) in &modules {
        for copy in ["a", "b", "c", "d"] {
            let dir = entries.join(format!("{name}-{copy}"));
            std::fs::create_dir_all(&dir).unwrap();
            let file = module.file_name().unwrap().to_str().unwrap();
            std::fs::copy(module, dir.join(file)).unwrap();
            let manifest = serde_json::json!({ "name": format!("{name} ({copy})"), "team": format!("team-{copy}"), "r1": file });
            std::fs::write(dir.join("entry.json"), manifest.to_string()).unwrap();
        }
    }
    entries
}

#[test]
fn a_secret_batch_with_seeds_and_the_audit_marks_ties_and_flags_on_the_leaderboard_and_the_site() {
    let root = std::env::temp_dir().join(format!("armbench-integrity-batch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let entries = entries_dir(&root);
    let out = root.join("out");
    let secret = Secret::new(SECRET).unwrap();
    let options = BatchOptions {
        secret: Some(Scenario::secret(&secret)),
        audit: true,
        seeds: SEEDS,
        keep_traces: false,
        ..BatchOptions::new(&entries, &out)
    };
    let summary = run_batch(&options, &|_| {}).unwrap();
    assert_eq!(summary.judged(), 20, "{summary}");

    let board: LeaderboardDoc =
        serde_json::from_slice(&std::fs::read(out.join("leaderboard.json")).unwrap()).unwrap();
    assert_eq!(board.scenario.kind, "secret");
    assert_eq!(board.scenario.commitment_sha256.as_deref(), Some(secret.commitment_sha256().as_str()));
    assert_eq!(board.seeds, SEEDS);
    assert_eq!(board.entries.len(), 20);

    // Every rule-breaker's copies are flagged, no honest entry is.
    let cheats = ["schedule_feedforward", "quiet_in_t_noise"];
    for row in &board.entries {
        let cheat = cheats.iter().any(|c| row.id.starts_with(c));
        assert_eq!(row.audit_flagged, Some(cheat), "{}: {:?}", row.id, row.reasons);
        assert!(row.noise_spread.is_some_and(|s| s.n == SEEDS), "{}", row.id);
    }
    // Two copies of one module are neighbours and tied; a tie is only ever claimed between
    // neighbours, and every ranked entry but the last is compared with the next.
    let ranked: Vec<_> = board.entries.iter().filter(|r| r.rank.is_some()).collect();
    // The honest entries are valid; a rule-breaker may miss a requirement on a secret scenario.
    assert!(ranked.len() >= 12, "{} ranked", ranked.len());
    let mut copies_tied = 0;
    for pair in ranked.windows(2) {
        let tie = pair[0].tie_with_next.as_ref().unwrap_or_else(|| panic!("{} has no comparison", pair[0].id));
        assert_eq!(tie.next_id, pair[1].id);
        let module = |id: &str| id.rsplit_once('-').unwrap().0.to_string();
        let same_module = module(&pair[0].id) == module(&pair[1].id);
        if same_module {
            assert!(tie.tied, "{} and {}", pair[0].id, pair[1].id);
            assert_eq!(tie.difference.mean, 0.0);
            // The later copy (by id: no submission times) is marked as one of the first.
            let first = format!("{}-a", module(&pair[0].id));
            assert_eq!(pair[1].duplicate_of.as_deref(), Some(first.as_str()), "{}", pair[1].id);
            assert_eq!(pair[1].identical_results_to.as_deref(), Some(first.as_str()), "{}", pair[1].id);
            copies_tied += 1;
        }
    }
    assert!(copies_tied >= 3 * 3, "{copies_tied} pairs of copies tied");
    assert!(ranked.last().unwrap().tie_with_next.is_none());
    // Some neighbours are not tied: their gap is larger than the noise can reverse.
    assert!(ranked.windows(2).any(|p| !p[0].tie_with_next.as_ref().unwrap().tied));

    // The site shows them.
    armbench_leaderboard::render_site(&out).unwrap();
    let index = std::fs::read_to_string(out.join("site").join("index.html")).unwrap();
    assert!(index.contains(&secret.commitment_sha256()), "the site names the commitment");
    // Row marks, not the legend (which names both on every page with seeds and an audit).
    // The ranking shows the flag on a valid entry only: a rule-breaker that misses a
    // requirement on the secret scenario is not ranked, and its page reports the audit.
    let flags = index.matches("data-audit=\"flagged\"").count();
    let shown = board.entries.iter().filter(|r| r.valid && r.audit_flagged == Some(true)).count();
    assert!(shown > 0, "some flagged copy is valid");
    assert_eq!(flags, shown, "the site flags the valid copies of the two rule-breakers");
    // Copies of one module are equal on every seed: the site says so, never "tied" (which
    // would call their order luck); every other tie of the leaderboard it marks as tied.
    let row = |id: &str| board.entries.iter().find(|r| r.id == id).unwrap();
    let (copies, tied_rows): (Vec<&armbench::output::LeaderboardRow>, Vec<_>) = board
        .entries
        .iter()
        .filter(|r| r.tie_with_next.as_ref().is_some_and(|t| t.tied))
        .partition(|r| {
            let next = row(&r.tie_with_next.as_ref().unwrap().next_id);
            r.duplicate_of.as_ref().unwrap_or(&r.id) == next.duplicate_of.as_ref().unwrap_or(&next.id)
        });
    assert_eq!(index.matches("⇅ tied with").count(), tied_rows.len(), "the site marks every other tie");
    assert_eq!(index.matches("= same results as").count(), copies.len(), "and every pair of copies");
    assert!(copies.len() >= 9);
    assert!(!index.contains(SECRET));
    std::fs::remove_dir_all(&root).unwrap();
}

/// Every file under `dir`, by path relative to it, with its bytes.
fn files(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for item in std::fs::read_dir(&d).unwrap() {
            let path = item.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.insert(path.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&path).unwrap());
            }
        }
    }
    out
}

/// The leaderboard without the rows' `traces_file`, which the reveal sets.
fn without_traces_files(bytes: &[u8]) -> serde_json::Value {
    let mut doc: serde_json::Value = serde_json::from_slice(bytes).unwrap();
    for row in doc["entries"].as_array_mut().unwrap() {
        row.as_object_mut().unwrap().remove("traces_file");
    }
    doc
}

/// The organisers' sequence (docs/organisers.md): a secret batch, which keeps no traces and
/// whose site draws no run; the secret published; the reveal, which refuses a wrong secret
/// without writing anything, and with the right one replays every entry bit for bit and gives
/// a site with every plot on the secret scenario's clock and the statement that the secret was
/// revealed and verified.
#[test]
fn a_secret_batch_is_revealed_with_its_secret_and_the_site_gets_every_plot() {
    use armbench::batch::{RevealError, RevealOptions, run_reveal};
    const REVEAL_SECRET: &str = "reveal-secret-7d1c9e0b2a4f6e83";
    let root = std::env::temp_dir().join(format!("armbench-reveal-batch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let entries = root.join("entries");
    for (id, module) in [("pid", sample_module("sample_pid.wasm")), ("filtered", sample_module("sample_filtered_pid.wasm")), ("wat", sample_module("pid.wat"))] {
        let dir = entries.join(id);
        std::fs::create_dir_all(&dir).unwrap();
        let file = module.file_name().unwrap().to_str().unwrap().to_string();
        std::fs::copy(&module, dir.join(&file)).unwrap();
        let manifest = serde_json::json!({ "name": id, "r1": file });
        std::fs::write(dir.join("entry.json"), manifest.to_string()).unwrap();
    }
    let out = root.join("out");
    let secret = Secret::new(REVEAL_SECRET).unwrap();
    let options = BatchOptions { secret: Some(Scenario::secret(&secret)), ..BatchOptions::new(&entries, &out) };
    let summary = run_batch(&options, &|_| {}).unwrap();
    assert_eq!(summary.judged(), 3, "{summary}");

    // Before the reveal nothing of the timeline is out: no traces, no plot, no pause.
    armbench_leaderboard::render_site(&out).unwrap();
    let before = files(&out);
    assert!(!before.keys().any(|p| p.starts_with("traces") && p.extension().is_some_and(|x| x == "json")));
    for (path, bytes) in &before {
        if path.starts_with("site") && path.extension().is_some_and(|x| x == "html") {
            let page = String::from_utf8_lossy(bytes);
            assert!(!page.contains("<svg class=\"plot\"") && !page.contains("class=\"pause\""), "{}", path.display());
            assert!(!page.contains("Secret revealed"), "{}", path.display());
        }
    }
    assert!(!out.join("site/entries/zoom/pid.html").exists());

    // A wrong secret: refused in one line naming the file and the reason; nothing written.
    let wrong_file = root.join("wrong.key");
    let reveal = |secret: &str, file: &Path| {
        std::fs::write(file, format!("{secret}\n")).unwrap();
        let options = RevealOptions {
            out_dir: out.clone(),
            entries_dir: entries.clone(),
            secret: Secret::new(secret).unwrap(),
            secret_file: file.to_path_buf(),
        };
        run_reveal(&options, &|_| {})
    };
    let err = reveal("another-secret-3b8e1f0a9c2d7e65", &wrong_file).unwrap_err();
    assert!(matches!(err, RevealError::Refused(_)), "{err}");
    let message = err.to_string();
    assert!(!message.contains('\n'), "{message}");
    assert!(message.contains(&wrong_file.display().to_string()), "{message}");
    assert!(message.contains("not the secret this batch was judged on"), "{message}");
    assert!(message.contains(&secret.commitment_sha256()) && message.ends_with("nothing was written"), "{message}");
    assert_eq!(files(&out), before, "a refused reveal writes nothing");

    // A recorded K_total one bit off: the replay does not reproduce it, and the reveal says so
    // and writes nothing.
    let result_path = out.join("results/wat.json");
    let recorded = std::fs::read(&result_path).unwrap();
    let mut doc: serde_json::Value = serde_json::from_slice(&recorded).unwrap();
    let k = doc["k_total"].as_f64().unwrap();
    doc["k_total"] = serde_json::json!(f64::from_bits(k.to_bits() + 1));
    std::fs::write(&result_path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    let tampered = files(&out);
    let err = reveal(REVEAL_SECRET, &root.join("secret.key")).unwrap_err().to_string();
    assert!(err.contains("wat: the replay on the revealed scenario is not the recorded result"), "{err}");
    assert!(err.contains("1 of 3 entries could not be verified"), "{err}");
    std::fs::remove_file(root.join("secret.key")).unwrap();
    assert_eq!(files(&out), tampered, "nothing written");
    std::fs::write(&result_path, &recorded).unwrap();

    // The right secret.
    let done = reveal(REVEAL_SECRET, &root.join("secret.key")).unwrap();
    assert_eq!((done.entries, done.rejudged), (3, 3), "{done}");
    let after = files(&out);
    for (path, bytes) in &before {
        if path.starts_with("results") {
            assert_eq!(after.get(path), Some(bytes), "{}: a result is never rewritten", path.display());
        }
    }
    // The leaderboard is the secret batch's, byte for byte but for the traces it now names.
    let (old, new) = (&before[Path::new("leaderboard.json")], &after[Path::new("leaderboard.json")]);
    assert_ne!(old, new);
    assert_eq!(without_traces_files(old), without_traces_files(new));
    let board: LeaderboardDoc = serde_json::from_slice(new).unwrap();
    let old_board: LeaderboardDoc = serde_json::from_slice(old).unwrap();
    for (row, old_row) in board.entries.iter().zip(&old_board.entries) {
        assert_eq!(row.traces_file.as_deref(), Some(format!("traces/{}.json", row.id).as_str()));
        assert_eq!(row.k_total.map(f64::to_bits), old_row.k_total.map(f64::to_bits), "{}", row.id);
        assert!(out.join("traces").join(format!("{}.json", row.id)).is_file());
    }
    let reveal_doc: armbench::output::RevealDoc =
        serde_json::from_slice(&after[Path::new("reveal.json")]).unwrap();
    assert_eq!(reveal_doc.commitment_sha256, secret.commitment_sha256());
    assert_eq!(reveal_doc.schedule().unwrap(), Scenario::secret(&secret).schedule);
    assert!(reveal_doc.entries.iter().all(|e| e.rejudged));

    // The site: every plot, the zoom pages, the pauses, the statement.
    let site = armbench_leaderboard::render_site(&out).unwrap();
    assert_eq!(site.zoom_pages.len(), 3);
    let statement = "Secret revealed and verified";
    let index = std::fs::read_to_string(out.join("site/index.html")).unwrap();
    assert!(index.contains(statement) && index.contains(&secret.commitment_sha256()));
    let pauses = reveal_doc.pauses.len();
    assert!(pauses >= 8, "{pauses} pauses");
    for id in ["pid", "filtered", "wat"] {
        let page = std::fs::read_to_string(out.join(format!("site/entries/{id}.html"))).unwrap();
        for plot in ["nom-z", "nom-u", "m1-z", "m2-u", "margins-z"] {
            assert!(page.contains(&format!("data-plot=\"{plot}\"")), "{id}: plot {plot}");
        }
        assert!(page.contains(statement), "{id}");
        // Every time plot shades every pause of the scenario.
        let plots = page.matches("<svg class=\"plot\"").count();
        assert_eq!(page.matches("class=\"pause\"").count(), plots * pauses, "{id}");
        let zoom = std::fs::read_to_string(out.join(format!("site/entries/zoom/{id}.html"))).unwrap();
        assert!(zoom.contains("\"pauses\":[["), "{id}: the zoom page marks the pauses");
    }
    for (_, bytes) in files(&out.join("site")) {
        assert!(!String::from_utf8_lossy(&bytes).contains(REVEAL_SECRET), "the secret itself is never written");
    }
    std::fs::remove_dir_all(&root).unwrap();
}
