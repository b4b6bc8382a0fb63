//! Judges the example PID natively (measurement noise on) and prints its result document:
//! `cargo run -p armbench-results --example result_json`. With `--all`, it also prints its
//! traces, a not-judged result and the leaderboard of the two, one document per line.

use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
use armbench_results::{EntryDoc, LeaderboardDoc, ModuleDoc, ResultDoc, TracesDoc};

fn main() {
    let all = std::env::args().any(|a| a == "--all");
    let judge = Judge::new(JudgeOptions { keep_traces: all, ..Default::default() });
    let evaluation = judge.evaluate(Entry::single(&armbench_sdk::ExamplePid::new));
    let pid = ModuleDoc { source: "builtin:pid".into(), sha256: None };
    let entry = |name: &str| EntryDoc {
        name: name.into(),
        team: None,
        source_url: None,
        r1: pid.clone(),
        r2: pid.clone(),
        same_controller: true,
        manifest_sha256: None,
        submitted_at: None,
    };
    let result = ResultDoc::new(entry("Example PID"), &evaluation);
    println!("{}", serde_json::to_string_pretty(&result).unwrap());
    if all {
        let broken = ResultDoc::not_judged(entry("broken"), result.options, result.scenario.clone(), "not a module".into());
        println!("{}", serde_json::to_string(&TracesDoc::new(&evaluation, result.inputs())).unwrap());
        println!("{}", serde_json::to_string(&broken).unwrap());
        let board =
            LeaderboardDoc::rank(&[("pid".into(), result, true), ("broken".into(), broken, false)]);
        println!("{}", serde_json::to_string(&board).unwrap());
    }
}
