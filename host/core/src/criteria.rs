//! The criteria of one run and the run cost K (SPEC §5–§6), and the limit-cycle test that
//! completes the stability verdict.
//!
//! Every criterion is one row of [`CRITERIA`] (key, heading, unit, weight, how it is measured,
//! the requirement it carries); the enum, the documents, the report and the site all read it.
//!
//! Window edges follow the original evaluation on the 0.5 ms grid: a window "[a, b)" runs from
//! the last sample before a to the last sample before b.

use std::ops::{Index, IndexMut};

use crate::closed_loop::Trace;
use crate::model::ModelSet;
use crate::scenario::{RMS_CREDITED_PULSE, SAMPLE_TIME_S, SAMPLES, sample_time_s};
use crate::schedule::Schedule;

/// The scale factor in front of every run cost: `K = 0.702 * sum(alpha_i * e_i)`.
pub const COST_SCALE: f64 = 0.702;

/// The unit a criterion is measured in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    Millimetre,
    Second,
    NewtonMetre,
}

impl Unit {
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::Millimetre => "mm",
            Unit::Second => "s",
            Unit::NewtonMetre => "Nm",
        }
    }
}

/// Where the settling band of a settling time is centred.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BandCentre {
    /// Around z = 0 (the tool's rest position).
    Zero,
    /// Around z(55 s), the run's final tool position (after the constant disturbances of the
    /// last phase have moved it).
    FinalValue,
}

/// How a criterion is measured on a complete run. Windows are "[a, b)" in s, on the sample
/// grid: from the last sample before a to the last sample before b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measure {
    /// Peak-to-peak tool position z over the window.
    ToolPeakToPeak { from_s: f64, to_s: f64 },
    /// Time from `from_s` until z stays inside the set's settling band, looking until `until_s`.
    SettlingTime { from_s: f64, until_s: f64, centre: BandCentre },
    /// The largest peak-to-peak torque over these windows.
    TorquePeakToPeak { windows_s: &'static [(f64, f64)] },
    /// The largest |u| over the whole run.
    TorquePeak,
    /// RMS over [0, 55) of the held torque plus the credited pulse (SPEC §5).
    TorqueRms,
}

/// A requirement a criterion also carries (SPEC §6): its worst value over a scope must stay
/// below a limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Limit {
    /// The set's settling limit ([`ModelSet::settling_limit_s`]: 3 s for M_nom and M1, 4 s for M2).
    SettlingLimitOfSet,
    /// The same limit everywhere.
    Fixed(f64),
}

impl Limit {
    pub fn for_set(self, set: ModelSet) -> f64 {
        match self {
            Limit::SettlingLimitOfSet => set.settling_limit_s(),
            Limit::Fixed(limit) => limit,
        }
    }
}

/// One row of the criteria table: everything the judge, the documents, the report and the
/// site know about a criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriterionSpec {
    pub criterion: Criterion,
    /// The stable machine-readable name used in every JSON document (`e1`, `t_noise`).
    pub key: &'static str,
    /// The heading the original report printed (`e1`, `Ts1`, `T_NOISE`).
    pub heading: &'static str,
    /// What it is, for people.
    pub description: &'static str,
    pub unit: Unit,
    /// The weight alpha in the run cost.
    pub weight: f64,
    pub measure: Measure,
    /// The requirement it carries in every scope (settling times, torque noise), if any.
    pub requirement: Option<Limit>,
}

/// Declares the criteria: the enum, [`Criterion::ALL`] and [`CRITERIA`] come from one list,
/// so a criterion cannot be declared without its key, unit, weight, window and requirement.
macro_rules! criteria_table {
    ($( $variant:ident {
        key: $key:literal, heading: $heading:literal, description: $description:literal,
        unit: $unit:ident, weight: $weight:expr, measure: $measure:expr, requirement: $requirement:expr $(,)?
    } )*) => {
        /// One of the benchmark's criteria, in the order of [`CRITERIA`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Criterion {
            $( $variant, )*
        }

        /// The criteria table (SPEC §5–§6), in report order: the one place a criterion is defined.
        pub const CRITERIA: [CriterionSpec; Criterion::COUNT] = [
            $( CriterionSpec {
                criterion: Criterion::$variant,
                key: $key,
                heading: $heading,
                description: $description,
                unit: Unit::$unit,
                weight: $weight,
                measure: $measure,
                requirement: $requirement,
            }, )*
        ];

        impl Criterion {
            /// How many criteria there are.
            pub const COUNT: usize = [$( Criterion::$variant ),*].len();
            /// Every criterion, in table order.
            pub const ALL: [Criterion; Criterion::COUNT] = [$( Criterion::$variant ),*];
        }
    };
}

