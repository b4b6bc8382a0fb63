//! The benchmark's fixed scenario: the time grid (SPEC §3) and the disturbance torques w and v
//! (SPEC §4), the same in every run. A run's timeline may insert quiet pauses between the
//! phases ([`crate::schedule`]); the tables here are built for a schedule.

use crate::schedule::{IntervalSource, Schedule};

/// Sample time, s.
pub const SAMPLE_TIME_S: f64 = 0.5e-3;
/// Length of a run, s.
pub const DURATION_S: f64 = 55.0;
/// Samples in a run, `t = 0, Ts, …, 55 s` (110 001 of them).
pub const SAMPLES: usize = 110_001;
/// The judge clamps every controller torque to ±this, Nm.
pub const TORQUE_LIMIT_NM: f64 = 20.0;

/// The sample instant `t_k`, s. Computed from the index, never accumulated, so it is exact to
/// the last bit for every k.
#[inline(always)]
pub fn sample_time_s(k: usize) -> f64 {
    k as f64 * SAMPLE_TIME_S
}

/// The index of the sample at `t_s` (which must lie on the grid), for window edges.
pub fn sample_index(t_s: f64) -> usize {
    (t_s / SAMPLE_TIME_S).round() as usize
}

/// A step of +A at t1 and −A at t2 (t2 = ∞ for a step that never ends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    pub amplitude_nm: f64,
    pub start_s: f64,
    pub end_s: f64,
}

impl Pulse {
    #[inline(always)]
    pub fn torque_nm(&self, t_s: f64) -> f64 {
        if t_s >= self.start_s && t_s < self.end_s { self.amplitude_nm } else { 0.0 }
    }

    /// The limit from the left at `t_s`: what an integration step that ends at `t_s` must see.
    #[inline(always)]
    pub fn torque_before_nm(&self, t_s: f64) -> f64 {
        if t_s > self.start_s && t_s <= self.end_s { self.amplitude_nm } else { 0.0 }
    }
}

/// A linear chirp from f1 to f2 over [T1, T2): `A sin(tau (2 pi f1 + pi (f2 - f1) tau / (T2 - T1)))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chirp {
    pub amplitude_nm: f64,
    pub start_hz: f64,
    pub end_hz: f64,
    pub start_s: f64,
    pub end_s: f64,
}

impl Chirp {
    pub fn torque_nm(&self, t_s: f64) -> f64 {
        if t_s < self.start_s || t_s >= self.end_s {
            return 0.0;
        }
        let tau = t_s - self.start_s;
        let phase = tau
            * (2.0 * std::f64::consts::PI * self.start_hz
                + std::f64::consts::PI * (self.end_hz - self.start_hz) * tau
                    / (self.end_s - self.start_s));
        // libm's, not the platform's: the same bits on every processor (see Cargo.toml).
        self.amplitude_nm * libm::sin(phase)
    }
}

/// One disturbance signal: a sum of pulses and chirps.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    pub pulses: Vec<Pulse>,
    pub chirps: Vec<Chirp>,
}

impl Disturbance {
    pub fn torque_nm(&self, t_s: f64) -> f64 {
        self.pulses.iter().map(|p| p.torque_nm(t_s)).sum::<f64>()
            + self.chirps.iter().map(|c| c.torque_nm(t_s)).sum::<f64>()
    }

    /// The limit from the left: the pulses' edges all fall on sample instants, and a step that
    /// ends at an edge must not see the torque that only starts there.
    pub fn torque_before_nm(&self, t_s: f64) -> f64 {
        self.pulses.iter().map(|p| p.torque_before_nm(t_s)).sum::<f64>()
            + self.chirps.iter().map(|c| c.torque_nm(t_s)).sum::<f64>()
    }

    /// The last instant at which the signal changes; after it, it is constant.
    pub fn last_change_s(&self) -> f64 {
        let pulses = self.pulses.iter().map(|p| if p.end_s.is_finite() { p.end_s } else { p.start_s });
        let chirps = self.chirps.iter().map(|c| c.end_s);
        pulses.chain(chirps).fold(0.0, f64::max)
    }
}

