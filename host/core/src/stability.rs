//! Whether the whole loop of a run is stable (SPEC §6): not only a calm tool position.
//!
//! The benchmark's authors warn that "the tool position may for instance seem stable while the
//! system is internally unstable": a loop that is linearly unstable can be held in bounds by
//! the ±20 Nm clamp, banging between the limits while z moves by a few µm. So the judge looks
//! at every signal inside the loop, and at every time the disturbances leave the loop alone,
//! not only at z in the last seconds.
//!
//! # The evidence: a noise-free companion of every run
//!
//! With the measurement noise on, every signal keeps moving however stable the loop is, and
//! telling a noise-driven torque from a limit cycle by thresholds would make the verdict on a
//! clear-cut instability depend on the noise realisation. So every judged run has a
//! *companion*: the same controller (a fresh instance), model and disturbances with the noise
//! switched off. (With `--no-noise` the judged run is its own companion.) Without noise a
//! stable loop is deterministic and, once the disturbances are constant, comes to rest: every
//! signal's oscillation decays exponentially, to rounding. An unstable loop cannot: its
//! oscillation grows until the clamp or the gear's stiffening holds it, and then stays. The
//! two are far apart (a factor of 10¹⁰ between a decayed transient and a clamp-held limit
//! cycle), so the verdict needs no fine tuning and is the same with the noise on and off.
//!
//! # Where it looks, and the thresholds
//!
//! - In every interval where both disturbances are constant ([`quiet_intervals_s`]) and that
//!   lasts at least [`MIN_QUIET_INTERVAL_S`], the last [`REST_WINDOWS`] windows of
//!   [`REST_WINDOW_S`] (the first starts at least 1.5 s after the event that opened the
//!   interval): 0.5–5 s, 6–10.5 s, 21.5–25 s, 27.5–32 s, 32.5–37 s and 48–55 s of the scenario.
//!   A loop that chatters for seconds while the gear sits in its soft region is caught there,
//!   even if it is calm in the stiff region at the end.
//! - In each, for the tool position, the motor torque, the motor angle and the gear deflection
//!   (together they observe every plant state), the peak-to-peak in the first and the last
//!   window. A signal is *not decaying* when the last is at least [`DECAY_RATIO`] of the first
//!   (a stable loop's slowest mode would have to have a time constant above 2 s; any entry
//!   that meets the settling requirements decays far faster).
//! - The run is unstable when, in one of these intervals:
//!   - the torque touches the clamp in the last window (held by the clamp: a loop at rest
//!     needs at most the constant load, under 10 Nm in every quiet interval); or
//!   - a signal is not decaying and its peak-to-peak exceeds its limit ([`RestLimits`]): a
//!     sustained oscillation, judged by its amplitude, so a controller that keeps a small limit
//!     cycle on purpose (a relay with a dead zone) passes if it is small. An oscillation that
//!     grows is not decaying, so it counts once it passes its limit; one that grows and
//!     settles below its limits is a small limit cycle like any other (a growth that never
//!     reaches a limit within 55 s is harmless in the run; the linear analysis of
//!     [`crate::margins`] reports such a loop as not stable anyway).
//! - The limits: z 10 µm (SPEC §6); torque 5 Nm peak-to-peak, the torque activity the
//!   benchmark accepts at rest from the noise (the T_NOISE requirement) — a loop that makes
//!   more on its own, without noise, is not at rest; the motor angle that would move the rigid
//!   arm by 10 µm (`10 µm · n / (l1 + l2 + l3)`, 1.02 mrad nominally); the gear deflection: one
//!   segment of the spring (`dx`, 0.016 rad nominally), a swing that changes the gear's
//!   stiffness within a cycle.
//! - The published rule stays: the judged run's z must not keep a limit cycle above 10 µm
//!   over the last three seconds ([`crate::criteria::sustained_oscillation_mm`]), and a run that diverges (its
//!   own or its companion) is unstable.

use std::fmt;

use crate::closed_loop::{Divergence, RunEnd, RunRecord, Trace, UNBOUNDED_TOOL_POSITION_MM};
use crate::criteria::{LIMIT_CYCLE_THRESHOLD_MM, TORQUE_NOISE_LIMIT_NM, peak_to_peak, sustained_oscillation_on};
use crate::schedule::Schedule;
use crate::model::{PlantParameters, gear_deflection_scale_rad};
use crate::scenario::{SAMPLE_TIME_S, TORQUE_LIMIT_NM, quiet_intervals_s, sample_index};

