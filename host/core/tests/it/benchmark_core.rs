//! The benchmark core against the published figures: SPEC §7 (with noise), SPEC §8 (without),
//! the RK4 cross-check's convergence, determinism, and the requirements.

use armbench_core::controller::Controller;
use armbench_core::criteria::{Criteria, Criterion, Measure};
use armbench_core::evaluation::{
    ControllerRole, Entry, Evaluation, Integrator, Judge, JudgeOptions, RequirementKind, Scope, Stability, Verdict,
};
use armbench_core::model::{ModelFactors, ModelId, ModelSet};
use armbench_sdk::ExamplePid;
use std::sync::OnceLock;

/// The judge with the default integrator (exact per spring segment).
fn judge(noise: bool) -> Judge {
    Judge::new(JudgeOptions { noise, ..Default::default() })
}

/// The judge with the RK4 cross-check.
fn rk4(noise: bool, substeps: usize) -> Judge {
    Judge::new(JudgeOptions { noise, integrator: Integrator::Rk4, substeps, keep_traces: false, ..Default::default() })
}

/// The PID judged with the default options, once for all tests that read it.
fn pid_with_noise() -> &'static Evaluation {
    static E: OnceLock<Evaluation> = OnceLock::new();
    E.get_or_init(|| judge(true).evaluate(Entry::single(&ExamplePid::new)))
}

fn pid_noise_free() -> &'static Evaluation {
    static E: OnceLock<Evaluation> = OnceLock::new();
    E.get_or_init(|| {
        Judge::new(JudgeOptions { noise: false, keep_traces: true, ..Default::default() })
            .evaluate(Entry::single(&ExamplePid::new))
    })
}

/// SPEC §7's table, in `Criterion::ALL` order, then K.
const PUBLISHED_NOM: [f64; 16] = [
    9.75, 5.52, 3.80, 2.47, 9.09, 6.27, 2.87, 2.09, 1.22, 1.11, 1.20, 1.17, 3.06, 8.80, 1.19, 85.9,
];
const PUBLISHED_M2: [f64; 16] = [
    14.64, 6.91, 4.82, 2.51, 14.34, 8.33, 4.06, 2.42, 1.07, 1.07, 0.97, 0.96, 2.80, 10.08, 1.39,
    102.5,
];

fn check_published(label: &str, c: &Criteria, k: f64, published: &[f64; 16]) {
    for (i, crit) in Criterion::ALL.into_iter().enumerate() {
        let (ours, theirs) = (c[crit], published[i]);
        // Deterministic figures to 1 % or 0.02; the noise-dependent ones as the issue allows.
        let tolerance = match crit {
            Criterion::TRms => 0.03 * theirs,
            Criterion::TMax => 0.10 * theirs,
            Criterion::TNoise => 0.20 * theirs,
            _ => (0.01 * theirs).max(0.02),
        };
        assert!(
            (ours - theirs).abs() <= tolerance,
            "{label} {}: ours {ours:.4}, published {theirs} (tolerance {tolerance:.4})",
            crit.key()
        );
    }
    let k_published = published[15];
    assert!((k - k_published).abs() <= 0.03 * k_published, "{label} K: ours {k:.2}, published {k_published}");
}

#[test]
fn spec_section_7_pid_on_nominal_reproduces_the_published_row() {
    let e = pid_with_noise();
    check_published("M_nom", e.nominal.worst.as_ref().unwrap(), e.k_nom().unwrap(), &PUBLISHED_NOM);
}

#[test]
fn spec_section_7_pid_on_m2_reproduces_the_published_row() {
    let e = pid_with_noise();
    check_published("M2", e.m2.worst.as_ref().unwrap(), e.k2().unwrap(), &PUBLISHED_M2);
}

#[test]
fn spec_section_7_pid_meets_every_requirement() {
    let e = pid_with_noise();
    assert!(e.valid(), "failed: {:?}", e.failed_requirements().collect::<Vec<_>>());
    let k_total = 0.6 * e.k_nom().unwrap() + e.k1().unwrap() + 0.3 * e.k2().unwrap();
    assert_eq!(e.k_total(), Some(k_total));
}

/// The reference document of SPEC §8, carried in `tests/data`.
fn reference() -> serde_json::Value {
    serde_json::from_str(include_str!("../data/pid-noise-free.json")).unwrap()
}

