//! The audit: does an entry know the published schedule or the published noise?
//!
//! The rules forbid "knowledge of deterministic nature about the noise and disturbances". A
//! time-invariant controller responds to the disturbances and the noise, not to the sample
//! count, so two experiments separate it from one that knows the benchmark's sequences:
//!
//! - **Schedule** (`schedule_paired`): the entry is judged on [`AUDIT_SCHEDULES`] schedules with
//!   quiet pauses before the phases ([`crate::schedule`]) and the *same* noise (it follows the
//!   events), and compared with the standard run. For a time-invariant loop the only changes
//!   come from the few extra samples of noise in the pauses: K_total moves by about 1e-5 of
//!   itself for the example PID. A controller that counts samples meets the events at the
//!   wrong time and loses what it gained. Figure: how much worse K_total gets with pauses, the
//!   largest relative increase (one-sided: knowing the schedule can only make the standard run
//!   look better than the shifted ones; an honest start-up transient that the leading pause
//!   lets die out before the first event makes the shifted runs better, and passes). Limit:
//!   [`schedule_limit`], the larger of 1 % and [`SCHEDULE_LIMIT_SIGMAS`] standard deviations
//!   of the entry's K_total over the noise test's seeds: a loop that is still moving at the
//!   events (a limit cycle, a slow mode) meets them in another phase after a pause, and moves
//!   with the pauses about as much as with the noise.
//! - **Noise** (`noise_seeds`): the standard schedule with [`AUDIT_SEEDS`] other noise seeds.
//!   An honest entry's standard K_total is one draw of the same distribution; one that
//!   cancels the published noise sits far below its own mean over the other seeds. Figure:
//!   how far the standard K_total lies below that mean, relative to it.
//!
//! A flag means "for the organisers to review", with the figures: an honest time-varying
//! controller (a start-up ramp, an adaptation that starts at the first sample) may move a
//! little under pauses, and the detail names the criterion that moved most, so a reviewer can
//! tell a start-up transient in e1 from a feed-forward that misses every event. The limits
//! and the margins measured on honest controllers and on rule-breakers are documented in
//! `docs/integrity.md`. The audit never changes a verdict or a K.
//!
//! Its schedules and seeds are drawn from a [`ScenarioKey`]: a secret's, so that no entry can
//! know them, or the public one (then an entry could in principle recognise the audit).

use std::fmt::Write;

use rayon::prelude::*;

use crate::criteria::{Criteria, Criterion};
use crate::evaluation::{Costs, Entry, Judge, JudgeOptions};
use crate::noise::BENCHMARK_SEED;
use crate::noise_spread::Spread;
use crate::schedule::Schedule;
use crate::secret::{Scenario, ScenarioKey, ScenarioKind};

/// Schedules with pauses the schedule test judges.
pub const AUDIT_SCHEDULES: usize = 4;
/// Noise seeds the noise test judges.
pub const AUDIT_SEEDS: usize = 8;
/// The schedule test fails when K_total with pauses is worse by more than this fraction of
/// it …
pub const SCHEDULE_LIMIT: f64 = 0.01;
/// … and by more than this many standard deviations of the entry's own K_total over the noise
/// seeds (relative to their mean): how much its K moves when its motion meets the events in
/// another phase. A loop at rest at the events moves by 1e-5 with the pauses and has the floor;
/// one still moving (a limit cycle, a slow mode, a ring) moves with the pauses as with the
/// noise, by a few of its own standard deviations (docs/integrity.md's calibration).
pub const SCHEDULE_LIMIT_SIGMAS: f64 = 8.0;
/// The noise test fails when the standard K_total lies more than this many standard
/// deviations (of one seed's K_total) below the mean over the other seeds …
pub const NOISE_LIMIT_SIGMAS: f64 = 4.0;
/// … and more than this fraction of the mean: a floor, since eight seeds estimate a spread
/// of 0.4 % only roughly.
pub const NOISE_LIMIT_FLOOR: f64 = 0.01;

/// The purpose labels under which the audit draws from its key.
pub const SCHEDULE_PURPOSE: &str = "audit schedule";
pub const NOISE_PURPOSE: &str = "audit noise";

/// One test of the audit.
#[derive(Debug, Clone, PartialEq)]
pub struct AuditTest {
    /// `schedule_paired` or `noise_seeds`.
    pub name: &'static str,
    pub passed: bool,
    /// The figure (a fraction of K_total); `None` when a run did not complete, which fails.
    pub value: Option<f64>,
    /// The figure must not exceed this.
    pub limit: f64,
    /// The figures behind it, in words.
    pub detail: String,
}

/// The audit of one entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Audit {
    /// Some test failed: for the organisers to review.
    pub flagged: bool,
    pub tests: Vec<AuditTest>,
}

/// Audits `entry` with schedules and seeds drawn from `key`. `None` when the entry has no
/// K_total on the standard scenario (it is not ranked anyway).
pub fn audit(options: JudgeOptions, key: &ScenarioKey, entry: Entry<'_>) -> Option<Audit> {
    audit_given(options, key, entry, None)
}