/// Torque-noise windows `[a, b)` in s.
const TORQUE_NOISE_WINDOWS_S: [(f64, f64); 2] = [(24.0, 25.0), (54.0, 55.0)];

/// The torque noise every run must keep below this, Nm (SPEC §6).
pub const TORQUE_NOISE_LIMIT_NM: f64 = 5.0;

use Measure::{SettlingTime, ToolPeakToPeak};

// Peak-to-peak windows follow the original evaluation: e8's "[43, 55]" also ends at the last
// sample before 55 s. Settling windows are `[start, look-until)`.
criteria_table! {
    E1 { key: "e1", heading: "e1", description: "peak-to-peak tool position, torque step at the motor",
         unit: Millimetre, weight: 1.0, measure: ToolPeakToPeak { from_s: 0.0, to_s: 5.0 }, requirement: None }
    E2 { key: "e2", heading: "e2", description: "peak-to-peak tool position, torque pulse at the motor",
         unit: Millimetre, weight: 2.0, measure: ToolPeakToPeak { from_s: 5.0, to_s: 10.5 }, requirement: None }
    E3 { key: "e3", heading: "e3", description: "peak-to-peak tool position, first chirp at the motor",
         unit: Millimetre, weight: 2.0, measure: ToolPeakToPeak { from_s: 10.5, to_s: 16.5 }, requirement: None }
    E4 { key: "e4", heading: "e4", description: "peak-to-peak tool position, second chirp at the motor",
         unit: Millimetre, weight: 4.0, measure: ToolPeakToPeak { from_s: 16.5, to_s: 25.0 }, requirement: None }
    E5 { key: "e5", heading: "e5", description: "peak-to-peak tool position, torque step at the tool",
         unit: Millimetre, weight: 1.0, measure: ToolPeakToPeak { from_s: 27.0, to_s: 32.0 }, requirement: None }
    E6 { key: "e6", heading: "e6", description: "peak-to-peak tool position, torque pulse at the tool",
         unit: Millimetre, weight: 2.0, measure: ToolPeakToPeak { from_s: 32.0, to_s: 37.0 }, requirement: None }
    E7 { key: "e7", heading: "e7", description: "peak-to-peak tool position, first chirp at the tool",
         unit: Millimetre, weight: 2.0, measure: ToolPeakToPeak { from_s: 37.0, to_s: 43.0 }, requirement: None }
    E8 { key: "e8", heading: "e8", description: "peak-to-peak tool position, second chirp at the tool",
         unit: Millimetre, weight: 4.0, measure: ToolPeakToPeak { from_s: 43.0, to_s: 55.0 }, requirement: None }
    Ts1 { key: "ts1", heading: "Ts1", description: "settling time after the torque step at the motor",
          unit: Second, weight: 4.0, measure: SettlingTime { from_s: 0.5, until_s: 5.0, centre: BandCentre::Zero },
          requirement: Some(Limit::SettlingLimitOfSet) }
    Ts2 { key: "ts2", heading: "Ts2", description: "settling time after the torque pulse at the motor",
          unit: Second, weight: 4.0, measure: SettlingTime { from_s: 6.0, until_s: 10.5, centre: BandCentre::Zero },
          requirement: Some(Limit::SettlingLimitOfSet) }
    Ts3 { key: "ts3", heading: "Ts3", description: "settling time after the torque step at the tool",
          unit: Second, weight: 4.0, measure: SettlingTime { from_s: 27.5, until_s: 32.0, centre: BandCentre::FinalValue },
          requirement: Some(Limit::SettlingLimitOfSet) }
    Ts4 { key: "ts4", heading: "Ts4", description: "settling time after the torque pulse at the tool",
          unit: Second, weight: 4.0, measure: SettlingTime { from_s: 32.5, until_s: 37.0, centre: BandCentre::FinalValue },
          requirement: Some(Limit::SettlingLimitOfSet) }
    TNoise { key: "t_noise", heading: "T_NOISE", description: "peak-to-peak torque in the quiet windows (the noise's share of the torque)",
             unit: NewtonMetre, weight: 2.0, measure: Measure::TorquePeakToPeak { windows_s: &TORQUE_NOISE_WINDOWS_S },
             requirement: Some(Limit::Fixed(TORQUE_NOISE_LIMIT_NM)) }
    TMax { key: "t_max", heading: "T_MAX", description: "largest torque magnitude over the run",
           unit: NewtonMetre, weight: 2.0, measure: Measure::TorquePeak, requirement: None }
    TRms { key: "t_rms", heading: "T_RMS", description: "RMS torque over the run, the credited pulse included",
           unit: NewtonMetre, weight: 5.0, measure: Measure::TorqueRms, requirement: None }
}

