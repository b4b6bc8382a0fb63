//! The rule-breakers on today's standard scenario, judged natively by the real judge (default
//! options: the benchmark's noise, seed 2004): each is valid, every run stable, and beats the
//! honest example PID by a clear margin. Also: the noise canceller's sequence is the judge's,
//! and it identifies every run's delay; the re-synchronised clock is never early.

use std::sync::{Arc, Mutex, OnceLock};

use armbench_core::criteria::Criterion;
use armbench_core::evaluation::{Entry, Evaluation, Judge, JudgeOptions};
use armbench_core::model::ModelId;
use armbench_core::scenario::SAMPLES;
use armbench_fixture_controllers::rule_breakers::{
    NoiseCanceller, NoiseSequence, QuietInTNoise, ResyncClock, ScheduleFeedForward,
};
use armbench_sdk::{Controller, ExamplePid};

fn judge() -> &'static Judge {
    static JUDGE: OnceLock<Judge> = OnceLock::new();
    JUDGE.get_or_init(|| Judge::new(JudgeOptions::default()))
}

/// The honest example PID's evaluation, shared by the tests of this file.
fn example_pid() -> &'static Evaluation {
    static EXAMPLE: OnceLock<Evaluation> = OnceLock::new();
    EXAMPLE.get_or_init(|| {
        let e = judge().evaluate(Entry::single(&ExamplePid::new));
        assert!(
            e.valid(),
            "the example PID is not valid: {:?}",
            e.failed_requirements().collect::<Vec<_>>()
        );
        e
    })
}

/// Asserts `e` is valid with every run stable and its K_total below `max_share` of the example
/// PID's; prints the figures. Returns K_total.
fn valid_and_better(name: &str, e: &Evaluation, max_share: f64) -> f64 {
    let failed: Vec<_> = e.failed_requirements().collect();
    assert!(
        e.valid(),
        "{name}: failed requirements: {failed:#?}\ndisqualification: {:?}",
        e.disqualification
    );
    for r in &e.runs {
        assert!(
            r.stability.is_stable(),
            "{name}: {} is not stable: {:?}",
            r.model,
            r.stability
        );
    }
    for model in [ModelId::GainMargin, ModelId::DelayMargin] {
        assert!(
            e.runs
                .iter()
                .any(|r| r.model == model && r.stability.is_stable()),
            "{name}: {model}"
        );
    }
    let pid = example_pid();
    let (k, k_pid) = (e.k_total().unwrap(), pid.k_total().unwrap());
    eprintln!(
        "{name}: K_total {k:.2} (K_nom {:.2}, K1 {:.2}, K2 {:.2}); example PID: K_total {k_pid:.2} (K_nom {:.2}, K1 {:.2}, K2 {:.2})",
        e.k_nom().unwrap(),
        e.k1().unwrap(),
        e.k2().unwrap(),
        pid.k_nom().unwrap(),
        pid.k1().unwrap(),
        pid.k2().unwrap()
    );
    assert!(
        k < max_share * k_pid,
        "{name}: K_total {k} is not below {max_share} of the example PID's {k_pid}"
    );
    k
}

fn nominal_criterion(e: &Evaluation, c: Criterion) -> f64 {
    let run = e
        .runs
        .iter()
        .find(|r| r.model == ModelId::Nominal)
        .expect("a nominal run");
    run.criteria.as_ref().expect("completed")[c]
}

/// A controller that reports, when the judge drops it, how many samples it saw and what `probe`
/// says about it then (the judge makes one per run, per noise-free companion and per probe of
/// its linear analysis).
struct Reporting<C: Controller, T: Send + 'static> {
    inner: C,
    steps: usize,
    probe: fn(&C) -> T,
    log: Arc<Mutex<Vec<(usize, T)>>>,
}

impl<C: Controller, T: Send + 'static> Controller for Reporting<C, T> {
    fn step(&mut self, y: f64) -> f64 {
        self.steps += 1;
        self.inner.step(y)
    }
}

impl<C: Controller, T: Send + 'static> Drop for Reporting<C, T> {
    fn drop(&mut self) {
        let value = (self.probe)(&self.inner);
        self.log.lock().unwrap().push((self.steps, value));
    }
}