const fn pulse(amplitude_nm: f64, start_s: f64, end_s: f64) -> Pulse {
    Pulse { amplitude_nm, start_s, end_s }
}

/// The benchmark's chirps all sweep 15 Hz down to 2 Hz with amplitude 1.5 Nm over 5 s.
const fn chirp(start_s: f64, end_s: f64) -> Chirp {
    Chirp { amplitude_nm: 1.5, start_hz: 15.0, end_hz: 2.0, start_s, end_s }
}

/// The motor disturbance torque w (SPEC §4).
pub fn motor_disturbance() -> Disturbance {
    Disturbance {
        pulses: vec![
            pulse(3.5, 5.0, 5.5),
            pulse(3.5, 6.0, 25.0),
            pulse(7.0, 25.0, f64::INFINITY),
            pulse(4.5, 32.0, 32.5),
        ],
        chirps: vec![chirp(16.5, 21.5), chirp(43.0, 48.0)],
    }
}

/// The tool disturbance torque v (SPEC §4).
pub fn tool_disturbance() -> Disturbance {
    Disturbance {
        pulses: vec![
            pulse(5.0, 0.0, 0.5),
            pulse(-7.0, 25.0, f64::INFINITY),
            pulse(5.0, 27.0, 27.5),
        ],
        chirps: vec![chirp(10.5, 15.5), chirp(37.0, 42.0)],
    }
}

/// The intervals `[a, b)` in which both disturbances are constant (between two pulse edges, with
/// no chirp running), in time order: where a stable loop must come to rest. The last one ends
/// at the end of the run.
pub fn quiet_intervals_s() -> Vec<(f64, f64)> {
    let signals = [motor_disturbance(), tool_disturbance()];
    let mut edges = vec![0.0, DURATION_S];
    let mut chirping = Vec::new();
    for d in &signals {
        for p in &d.pulses {
            edges.push(p.start_s);
            if p.end_s.is_finite() {
                edges.push(p.end_s);
            }
        }
        for c in &d.chirps {
            edges.extend([c.start_s, c.end_s]);
            chirping.push((c.start_s, c.end_s));
        }
    }
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    edges
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|&(a, b)| !chirping.iter().any(|&(c0, c1)| a < c1 && b > c0))
        .collect()
}

/// The motor pulse p(t) that T_RMS credits (3.5 Nm on [6, 25)): holding that load costs nothing.
pub const RMS_CREDITED_PULSE: Pulse = pulse(3.5, 6.0, 25.0);

/// Both disturbances tabulated on the integrator's half-sub-step grid, computed once and shared
/// by every run: the chirps' `sin` would otherwise dominate the inner loop.
#[derive(Debug, Clone)]
pub struct DisturbanceTable {
    substeps: usize,
    /// Per sample interval `[t_k, t_k+1)`, `(w, v)` at `t_k + j h / 2` for `j < 2 * substeps`,
    /// then their limit from the left at `t_k+1` (`j = 2 * substeps`).
    values: Vec<(f64, f64)>,
}

impl DisturbanceTable {
    /// The table of the standard schedule.
    pub fn new(substeps: usize) -> Self {
        Self::for_schedule(substeps, &Schedule::standard())
    }

    /// The table of a run on `schedule`: the benchmark's values, each pause interval a repeat of
    /// the constant interval before its event (see [`crate::schedule`]).
    pub fn for_schedule(substeps: usize, schedule: &Schedule) -> Self {
        assert!(substeps >= 1, "at least one integrator step per sample");
        let w = motor_disturbance();
        let v = tool_disturbance();
        let half_steps = 2 * substeps;
        let half_step = SAMPLE_TIME_S / half_steps as f64;
        let mut values = Vec::with_capacity((schedule.samples() - 1) * (half_steps + 1));
        for source in schedule.interval_sources() {
            let IntervalSource::Benchmark(k) = source else {
                values.extend(std::iter::repeat_n((0.0, 0.0), half_steps + 1));
                continue;
            };
            let t_k = sample_time_s(k);
            for j in 0..half_steps {
                let t = t_k + j as f64 * half_step;
                values.push((w.torque_nm(t), v.torque_nm(t)));
            }
            let t_next = sample_time_s(k + 1);
            values.push((w.torque_before_nm(t_next), v.torque_before_nm(t_next)));
        }
        DisturbanceTable { substeps, values }
    }

