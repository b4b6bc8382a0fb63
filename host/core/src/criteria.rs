//! The fifteen criteria of one run and the run cost K (SPEC §5–§6), and the limit-cycle test
//! that completes the stability verdict.
//!
//! Window edges follow the original evaluation on the 0.5 ms grid: a window "[a, b)" runs from
//! the last sample before a to the last sample before b.

use std::ops::{Index, IndexMut};

use crate::closed_loop::Trace;
use crate::model::ModelSet;
use crate::scenario::{RMS_CREDITED_PULSE, SAMPLE_TIME_S, SAMPLES, sample_index, sample_time_s};

/// The scale factor in front of every run cost: `K = 0.702 * sum(alpha_i * e_i)`.
pub const COST_SCALE: f64 = 0.702;

/// One of the fifteen criteria.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Criterion {
    E1,
    E2,
    E3,
    E4,
    E5,
    E6,
    E7,
    E8,
    Ts1,
    Ts2,
    Ts3,
    Ts4,
    TNoise,
    TMax,
    TRms,
}

impl Criterion {
    pub const ALL: [Criterion; 15] = [
        Criterion::E1,
        Criterion::E2,
        Criterion::E3,
        Criterion::E4,
        Criterion::E5,
        Criterion::E6,
        Criterion::E7,
        Criterion::E8,
        Criterion::Ts1,
        Criterion::Ts2,
        Criterion::Ts3,
        Criterion::Ts4,
        Criterion::TNoise,
        Criterion::TMax,
        Criterion::TRms,
    ];

    pub const SETTLING_TIMES: [Criterion; 4] =
        [Criterion::Ts1, Criterion::Ts2, Criterion::Ts3, Criterion::Ts4];

    /// The weight alpha in the run cost.
    pub fn weight(self) -> f64 {
        use Criterion::*;
        match self {
            E1 | E5 => 1.0,
            E2 | E3 | E6 | E7 => 2.0,
            E4 | E8 => 4.0,
            Ts1 | Ts2 | Ts3 | Ts4 => 4.0,
            TNoise | TMax => 2.0,
            TRms => 5.0,
        }
    }