/// Length of one window of the rest check, s.
pub const REST_WINDOW_S: f64 = 0.5;
/// Windows per quiet interval: the check spans the last `REST_WINDOWS · REST_WINDOW_S` = 2 s.
pub const REST_WINDOWS: usize = 4;
/// Quiet intervals shorter than this are skipped: the loop has had at least 1.5 s to respond
/// to the event before the first window.
pub const MIN_QUIET_INTERVAL_S: f64 = 3.5;
/// Last window's peak-to-peak over the first's at or above which a signal is not decaying.
pub const DECAY_RATIO: f64 = 0.5;

/// A signal inside the loop that the rest check watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Signal {
    ToolPosition,
    MotorTorque,
    MotorAngle,
    GearDeflection,
}

impl Signal {
    pub const ALL: [Signal; 4] =
        [Signal::ToolPosition, Signal::MotorTorque, Signal::MotorAngle, Signal::GearDeflection];

    /// `tool_position_mm`, `motor_torque_nm`, `motor_angle_rad`, `gear_deflection_rad`.
    pub fn key(self) -> &'static str {
        match self {
            Signal::ToolPosition => "tool_position_mm",
            Signal::MotorTorque => "motor_torque_nm",
            Signal::MotorAngle => "motor_angle_rad",
            Signal::GearDeflection => "gear_deflection_rad",
        }
    }

    pub fn from_key(key: &str) -> Option<Signal> {
        Self::ALL.into_iter().find(|s| s.key() == key)
    }

    /// For people: `tool position`, `torque`, `motor angle`, `gear deflection`.
    pub fn label(self) -> &'static str {
        match self {
            Signal::ToolPosition => "tool position",
            Signal::MotorTorque => "torque",
            Signal::MotorAngle => "motor angle",
            Signal::GearDeflection => "gear deflection",
        }
    }

    fn samples(self, trace: &Trace) -> &[f64] {
        match self {
            Signal::ToolPosition => &trace.tool_position_mm,
            Signal::MotorTorque => &trace.motor_torque_nm,
            Signal::MotorAngle => &trace.motor_angle_rad,
            Signal::GearDeflection => &trace.gear_deflection_rad,
        }
    }

    /// A value of this signal with its unit, for reasons.
    fn show(self, value: f64) -> String {
        let (scaled, unit) = match self {
            Signal::ToolPosition => (value * 1e3, "µm"),
            Signal::MotorTorque => (value, "Nm"),
            Signal::MotorAngle | Signal::GearDeflection => (value * 1e3, "mrad"),
        };
        // A decayed transient is 1e-12 of anything shown here: say how small, not "0.00".
        if scaled != 0.0 && scaled.abs() < 0.01 { format!("{scaled:.1e} {unit}") } else { format!("{scaled:.2} {unit}") }
    }
}

/// The peak-to-peak above which a sustained oscillation of each signal makes a run unstable
/// (see the module doc for where each comes from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestLimits {
    pub tool_position_mm: f64,
    pub motor_torque_nm: f64,
    pub motor_angle_rad: f64,
    pub gear_deflection_rad: f64,
}

impl RestLimits {
    pub fn of(p: &PlantParameters) -> Self {
        let arm_mm_per_rad = p.arm_lengths_mm.iter().sum::<f64>() / p.gear_ratio;
        RestLimits {
            tool_position_mm: LIMIT_CYCLE_THRESHOLD_MM,
            motor_torque_nm: TORQUE_NOISE_LIMIT_NM,
            motor_angle_rad: LIMIT_CYCLE_THRESHOLD_MM / arm_mm_per_rad,
            gear_deflection_rad: p.gear_breakpoint_scale * gear_deflection_scale_rad(p.gear_ratio) / 4.0,
        }
    }

    pub fn of_signal(&self, s: Signal) -> f64 {
        match s {
            Signal::ToolPosition => self.tool_position_mm,
            Signal::MotorTorque => self.motor_torque_nm,
            Signal::MotorAngle => self.motor_angle_rad,
            Signal::GearDeflection => self.gear_deflection_rad,
        }
    }
}