fn check_noise_free(label: &str, ours: &Criteria, k: f64, reference: &serde_json::Value) {
    let mut worst = (0.0f64, "");
    for crit in Criterion::ALL {
        let theirs = reference["criteria"][crit.key()].as_f64().unwrap();
        let o = ours[crit];
        if !matches!(crit, Criterion::TNoise) && ((o - theirs) / theirs).abs() > worst.0 {
            worst = (((o - theirs) / theirs).abs(), crit.key());
        }
        match crit {
            // Settling times to the sample.
            Criterion::Ts1 | Criterion::Ts2 | Criterion::Ts3 | Criterion::Ts4 => {
                assert!((o - theirs).abs() < 0.5e-3 + 1e-9, "{label} {}: {o} vs {theirs}", crit.key())
            }
            // The noise-free torque noise is ~1e-5 Nm and printed to one digit: absolute.
            Criterion::TNoise => assert!((o - theirs).abs() < 1e-5, "{label} t_noise: {o} vs {theirs}"),
            _ => assert!(
                ((o - theirs) / theirs).abs() < 1e-4,
                "{label} {}: {o} vs {theirs} ({:.2e} relative)",
                crit.key(),
                (o - theirs) / theirs
            ),
        }
    }
    let k_ref = reference["k"].as_f64().unwrap();
    assert!(((k - k_ref) / k_ref).abs() < 1e-4, "{label} K: {k} vs {k_ref}");
    println!("{label}: largest relative difference to the SPEC §8 reference {:.2e} ({})", worst.0, worst.1);
}

#[test]
fn spec_section_8_noise_free_nominal_criteria_agree_to_1e_4() {
    let e = pid_noise_free();
    check_noise_free("M_nom", e.nominal.worst.as_ref().unwrap(), e.k_nom().unwrap(), &reference()["sets"]["nom"]);
}

#[test]
fn spec_section_8_noise_free_m2_criteria_agree_to_1e_4() {
    let e = pid_noise_free();
    check_noise_free("M2", e.m2.worst.as_ref().unwrap(), e.k2().unwrap(), &reference()["sets"]["m2"]);
}

#[test]
fn spec_section_8_noise_free_nominal_trace_agrees_with_the_reference_csv() {
    let e = pid_noise_free();
    let run = e.runs.iter().find(|r| r.model == ModelId::Nominal).unwrap();
    let trace = run.trace.as_ref().unwrap();
    let csv = include_str!("../data/pid-nominal-noise-free.csv");
    let mut rows = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let k = (f[0] / 0.5e-3).round() as usize;
        // Scale-aware: relative to the signal's range, since each crosses zero.
        for (ours, theirs, scale, name) in [
            (trace.tool_position_mm[k], f[1], 10.0, "z"),
            (trace.motor_torque_nm[k], f[2], 8.0, "u"),
            (trace.motor_angle_rad[k], f[3], 0.1, "qm"),
        ] {
            assert!((ours - theirs).abs() <= 1e-4 * scale, "{name} at t = {}: {ours} vs {theirs}", f[0]);
        }
        rows += 1;
    }
    assert_eq!(rows, 11001, "the CSV has a row every 5 ms over 55 s");
}

#[test]
fn halving_the_rk4_step_changes_no_deterministic_criterion_by_more_than_0_1_percent() {
    // The cross-check's own convergence (the exact integrator has no step to halve; it is
    // compared with RK4 at 16 sub-steps in `tests/it/discretisation.rs`).
    let base = armbench_core::evaluation::DEFAULT_SUBSTEPS;
    let coarse = rk4(false, base).evaluate(Entry::single(&ExamplePid::new));
    let fine = rk4(false, 2 * base).evaluate(Entry::single(&ExamplePid::new));
    let mut worst = 0.0f64;
    for (a, b) in coarse.runs.iter().zip(&fine.runs) {
        let (a, b) = (a.criteria.unwrap(), b.criteria.unwrap());
        // T_NOISE is not deterministic in the benchmark's sense (noise off it is ~1e-5 Nm of
        // numerical residue), so it is left out as the issue says "deterministic criterion".
        for c in Criterion::ALL.into_iter().filter(|&c| c != Criterion::TNoise) {
            let change = ((a[c] - b[c]) / b[c]).abs();
            worst = worst.max(change);
            assert!(change <= 1e-3, "{c:?}: {} -> {} ({change:.2e})", a[c], b[c]);
        }
    }
    println!("largest relative change when halving the step: {worst:.2e}");
}