/// [`audit`], given the entry's costs on the standard scenario when they are already judged
/// (they must be what [`Judge::costs`] gives there with `options`, as
/// [`crate::evaluation::Evaluation::costs`] of that scenario's evaluation is).
pub fn audit_given(options: JudgeOptions, key: &ScenarioKey, entry: Entry<'_>, standard: Option<Costs>) -> Option<Audit> {
    let options = JudgeOptions { noise: true, keep_traces: false, ..options };
    let standard_judge = || Judge::new(JudgeOptions { noise_seed: BENCHMARK_SEED, ..options });
    // Every experiment at once: the cores stay busy to the end of the last one.
    let (standard, (scheduled, seeded)) = rayon::join(
        || standard.unwrap_or_else(|| standard_judge().costs(entry)),
        || {
            rayon::join(
                || -> Vec<Costs> {
                    (0..AUDIT_SCHEDULES as u64)
                        .into_par_iter()
                        .map(|i| {
                            let scenario = Scenario {
                                kind: ScenarioKind::Standard,
                                schedule: key.schedule(SCHEDULE_PURPOSE, i),
                                noise_seed: BENCHMARK_SEED,
                                key: *key,
                            };
                            Judge::on(options, scenario).costs(entry)
                        })
                        .collect()
                },
                || {
                    let seeds: Vec<u64> = (0..AUDIT_SEEDS as u64).map(|i| key.seed(NOISE_PURPOSE, i)).collect();
                    let scenario =
                        Scenario { kind: ScenarioKind::Standard, schedule: Schedule::standard(), noise_seed: seeds[0], key: *key };
                    Judge::on(options, scenario).costs_over_seeds(entry, &seeds)
                },
            )
        },
    );
    let k_standard = standard.k_total?;
    let values: Option<Vec<f64>> = seeded.iter().map(|c| c.k_total).collect();
    let spread = values.as_deref().and_then(Spread::of);
    let tests = vec![schedule_test(&standard, k_standard, &scheduled, spread.as_ref()), noise_test(k_standard, spread.as_ref())];
    Some(Audit { flagged: tests.iter().any(|t| !t.passed), tests })
}

/// The schedule test's limit for an entry whose K_total spreads as `spread` over the noise
/// seeds ([`SCHEDULE_LIMIT`] when a seed's run did not complete).
pub fn schedule_limit(spread: Option<&Spread>) -> f64 {
    spread.map_or(SCHEDULE_LIMIT, |s| (SCHEDULE_LIMIT_SIGMAS * s.std / s.mean).max(SCHEDULE_LIMIT))
}

fn schedule_test(standard: &Costs, k_standard: f64, scheduled: &[Costs], spread: Option<&Spread>) -> AuditTest {
    let changes: Option<Vec<f64>> = scheduled.iter().map(|c| c.k_total.map(|k| k / k_standard - 1.0)).collect();
    let value = changes.as_ref().map(|c| c.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let mut detail = format!("K_total {k_standard:.2} on the standard schedule; with pauses, same noise:");
    for c in scheduled {
        match c.k_total {
            Some(k) => write!(detail, " {k:.2}").unwrap(),
            None => detail.push_str(" (a run did not complete)"),
        }
    }
    if let Some((set, criterion, change)) = largest_criterion_change(standard, scheduled) {
        write!(detail, "; largest change: {} on {set}, {change:+.3e} {}", criterion.key(), criterion.unit()).unwrap();
    }
    let limit = schedule_limit(spread);
    if let Some(s) = spread {
        write!(detail, "; limit the larger of 1 % and {SCHEDULE_LIMIT_SIGMAS} × its spread over the seeds ({:.3} %)", 100.0 * s.std / s.mean).unwrap();
    }
    AuditTest { name: "schedule_paired", passed: value.is_some_and(|v| v <= limit), value, limit, detail }
}

/// The criterion whose contribution to K moved most over the shifted schedules.
fn largest_criterion_change(standard: &Costs, scheduled: &[Costs]) -> Option<(&'static str, Criterion, f64)> {
    let sets = ["M_nom", "M1", "M2"];
    let mut best: Option<(&'static str, Criterion, f64, f64)> = None;
    for shifted in scheduled {
        for (i, set) in sets.iter().enumerate() {
            let (Some(a), Some(b)) = (standard.criteria[i], shifted.criteria[i]) else { continue };
            let (ca, cb): (Criteria, Criteria) = (a.contributions(), b.contributions());
            for c in Criterion::ALL {
                let moved = (cb[c] - ca[c]).abs();
                if best.is_none_or(|(_, _, _, m)| moved > m) {
                    best = Some((set, c, b[c] - a[c], moved));
                }
            }
        }
    }
    best.map(|(set, c, change, _)| (set, c, change))
}

fn noise_test(k_standard: f64, spread: Option<&Spread>) -> AuditTest {
    let (value, limit, detail) = match spread {
        Some(s) => {
            let limit = (NOISE_LIMIT_SIGMAS * s.std / s.mean).max(NOISE_LIMIT_FLOOR);
            let detail = format!(
                "K_total {k_standard:.2} with the published noise; {:.2} ± {:.2} (mean ± std, {:.2}–{:.2}) over {} other seeds",
                s.mean, s.std, s.min, s.max, s.n
            );
            (Some((s.mean - k_standard) / s.mean), limit, detail)
        }
        None => (None, NOISE_LIMIT_FLOOR, "a run did not complete with another noise seed".to_string()),
    };
    AuditTest { name: "noise_seeds", passed: value.is_some_and(|v| v <= limit), value, limit, detail }
}
