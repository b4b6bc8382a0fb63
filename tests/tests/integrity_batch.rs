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
    let flags = index.matches("data-audit=\"flagged\"").count();
    assert_eq!(flags, 8, "the site flags the two rule-breakers' four copies each");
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