/// One signal in one quiet interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalRest {
    /// Peak-to-peak over the last window (in the signal's unit).
    pub peak_to_peak: f64,
    /// Peak-to-peak over the first window.
    pub first_peak_to_peak: f64,
    /// The oscillation's frequency in the last window, from its crossings of the mean; `None`
    /// when it does not cross.
    pub frequency_hz: Option<f64>,
    /// The limit on a sustained oscillation of this signal.
    pub limit: f64,
}

impl SignalRest {
    /// The oscillation shrank to under [`DECAY_RATIO`] of its size within the check (or there
    /// is none).
    pub fn decaying(&self) -> bool {
        self.peak_to_peak == 0.0 || self.peak_to_peak < DECAY_RATIO * self.first_peak_to_peak
    }

    fn sustained(&self) -> bool {
        self.peak_to_peak > self.limit && !self.decaying()
    }
}

/// Why the loop did not come to rest in a quiet interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RestFailure {
    /// The torque was at the ±20 Nm clamp in the last window.
    HeldByClamp,
    /// The signal kept (or grew) an oscillation above its limit that was not decaying.
    Sustained(Signal),
}

/// The rest check of one quiet interval of the noise-free companion.
#[derive(Debug, Clone, PartialEq)]
pub struct RestCheck {
    /// The quiet interval, s, on the benchmark's clock (a pause before its end lengthens it).
    pub quiet_interval_s: (f64, f64),
    /// The span the windows cover (the interval's last 2 s), s, on the run's clock.
    pub checked_s: (f64, f64),
    /// The same span on the benchmark's clock, when no pause of the schedule falls inside it
    /// (always on the standard schedule, and for the quiet tail on every schedule); `None`
    /// otherwise: a pause shrinks the span on the benchmark's clock by its own length, so the
    /// span's ends would tell a secret schedule's pause.
    pub benchmark_checked_s: Option<(f64, f64)>,
    /// In [`Signal::ALL`] order.
    pub signals: [SignalRest; 4],
    /// Samples of the last window at which the torque was at the clamp.
    pub clamped_samples: usize,
    pub failure: Option<RestFailure>,
}

impl RestCheck {
    pub fn signal(&self, s: Signal) -> &SignalRest {
        &self.signals[Signal::ALL.iter().position(|&x| x == s).expect("every signal is checked")]
    }

    fn of(trace: &Trace, quiet_interval_s: (f64, f64), schedule: &Schedule, limits: &RestLimits) -> RestCheck {
        let window = sample_index(REST_WINDOW_S);
        // Up to the last sample before the interval's end (the run's last sample, t = 55 s,
        // stays out so that every window has the same 1000 samples).
        let end = schedule.run_index_of_s(quiet_interval_s.1).min(schedule.samples() - 1);
        let start = end - REST_WINDOWS * window;
        let span = |j: usize| start + j * window..start + (j + 1) * window;
        let signals = Signal::ALL.map(|s| {
            let x = s.samples(trace);
            let last = &x[span(REST_WINDOWS - 1)];
            SignalRest {
                peak_to_peak: peak_to_peak(last),
                first_peak_to_peak: peak_to_peak(&x[span(0)]),
                frequency_hz: crossing_frequency_hz(last),
                limit: limits.of_signal(s),
            }
        });
        let clamped_samples = trace.motor_torque_nm[span(REST_WINDOWS - 1)]
            .iter()
            .filter(|u| u.abs() >= TORQUE_LIMIT_NM)
            .count();
        let failure = if clamped_samples > 0 {
            Some(RestFailure::HeldByClamp)
        } else {
            Signal::ALL
                .into_iter()
                .zip(&signals)
                .find(|(_, r)| r.sustained())
                .map(|(s, _)| RestFailure::Sustained(s))
        };
        let t = |k: usize| k as f64 * SAMPLE_TIME_S;
        let benchmark_checked_s = (!schedule.pauses_within(start..end))
            .then(|| (schedule.benchmark_time_s(start), schedule.benchmark_time_s(end - 1)));
        RestCheck {
            quiet_interval_s,
            checked_s: (t(start), t(end - 1)),
            benchmark_checked_s,
            signals,
            clamped_samples,
            failure,
        }
    }
}


