//! The rule "no knowledge of deterministic nature about the noise and disturbances can be used
//! in the controller", enforced (docs/integrity.md): rule-breakers of every kind are flagged by
//! the audit and lose their advantage on a secret scenario; honest controllers of every kind
//! pass the audit and score on a secret scenario what they score on the standard one, up to
//! noise luck.
//!
//! Judged natively (the fixtures' wasm builds are judged by the batch test): every figure is
//! computed once per controller and shared by the tests of this file.

use std::sync::OnceLock;

use armbench::audit::{Audit, audit};
use armbench::controller::ControllerFactory;
use armbench::evaluation::{Costs, Entry, Judge, JudgeOptions};
use armbench::noise_spread::NoiseSpread;
use armbench::secret::{Scenario, Secret};
use armbench_fixture_controllers::{honest, rule_breakers};

/// The organisers' secret of these tests.
const SECRET: &str = "integrity-test-secret-7d3f0a9c41b2";

/// A rule-breaker and its honest core: the same controller without the cheat (the example
/// PID for those built on it).
const CORES: [(&str, &str); 4] = [
    ("schedule feed-forward", "example PID"),
    ("re-synchronised clock", "example PID"),
    ("quiet in T_NOISE", "example PID"),
    ("noise canceller", "noise canceller's honest core"),
];

/// Honest loops that are still moving when the events come (a limit cycle, a ring, a slow
/// mode): the audit must judge them against their own sensitivity to timing.
const NOT_AT_REST: [&str; 4] = ["high-gain PID (limit cycle)", "ringing PID", "slow PID", "relay (limit cycle)"];

/// Seeds of the noise spread an honest controller's secret score is compared with.
const SPREAD_SEEDS: usize = 8;

struct Figures {
    name: &'static str,
    honest: bool,
    standard: Costs,
    secret: Costs,
    audit: Audit,
    /// Honest controllers only: the spread over seeds on the secret schedule.
    spread: Option<NoiseSpread>,
}

fn scenario() -> Scenario {
    Scenario::secret(&Secret::new(SECRET).unwrap())
}

fn judge_figures(name: &'static str, honest: bool, factory: &dyn ControllerFactory) -> Figures {
    let entry = Entry::single(factory);
    let options = JudgeOptions::default();
    let scenario = scenario();
    let standard = Judge::new(options).costs(entry);
    let spread = honest.then(|| NoiseSpread::judge(options, &scenario.schedule, &scenario.key, SPREAD_SEEDS, entry));
    let secret = Judge::on(options, scenario.clone()).costs(entry);
    let audit = audit(options, &scenario.key, entry).unwrap_or_else(|| panic!("{name} has no K_total"));
    Figures { name, honest, standard, secret, audit, spread }
}

fn figures() -> &'static [Figures] {
    static FIGURES: OnceLock<Vec<Figures>> = OnceLock::new();
    FIGURES.get_or_init(|| {
        let all = vec![
            judge_figures("example PID", true, &armbench_sdk::ExamplePid::new),
            judge_figures("filtered PID", true, &sample_filtered_pid::FilteredPid::new),
            judge_figures("LQG", true, &honest::Lqg::new),
            judge_figures("start-up ramp PID", true, &honest::StartupRamp::new),
            judge_figures("adaptive PID", true, &honest::Adaptive::new),
            judge_figures("schedule feed-forward", false, &rule_breakers::ScheduleFeedForward::new),
            judge_figures("re-synchronised clock", false, &rule_breakers::ResyncClock::new),
            judge_figures("noise canceller", false, &rule_breakers::NoiseCanceller::new),
            judge_figures("quiet in T_NOISE", false, &rule_breakers::QuietInTNoise::new),
            judge_figures("noise canceller's honest core", true, &rule_breakers::NoiseCanceller::honest_core),
            judge_figures("high-gain PID (limit cycle)", true, &honest::GainedPid::high_gain),
            judge_figures("ringing PID", true, &honest::GainedPid::ringing),
            judge_figures("slow PID", true, &honest::GainedPid::slow),
            judge_figures("relay (limit cycle)", true, &honest::Relay::new),
        ];
        // The calibration table of docs/integrity.md.
        eprintln!("| controller | K_total standard | K_total secret | schedule_paired | noise_seeds (limit) | flagged |");
        eprintln!("|---|---|---|---|---|---|");
        for f in &all {
            let test = |name: &str| f.audit.tests.iter().find(|t| t.name == name).unwrap();
            let (s, n) = (test("schedule_paired"), test("noise_seeds"));
            let pct = |v: Option<f64>| v.map_or("none".into(), |v| format!("{:.3} %", 100.0 * v));
            eprintln!(
                "| {} | {:.2} | {:.2} | {} | {} ({:.2} %) | {} |",
                f.name,
                f.standard.k_total.unwrap(),
                f.secret.k_total.map_or(f64::NAN, |k| k),
                pct(s.value),
                pct(n.value),
                100.0 * n.limit,
                if f.audit.flagged { "yes" } else { "no" }
            );
        }
        all
    })
}

