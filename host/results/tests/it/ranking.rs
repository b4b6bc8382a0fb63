//! The leaderboard's order and its marks (docs/organisers.md, "Ranking, ties and copies"):
//! exact ties go by submission time, then id, never by name; an entry whose modules are
//! byte for byte an earlier one's is `duplicate_of` it, one whose runs gave the same torque is
//! `identical_results_to` it; `drop_duplicates` takes duplicates out of the ranking. And a
//! failed entry's reasons start with their cause.

use armbench_core::evaluation::{Entry, Judge, JudgeOptions, RequirementKind};
use armbench_results::{EntryDoc, LeaderboardDoc, ModuleDoc, RankOptions, ResultDoc};

/// The example PID's result, noise-free: one evaluation for every entry of these tests.
fn pid_result() -> &'static ResultDoc {
    static DOC: std::sync::OnceLock<ResultDoc> = std::sync::OnceLock::new();
    DOC.get_or_init(|| {
        let judge = Judge::new(JudgeOptions { noise: false, ..Default::default() });
        let evaluation = judge.evaluate(Entry::single(&armbench_sdk::ExamplePid::new));
        let module = ModuleDoc { source: "builtin:pid".into(), sha256: None };
        let entry = EntryDoc {
            name: "Example PID".into(),
            team: None,
            source_url: None,
            r1: module.clone(),
            r2: module,
            same_controller: true,
            manifest_sha256: None,
            submitted_at: None,
        };
        ResultDoc::new(entry, &evaluation)
    })
}

/// An entry with these modules (one digit each stands for a SHA-256), this fingerprint and
/// K_total, named `name`, submitted at `at`.
fn entry(name: &str, at: Option<&str>, modules: (char, char), fingerprint: char, k_total: f64) -> ResultDoc {
    let mut r = pid_result().clone();
    r.entry.name = name.into();
    r.entry.submitted_at = at.map(|t| t.parse().unwrap());
    r.entry.r1.sha256 = Some(modules.0.to_string().repeat(64));
    r.entry.r2.sha256 = Some(modules.1.to_string().repeat(64));
    r.torque_fingerprint_sha256 = Some(fingerprint.to_string().repeat(64));
    r.k_total = Some(k_total);
    r
}

fn order(board: &LeaderboardDoc) -> Vec<(&str, Option<usize>)> {
    board.entries.iter().map(|r| (r.id.as_str(), r.rank)).collect()
}

fn row<'a>(board: &'a LeaderboardDoc, id: &str) -> &'a armbench_results::LeaderboardRow {
    board.entries.iter().find(|r| r.id == id).unwrap()
}

#[test]
fn a_copy_submitted_later_ranks_after_its_original_whatever_the_ids_and_names_sort_to() {
    for copy_id in ["aa-copy", "zz-copy"] {
        let results = [
            (copy_id.to_string(), entry("A stolen copy", Some("2026-03-02T09:00:00Z"), ('1', '1'), 'f', 150.0), true),
            ("original".to_string(), entry("Original Authors", Some("2026-03-01T09:00:00Z"), ('1', '1'), 'f', 150.0), true),
            ("other".to_string(), entry("Other", None, ('2', '2'), 'e', 160.0), true),
        ];
        let board = LeaderboardDoc::rank(&results);
        assert_eq!(order(&board), [("original", Some(1)), (copy_id, Some(2)), ("other", Some(3))]);
        let copy = row(&board, copy_id);
        assert_eq!(copy.duplicate_of.as_deref(), Some("original"));
        assert_eq!(copy.identical_results_to.as_deref(), Some("original"));
        assert_eq!(copy.submitted_at.as_ref().map(|t| t.as_str()), Some("2026-03-02T09:00:00Z"));
        let original = row(&board, "original");
        assert_eq!((original.duplicate_of.as_ref(), original.identical_results_to.as_ref()), (None, None));
        assert!(!board.duplicates_dropped);

        // The organisers' option: the duplicate is listed after the ranked entries, unranked.
        let dropped = LeaderboardDoc::rank_with(&results, RankOptions { drop_duplicates: true });
        assert_eq!(order(&dropped), [("original", Some(1)), ("other", Some(2)), (copy_id, None)]);
        let copy = row(&dropped, copy_id);
        assert!(copy.valid && copy.reasons.len() == 1, "{:?}", copy.reasons);
        assert!(copy.reasons[0].starts_with("duplicate of original: "), "{}", copy.reasons[0]);
        assert!(dropped.duplicates_dropped);
    }
}