/// Half the number of crossings of the mean per second.
fn crossing_frequency_hz(x: &[f64]) -> Option<f64> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let mut crossings = 0usize;
    let mut previous = 0.0f64;
    for &v in x {
        let d = v - mean;
        if d != 0.0 {
            if previous != 0.0 && (d > 0.0) != (previous > 0.0) {
                crossings += 1;
            }
            previous = d;
        }
    }
    (crossings >= 2).then(|| crossings as f64 / 2.0 / (x.len() as f64 * SAMPLE_TIME_S))
}

/// What the verdict was decided on.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityEvidence {
    /// The published rule, on the judged run: the smallest peak-to-peak z over the last three
    /// one-second windows, mm.
    pub tool_tail_mm: f64,
    /// The noise-free companion's rest check of every long quiet interval, in time order; the
    /// last one is the quiet tail (53–55 s).
    pub rest: Vec<RestCheck>,
    /// The evidence came from a separate noise-free run (the judged run had noise).
    pub companion: bool,
}

impl StabilityEvidence {
    /// The rest check of the quiet tail.
    pub fn tail(&self) -> &RestCheck {
        self.rest.last().expect("the run ends in a quiet interval")
    }
}

/// Why a completed run is unstable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Instability {
    /// The published rule: z keeps a limit cycle above 10 µm over the last 3 s.
    ToolLimitCycle,
    /// The noise-free companion did not come to rest in the quiet interval
    /// `evidence.rest[check]`.
    NotAtRest { check: usize, failure: RestFailure },
}

/// Whether a completed or aborted run was stable.
#[derive(Debug, Clone, PartialEq)]
pub enum Stability {
    Stable { evidence: StabilityEvidence },
    Unstable { cause: Instability, evidence: StabilityEvidence },
    /// The run, or its noise-free companion, diverged; `sample` on the benchmark's clock
    /// ([`Schedule::benchmark_sample`]: a secret schedule's pauses do not show).
    Diverged { sample: usize, reason: Divergence, companion: bool },
    /// The controller failed before the run could tell.
    Unknown,
}

impl Stability {
    pub fn is_stable(&self) -> bool {
        matches!(self, Stability::Stable { .. })
    }

    pub fn evidence(&self) -> Option<&StabilityEvidence> {
        match self {
            Stability::Stable { evidence } | Stability::Unstable { evidence, .. } => Some(evidence),
            _ => None,
        }
    }

    /// The published figure: z's sustained peak-to-peak over the last 3 s, mm.
    pub fn tool_tail_mm(&self) -> Option<f64> {
        self.evidence().map(|e| e.tool_tail_mm)
    }
}

/// Decides a run's stability from the judged run and its noise-free companion (`None` when the
/// judged run is itself noise-free). Both must have been simulated on `parameters`.
pub fn assess(parameters: &PlantParameters, judged: &RunRecord, companion: Option<&RunRecord>) -> Stability {
    assess_on(parameters, judged, companion, &Schedule::standard())
}

/// [`assess`] for runs on `schedule`.
pub fn assess_on(
    parameters: &PlantParameters,
    judged: &RunRecord,
    companion: Option<&RunRecord>,
    schedule: &Schedule,
) -> Stability {
    let evidence_run = companion.unwrap_or(judged);
    match (&judged.end, &evidence_run.end) {
        (RunEnd::ControllerFailed { .. }, _) | (_, RunEnd::ControllerFailed { .. }) => Stability::Unknown,
        (RunEnd::Diverged { sample, reason }, _) => {
            Stability::Diverged { sample: schedule.benchmark_sample(*sample), reason: *reason, companion: false }
        }
        (RunEnd::Completed, RunEnd::Diverged { sample, reason }) => {
            Stability::Diverged { sample: schedule.benchmark_sample(*sample), reason: *reason, companion: true }
        }
        (RunEnd::Completed, RunEnd::Completed) => {
            let limits = RestLimits::of(parameters);
            let rest: Vec<RestCheck> = quiet_intervals_s()
                .into_iter()
                .filter(|(a, b)| b - a >= MIN_QUIET_INTERVAL_S)
                .map(|interval| RestCheck::of(&evidence_run.trace, interval, schedule, &limits))
                .collect();
            let evidence = StabilityEvidence {
                tool_tail_mm: sustained_oscillation_on(&judged.trace, schedule),
                rest,
                companion: companion.is_some(),
            };
            let not_at_rest = evidence
                .rest
                .iter()
                .enumerate()
                .find_map(|(check, r)| r.failure.map(|failure| Instability::NotAtRest { check, failure }));
            let cause = not_at_rest
                .or((evidence.tool_tail_mm > LIMIT_CYCLE_THRESHOLD_MM).then_some(Instability::ToolLimitCycle));
            match cause {
                Some(cause) => Stability::Unstable { cause, evidence },
                None => Stability::Stable { evidence },
            }
        }
    }
}

