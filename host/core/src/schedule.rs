//! The timeline of a run: the benchmark's standard schedule (SPEC §4, 110 001 samples), or the
//! same sequence of disturbance phases with quiet pauses of whole samples inserted before some
//! of its events.
//!
//! A pause is time at constant disturbance: before each pause point the disturbances have been
//! constant for at least a second ([`PAUSE_POINTS_S`] are the starts of the phases that follow
//! a quiet interval), and the pause lets that quiet interval run longer. A time-invariant
//! controller cannot tell: its loop simply rests longer before the next event, and every
//! scoring window moves with the event it follows, keeping its length. A controller keyed to
//! the sample count (a feed-forward of the published schedule, a canceller of the published
//! noise, a trick timed to the torque-noise windows) meets the events at the wrong time.
//!
//! The mapping is the whole definition: the benchmark's sample `m` is the run's sample
//! [`Schedule::run_index`]`(m)`; the pauses are the run's other samples, each driven like the
//! benchmark's last interval before the event it precedes (all zeros before the first event).

use crate::scenario::{SAMPLE_TIME_S, SAMPLES, sample_index};

/// The events a pause may precede, s: the start of the run (before the tool pulse at 0 s), and
/// every phase start that follows at least a second of constant disturbances (the motor pulse
/// at 5 s, the chirps at 10.5, 16.5, 37 and 43 s, the steps at 25 and 27 s, the motor pulse at
/// 32 s). A pause never falls inside a pulse or a chirp: their shapes are the benchmark's. The
/// motor step at 6 s is not a pause point: it comes 0.5 s after the pulse before it, when the
/// loop is still moving, and a pause there would change the step's response (Ts2 by 0.07 s
/// for the example PID), not just its timing.
pub const PAUSE_POINTS_S: [f64; 9] = [0.0, 5.0, 10.5, 16.5, 25.0, 27.0, 32.0, 37.0, 43.0];

/// A pause of `samples` samples before the benchmark's sample `before` (an event).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Pause {
    /// The benchmark sample index of the event the pause precedes.
    pub before: usize,
    pub samples: usize,
}

/// Why a schedule could not be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScheduleError {
    #[error("a pause must precede one of the pause points {PAUSE_POINTS_S:?} s; sample {0} is none of them")]
    NotAPausePoint(usize),
    #[error("two pauses precede sample {0}")]
    Repeated(usize),
}

/// The timeline of a run. [`Schedule::standard`] is the benchmark's own.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct Schedule {
    /// Sorted by `before`, non-empty pauses only.
    pauses: Vec<Pause>,
}

/// Where the run's sample interval `[t_j, t_j+1)` takes its disturbances from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntervalSource {
    /// The benchmark's interval `m` (itself, or a repeat of it during the pause after it).
    Benchmark(usize),
    /// Before the first event: no disturbance at all.
    Rest,
}

impl Schedule {
    /// The benchmark's schedule, with no pauses.
    pub fn standard() -> Schedule {
        Schedule::default()
    }

    /// A schedule with these pauses (empty ones are dropped).
    pub fn with_pauses(pauses: impl IntoIterator<Item = Pause>) -> Result<Schedule, ScheduleError> {
        let points: Vec<usize> = PAUSE_POINTS_S.iter().map(|&t| sample_index(t)).collect();
        let mut pauses: Vec<Pause> = pauses.into_iter().filter(|p| p.samples > 0).collect();
        pauses.sort_by_key(|p| p.before);
        for (i, p) in pauses.iter().enumerate() {
            if !points.contains(&p.before) {
                return Err(ScheduleError::NotAPausePoint(p.before));
            }
            if i > 0 && pauses[i - 1].before == p.before {
                return Err(ScheduleError::Repeated(p.before));
            }
        }
        Ok(Schedule { pauses })
    }

    /// No pauses: the benchmark's timeline.
    pub fn is_standard(&self) -> bool {
        self.pauses.is_empty()
    }

    pub fn pauses(&self) -> &[Pause] {
        &self.pauses
    }

    /// Samples of all pauses together.
    pub fn pause_samples(&self) -> usize {
        self.pauses.iter().map(|p| p.samples).sum()
    }

    /// Samples in a run on this schedule: the benchmark's 110 001 and the pauses'.
    pub fn samples(&self) -> usize {
        SAMPLES + self.pause_samples()
    }

    /// The run's duration, s (55 s on the standard schedule).
    pub fn duration_s(&self) -> f64 {
        (self.samples() - 1) as f64 * SAMPLE_TIME_S
    }

    /// The run sample of the benchmark's sample `m`: `m` plus every pause before or at it.
    pub fn run_index(&self, m: usize) -> usize {
        m + self.pauses.iter().take_while(|p| p.before <= m).map(|p| p.samples).sum::<usize>()
    }