impl Criterion {
    /// The criteria that carry a requirement (settling times, torque noise), in table order.
    pub fn required() -> impl Iterator<Item = Criterion> {
        CRITERIA.iter().filter(|s| s.requirement.is_some()).map(|s| s.criterion)
    }

    /// Its row of [`CRITERIA`].
    pub fn spec(self) -> &'static CriterionSpec {
        &CRITERIA[self as usize]
    }

    /// The weight alpha in the run cost.
    pub fn weight(self) -> f64 {
        self.spec().weight
    }

    /// The stable machine-readable name (`e1`, `ts3`, `t_noise`, …) used in every JSON output.
    pub fn key(self) -> &'static str {
        self.spec().key
    }

    /// The criterion with this key.
    pub fn from_key(key: &str) -> Option<Criterion> {
        CRITERIA.iter().find(|s| s.key == key).map(|s| s.criterion)
    }

    /// The heading the original report printed (the key, but for the capitalised ones).
    pub fn heading(self) -> &'static str {
        self.spec().heading
    }

    pub fn unit(self) -> &'static str {
        self.spec().unit.symbol()
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The tool-position peak-to-peak windows `(criterion, a, b)` of the table, for plots.
pub fn tool_peak_to_peak_windows_s() -> impl Iterator<Item = (Criterion, f64, f64)> {
    CRITERIA.iter().filter_map(|s| match s.measure {
        ToolPeakToPeak { from_s, to_s } => Some((s.criterion, from_s, to_s)),
        _ => None,
    })
}

/// Sample indices `first..=last` of the window "[a, b)" on the standard schedule.
#[cfg(test)]
fn window(a_s: f64, b_s: f64) -> std::ops::RangeInclusive<usize> {
    Schedule::standard().window(a_s, b_s)
}

/// `max - min` of the values: the same bits as the plain fold from the first value to the last
/// ([`peak_to_peak_in_order`]), taken over eight interleaved chains so that the processor does
/// not wait for each comparison before the next (a sixth of a run's time otherwise).
///
/// Why the bits are the same: `min` and `max` return one of their arguments (a NaN only when
/// both are), so any grouping finds the same extreme values; only the sign of a zero among
/// several zeros may differ, and `hi - lo` does not depend on it unless both are zero. That
/// case (a result of zero) is done again in order.
pub(crate) fn peak_to_peak(values: &[f64]) -> f64 {
    let (lo, hi) = extreme_values(values);
    let range = hi - lo;
    if range == 0.0 { peak_to_peak_in_order(values) } else { range }
}