    /// Samples of the run the table drives (one more than its intervals).
    pub fn samples(&self) -> usize {
        self.values.len() / (2 * self.substeps + 1) + 1
    }

    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The `2 * substeps + 1` values `(w, v)` that drive the interval `[t_k, t_k+1)`.
    #[inline(always)]
    pub fn interval(&self, k: usize) -> &[(f64, f64)] {
        let n = 2 * self.substeps + 1;
        &self.values[k * n..(k + 1) * n]
    }
}

/// One sample interval's disturbances as the exact integrator takes them: over `[t_k, t_k+1)`,
/// with `tau = (t - t_k) / Ts` in `[0, 1)`, `w(t) = motor_nm + motor_ramp_nm * tau` and likewise
/// for v.
///
/// The pulses are exact: every pulse edge falls on a sample instant, so a pulse is constant
/// within a sample. The chirps vary within a sample and are replaced by the straight line with
/// the same integral and the same first moment over the interval (a first-order hold fitted by
/// moments): the plant's response to an input over one sample is, to first order in the
/// kernel's variation, a function of exactly those two numbers, so the error is of the order of
/// a cubic fit's (about 1e-9 of the chirp's effect; `tests/it/discretisation.rs` measures it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeldDisturbance {
    /// w at the start of the interval (its line's value at `tau = 0`), Nm.
    pub motor_nm: f64,
    /// w's change over the interval along the line, Nm.
    pub motor_ramp_nm: f64,
    /// v at the start of the interval, Nm.
    pub tool_nm: f64,
    /// v's change over the interval, Nm.
    pub tool_ramp_nm: f64,
}

/// Gauss–Legendre nodes and weights on [0, 1], five points: exact for polynomials of degree 9;
/// a chirp turns by at most 0.05 rad in a sample, so its moments are exact to rounding.
const GAUSS_5: [(f64, f64); 5] = [
    (0.046_910_077_030_668, 0.118_463_442_528_094_54),
    (0.230_765_344_947_158_45, 0.239_314_335_249_683_23),
    (0.5, 0.284_444_444_444_444_44),
    (0.769_234_655_052_841_6, 0.239_314_335_249_683_23),
    (0.953_089_922_969_332, 0.118_463_442_528_094_54),
];

impl Disturbance {
    /// The signal over `[t_k, t_k+1)` as a line `(value at tau = 0, change over the interval)`:
    /// the pulses as held at the interval's middle, the chirps fitted by their integral and
    /// first moment (see [`HeldDisturbance`]).
    pub fn held_over_sample(&self, k: usize) -> (f64, f64) {
        let t_k = sample_time_s(k);
        let middle = t_k + 0.5 * SAMPLE_TIME_S;
        let held: f64 = self.pulses.iter().map(|p| p.torque_nm(middle)).sum();
        let (mut m0, mut m1) = (0.0, 0.0);
        for c in self.chirps.iter().filter(|c| middle >= c.start_s && middle < c.end_s) {
            for (tau, weight) in GAUSS_5 {
                let f = c.torque_nm(t_k + tau * SAMPLE_TIME_S);
                m0 += weight * f;
                m1 += weight * tau * f;
            }
        }
        // a + b/2 = m0 and a/2 + b/3 = m1.
        let ramp = 12.0 * (m1 - 0.5 * m0);
        (held + (m0 - 0.5 * ramp), ramp)
    }
}