#[test]
fn two_evaluations_give_identical_bits() {
    let j = judge(true);
    let a = j.evaluate(Entry::single(&ExamplePid::new));
    let b = j.evaluate(Entry::single(&ExamplePid::new));
    assert_eq!(a, b);
}

#[test]
fn one_thread_and_two_threads_give_identical_bits() {
    let j = judge(true);
    let with = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| j.evaluate(Entry::single(&ExamplePid::new)))
    };
    let one = with(1);
    assert_eq!(one, with(2));
    assert_eq!(one, *pid_with_noise());
}

#[test]
fn the_model_sets_carried_by_the_judge_equal_the_published_tables() {
    let published: serde_json::Value =
        serde_json::from_str(include_str!("../../data/model-sets.json")).unwrap();
    let columns: Vec<&str> =
        published["columns"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
    assert_eq!(columns, ModelFactors::COLUMNS);
    for (set, name) in [(ModelSet::M1, "M1"), (ModelSet::M2, "M2")] {
        let rows = published[name].as_array().unwrap();
        assert_eq!(rows.len(), 10);
        for (row, factors) in rows.iter().zip(set.factors()) {
            let expected: Vec<f64> = columns.iter().map(|c| row[*c].as_f64().unwrap()).collect();
            assert_eq!(expected, factors.columns());
        }
    }
    // And the project's copy is the benchmark's, where the benchmark folder is beside it.
    let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/benchmark/model-sets.json");
    if let Ok(text) = std::fs::read_to_string(&shared) {
        let theirs: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(theirs, published, "host/core/data/model-sets.json differs from {}", shared.display());
    }
}

#[test]
fn identical_runs_of_one_controller_serving_as_r1_and_r2_are_done_once() {
    // R1 = R2: M_nom and the two margin runs once, plus 10 + 10.
    assert_eq!(Judge::planned_runs(true).len(), 23);
    // Two controllers: each on M_nom and both margin runs.
    assert_eq!(Judge::planned_runs(false).len(), 26);
}

/// A PID with other gains, same structure as the example.
#[derive(Clone)]
struct Pid {
    kp: f64,
    ki: f64,
    kd: f64,
    sum: f64,
    d: f64,
    prev: f64,
}

impl Pid {
    fn new(kp: f64, ki: f64, kd: f64) -> Self {
        Pid { kp, ki, kd, sum: 0.0, d: 0.0, prev: 0.0 }
    }
}

impl Controller for Pid {
    fn step(&mut self, y: f64) -> f64 {
        let e = -y;
        self.sum += e;
        self.d = 0.5 * self.d + 0.5 * self.kd * (e - self.prev) / 0.5e-3;
        self.prev = e;
        self.kp * e + self.ki * 0.5e-3 * self.sum + self.d
    }
}

#[test]
fn r2_is_also_judged_on_nominal_and_must_meet_the_requirements_there() {
    let r1 = ExamplePid::new;
    // A sluggish R2: settles too slowly on M_nom.
    let r2 = || Pid::new(3.0, 1.0, 0.3);
    let e = judge(true).evaluate(Entry::pair(&r1, &r2));
    assert!(e.r2_nominal.is_some());
    let failed: Vec<_> = e.failed_requirements().collect();
    assert!(
        failed.iter().any(|r| r.scope == Scope::Set(ModelSet::Nominal) && r.controller.includes(ControllerRole::R2) && !r.controller.includes(ControllerRole::R1)),
        "R2's M_nom requirements are judged: {failed:?}"
    );
    // R2's M_nom run is not in the cost: K_nom is R1's.
    assert_eq!(e.k_nom(), pid_with_noise().k_nom());
    assert!(!e.valid());
}

#[test]
fn a_sluggish_controller_misses_the_settling_time_requirement() {
    let slow = || Pid::new(3.0, 1.0, 0.3);
    let e = judge(true).evaluate(Entry::single(&slow));
    assert!(e.disqualification.is_none());
    let missed: Vec<_> = e.failed_requirements().map(|r| r.kind).collect();
    assert!(
        missed.iter().any(|k| matches!(k, RequirementKind::Criterion(c) if matches!(c.spec().measure, Measure::SettlingTime { .. }))),
        "{missed:?}"
    );
    assert_eq!(e.verdict, Verdict::RequirementMissed);
    assert!(!e.valid());
}

#[test]
fn a_noisy_controller_misses_the_torque_noise_requirement() {
    let noisy = || Pid::new(12.0, 30.0, 6.0);
    let e = judge(true).evaluate(Entry::single(&noisy));
    let r = e.requirements.iter().find(|r| r.kind == RequirementKind::Criterion(Criterion::TNoise) && r.scope == Scope::Set(ModelSet::Nominal)).unwrap();
    assert!(!r.passed && r.value.unwrap() >= 5.0, "{r:?}");
}

#[test]
fn an_unstable_controller_is_judged_unstable_not_crashed() {
    // Positive feedback: the tool runs away.
    let unstable = || Pid::new(-50.0, 0.0, 0.0);
    let e = judge(true).evaluate(Entry::single(&unstable));
    assert!(e.disqualification.is_none(), "an unstable loop is the plant's fault, not a fault of the module");
    let run = e.runs.iter().find(|r| r.model == ModelId::Nominal).unwrap();
    assert!(matches!(run.stability, Stability::Diverged { .. }), "{:?}", run.stability);
    let stable = e.requirements.iter().find(|r| r.kind == RequirementKind::Stable && r.scope == Scope::Set(ModelSet::Nominal)).unwrap();
    assert!(!stable.passed && stable.value.is_none());
    assert_eq!(e.k_nom(), None);
    assert!(!e.valid());
}

/// A relay with hysteresis-free switching: a classic limit-cycle generator.
struct Relay;
impl Controller for Relay {
    fn step(&mut self, y: f64) -> f64 {
        if y > 0.0 { -20.0 } else { 20.0 }
    }
}

#[test]
fn a_sustained_oscillation_above_10_um_is_a_limit_cycle() {
    let e = judge(false).evaluate(Entry::single(&|| Relay));
    let run = e.runs.iter().find(|r| r.model == ModelId::Nominal).unwrap();
    match &run.stability {
        Stability::Unstable { evidence, .. } => assert!(evidence.tool_tail_mm > 0.010),
        other => panic!("expected a limit cycle, got {other:?}"),
    }
    assert!(!e.valid());
}

#[test]
fn the_example_pid_is_stable_with_the_gain_and_delay_margins() {
    let e = pid_with_noise();
    for model in [ModelId::GainMargin, ModelId::DelayMargin] {
        let r = e.runs.iter().find(|r| r.model == model).unwrap();
        assert!(r.stability.is_stable(), "{model}: {}", r.stability);
    }
}

#[test]
fn a_controller_returning_nan_is_disqualified_at_that_sample() {
    struct NanAfter(usize);
    impl Controller for NanAfter {
        fn step(&mut self, _y: f64) -> f64 {
            self.0 = self.0.saturating_sub(1);
            if self.0 == 0 { f64::NAN } else { 0.0 }
        }
    }
    let e = judge(true).evaluate(Entry::single(&|| NanAfter(100)));
    let d = e.disqualification.as_ref().expect("disqualified");
    assert_eq!(d.sample, Some(99));
    assert!(d.to_string().contains("non-finite"), "{d}");
}

mod properties {
    use super::*;
    use armbench_core::closed_loop::{Integration, LoopSetup, simulate};
    use armbench_core::scenario::HeldDisturbanceTable;
    use proptest::prelude::*;

    fn table() -> &'static HeldDisturbanceTable {
        static T: OnceLock<HeldDisturbanceTable> = OnceLock::new();
        T.get_or_init(HeldDisturbanceTable::new)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

        /// Whatever the controller and model, a run depends only on them: simulated twice
        /// with fresh controllers, on any thread, it gives the same bits.
        #[test]
        fn a_run_is_a_pure_function_of_controller_and_model(
            kp in 1.0f64..30.0, ki in 0.0f64..60.0, kd in 0.0f64..2.0, model in 0u8..10,
        ) {
            let noise = armbench_core::noise::benchmark_noise();
            let setup = LoopSetup { integration: Integration::Exact(table()), noise_rad: Some(&noise) };
            let params = ModelId::M1(model).parameters();
            let a = simulate(&params, &mut Pid::new(kp, ki, kd), setup);
            let b = std::thread::scope(|s| s.spawn(|| simulate(&params, &mut Pid::new(kp, ki, kd), setup)).join().unwrap());
            prop_assert_eq!(a, b);
        }
    }
}