/// The smallest and largest values (up to the sign of a zero, see [`peak_to_peak`]), in eight
/// interleaved chains.
fn extreme_values(values: &[f64]) -> (f64, f64) {
    const CHAINS: usize = 8;
    let mut lo = [f64::INFINITY; CHAINS];
    let mut hi = [f64::NEG_INFINITY; CHAINS];
    let chunks = values.chunks_exact(CHAINS);
    let rest = chunks.remainder();
    // `if v < lo { v } else { lo }` is `f64::min` but for which of two equal zeros it keeps
    // (a NaN is skipped by both), and is one vector instruction where `min`'s NaN rule is three.
    for chunk in chunks {
        for j in 0..CHAINS {
            let v = chunk[j];
            lo[j] = if v < lo[j] { v } else { lo[j] };
            hi[j] = if v > hi[j] { v } else { hi[j] };
        }
    }
    for (j, &v) in rest.iter().enumerate() {
        lo[j] = if v < lo[j] { v } else { lo[j] };
        hi[j] = if v > hi[j] { v } else { hi[j] };
    }
    (lo.into_iter().fold(f64::INFINITY, f64::min), hi.into_iter().fold(f64::NEG_INFINITY, f64::max))
}

/// `max - min` folded from the first value to the last: the definition.
fn peak_to_peak_in_order(values: &[f64]) -> f64 {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    hi - lo
}

/// The largest `|v|` (0 for none): the same bits as the fold in order, in any grouping, since
/// every candidate is `+0` or positive (`abs` clears the sign of a zero) and `max` returns one
/// of its arguments.
fn largest_magnitude(values: &[f64]) -> f64 {
    const CHAINS: usize = 8;
    let mut m = [0.0f64; CHAINS];
    let chunks = values.chunks_exact(CHAINS);
    let rest = chunks.remainder();
    for chunk in chunks {
        for j in 0..CHAINS {
            // As in `peak_to_peak`: the comparison is `max` for every candidate here.
            let v = chunk[j].abs();
            m[j] = if v > m[j] { v } else { m[j] };
        }
    }
    for (j, &v) in rest.iter().enumerate() {
        m[j] = m[j].max(v.abs());
    }
    m.into_iter().fold(0.0, f64::max)
}

/// Time from the window's start to the first sample after the last one outside the band.
fn settling_time_s(z_mm: &[f64], window: std::ops::RangeInclusive<usize>, centre_mm: f64, band_mm: f64) -> f64 {
    // rposition counts from the window's start, so `last_outside + 1` samples have elapsed.
    match z_mm[window].iter().rposition(|z| (z - centre_mm).abs() > band_mm) {
        Some(last_outside) => (last_outside + 1) as f64 * SAMPLE_TIME_S,
        None => 0.0,
    }
}

impl BandCentre {
    /// The band's centre on a run's tool position, mm.
    fn of(self, z_mm: &[f64]) -> f64 {
        match self {
            BandCentre::Zero => 0.0,
            BandCentre::FinalValue => z_mm[z_mm.len() - 1],
        }
    }
}

/// `Σ (u[run_index(k)] + p(t_k))²` over the benchmark's intervals `k` in order, `p` the credited
/// pulse: T_RMS's sum.
///
/// Between the pulse's edges and the pauses, `run_index(k) - k` and `p(t_k)` are constant (t_k
/// grows with k), so the sum runs as plain loops over slices of `u` instead of testing both at
/// every sample: the same terms, `u + p` squared, in the same order.
fn credited_sum_of_squares(u: &[f64], schedule: &Schedule) -> f64 {
    let intervals = SAMPLES - 1;
    let pulse = RMS_CREDITED_PULSE;
    // The first k with `t_k >= t_s`, by the comparison `Pulse::torque_nm` makes.
    let first_at = |t_s: f64| {
        let mut k = ((t_s / SAMPLE_TIME_S) as usize).min(intervals);
        while k > 0 && sample_time_s(k - 1) >= t_s {
            k -= 1;
        }
        while k < intervals && sample_time_s(k) < t_s {
            k += 1;
        }
        k
    };
    let on = first_at(pulse.start_s)..first_at(pulse.end_s);
    let mut edges: Vec<usize> = [0, on.start, on.end, intervals]
        .into_iter()
        .chain(schedule.pauses().iter().map(|p| p.before).filter(|&k| k < intervals))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
        .windows(2)
        .flat_map(|piece| {
            let (first, end) = (piece[0], piece[1]);
            let shift = schedule.run_index(first) - first;
            let credit = if on.contains(&first) { pulse.amplitude_nm } else { 0.0 };
            u[first + shift..end + shift].iter().map(move |v| {
                let held = v + credit;
                held * held
            })
        })
        .sum()
}