/// Both disturbances per sample interval as [`HeldDisturbance`]s, computed once and shared by
/// every run of the exact integrator.
#[derive(Debug, Clone)]
pub struct HeldDisturbanceTable {
    samples: Vec<HeldDisturbance>,
}

impl HeldDisturbanceTable {
    /// The table of the standard schedule.
    pub fn new() -> Self {
        Self::for_schedule(&Schedule::standard())
    }

    /// The table of a run on `schedule` (see [`DisturbanceTable::for_schedule`]).
    pub fn for_schedule(schedule: &Schedule) -> Self {
        let benchmark = Self::standard();
        if schedule.is_standard() {
            return HeldDisturbanceTable::clone(benchmark);
        }
        let benchmark = &benchmark.samples;
        let samples = schedule
            .interval_sources()
            .map(|source| match source {
                IntervalSource::Benchmark(k) => benchmark[k],
                IntervalSource::Rest => HeldDisturbance::default(),
            })
            .collect();
        HeldDisturbanceTable { samples }
    }

    /// The table of the standard schedule, computed once per process and shared (the chirps'
    /// moments take a few milliseconds; every judge of the standard schedule uses this one).
    pub fn standard() -> &'static HeldDisturbanceTable {
        static STANDARD: std::sync::OnceLock<HeldDisturbanceTable> = std::sync::OnceLock::new();
        if let Some(table) = STANDARD.get() {
            return table;
        }
        // Computed outside `get_or_init`: the rayon tasks below must never run inside the
        // once-cell's initialiser, where a worker that steals a task calling `standard()` again
        // would wait on itself. Two first callers at once both compute it; one table is kept.
        let table = {
            use rayon::prelude::*;
            let (w, v) = (motor_disturbance(), tool_disturbance());
            // Each interval on its own (collected in order): the same values on any thread count.
            let samples = (0..SAMPLES - 1)
                .into_par_iter()
                .map(|k| {
                    let (motor_nm, motor_ramp_nm) = w.held_over_sample(k);
                    let (tool_nm, tool_ramp_nm) = v.held_over_sample(k);
                    HeldDisturbance { motor_nm, motor_ramp_nm, tool_nm, tool_ramp_nm }
                })
                .collect();
            HeldDisturbanceTable { samples }
        };
        STANDARD.get_or_init(|| table)
    }

    /// Samples of the run the table drives (one more than its intervals).
    pub fn samples(&self) -> usize {
        self.samples.len() + 1
    }

    /// What drives the interval `[t_k, t_k+1)`.
    #[inline(always)]
    pub fn interval(&self, k: usize) -> &HeldDisturbance {
        &self.samples[k]
    }
}

impl Default for HeldDisturbanceTable {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_has_110001_samples_ending_at_55_s() {
        assert_eq!(sample_time_s(SAMPLES - 1), DURATION_S);
        assert_eq!(sample_index(4.9995), 9999);
    }

    #[test]
    fn motor_disturbance_matches_section_4() {
        let w = motor_disturbance();
        assert_eq!(w.torque_nm(4.9999), 0.0);
        assert_eq!(w.torque_nm(5.0), 3.5);
        assert_eq!(w.torque_nm(5.5), 0.0);
        assert_eq!(w.torque_nm(6.0), 3.5);
        assert_eq!(w.torque_nm(25.0), 7.0);
        assert_eq!(w.torque_nm(32.2), 11.5);
        assert_eq!(w.torque_nm(54.0), 7.0);
        // The chirp starts at zero phase and sweeps down from 15 Hz.
        assert_eq!(w.torque_nm(16.5), 3.5);
        let quarter_period = 1.0 / 15.0 / 4.0;
        assert!((w.torque_nm(16.5 + quarter_period) - 3.5 - 1.5).abs() < 0.01);
        assert_eq!(w.last_change_s(), 48.0);
    }

    #[test]
    fn tool_disturbance_matches_section_4() {
        let v = tool_disturbance();
        assert_eq!(v.torque_nm(0.0), 5.0);
        assert_eq!(v.torque_nm(0.5), 0.0);
        assert_eq!(v.torque_nm(25.0), -7.0);
        assert_eq!(v.torque_nm(27.2), -2.0);
        assert_eq!(v.torque_nm(42.0), -7.0);
        assert_eq!(v.last_change_s(), 42.0);
    }