impl fmt::Display for Stability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let source = |companion: bool| if companion { "noise-free companion" } else { "run" };
        match self {
            Stability::Stable { evidence } => {
                let tail = evidence.tail();
                // A limit cycle within the limits is allowed (judged by its amplitude); say so.
                let small_cycle = tail.signals.iter().any(|x| !x.decaying() && x.peak_to_peak > 1e-3 * x.limit);
                let how = if small_cycle {
                    "a small limit cycle within the limits"
                } else {
                    "comes to rest after every event"
                };
                // On the benchmark's clock: the run's would end 55 s plus every pause.
                let (from_s, to_s) = tail.benchmark_checked_s.unwrap_or(tail.checked_s);
                write!(
                    f,
                    "stable: {how} (quiet tail {:.0}–{:.0} s: z {}, torque {}, motor angle {} peak-to-peak; z {:.4} mm over the last 3 s)",
                    from_s,
                    to_s,
                    Signal::ToolPosition.show(tail.signal(Signal::ToolPosition).peak_to_peak),
                    Signal::MotorTorque.show(tail.signal(Signal::MotorTorque).peak_to_peak),
                    Signal::MotorAngle.show(tail.signal(Signal::MotorAngle).peak_to_peak),
                    evidence.tool_tail_mm,
                )
            }
            Stability::Unstable { cause: Instability::ToolLimitCycle, evidence } => write!(
                f,
                "limit cycle of {:.4} mm peak-to-peak in z over the last 3 s (over {} mm)",
                evidence.tool_tail_mm, LIMIT_CYCLE_THRESHOLD_MM
            ),
            Stability::Unstable { cause: Instability::NotAtRest { check, failure }, evidence } => {
                let r = &evidence.rest[*check];
                let torque = r.signal(Signal::MotorTorque);
                let z = r.signal(Signal::ToolPosition);
                let at = |s: &SignalRest| s.frequency_hz.map(|h| format!(" at {h:.0} Hz")).unwrap_or_default();
                match failure {
                    RestFailure::HeldByClamp => write!(
                        f,
                        "torque limit cycle held by the ±{TORQUE_LIMIT_NM} Nm clamp, {} peak-to-peak{}, z {}",
                        Signal::MotorTorque.show(torque.peak_to_peak),
                        at(torque),
                        Signal::ToolPosition.show(z.peak_to_peak),
                    )?,
                    RestFailure::Sustained(s) => {
                        let x = r.signal(*s);
                        let trend = if x.peak_to_peak > 1.1 * x.first_peak_to_peak { "growing" } else { "not decaying" };
                        write!(
                            f,
                            "{} limit cycle, {} peak-to-peak{}, {trend} (limit {})",
                            s.label(),
                            s.show(x.peak_to_peak),
                            at(x),
                            s.show(x.limit),
                        )?;
                        if *s != Signal::ToolPosition {
                            write!(f, ", z {}", Signal::ToolPosition.show(z.peak_to_peak))?;
                        }
                    }
                }
                match r.benchmark_checked_s {
                    Some((from_s, to_s)) => write!(f, " ({}, {from_s:.1}–{to_s:.1} s)", source(evidence.companion)),
                    // A pause inside: the span named by its interval, on the benchmark's clock.
                    None => write!(
                        f,
                        " ({}, the last {:.0} s before the event at {:.1} s)",
                        source(evidence.companion),
                        REST_WINDOWS as f64 * REST_WINDOW_S,
                        r.quiet_interval_s.1
                    ),
                }
            }
            Stability::Diverged { sample, reason, companion } => {
                match reason {
                    Divergence::NonFinite => write!(f, "diverged: the plant's state became non-finite at sample {sample}")?,
                    Divergence::Unbounded => {
                        write!(f, "diverged: the tool passed {UNBOUNDED_TOOL_POSITION_MM} mm at sample {sample}")?
                    }
                }
                if *companion {
                    f.write_str(" of the noise-free companion")?;
                }
                Ok(())
            }
            Stability::Unknown => f.write_str("unknown (the controller failed)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::SAMPLES;
    use crate::closed_loop::Trace;

    /// A run whose torque is `torque(t)` and whose other signals are zero.
    fn trace_with_torque(torque: impl Fn(f64) -> f64) -> Trace {
        let t = |k: usize| k as f64 * SAMPLE_TIME_S;
        Trace {
            tool_position_mm: vec![0.0; SAMPLES],
            motor_torque_nm: (0..SAMPLES).map(|k| torque(t(k))).collect(),
            motor_angle_rad: vec![0.0; SAMPLES],
            gear_deflection_rad: vec![0.0; SAMPLES],
        }
    }

    fn judged(trace: Trace) -> Stability {
        let record = RunRecord { end: RunEnd::Completed, trace, step_cost: None };
        assess(&PlantParameters::nominal(), &record, None)
    }

    fn sine(amplitude: f64, hz: f64) -> impl Fn(f64) -> f64 {
        move |t| amplitude * (2.0 * std::f64::consts::PI * hz * t).sin()
    }

    #[test]
    fn the_checks_cover_every_long_quiet_interval_ending_with_the_tail() {
        let s = judged(trace_with_torque(|_| 0.0));
        let checked: Vec<(f64, f64)> = s.evidence().unwrap().rest.iter().map(|r| r.checked_s).collect();
        let starts: Vec<f64> = checked.iter().map(|c| c.0).collect();
        assert_eq!(starts, [3.0, 8.5, 23.0, 30.0, 35.0, 53.0]);
        assert_eq!(checked.last().unwrap().1, 54.9995);
        assert!(s.is_stable());
    }

    #[test]
    fn a_sustained_torque_oscillation_above_5_nm_is_unstable_below_it_stable() {
        let big = judged(trace_with_torque(sine(3.0, 240.0)));
        match &big {
            Stability::Unstable { cause: Instability::NotAtRest { failure, .. }, .. } => {
                assert_eq!(*failure, RestFailure::Sustained(Signal::MotorTorque))
            }
            other => panic!("{other:?}"),
        }
        let text = big.to_string();
        assert!(text.contains("torque limit cycle, 5.99 Nm peak-to-peak at 240 Hz"), "{text}");
        assert!(judged(trace_with_torque(sine(2.0, 240.0))).is_stable());
    }

    #[test]
    fn a_decaying_oscillation_is_at_rest_whatever_its_size() {
        // 44 Nm peak-to-peak in the first check's first window, but shrinking by e^-0.75 = 0.47
        // over the 1.5 s to its last window: a stable loop's (slow) transient.
        let s = judged(trace_with_torque(|t: f64| 100.0 * (-0.5 * t).exp() * (2.0 * std::f64::consts::PI * 50.0 * t).sin()));
        assert!(s.is_stable(), "{s}");
    }

    #[test]
    fn touching_the_clamp_in_a_quiet_window_is_held_by_the_clamp() {
        let s = judged(trace_with_torque(|t| if (23.0..25.0).contains(&t) && (t * 100.0) as i64 % 2 == 0 { 20.0 } else { 19.0 }));
        match s {
            Stability::Unstable { cause: Instability::NotAtRest { check, failure: RestFailure::HeldByClamp }, evidence } => {
                assert_eq!(evidence.rest[check].quiet_interval_s, (21.5, 25.0))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_motor_angle_limit_moves_the_rigid_arm_by_10_um() {
        let p = PlantParameters::nominal();
        let limits = RestLimits::of(&p);
        assert!((limits.motor_angle_rad * 2150.0 / 220.0 - 0.010).abs() < 1e-12);
        assert!((limits.gear_deflection_rad - 0.016).abs() < 1e-4);
    }
}