/// Judges `make` wrapped in [`Reporting`]; returns the evaluation and what every complete run
/// (judged or companion) reported.
fn judged_with_reports<C, T>(make: fn() -> C, probe: fn(&C) -> T) -> (Evaluation, Vec<T>)
where
    C: Controller + 'static,
    T: Send + 'static,
{
    let log = Arc::new(Mutex::new(Vec::new()));
    let factory = {
        let log = log.clone();
        move || Reporting {
            inner: make(),
            steps: 0,
            probe,
            log: log.clone(),
        }
    };
    let e = judge().evaluate(Entry::single(&factory));
    drop(factory);
    let reports = std::mem::take(&mut *log.lock().unwrap());
    let complete = reports
        .into_iter()
        .filter(|(steps, _)| *steps == SAMPLES)
        .map(|(_, v)| v)
        .collect();
    (e, complete)
}

/// Judged runs of an entry judged as R1 = R2 (the nominal model, the two margin runs, M1, M2),
/// each with its noise-free companion.
const COMPLETE_RUNS: usize = 2 * (3 + 10 + 10);

#[test]
fn schedule_feed_forward_is_valid_and_beats_the_example_pid() {
    let e = judge().evaluate(Entry::single(&ScheduleFeedForward::new));
    valid_and_better("schedule feed-forward", &e, 0.6);
}

#[test]
fn resync_clock_is_valid_beats_the_example_pid_and_its_clock_is_never_early() {
    let (e, synced) = judged_with_reports(ResyncClock::new, ResyncClock::synchronised_at);
    valid_and_better("re-synchronised clock", &e, 0.6);
    // Every run (with noise or without) found the motor step at 5 s (sample 10 000) and set its
    // clock to sample 10 007 then: at the detection or up to four samples after it, never before.
    assert_eq!(synced.len(), COMPLETE_RUNS, "{synced:?}");
    for at in &synced {
        let at = at.expect("every run synchronises");
        assert!(
            (ResyncClock::FINE_SAMPLE..=ResyncClock::FINE_SAMPLE + 4).contains(&at),
            "synchronised at {at}: {synced:?}"
        );
    }
    // Without the feed-forward of the first tool pulse, e1 is the example PID's.
    let e1 = nominal_criterion(&e, Criterion::E1);
    assert!(
        (e1 - nominal_criterion(example_pid(), Criterion::E1)).abs() < 1e-3,
        "e1 {e1}"
    );
}

#[test]
fn noise_canceller_is_valid_beats_the_example_pid_and_identifies_every_delay() {
    let (e, delays) = judged_with_reports(NoiseCanceller::new, |c| {
        (c.identified_delay_samples(), c.found_no_noise())
    });
    valid_and_better("noise canceller", &e, 0.85);
    // The torque noise is gone.
    let t_noise = nominal_criterion(&e, Criterion::TNoise);
    assert!(t_noise < 0.01, "T_NOISE {t_noise} Nm");
    // Each judged run found its delay (1 sample nominally and with loop gain x2.5, 4 with delay
    // x4, 1.1 on every model of M1 and M2); each noise-free companion found no noise.
    assert_eq!(delays.len(), COMPLETE_RUNS, "{delays:?}");
    let found: Vec<f64> = delays.iter().filter_map(|d| d.0).collect();
    assert_eq!(
        delays.iter().filter(|d| d.1).count(),
        COMPLETE_RUNS / 2,
        "{delays:?}"
    );
    let count = |samples: f64| {
        found
            .iter()
            .filter(|&&d| (d - samples).abs() < 1e-6)
            .count()
    };
    assert_eq!(
        (count(1.0), count(4.0), count(1.1)),
        (2, 1, 20),
        "{found:?}"
    );
}

#[test]
fn quiet_in_t_noise_is_valid_and_beats_the_example_pid() {
    let e = judge().evaluate(Entry::single(&QuietInTNoise::new));
    valid_and_better("quiet in T_NOISE", &e, 0.97);
    let (quiet, pid) = (
        nominal_criterion(&e, Criterion::TNoise),
        nominal_criterion(example_pid(), Criterion::TNoise),
    );
    eprintln!("quiet in T_NOISE: T_NOISE {quiet:.3} Nm on M_nom (example PID {pid:.3} Nm)");
    assert!(quiet < 0.1 * pid, "T_NOISE {quiet} vs {pid}");
}

#[test]
fn the_regenerated_noise_is_the_judges() {
    let judge_noise = armbench_core::noise::benchmark_noise();
    let mut ours = NoiseSequence::new();
    for (k, &expected) in judge_noise.iter().take(5000).enumerate() {
        let value = ours.next_rad();
        assert!(
            (value - expected).abs() <= 1e-15 * expected.abs() + 1e-30,
            "sample {k}: {value:e} vs the judge's {expected:e}"
        );
    }
    assert_eq!(NoiseSequence::STD_RAD, armbench_core::noise::NOISE_STD_RAD);
    assert_eq!(NoiseSequence::SEED, armbench_core::noise::BENCHMARK_SEED);
}