    /// The run's sample of the benchmark's instant `t_s` (on the grid).
    pub fn run_index_of_s(&self, t_s: f64) -> usize {
        self.run_index(sample_index(t_s))
    }

    /// The benchmark's window "[a, b)" as run samples `first..=last`: it starts from the last
    /// sample before the event at `a` (the last pause sample when a pause precedes it) and keeps
    /// its length, so it covers the same part of the response to that event.
    pub fn window(&self, a_s: f64, b_s: f64) -> std::ops::RangeInclusive<usize> {
        let (a, b) = (sample_index(a_s), sample_index(b_s));
        let first = self.run_index(a).saturating_sub(1);
        let last = self.run_index(a) + (b - a) - 1;
        first..=last
    }

    /// How much later than on the benchmark's clock the event at `t_s` comes in the run, s:
    /// the pauses before or at it. A scoring window "[a, b)" is drawn at `a + shift, b + shift`.
    pub fn shift_s(&self, t_s: f64) -> f64 {
        let m = sample_index(t_s);
        (self.run_index(m) - m) as f64 * SAMPLE_TIME_S
    }

    /// Each pause on the run's clock, in order: `(start_s, end_s)`, the run's time of its first
    /// sample and of the event it precedes (what a plot of the run shades as a pause).
    pub fn pause_spans_s(&self) -> Vec<(f64, f64)> {
        self.pause_ranges()
            .into_iter()
            .map(|r| (r.start as f64 * SAMPLE_TIME_S, r.end as f64 * SAMPLE_TIME_S))
            .collect()
    }

    /// The run's sample `j`: the benchmark's sample it is (`Ok`), or the pause it falls in.
    fn locate(&self, j: usize) -> Result<usize, &Pause> {
        let mut shift = 0;
        for p in &self.pauses {
            let start = p.before + shift;
            if j < start {
                break;
            }
            if j < start + p.samples {
                return Err(p);
            }
            shift += p.samples;
        }
        Ok(j - shift)
    }

    /// The benchmark's sample at the run's sample `j`; `None` in a pause.
    pub fn benchmark_index(&self, j: usize) -> Option<usize> {
        self.locate(j).ok().filter(|&m| m < SAMPLES)
    }

    /// The benchmark's time of the run's sample `j`, s: its own sample's time, or for a sample
    /// in a pause the time of the benchmark's last sample before the event the pause precedes
    /// (the pause holds that moment). What the report says a figure happened at: the benchmark's
    /// clock, so that a run on a secret schedule tells nothing of its pauses.
    pub fn benchmark_time_s(&self, j: usize) -> f64 {
        crate::scenario::sample_time_s(self.benchmark_sample(j))
    }

    /// The benchmark's sample that the run's sample `j` stands for on the benchmark's clock:
    /// its own, or for a sample in a pause the benchmark's last sample before the event the
    /// pause precedes ([`Schedule::benchmark_time_s`] is its time). What a document names as
    /// the sample of a failure, so that it tells nothing of a secret schedule's pauses.
    pub fn benchmark_sample(&self, j: usize) -> usize {
        match self.locate(j) {
            Ok(m) => m.min(SAMPLES - 1),
            Err(p) => p.before.saturating_sub(1),
        }
    }

    /// Whether one of the run's samples `range` falls in a pause: on the benchmark's clock the
    /// span then shrinks by the pause, and its ends alone would tell the pause's length.
    pub fn pauses_within(&self, range: std::ops::Range<usize>) -> bool {
        if range.is_empty() {
            return false;
        }
        match (self.locate(range.start), self.locate(range.end - 1)) {
            (Ok(a), Ok(b)) => b - a != range.end - 1 - range.start,
            _ => true,
        }
    }

    /// Each pause as the run's samples it holds, in order.
    pub fn pause_ranges(&self) -> Vec<std::ops::Range<usize>> {
        let mut shift = 0;
        self.pauses
            .iter()
            .map(|p| {
                let start = p.before + shift;
                shift += p.samples;
                start..start + p.samples
            })
            .collect()
    }

    /// The run's samples `0..n` that are the benchmark's, as run-sample ranges between the
    /// pauses, in order (one range `0..n` on the standard schedule).
    pub fn benchmark_ranges(&self, n: usize) -> Vec<std::ops::Range<usize>> {
        let mut out = Vec::with_capacity(self.pauses.len() + 1);
        let (mut next, mut shift) = (0, 0);
        for p in &self.pauses {
            let start = p.before + shift;
            out.push(next.min(n)..start.min(n));
            shift += p.samples;
            next = start + p.samples;
        }
        out.push(next.min(n)..n);
        out.retain(|r| !r.is_empty());
        out
    }