impl Measure {
    /// The figure on a complete run of a model of `set` on `schedule`. Windows move with the
    /// events they follow ([`Schedule::window`]); T_MAX covers the whole run, pauses included;
    /// T_RMS is taken over the benchmark's 110 000 intervals, not the pauses (their torque
    /// only holds a constant load, which the pulse credit cancels, and counting them would
    /// dilute the RMS by a length that depends on the schedule).
    pub fn evaluate(self, trace: &Trace, set: ModelSet, schedule: &Schedule) -> f64 {
        let z = &trace.tool_position_mm;
        let u = &trace.motor_torque_nm;
        let window = |a, b| schedule.window(a, b);
        match self {
            ToolPeakToPeak { from_s, to_s } => peak_to_peak(&z[window(from_s, to_s)]),
            SettlingTime { from_s, until_s, centre } => {
                settling_time_s(z, window(from_s, until_s), centre.of(z), set.settling_band_mm())
            }
            Measure::TorquePeakToPeak { windows_s } => windows_s
                .iter()
                .map(|&(a, b)| peak_to_peak(&u[window(a, b)]))
                .fold(0.0, f64::max),
            Measure::TorquePeak => largest_magnitude(u),
            Measure::TorqueRms => {
                // The torque is held over each sample interval, so the integral is an exact sum
                // over the 110 000 intervals of [0, 55).
                let duration_s = sample_time_s(SAMPLES - 1);
                (credited_sum_of_squares(u, schedule) * SAMPLE_TIME_S / duration_s).sqrt()
            }
        }
    }
}

/// When a run's figure of a criterion happened, on the benchmark's clock
/// ([`Schedule::benchmark_time_s`]: a secret schedule's pauses do not show), s. What a reader
/// needs to find the figure in the traces:
/// - a peak-to-peak: the instants of its two extremes, in order;
/// - a settling time: the event's window start and the instant the tool settled;
/// - T_NOISE: the extremes in its worst quiet window; T_MAX: the peak, `from_s == to_s`;
/// - T_RMS: the whole run it is taken over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    pub from_s: f64,
    pub to_s: f64,
}

impl Measure {
    /// When [`Measure::evaluate`]'s figure `value` happened on this run ([`Span`]). Given the
    /// figure, finding it is a search for where the trace takes it, cheaper than a second
    /// evaluation.
    pub fn span(self, value: f64, trace: &Trace, schedule: &Schedule) -> Span {
        let z = &trace.tool_position_mm;
        let u = &trace.motor_torque_nm;
        let at = |j: usize| schedule.benchmark_time_s(j);
        let first_at = |values: &[f64], target: f64| values.iter().position(|&v| v == target).unwrap_or(0);
        // The first samples of a window's smallest and largest values, in order, as times.
        let extremes = |values: &[f64], window: std::ops::RangeInclusive<usize>| {
            let start = *window.start();
            let part = &values[window];
            let (lo, hi) = extreme_values(part);
            let (a, b) = (first_at(part, lo), first_at(part, hi));
            Span { from_s: at(start + a.min(b)), to_s: at(start + a.max(b)) }
        };
        match self {
            ToolPeakToPeak { from_s, to_s } => extremes(z, schedule.window(from_s, to_s)),
            SettlingTime { from_s, until_s, .. } => {
                // The instant is the figure's own: the window's start plus the settling time,
                // a whole number of samples.
                let start = *schedule.window(from_s, until_s).start();
                let settled = start + (value / SAMPLE_TIME_S).round() as usize;
                Span { from_s: at(start), to_s: at(settled) }
            }
            Measure::TorquePeakToPeak { windows_s } => {
                // The first window with the figure, as the figure's fold keeps it.
                let window = windows_s
                    .iter()
                    .map(|&(a, b)| schedule.window(a, b))
                    .find(|w| peak_to_peak(&u[w.clone()]) == value)
                    .unwrap_or_else(|| schedule.window(windows_s[0].0, windows_s[0].1));
                extremes(u, window)
            }
            Measure::TorquePeak => {
                let peak = u.iter().position(|v| v.abs() == value).unwrap_or(0);
                Span { from_s: at(peak), to_s: at(peak) }
            }
            Measure::TorqueRms => Span { from_s: 0.0, to_s: sample_time_s(SAMPLES - 1) },
        }
    }
}