    /// The stable machine-readable name (`e1`, `ts3`, `t_noise`, …) used in every JSON output.
    pub fn key(self) -> &'static str {
        use Criterion::*;
        match self {
            E1 => "e1",
            E2 => "e2",
            E3 => "e3",
            E4 => "e4",
            E5 => "e5",
            E6 => "e6",
            E7 => "e7",
            E8 => "e8",
            Ts1 => "ts1",
            Ts2 => "ts2",
            Ts3 => "ts3",
            Ts4 => "ts4",
            TNoise => "t_noise",
            TMax => "t_max",
            TRms => "t_rms",
        }
    }

    /// The heading the original report printed (the key, but for the capitalised ones).
    pub fn heading(self) -> &'static str {
        use Criterion::*;
        match self {
            Ts1 => "Ts1",
            Ts2 => "Ts2",
            Ts3 => "Ts3",
            Ts4 => "Ts4",
            TNoise => "T_NOISE",
            TMax => "T_MAX",
            TRms => "T_RMS",
            _ => self.key(),
        }
    }

    pub fn unit(self) -> &'static str {
        use Criterion::*;
        match self {
            E1 | E2 | E3 | E4 | E5 | E6 | E7 | E8 => "mm",
            Ts1 | Ts2 | Ts3 | Ts4 => "s",
            TNoise | TMax | TRms => "Nm",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Peak-to-peak windows of the tool position, `[a, b)` in s (e8's "[43, 55]" also ends at the
/// last sample before 55 s, as the original evaluated it).
pub const PEAK_TO_PEAK_WINDOWS_S: [(Criterion, f64, f64); 8] = [
    (Criterion::E1, 0.0, 5.0),
    (Criterion::E2, 5.0, 10.5),
    (Criterion::E3, 10.5, 16.5),
    (Criterion::E4, 16.5, 25.0),
    (Criterion::E5, 27.0, 32.0),
    (Criterion::E6, 32.0, 37.0),
    (Criterion::E7, 37.0, 43.0),
    (Criterion::E8, 43.0, 55.0),
];

/// Settling windows `[start, look-until)` in s, and whether the band is centred on z(55).
const SETTLING_WINDOWS_S: [(Criterion, f64, f64, bool); 4] = [
    (Criterion::Ts1, 0.5, 5.0, false),
    (Criterion::Ts2, 6.0, 10.5, false),
    (Criterion::Ts3, 27.5, 32.0, true),
    (Criterion::Ts4, 32.5, 37.0, true),
];

/// Torque-noise windows `[a, b)` in s.
const TORQUE_NOISE_WINDOWS_S: [(f64, f64); 2] = [(24.0, 25.0), (54.0, 55.0)];

/// Sample indices `first..=last` of the window "[a, b)".
fn window(a_s: f64, b_s: f64) -> std::ops::RangeInclusive<usize> {
    sample_index(a_s).saturating_sub(1)..=sample_index(b_s) - 1
}

fn peak_to_peak(values: &[f64]) -> f64 {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    hi - lo
}

/// Time from the window's start to the first sample after the last one outside the band.
fn settling_time_s(z_mm: &[f64], window: std::ops::RangeInclusive<usize>, centre_mm: f64, band_mm: f64) -> f64 {
    // rposition counts from the window's start, so `last_outside + 1` samples have elapsed.
    match z_mm[window].iter().rposition(|z| (z - centre_mm).abs() > band_mm) {
        Some(last_outside) => (last_outside + 1) as f64 * SAMPLE_TIME_S,
        None => 0.0,
    }
}

/// The fifteen criteria of one run, indexed by [`Criterion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria([f64; 15]);

impl Criteria {
    /// Evaluates a complete run on the given set's settling band.
    ///
    /// Panics if the trace is not complete: callers only score runs that ran to the end.
    pub fn of_run(trace: &Trace, set: ModelSet) -> Criteria {
        let z = &trace.tool_position_mm;
        let u = &trace.motor_torque_nm;
        assert_eq!(z.len(), SAMPLES, "criteria need a complete run");
        let mut c = Criteria([0.0; 15]);

        for (criterion, a, b) in PEAK_TO_PEAK_WINDOWS_S {
            c[criterion] = peak_to_peak(&z[window(a, b)]);
        }

        let final_value_mm = z[SAMPLES - 1];
        let band_mm = set.settling_band_mm();
        for (criterion, a, b, around_final) in SETTLING_WINDOWS_S {
            let centre = if around_final { final_value_mm } else { 0.0 };
            c[criterion] = settling_time_s(z, window(a, b), centre, band_mm);
        }

        c[Criterion::TNoise] = TORQUE_NOISE_WINDOWS_S
            .iter()
            .map(|&(a, b)| peak_to_peak(&u[window(a, b)]))
            .fold(0.0, f64::max);
        c[Criterion::TMax] = u.iter().fold(0.0, |m: f64, v| m.max(v.abs()));

        // The torque is held over each sample interval, so the integral is an exact sum over
        // the 110 000 intervals of [0, 55).
        let duration_s = sample_time_s(SAMPLES - 1);
        let sum_sq: f64 = u[..SAMPLES - 1]
            .iter()
            .enumerate()
            .map(|(k, &u)| {
                let held = u + RMS_CREDITED_PULSE.torque_nm(sample_time_s(k));
                held * held
            })
            .sum();
        c[Criterion::TRms] = (sum_sq * SAMPLE_TIME_S / duration_s).sqrt();
        c
    }

    pub fn from_values(values: [f64; 15]) -> Criteria {
        Criteria(values)
    }

    pub fn values(&self) -> &[f64; 15] {
        &self.0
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
    let z = &trace.tool_position_mm;
    LIMIT_CYCLE_WINDOWS_S
        .iter()
        .map(|&(a, b)| peak_to_peak(&z[sample_index(a)..=sample_index(b).min(SAMPLES - 1)]))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn worst_of_takes_the_maximum_criterion_by_criterion() {
        let mut a = Criteria([1.0; 15]);
        let mut b = Criteria([1.0; 15]);
        a[Criterion::E1] = 3.0;
        b[Criterion::TRms] = 2.0;
        let w = Criteria::worst_of([&a, &b]).unwrap();
        assert_eq!(w[Criterion::E1], 3.0);
        assert_eq!(w[Criterion::TRms], 2.0);
        assert_eq!(w[Criterion::E2], 1.0);
    }
}