    /// Where the run's interval `[t_j, t_j+1)` takes its disturbances from: a pause repeats the
    /// benchmark's (constant) interval just before the event it precedes.
    pub fn interval_source(&self, j: usize) -> IntervalSource {
        match self.locate(j) {
            Ok(m) => IntervalSource::Benchmark(m),
            Err(Pause { before: 0, .. }) => IntervalSource::Rest,
            Err(p) => IntervalSource::Benchmark(p.before - 1),
        }
    }

    /// Every run interval's source, in order (`samples() - 1` of them): what the disturbance
    /// tables are built from.
    pub fn interval_sources(&self) -> impl Iterator<Item = IntervalSource> + '_ {
        let mut out = Vec::with_capacity(self.samples() - 1);
        let mut next = 0;
        for p in &self.pauses {
            out.extend((next..p.before).map(IntervalSource::Benchmark));
            let repeated = match p.before {
                0 => IntervalSource::Rest,
                n => IntervalSource::Benchmark(n - 1),
            };
            out.extend(std::iter::repeat_n(repeated, p.samples));
            next = p.before;
        }
        out.extend((next..SAMPLES - 1).map(IntervalSource::Benchmark));
        out.into_iter()
    }

    /// The measurement noise of a run: the benchmark's sequence for `seed` at the benchmark's
    /// samples, so that the noise follows the events, and the pauses' own values from a second
    /// sequence. On the standard schedule it is exactly the benchmark's sequence.
    pub fn noise_rad(&self, seed: u64) -> Vec<f64> {
        use crate::noise::{NOISE_STD_RAD, gaussian_sequence};
        let benchmark = gaussian_sequence(seed, SAMPLES, NOISE_STD_RAD);
        if self.is_standard() {
            return benchmark;
        }
        let mut extra = gaussian_sequence(pause_noise_seed(seed), self.pause_samples(), NOISE_STD_RAD).into_iter();
        (0..self.samples())
            .map(|j| match self.benchmark_index(j) {
                Some(m) => benchmark[m],
                None => extra.next().expect("one value per pause sample"),
            })
            .collect()
    }
}