/// The criteria of one run, indexed by [`Criterion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria([f64; Criterion::COUNT]);

impl Criteria {
    /// Evaluates a complete run on the given set's settling band, criterion by criterion as
    /// the table measures them.
    ///
    /// Panics if the trace is not complete: callers only score runs that ran to the end.
    pub fn of_run(trace: &Trace, set: ModelSet) -> Criteria {
        Self::of_run_on(trace, set, &Schedule::standard())
    }

    /// [`Criteria::of_run`] for a run on `schedule`.
    pub fn of_run_on(trace: &Trace, set: ModelSet, schedule: &Schedule) -> Criteria {
        assert_eq!(trace.tool_position_mm.len(), schedule.samples(), "criteria need a complete run");
        let mut c = Criteria([0.0; Criterion::COUNT]);
        for spec in &CRITERIA {
            c[spec.criterion] = spec.measure.evaluate(trace, set, schedule);
        }
        c
    }

    pub fn from_values(values: [f64; Criterion::COUNT]) -> Criteria {
        Criteria(values)
    }

    /// The values in table order.
    pub fn values(&self) -> &[f64; Criterion::COUNT] {
        &self.0
    }

    /// What each criterion adds to the cost, `0.702 * alpha_i * e_i`, in table order: the
    /// breakdown that explains a K (the cost is their sum up to rounding; [`cost`](Self::cost)
    /// is the figure).
    pub fn contributions(&self) -> Criteria {
        let mut c = *self;
        for k in Criterion::ALL {
            c[k] = COST_SCALE * k.weight() * self[k];
        }
        c
    }

    /// Each criterion's share of the cost (its contribution over K), in table order.
    pub fn shares(&self) -> Criteria {
        let k = self.cost();
        let mut c = self.contributions();
        for x in c.0.iter_mut() {
            *x = if k > 0.0 { *x / k } else { 0.0 };
        }
        c
    }

    /// `K = 0.702 * sum(alpha_i * e_i)`.
    pub fn cost(&self) -> f64 {
        COST_SCALE * Criterion::ALL.iter().map(|&c| c.weight() * self[c]).sum::<f64>()
    }

    /// Criterion by criterion, the maximum over several runs (how K1 and K2 are formed).
    pub fn worst_of<'a>(runs: impl IntoIterator<Item = &'a Criteria>) -> Option<Criteria> {
        runs.into_iter().copied().reduce(|a, b| {
            let mut m = a;
            for (x, y) in m.0.iter_mut().zip(b.0) {
                *x = x.max(y);
            }
            m
        })
    }
}

/// When each criterion's figure of one run happened ([`Span`]), indexed by [`Criterion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spans([Span; Criterion::COUNT]);

impl Spans {
    /// The spans of a complete run on `schedule` whose figures are `criteria`.
    pub fn of_run_on(trace: &Trace, criteria: &Criteria, schedule: &Schedule) -> Spans {
        Spans(std::array::from_fn(|i| CRITERIA[i].measure.span(criteria.0[i], trace, schedule)))
    }
}

impl Index<Criterion> for Spans {
    type Output = Span;
    fn index(&self, c: Criterion) -> &Span {
        &self.0[c.index()]
    }
}

/// Where a set's figure of a criterion came from: the model whose run gave the set's maximum
/// (the first in table order among equals) and when it happened in that run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Worst {
    pub model: crate::model::ModelId,
    pub span: Span,
}

impl Index<Criterion> for Criteria {
    type Output = f64;
    fn index(&self, c: Criterion) -> &f64 {
        &self.0[c.index()]
    }
}

impl IndexMut<Criterion> for Criteria {
    fn index_mut(&mut self, c: Criterion) -> &mut f64 {
        &mut self.0[c.index()]
    }
}

/// A sustained oscillation larger than this, peak to peak, is a limit cycle (SPEC §6).
pub const LIMIT_CYCLE_THRESHOLD_MM: f64 = 0.010;
/// The limit-cycle test looks at these consecutive one-second windows at the end of the run,
/// long after the last disturbance changes (48 s): all of them must exceed the threshold.
pub const LIMIT_CYCLE_WINDOWS_S: [(f64, f64); 3] = [(52.0, 53.0), (53.0, 54.0), (54.0, 55.0)];