#[test]
fn exact_ties_go_by_submission_time_those_without_one_after_then_by_id() {
    let tied = |id: &str, at: Option<&str>, module: char| (id.to_string(), entry(id, at, (module, module), module, 150.0), true);
    let results = [
        tied("a-none", None, '1'),
        tied("b-late", Some("2026-03-01T12:00:00.5Z"), '2'),
        tied("c-early", Some("2026-03-01T12:00:00Z"), '3'),
        tied("d-none", None, '4'),
        tied("e-early", Some("2026-03-01T12:00:00.000Z"), '5'),
    ];
    let board = LeaderboardDoc::rank(&results);
    let ids: Vec<&str> = board.entries.iter().map(|r| r.id.as_str()).collect();
    // c and e name the same instant: then the id decides.
    assert_eq!(ids, ["c-early", "e-early", "b-late", "a-none", "d-none"]);
    assert!(board.entries.iter().all(|r| r.duplicate_of.is_none() && r.identical_results_to.is_none()));
    // A lower K_total still ranks first, however late.
    let mut better = entry("late but better", Some("2027-01-01T00:00:00Z"), ('9', '9'), '9', 149.0);
    better.entry.name = "zzz".into();
    let mut with_better = results.to_vec();
    with_better.push(("z-better".into(), better, true));
    assert_eq!(LeaderboardDoc::rank(&with_better).entries[0].id, "z-better");
}

#[test]
fn identical_results_are_marked_apart_from_duplicates_and_never_dropped() {
    let results = [
        ("wat-pid".to_string(), entry("WAT PID", Some("2026-03-01T00:00:00Z"), ('1', '1'), 'f', 150.0), true),
        ("sdk-pid".to_string(), entry("SDK PID", Some("2026-03-02T00:00:00Z"), ('2', '2'), 'f', 150.0), true),
        // R1 the same as wat-pid's, R2 not: not a duplicate.
        ("half".to_string(), entry("Half", Some("2026-03-03T00:00:00Z"), ('1', '3'), 'd', 151.0), true),
    ];
    for options in [RankOptions::default(), RankOptions { drop_duplicates: true }] {
        let board = LeaderboardDoc::rank_with(&results, options);
        assert_eq!(order(&board), [("wat-pid", Some(1)), ("sdk-pid", Some(2)), ("half", Some(3))]);
        let sdk = row(&board, "sdk-pid");
        assert_eq!((sdk.duplicate_of.as_deref(), sdk.identical_results_to.as_deref()), (None, Some("wat-pid")));
        let half = row(&board, "half");
        assert_eq!((half.duplicate_of.as_deref(), half.identical_results_to.as_deref()), (None, None));
    }
    // An entry without hashes or fingerprint (not judged) matches nothing.
    let mut blank = entry("blank", None, ('1', '1'), 'f', 150.0);
    blank.entry.r1.sha256 = None;
    blank.torque_fingerprint_sha256 = None;
    let mut with_blank = results.to_vec();
    with_blank.push(("0-blank".into(), blank, false));
    let board = LeaderboardDoc::rank(&with_blank);
    let blank = row(&board, "0-blank");
    assert_eq!((blank.duplicate_of.as_ref(), blank.identical_results_to.as_ref()), (None, None));
    assert_eq!(row(&board, "sdk-pid").identical_results_to.as_deref(), Some("wat-pid"));
}

/// A controller that pushes one way for ever: the arm runs away on every model.
struct Push;

impl armbench_sdk::Controller for Push {
    fn step(&mut self, _y: f64) -> f64 {
        1.0
    }
}

#[test]
fn a_diverged_controller_s_reasons_start_with_the_divergence_then_what_follows_from_it() {
    let judge = Judge::new(JudgeOptions { noise: false, ..Default::default() });
    let evaluation = judge.evaluate(Entry::single(&|| Push));
    let doc = ResultDoc::new(pid_result().entry.clone(), &evaluation);
    let reasons = doc.reasons();
    assert!(reasons[0].starts_with("R1=R2 unstable on M_nom (M_nom): diverged"), "{reasons:#?}");
    // Then the requirements it leaves without a figure, on the same scope.
    assert!(reasons[1].starts_with("R1=R2 ts1 on M_nom (M_nom): none"), "{reasons:#?}");
    // Every unstable scope leads its own rows.
    let failed = doc.failed_requirements_by_cause();
    assert_eq!(failed.len(), reasons.len());
    for (i, r) in failed.iter().enumerate() {
        if r.name == RequirementKind::Stable && i > 0 {
            assert_ne!((failed[i - 1].controller, failed[i - 1].scope), (r.controller, r.scope), "{i}");
        }
    }
    // The core orders its own rows alike.
    let core: Vec<_> = evaluation.failed_requirements_by_cause().iter().map(|r| (r.kind, r.scope)).collect();
    let docs: Vec<_> = failed.iter().map(|r| (r.name, r.scope)).collect();
    assert_eq!(core, docs);
    // A row that stands on its own (no instability in its scope) comes after the causes.
    let mut slow = pid_result().clone();
    let ts1 = slow.requirements.iter_mut().find(|r| r.name.key() == "ts1").unwrap();
    ts1.passed = false;
    let stable_m2 = slow.requirements.iter().rposition(|r| r.name == RequirementKind::Stable && r.scope.label() == "M2").unwrap();
    slow.requirements[stable_m2].passed = false;
    slow.requirements[stable_m2].detail = Some("limit cycle".into());
    let reasons = slow.reasons();
    assert!(reasons[0].contains("unstable on M2") && reasons[1].contains("ts1 on M_nom"), "{reasons:#?}");
}