/// The seed of the pauses' noise: another stream than the benchmark samples' for the same seed.
fn pause_noise_seed(seed: u64) -> u64 {
    seed ^ 0x7061_7573_655f_6e6f // "pause_no"
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Schedule {
        Schedule::with_pauses([
            Pause { before: 0, samples: 3 },
            Pause { before: sample_index(5.0), samples: 7 },
            Pause { before: sample_index(43.0), samples: 11 },
        ])
        .unwrap()
    }

    #[test]
    fn pauses_and_shifts_on_the_run_s_clock() {
        let s = example();
        let dt = SAMPLE_TIME_S;
        let spans = s.pause_spans_s();
        assert_eq!(spans.len(), 3);
        assert_eq!(spans[0], (0.0, 3.0 * dt));
        // The second pause starts at 5 s plus the first pause, and ends at the event.
        assert_eq!(spans[1], ((sample_index(5.0) + 3) as f64 * dt, (sample_index(5.0) + 10) as f64 * dt));
        assert_eq!(spans[2].1, s.run_index_of_s(43.0) as f64 * dt);
        assert_eq!(s.shift_s(0.0), 3.0 * dt);
        assert_eq!(s.shift_s(4.9), 3.0 * dt);
        assert_eq!(s.shift_s(5.0), 10.0 * dt);
        assert_eq!(s.shift_s(50.0), 21.0 * dt);
        assert!(Schedule::standard().pause_spans_s().is_empty());
        assert_eq!(Schedule::standard().shift_s(43.0), 0.0);
    }

    #[test]
    fn the_standard_schedule_is_the_benchmark() {
        let s = Schedule::standard();
        assert_eq!(s.samples(), SAMPLES);
        assert_eq!(s.duration_s(), 55.0);
        for m in [0, 1, 9_999, 10_000, SAMPLES - 1] {
            assert_eq!(s.run_index(m), m);
            assert_eq!(s.benchmark_index(m), Some(m));
        }
        assert_eq!(s.window(5.0, 10.5), 9999..=20999);
        assert_eq!(s.window(0.0, 5.0), 0..=9999);
        assert_eq!(s.interval_sources().count(), SAMPLES - 1);
        assert!(s.interval_sources().enumerate().all(|(j, src)| src == IntervalSource::Benchmark(j)));
        assert_eq!(s.noise_rad(2004), crate::noise::benchmark_noise());
    }

    #[test]
    fn a_run_sample_s_benchmark_time_hides_the_pauses() {
        let s = example();
        // Every benchmark sample reads its own time back, wherever the pauses moved it.
        for m in [0, 1, 9_999, 10_000, 85_999, 86_000, SAMPLES - 1] {
            assert_eq!(s.benchmark_time_s(s.run_index(m)), crate::scenario::sample_time_s(m), "{m}");
        }
        // A pause holds the moment just before its event (the start, for the first one).
        assert_eq!(s.benchmark_time_s(0), 0.0);
        let before_5 = s.run_index(sample_index(5.0)) - 1;
        assert_eq!(s.benchmark_time_s(before_5), crate::scenario::sample_time_s(sample_index(5.0) - 1));
        assert_eq!(Schedule::standard().benchmark_time_s(12_345), crate::scenario::sample_time_s(12_345));
    }

    #[test]
    fn the_pauses_and_the_benchmark_s_samples_partition_the_run() {
        let s = example();
        let pauses = s.pause_ranges();
        assert_eq!(pauses, [0..3, 10_003..10_010, 86_010..86_021]);
        let benchmark = s.benchmark_ranges(s.samples());
        assert_eq!(benchmark, [3..10_003, 10_010..86_010, 86_021..s.samples()]);
        assert_eq!(benchmark.iter().map(|r| r.len()).sum::<usize>(), SAMPLES);
        // A run that ended early: only what it reached.
        assert_eq!(s.benchmark_ranges(10_005), [3..10_003]);
        assert_eq!(Schedule::standard().benchmark_ranges(SAMPLES), [0..SAMPLES]);
        assert!(Schedule::standard().pause_ranges().is_empty());
        // A span with a pause inside shrinks on the benchmark's clock; one without does not.
        assert!(s.pauses_within(9_000..10_005) && s.pauses_within(0..1) && s.pauses_within(10_009..10_011));
        assert!(!s.pauses_within(3..10_003) && !s.pauses_within(10_010..86_010) && !s.pauses_within(5..5));
        assert!(!Schedule::standard().pauses_within(0..SAMPLES));
        // A failure in a pause is named at the moment the pause holds.
        assert_eq!(s.benchmark_sample(10_005), sample_index(5.0) - 1);
        assert_eq!(s.benchmark_sample(1), 0);
        assert_eq!(s.benchmark_sample(10_010), sample_index(5.0));
    }

    #[test]
    fn pauses_shift_every_later_sample_and_windows_keep_their_length() {
        let s = example();
        assert_eq!(s.samples(), SAMPLES + 21);
        assert_eq!(s.run_index(0), 3);
        assert_eq!(s.run_index(9_999), 10_002);
        assert_eq!(s.run_index(10_000), 10_010);
        assert_eq!(s.run_index(SAMPLES - 1), SAMPLES - 1 + 21);
        // e2 "[5, 10.5)" starts at the last pause sample before the motor pulse.
        assert_eq!(s.window(5.0, 10.5), 10_009..=21_009);
        // e8 "[43, 55)" still ends at the run's last sample but one.
        assert_eq!(*s.window(43.0, 55.0).end(), s.samples() - 2);
        for j in 0..s.samples() {
            match s.benchmark_index(j) {
                Some(m) => assert_eq!(s.run_index(m), j),
                None => assert!((0..3).contains(&j) || (10_003..10_010).contains(&j) || (86_010..86_021).contains(&j), "{j}"),
            }
        }
    }

    #[test]
    fn a_pause_repeats_the_quiet_interval_before_its_event() {
        let s = example();
        let sources: Vec<IntervalSource> = s.interval_sources().collect();
        assert_eq!(sources.len(), s.samples() - 1);
        for (j, &src) in sources.iter().enumerate() {
            assert_eq!(src, s.interval_source(j), "interval {j}");
        }
        assert_eq!(&sources[..4], &[IntervalSource::Rest, IntervalSource::Rest, IntervalSource::Rest, IntervalSource::Benchmark(0)]);
        // Benchmark interval 9999 = [4.9995, 5) runs 8 times: itself and the 7-sample pause.
        let repeats = sources.iter().filter(|&&s| s == IntervalSource::Benchmark(9_999)).count();
        assert_eq!(repeats, 8);
        assert_eq!(sources[10_010], IntervalSource::Benchmark(10_000));
    }

    #[test]
    fn noise_follows_the_events() {
        let s = example();
        let standard = crate::noise::benchmark_noise();
        let shifted = s.noise_rad(2004);
        assert_eq!(shifted.len(), s.samples());
        for m in [0, 9_999, 10_000, 86_000, SAMPLES - 1] {
            assert_eq!(shifted[s.run_index(m)].to_bits(), standard[m].to_bits());
        }
    }

    #[test]
    fn pauses_go_only_where_the_disturbances_have_been_constant() {
        let quiet = crate::scenario::quiet_intervals_s();
        for t in PAUSE_POINTS_S.into_iter().filter(|&t| t > 0.0) {
            assert!(quiet.iter().any(|&(a, b)| b == t && b - a >= 1.0), "no quiet second ends at {t} s");
        }
        assert_eq!(
            Schedule::with_pauses([Pause { before: sample_index(5.5), samples: 1 }]),
            Err(ScheduleError::NotAPausePoint(11_000))
        );
    }
}