    #[test]
    fn the_disturbances_are_constant_between_the_edges_of_section_4() {
        let quiet = quiet_intervals_s();
        let expected = [
            (0.0, 0.5), (0.5, 5.0), (5.0, 5.5), (5.5, 6.0), (6.0, 10.5), (15.5, 16.5), (21.5, 25.0),
            (25.0, 27.0), (27.0, 27.5), (27.5, 32.0), (32.0, 32.5), (32.5, 37.0), (42.0, 43.0),
            (48.0, 55.0),
        ];
        assert_eq!(quiet, expected);
        let (w, v) = (motor_disturbance(), tool_disturbance());
        for (a, b) in quiet {
            let mut t = a;
            while t < b {
                assert_eq!(w.torque_nm(t), w.torque_nm(a), "w changes at {t} in [{a}, {b})");
                assert_eq!(v.torque_nm(t), v.torque_nm(a), "v changes at {t} in [{a}, {b})");
                t += 0.01;
            }
        }
    }

    #[test]
    fn chirp_instantaneous_frequency_falls_linearly_from_f1_to_f2() {
        // d(phase)/dt = 2 pi (f1 + (f2 - f1) tau / T): 2 Hz at the end.
        let c = chirp(0.0, 5.0);
        let phase = |t: f64| t * (2.0 * std::f64::consts::PI * 15.0 + std::f64::consts::PI * (2.0 - 15.0) * t / 5.0);
        let f_end = (phase(4.9999) - phase(4.9998)) / 1e-4 / (2.0 * std::f64::consts::PI);
        assert!((f_end - 2.0).abs() < 1e-3);
        assert_eq!(c.torque_nm(5.0), 0.0);
    }

    #[test]
    fn the_held_line_of_a_pulse_interval_is_the_pulse_and_of_a_chirp_has_its_moments() {
        let w = motor_disturbance();
        // [5, 5.5) holds 3.5 Nm: the first interval of it and the one before.
        assert_eq!(w.held_over_sample(sample_index(5.0)), (3.5, 0.0));
        assert_eq!(w.held_over_sample(sample_index(5.0) - 1), (0.0, 0.0));
        assert_eq!(w.held_over_sample(sample_index(5.5) - 1), (3.5, 0.0));
        assert_eq!(w.held_over_sample(sample_index(5.5)), (0.0, 0.0));
        // In a chirp: the line's integral and first moment are the signal's (fine midpoint sums).
        for k in [sample_index(16.5), sample_index(17.123), sample_index(21.5) - 1] {
            let (a, b) = w.held_over_sample(k);
            let n = 20_000;
            let (mut m0, mut m1) = (0.0, 0.0);
            for i in 0..n {
                let tau = (i as f64 + 0.5) / n as f64;
                let f = w.torque_nm(sample_time_s(k) + tau * SAMPLE_TIME_S);
                m0 += f / n as f64;
                m1 += tau * f / n as f64;
            }
            assert!((a + b / 2.0 - m0).abs() < 1e-9, "k {k}: {} vs {m0}", a + b / 2.0);
            assert!((a / 2.0 + b / 3.0 - m1).abs() < 1e-9, "k {k}");
            // And the line is close to the signal itself: the chirp is nearly straight over 0.5 ms.
            let t = sample_time_s(k);
            assert!((a - w.torque_nm(t)).abs() < 1e-3 && (a + b - w.torque_nm(t + SAMPLE_TIME_S)).abs() < 1e-3);
        }
        let table = HeldDisturbanceTable::new();
        assert_eq!(table.interval(0).tool_nm, 5.0);
        assert_eq!(table.interval(SAMPLES - 2).motor_nm, 7.0);
        assert_eq!(table.interval(SAMPLES - 2).tool_nm, -7.0);
    }
}
