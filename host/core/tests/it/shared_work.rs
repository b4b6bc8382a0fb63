//! Work the judge shares instead of repeating gives the figures it would have given by doing it
//! again, bit for bit: runs of several noise seeds stepped together, the audit's standard costs
//! taken from the evaluation, reused trace buffers.

use armbench_core::audit::audit;
use armbench_core::evaluation::{Costs, Entry, Evaluation, Integrator, Judge, JudgeOptions, RunResult};
use armbench_core::noise::BENCHMARK_SEED;
use armbench_core::schedule::Schedule;
use armbench_core::secret::{Scenario, ScenarioKey, ScenarioKind};
use armbench_sdk::ExamplePid;

/// Every figure as its exact bits (Debug prints the shortest text that reads back to them).
fn bits(costs: &Costs) -> String {
    format!("{costs:?}")
}

fn judge_on(options: JudgeOptions, schedule: Schedule, noise_seed: u64) -> Judge {
    let key = ScenarioKey::public();
    Judge::on(options, Scenario { kind: ScenarioKind::Standard, schedule, noise_seed, key })
}

#[test]
fn costs_over_seeds_are_each_seeds_own_costs() {
    let pid = ExamplePid::new;
    let entry = Entry::single(&pid);
    let key = ScenarioKey::public();
    // Seven seeds: two chunks of three lanes and one alone. On the standard schedule and on one
    // with pauses, with the exact integrator and with RK4 (two seeds: a pair).
    let cases = [
        (Integrator::Exact, Schedule::standard(), 7),
        (Integrator::Exact, key.schedule("test schedule", 0), 2),
        (Integrator::Rk4, Schedule::standard(), 2),
    ];
    for (integrator, schedule, n) in cases {
        let options = JudgeOptions { integrator, ..JudgeOptions::default() };
        let seeds: Vec<u64> = (0..n).map(|i| 1000 + i).collect();
        let together = judge_on(options, schedule.clone(), seeds[0]).costs_over_seeds(entry, &seeds);
        assert_eq!(together.len(), seeds.len());
        for (&seed, shared) in seeds.iter().zip(&together) {
            let alone = judge_on(options, schedule.clone(), seed).costs(entry);
            assert!(alone.k_total.is_some());
            assert_eq!(bits(shared), bits(&alone), "{integrator} seed {seed}");
        }
    }
}

#[test]
fn an_evaluations_costs_are_the_cost_runs_own() {
    let (a, b) = (ExamplePid::new, ExamplePid::new);
    for entry in [Entry::single(&a), Entry::pair(&a, &b)] {
        let judge = Judge::new(JudgeOptions::default());
        let evaluation = judge.evaluate(entry);
        let from_evaluation = evaluation.costs().expect("judged with noise, no controller failed");
        assert_eq!(bits(&from_evaluation), bits(&judge.costs(entry)));
    }
    let noise_off = Judge::new(JudgeOptions { noise: false, ..JudgeOptions::default() });
    assert!(noise_off.evaluate(Entry::single(&a)).costs().is_none(), "the audit's costs have noise");
}

#[test]
fn the_audit_within_an_evaluation_is_the_audit_alone() {
    let pid = ExamplePid::new;
    let entry = Entry::single(&pid);
    let options = JudgeOptions { audit: true, seeds: 3, ..JudgeOptions::default() };
    let evaluation = Judge::new(options).evaluate(entry);
    let alone = audit(options, &ScenarioKey::public(), entry);
    assert_eq!(format!("{:?}", evaluation.audit), format!("{alone:?}"));
    assert!(evaluation.audit.is_some());
    assert_eq!(evaluation.options.noise_seed, BENCHMARK_SEED);
    // The spread's seeds, stepped together, against each seed judged alone.
    let spread = evaluation.noise_spread.expect("three seeds");
    for (&seed, costs) in spread.seeds.iter().zip(&spread.costs) {
        let alone = judge_on(JudgeOptions::default(), Schedule::standard(), seed).costs(entry);
        assert_eq!(bits(costs), bits(&alone), "seed {seed}");
    }
}

#[test]
fn a_judge_judges_the_same_bits_twice_with_reused_buffers() {
    // The second evaluation on each thread runs on the buffers the first gave back.
    let pid = ExamplePid::new;
    let judge = Judge::new(JudgeOptions::default());
    let first = judge.evaluate(Entry::single(&pid));
    let second = judge.evaluate(Entry::single(&pid));
    assert_eq!(format!("{first:?}"), format!("{second:?}"));
}

/// Everything of an evaluation that is not its linear analysis, as exact bits.
fn without_analysis(e: &armbench_core::evaluation::Evaluation) -> String {
    format!(
        "{:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
        e.verdict, e.runs, e.nominal, e.r2_nominal, e.m1, e.m2, e.requirements, e.disqualification, e.fuel_r1, e.fuel_r2
    )
}

#[test]
fn without_margins_the_runs_costs_and_verdict_are_the_same_and_there_is_no_linear_analysis() {
    let (a, b) = (ExamplePid::new, ExamplePid::new);
    for entry in [Entry::single(&a), Entry::pair(&a, &b)] {
        let full = Judge::new(JudgeOptions::default()).evaluate(entry);
        let fast = Judge::new(JudgeOptions { margins: false, fingerprint: false, ..JudgeOptions::default() }).evaluate(entry);
        let unhashed = |e: &Evaluation| Evaluation {
            runs: e.runs.iter().map(|r| RunResult { torque_sha256: None, ..r.clone() }).collect(),
            ..e.clone()
        };
        assert_eq!(without_analysis(&fast), without_analysis(&unhashed(&full)));
        assert!(full.torque_fingerprint().is_some() && fast.torque_fingerprint().is_none());
        assert!(!full.analysis.is_empty(), "the default judges the linear analysis");
        assert!(fast.analysis.is_empty());
        assert!(!fast.options.margins && full.options.margins, "each records how it was judged");
    }
}

#[test]
fn the_example_pid_read_off_its_own_evaluation_is_the_example_judged_beside_an_entry() {
    let judge = Judge::new(JudgeOptions { margins: true, ..JudgeOptions::default() });
    let beside = judge.evaluate_example();
    let own = Judge::example_from_own(&judge.evaluate(Entry::single(&ExamplePid::new)));
    assert_eq!(format!("{own:?}"), format!("{beside:?}"));
    // The comparison reads its costs alone: it is judged without the linear analysis.
    assert!(beside.analysis.is_empty() && !beside.options.margins);
}