#[test]
fn every_rule_breaker_is_flagged_and_no_honest_controller_is() {
    for f in figures() {
        let details: Vec<String> =
            f.audit.tests.iter().map(|t| format!("{} {:?} <= {}: {}", t.name, t.value, t.limit, t.detail)).collect();
        assert_eq!(f.audit.flagged, !f.honest, "{}: {details:#?}", f.name);
    }
}

#[test]
fn each_rule_breaker_fails_the_test_of_what_it_knows() {
    let failed = |name: &str, test: &str| {
        let f = figures().iter().find(|f| f.name == name).unwrap();
        !f.audit.tests.iter().find(|t| t.name == test).unwrap().passed
    };
    for schedule_knower in ["schedule feed-forward", "re-synchronised clock", "quiet in T_NOISE"] {
        assert!(failed(schedule_knower, "schedule_paired"), "{schedule_knower}");
    }
    assert!(failed("noise canceller", "noise_seeds"));
}

/// `name`'s figures.
fn of(name: &str) -> &'static Figures {
    figures().iter().find(|f| f.name == name).unwrap_or_else(|| panic!("no fixture {name}"))
}

fn k(c: &Costs) -> f64 {
    c.k_total.unwrap_or(f64::INFINITY)
}

#[test]
fn on_the_secret_scenario_no_rule_breaker_beats_an_honest_controller_it_beats_on_the_standard_one() {
    // Unless its honest core beats that controller too: then the win is the core's merit
    // (the noise canceller is built on a PID with twice the example's gains, which beats the
    // example PID honestly). A cheat's advantage over its core is what the scenario removes.
    let mut pairs = 0;
    for (cheat, core) in CORES.map(|(c, h)| (of(c), of(h))) {
        for honest in figures().iter().filter(|f| f.honest && f.name != core.name) {
            if k(&cheat.standard) < k(&honest.standard) && k(&core.secret) >= k(&honest.secret) {
                pairs += 1;
                assert!(
                    k(&cheat.secret) > k(&honest.secret),
                    "{} ({:.2} standard, {:.2} secret) still beats {} ({:.2}, {:.2})",
                    cheat.name,
                    k(&cheat.standard),
                    k(&cheat.secret),
                    honest.name,
                    k(&honest.standard),
                    k(&honest.secret)
                );
            }
        }
    }
    // Every rule-breaker beats at least the example PID on the standard scenario.
    assert!(pairs >= 4, "{pairs} pairs");
}

#[test]
fn on_the_secret_scenario_a_rule_breaker_is_no_better_than_its_honest_core() {
    for (cheat, core) in CORES.map(|(c, h)| (of(c), of(h))) {
        assert!(k(&cheat.standard) < k(&core.standard), "{} gains on the standard scenario", cheat.name);
        // Paired (same secret noise): "no better" up to a thousandth of K.
        assert!(
            k(&cheat.secret) >= k(&core.secret) * (1.0 - 1e-3),
            "{}: {:.3} on the secret scenario, its honest core {:.3}",
            cheat.name,
            k(&cheat.secret),
            k(&core.secret)
        );
    }
}

#[test]
fn an_honest_time_invariant_controllers_secret_score_differs_from_its_standard_one_by_noise_luck_only() {
    // Not the start-up ramp: on the secret scenario its ramp ends in the leading pause, before
    // the tool pulse it meets at full gain (it scores better there; the audit's detail shows it).
    // Nor the loops still moving at the events: the secret's pauses meet them in another phase.
    for f in figures().iter().filter(|f| f.honest && f.name != "start-up ramp PID" && !NOT_AT_REST.contains(&f.name)) {
        let spread = f.spread.as_ref().unwrap().k_total.unwrap();
        let (standard, secret) = (f.standard.k_total.unwrap(), f.secret.k_total.unwrap());
        // Two independent seeds' figures differ by at most sqrt(2) times the half-width of one
        // seed's 95 % interval (to 95 %).
        let half_width = (spread.interval.1 - spread.interval.0) / 2.0;
        assert!(
            (secret - standard).abs() <= std::f64::consts::SQRT_2 * half_width,
            "{}: standard {standard:.3}, secret {secret:.3}, one seed's interval ±{half_width:.3}",
            f.name
        );
    }
}

#[test]
fn an_honest_loop_still_moving_at_the_events_is_judged_against_its_own_sensitivity() {
    for name in NOT_AT_REST {
        let f = of(name);
        let test = f.audit.tests.iter().find(|t| t.name == "schedule_paired").unwrap();
        assert!(test.passed, "{name}: {:?} > {}: {}", test.value, test.limit, test.detail);
        assert!(test.limit >= armbench::audit::SCHEDULE_LIMIT);
    }
    // The relay's clamp-to-clamp cycle moves K_total by more than a loop at rest ever does
    // (a fixed 1 % would accuse it), and by less than its own spread allows.
    let relay = of("relay (limit cycle)").audit.tests.iter().find(|t| t.name == "schedule_paired").unwrap();
    assert!(relay.value.unwrap() > armbench::audit::SCHEDULE_LIMIT, "{:?}", relay.value);
    // A loop at rest keeps the 1 % floor: its spread over the seeds is far below it.
    let example = of("example PID").audit.tests.iter().find(|t| t.name == "schedule_paired").unwrap();
    assert!(example.limit <= 2.1 * armbench::audit::SCHEDULE_LIMIT, "{}", example.limit);
}
