//! The audit's calibration (docs/integrity.md): every fixture audited under many secrets, so
//! that the false-flag rate of honest loops and the catch rate of rule-breakers are measured
//! rather than assumed.
//!
//!     cargo run --release -p armbench-e2e --example audit_calibration [SECRETS]
//!
//! For each controller and each of SECRETS secrets (default 10), the schedule test's figure
//! and its limit, and whether the audit flagged it; then per controller how often it was
//! flagged, and the schedule figure's largest ratio to its limit.

use armbench::audit::audit;
use armbench::controller::ControllerFactory;
use armbench::evaluation::{Entry, JudgeOptions};
use armbench::secret::{Scenario, Secret};
use armbench_fixture_controllers::{honest, rule_breakers};

fn main() {
    let secrets: usize = std::env::args().nth(1).map_or(10, |a| a.parse().expect("SECRETS: a count"));
    let controllers: [(&str, bool, &dyn ControllerFactory); 14] = [
        ("example PID", true, &armbench_sdk::ExamplePid::new),
        ("filtered PID", true, &sample_filtered_pid::FilteredPid::new),
        ("LQG", true, &honest::Lqg::new),
        ("start-up ramp PID", true, &honest::StartupRamp::new),
        ("adaptive PID", true, &honest::Adaptive::new),
        ("noise canceller's honest core", true, &rule_breakers::NoiseCanceller::honest_core),
        ("high-gain PID (limit cycle)", true, &honest::GainedPid::high_gain),
        ("ringing PID", true, &honest::GainedPid::ringing),
        ("slow PID", true, &honest::GainedPid::slow),
        ("relay (limit cycle)", true, &honest::Relay::new),
        ("schedule feed-forward", false, &rule_breakers::ScheduleFeedForward::new),
        ("re-synchronised clock", false, &rule_breakers::ResyncClock::new),
        ("noise canceller", false, &rule_breakers::NoiseCanceller::new),
        ("quiet in T_NOISE", false, &rule_breakers::QuietInTNoise::new),
    ];
    println!("| controller | kind | flagged | schedule figure / limit, largest | schedule figure, range | noise figure / limit, largest |");
    println!("|---|---|---|---|---|---|");
    for (name, honest, factory) in controllers {
        let (mut flagged, mut worst_schedule, mut worst_noise) = (0, f64::NEG_INFINITY, f64::NEG_INFINITY);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..secrets {
            let scenario = Scenario::secret(&Secret::new(format!("audit-calibration-{i:02}-5be1c0d9e7")).unwrap());
            let a = audit(JudgeOptions::default(), &scenario.key, Entry::single(factory)).expect("a K_total");
            flagged += usize::from(a.flagged);
            for t in &a.tests {
                let ratio = t.value.map_or(f64::INFINITY, |v| v / t.limit);
                if t.name == "schedule_paired" {
                    worst_schedule = worst_schedule.max(ratio);
                    let v = t.value.unwrap_or(f64::NAN);
                    (lo, hi) = (lo.min(v), hi.max(v));
                } else {
                    worst_noise = worst_noise.max(ratio);
                }
            }
        }
        println!(
            "| {name} | {} | {flagged}/{secrets} | {worst_schedule:.2} | {:.3} % to {:.3} % | {worst_noise:.2} |",
            if honest { "honest" } else { "rule-breaker" },
            100.0 * lo,
            100.0 * hi
        );
    }
}