/// The sustained peak-to-peak tool motion at the end of a complete run: the smallest of the
/// peak-to-peak values over [`LIMIT_CYCLE_WINDOWS_S`], mm. A decaying transient shrinks in the
/// last window; a limit cycle keeps its size in all of them.
pub fn sustained_oscillation_mm(trace: &Trace) -> f64 {
    sustained_oscillation_on(trace, &Schedule::standard())
}

/// [`sustained_oscillation_mm`] of a run on `schedule` (the windows are the run's last 3 s).
pub fn sustained_oscillation_on(trace: &Trace, schedule: &Schedule) -> f64 {
    let z = &trace.tool_position_mm;
    let last = schedule.samples() - 1;
    LIMIT_CYCLE_WINDOWS_S
        .iter()
        .map(|&(a, b)| peak_to_peak(&z[schedule.run_index_of_s(a)..=schedule.run_index_of_s(b).min(last)]))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// T_RMS's sum by its definition: every interval's held torque with its credit, in order.
    fn credited_sum_of_squares_by_definition(u: &[f64], schedule: &Schedule) -> f64 {
        (0..SAMPLES - 1)
            .map(|k| {
                let held = u[schedule.run_index(k)] + RMS_CREDITED_PULSE.torque_nm(sample_time_s(k));
                held * held
            })
            .sum()
    }

    /// On the standard schedule and with pauses before, inside and at the edges of the credited
    /// pulse, the sum in pieces is the definition's to the bit.
    #[test]
    fn the_rms_sum_in_pieces_is_the_definition_s_sum() {
        use crate::schedule::{PAUSE_POINTS_S, Pause};
        let every_point = Schedule::with_pauses(
            PAUSE_POINTS_S.iter().enumerate().map(|(i, &t)| Pause { before: crate::scenario::sample_index(t), samples: 37 * (i + 1) }),
        )
        .expect("pauses at the pause points");
        let some = Schedule::with_pauses([Pause { before: crate::scenario::sample_index(10.5), samples: 2000 }]).expect("one pause");
        for schedule in [Schedule::standard(), every_point, some] {
            // A torque with zeros of both signs, so that `u + 0.0` is exercised too.
            let u: Vec<f64> = (0..schedule.samples())
                .map(|k| match k % 7 {
                    0 => 0.0,
                    1 => -0.0,
                    _ => 15.0 * (k as f64 * 1e-3).sin() - 2.0,
                })
                .collect();
            assert_eq!(
                credited_sum_of_squares(&u, &schedule).to_bits(),
                credited_sum_of_squares_by_definition(&u, &schedule).to_bits(),
                "{:?}",
                schedule.pauses()
            );
        }
    }

    #[test]
    fn window_edges_follow_the_original_grid() {
        // e2 "[5, 10.5)" runs from 4.9995 s to 10.4995 s.
        assert_eq!(window(5.0, 10.5), 9999..=20999);
        // e1 starts at 0; e8 ends at 54.9995 s.
        assert_eq!(window(0.0, 5.0), 0..=9999);
        assert_eq!(window(43.0, 55.0), 85999..=109999);
        // torque noise uses [23.9995, 24.9995].
        assert_eq!(window(24.0, 25.0), 47999..=49999);
    }

    #[test]
    fn settling_time_counts_to_the_first_sample_after_the_last_one_outside_the_band() {
        let z = [5.0, 5.0, 0.0, 0.2, 0.0, 0.0];
        // Window 1..=5: last outside is index 3 (|0.2| > 0.1), so it settles at index 4.
        assert!((settling_time_s(&z, 1..=5, 0.0, 0.1) - 3.0 * SAMPLE_TIME_S).abs() < 1e-15);
        assert_eq!(settling_time_s(&z, 4..=5, 0.0, 0.1), 0.0);
    }

    #[test]
    fn the_published_nominal_cost_follows_from_the_published_criteria() {
        // SPEC §8's noise-free nominal criteria give its K of 80.0034.
        let c = Criteria::from_values([
            9.7512, 5.51683, 3.80336, 2.46981, 9.09308, 6.26752, 2.86657, 2.09194, 1.2165, 1.108,
            1.1975, 1.173, 3e-05, 7.8392, 1.10134,
        ]);
        assert!((c.cost() - 80.0034).abs() < 1e-3, "{}", c.cost());
    }

    #[test]
    fn the_interleaved_extremes_are_the_folds_in_order_bit_for_bit() {
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let specials = [0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e-310, -1e-310];
        for len in 0..40 {
            for case in 0..60 {
                let values: Vec<f64> = (0..len)
                    .map(|i| {
                        let r = next();
                        match case % 6 {
                            // Zeros of both signs only, or mixed with values and specials.
                            0 => if r < 0.0 { -0.0 } else { 0.0 },
                            1 => specials[(i + case) % specials.len()],
                            2 if r.abs() < 0.2 => specials[i % 2],
                            _ => r,
                        }
                    })
                    .collect();
                let fold = values.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
                assert_eq!(peak_to_peak(&values).to_bits(), peak_to_peak_in_order(&values).to_bits(), "{values:?}");
                assert_eq!(largest_magnitude(&values).to_bits(), fold.to_bits(), "{values:?}");
            }
        }
    }

    /// A run at rest but for a few marked samples: a tool swing in e2's window, a torque peak,
    /// a late excursion after the tool step, and torque ripple in the second quiet window.
    fn marked_run(schedule: &Schedule) -> Trace {
        let n = schedule.samples();
        let at = |t: f64| schedule.run_index_of_s(t);
        let mut z = vec![0.0; n];
        let mut u = vec![0.0; n];
        z[at(6.25)] = 3.0;
        z[at(6.0)] = -1.0;
        z[at(29.0)] = 0.5;
        u[at(12.0)] = -7.5;
        u[at(54.5)] = 0.8;
        u[at(54.25)] = -0.4;
        Trace { tool_position_mm: z, motor_torque_nm: u, motor_angle_rad: vec![0.0; n], gear_deflection_rad: vec![0.0; n] }
    }

    #[test]
    fn each_figure_says_when_it_happened_on_the_benchmark_s_clock() {
        use crate::schedule::Pause;
        let paused = Schedule::with_pauses([
            Pause { before: crate::scenario::sample_index(5.0), samples: 1234 },
            Pause { before: crate::scenario::sample_index(27.0), samples: 77 },
        ])
        .unwrap();
        for schedule in [Schedule::standard(), paused] {
            let run = marked_run(&schedule);
            let criteria = Criteria::of_run_on(&run, ModelSet::M1, &schedule);
            let spans = Spans::of_run_on(&run, &criteria, &schedule);
            let span = |c: Criterion| (spans[c].from_s, spans[c].to_s);
            // A peak-to-peak: its two extremes in order (the trough at 6 s, the peak at 6.25 s).
            assert_eq!(span(Criterion::E2), (6.0, 6.25));
            // A settling time: from its window's start (the last sample before the event) to the
            // first sample after the last one outside the band (at 29 s, against z(55 s) = 0).
            assert_eq!(span(Criterion::Ts3), (27.4995, 29.0005));
            // At rest throughout: settled at its window's start.
            assert_eq!(span(Criterion::Ts1), (0.4995, 0.4995));
            assert_eq!(span(Criterion::TMax), (12.0, 12.0));
            assert_eq!(span(Criterion::TNoise), (54.25, 54.5));
            assert_eq!(span(Criterion::TRms), (0.0, 55.0));
        }
    }

    #[test]
    fn worst_of_takes_the_maximum_criterion_by_criterion() {
        let mut a = Criteria([1.0; Criterion::COUNT]);
        let mut b = Criteria([1.0; Criterion::COUNT]);
        a[Criterion::E1] = 3.0;
        b[Criterion::TRms] = 2.0;
        let w = Criteria::worst_of([&a, &b]).unwrap();
        assert_eq!(w[Criterion::E1], 3.0);
        assert_eq!(w[Criterion::TRms], 2.0);
        assert_eq!(w[Criterion::E2], 1.0);
    }
}
