//! One run of the benchmark (SPEC §3): plant, delayed noisy measurement, controller, clamp,
//! zero-order hold, loop gain, for 110 001 samples (more on a schedule with pauses).

use crate::controller::{ControllerFault, FallibleController, StepCost};
use crate::discretisation::{ExactPlant, ModalState};
use crate::model::PlantParameters;
use crate::plant::{Plant, PlantInputs, PlantState};
use crate::scenario::{DisturbanceTable, HeldDisturbanceTable, SAMPLE_TIME_S, TORQUE_LIMIT_NM};

/// Past this tool excursion (10 m, some five turns of the arm) a run has clearly lost the tool
/// and counts as growing without bound; simulating on would only produce infinities later.
pub const UNBOUNDED_TOOL_POSITION_MM: f64 = 1.0e4;

/// How the plant is advanced over a sample, with the disturbances tabulated for that method.
#[derive(Debug, Clone, Copy)]
pub enum Integration<'a> {
    /// Exact per gear-spring segment ([`crate::discretisation`]): the judge's default.
    Exact(&'a HeldDisturbanceTable),
    /// Classic RK4 on `table.substeps()` sub-steps per sample: the cross-check.
    Rk4(&'a DisturbanceTable),
}

impl Integration<'_> {
    /// Samples in a run: the length of the schedule the disturbance table was built for.
    pub fn samples(&self) -> usize {
        match self {
            Integration::Exact(table) => table.samples(),
            Integration::Rk4(table) => table.samples(),
        }
    }
}

/// What every run shares: the integration with its disturbance table and the noise sequence
/// (`None` switches the measurement noise off).
#[derive(Debug, Clone, Copy)]
pub struct LoopSetup<'a> {
    pub integration: Integration<'a>,
    pub noise_rad: Option<&'a [f64]>,
}

/// Which compiled copy of the sample loop runs. Both do the same arithmetic in the same order
/// (no fused multiply-add, fixed sums), so they give the same bits; the AVX2 copy only lets the
/// compiler use four-wide vector instructions for the exact step's eight rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// Compiled for the baseline of the target (SSE2 on x86-64).
    Portable,
    /// Compiled with AVX2 enabled; only where the processor has it.
    Avx2,
}

impl Kernel {
    /// The fastest copy this processor runs.
    pub fn detect() -> Kernel {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Kernel::Avx2;
        }
        Kernel::Portable
    }

    /// Every copy this processor runs (for the test that they agree).
    pub fn available() -> Vec<Kernel> {
        let mut all = vec![Kernel::Portable];
        if Kernel::detect() == Kernel::Avx2 {
            all.push(Kernel::Avx2);
        }
        all
    }
}

/// The signals of one run at the sample instants.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// z at t_k, mm.
    pub tool_position_mm: Vec<f64>,
    /// The clamped controller torque held over [t_k, t_k+1), Nm (before the loop gain).
    pub motor_torque_nm: Vec<f64>,
    /// qm at t_k, rad (without noise or delay).
    pub motor_angle_rad: Vec<f64>,
    /// The gear's deflection `qm - qa1` at t_k, rad.
    pub gear_deflection_rad: Vec<f64>,
}

thread_local! {
    /// Signal buffers of traces that were scored and given back ([`Trace::recycle`]), for the
    /// next runs on this thread: a fresh 110 001-sample buffer costs its page faults (some 10 %
    /// of a run) every time.
    static SPARE_BUFFERS: std::cell::RefCell<Vec<Vec<f64>>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Buffers a thread keeps for reuse: the four signals of a run and its companion, twice.
const SPARE_BUFFERS_KEPT: usize = 16;

/// An empty buffer for `n` samples: a spare one when this thread has one.
fn signal_buffer(n: usize) -> Vec<f64> {
    match SPARE_BUFFERS.with_borrow_mut(Vec::pop) {
        Some(mut buffer) => {
            buffer.clear();
            buffer.reserve(n);
            buffer
        }
        None => Vec::with_capacity(n),
    }
}

impl Trace {
    fn with_capacity(n: usize) -> Self {
        Trace {
            tool_position_mm: signal_buffer(n),
            motor_torque_nm: signal_buffer(n),
            motor_angle_rad: signal_buffer(n),
            gear_deflection_rad: signal_buffer(n),
        }
    }

    /// Gives the signals' memory back for the next runs on this thread (a trace that is not
    /// kept, once scored). Nothing else changes: a run's figures do not depend on where its
    /// buffers came from.
    pub fn recycle(self) {
        let signals = [self.tool_position_mm, self.motor_torque_nm, self.motor_angle_rad, self.gear_deflection_rad];
        SPARE_BUFFERS.with_borrow_mut(|spare| {
            for buffer in signals {
                if buffer.capacity() > 0 && spare.len() < SPARE_BUFFERS_KEPT {
                    spare.push(buffer);
                }
            }
        });
    }

    /// Samples logged (all 110 001 for a run that ended normally).
    pub fn len(&self) -> usize {
        self.tool_position_mm.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tool_position_mm.is_empty()
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunEnd {
    /// All 110 001 samples were simulated.
    Completed,
    /// The plant's state became non-finite or the tool ran away, at this sample.
    Diverged { sample: usize, reason: Divergence },
    /// The controller failed at this sample (or could not be made at all: sample `None`).
    ControllerFailed { sample: Option<usize>, fault: ControllerFault },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Divergence {
    NonFinite,
    Unbounded,
}

/// One simulated run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub end: RunEnd,
    pub trace: Trace,
    pub step_cost: Option<StepCost>,
}

/// The measurement delay: `y` is recorded at the sample instants and read back `Td` later with
/// linear interpolation between the two neighbouring records (what the original's transport
/// delay does), and 0 before `t = Td` (SPEC §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementDelay {
    /// Whole samples of delay.
    whole: usize,
    /// The fraction of a sample beyond `whole`, the older record's weight.
    fraction: f64,
    /// `1 - fraction`, the newer record's weight (taken once: it is read every sample).
    newer_weight: f64,
    /// The first sample at which a record has arrived (`t_k >= Td`, to rounding).
    first_sample: usize,
}

impl MeasurementDelay {
    pub fn new(delay_s: f64) -> Self {
        let samples = delay_s / SAMPLE_TIME_S;
        // A delay that is a whole number of samples up to rounding (2 ms = 4.000000000000001
        // samples) must read one record exactly, not interpolate with a 1e-16 weight.
        let nearest = samples.round();
        let (whole, fraction) = if (samples - nearest).abs() < 1e-9 {
            (nearest as usize, 0.0)
        } else {
            (samples.floor() as usize, samples - samples.floor())
        };
        // The smallest k with t_k >= Td up to rounding: k >= x for an integer k is k >= ceil(x).
        let first_sample = (samples - 1e-9).max(0.0).ceil() as usize;
        MeasurementDelay { whole, fraction, newer_weight: 1.0 - fraction, first_sample }
    }

    /// Whole samples of delay: `Td / Ts = whole + fraction`, a delay within 1e-9 samples of a
    /// whole number being that whole number. The one rounding of the delay: the margins'
    /// transfer function and the model export read it from here.
    pub fn whole_samples(&self) -> usize {
        self.whole
    }

    /// The fraction of a sample beyond [`whole_samples`](Self::whole_samples), in `[0, 1)`: the
    /// older record's weight.
    pub fn fraction(&self) -> f64 {
        self.fraction
    }

    /// The delayed measurement at sample `k`, given the records `y[0..=k]`.
    #[inline(always)]
    pub fn read(&self, records: &[f64], k: usize) -> f64 {
        if k < self.first_sample {
            return 0.0;
        }
        let newer = records[k - self.whole];
        if self.fraction == 0.0 {
            newer
        } else {
            let older = if k > self.whole { records[k - self.whole - 1] } else { 0.0 };
            self.newer_weight * newer + self.fraction * older
        }
    }
}

/// The last few measurement records, as many as the delay reads: what [`MeasurementDelay::read`]
/// reads from the whole record, without keeping 110 001 of them per run.
#[derive(Debug, Clone)]
struct RecentRecords {
    /// A power of two long, so that `i & mask` is always an index of it; zero where nothing was
    /// recorded yet.
    ring: Box<[f64]>,
    mask: usize,
}

impl RecentRecords {
    fn new(delay: &MeasurementDelay) -> Self {
        // At least `whole + 2` long: before `whole + 1` records exist, the older record's index
        // `k - whole - 1` wraps to a slot not yet written (`size + k - whole - 1 > k`), which
        // reads the 0.0 that `MeasurementDelay::read` takes for a record before the run.
        let size = (delay.whole + 2).next_power_of_two();
        RecentRecords { ring: vec![0.0; size].into_boxed_slice(), mask: size - 1 }
    }

    #[inline(always)]
    fn at(&self, i: usize) -> f64 {
        // SAFETY: `ring.len()` is `mask + 1`, a power of two, so `i & mask < ring.len()`.
        unsafe { *self.ring.get_unchecked(i & self.mask) }
    }

    #[inline(always)]
    fn push(&mut self, k: usize, y: f64) {
        // SAFETY: as in `at`.
        unsafe { *self.ring.get_unchecked_mut(k & self.mask) = y };
    }

    /// Exactly [`MeasurementDelay::read`] at `k`, given that `y[0..=k]` were pushed.
    #[inline(always)]
    fn read(&self, delay: &MeasurementDelay, k: usize) -> f64 {
        if k < delay.first_sample {
            return 0.0;
        }
        let newer = self.at(k - delay.whole);
        if delay.fraction == 0.0 {
            newer
        } else {
            // Zero while `k <= whole` (see `new`).
            let older = self.at(k.wrapping_sub(delay.whole + 1));
            delay.newer_weight * newer + delay.fraction * older
        }
    }
}

/// One closed loop that [`simulate_lanes`] drives: its model, its controller and its
/// measurement noise (`None`: noise-free). Lanes of one pass may be on different models.
pub struct Lane<'c, 'n> {
    pub parameters: &'n PlantParameters,
    pub controller: &'c mut dyn FallibleController,
    pub noise_rad: Option<&'n [f64]>,
}

/// Simulates one run of `controller` on the model `parameters`.
pub fn simulate(
    parameters: &PlantParameters,
    controller: &mut dyn FallibleController,
    setup: LoopSetup<'_>,
) -> RunRecord {
    let [record] = simulate_lanes([Lane { parameters, controller, noise_rad: setup.noise_rad }], setup.integration);
    record
}

/// Simulates `N` independent loops on the same disturbances, sample by sample in one pass; each
/// lane on its own model. Each lane does exactly the arithmetic [`simulate`] does alone (the
/// results are bit-identical); stepping them together only lets the processor overlap their
/// loops, each of which is one chain of dependent operations (measurement, controller, torque,
/// step) that a lone run waits on. That is what makes the noise-free companion of every judged
/// run (the stability verdict's evidence) cost far less than a second run, and two noise-free
/// runs on two models less than two passes.
pub fn simulate_lanes<const N: usize>(lanes: [Lane<'_, '_>; N], integration: Integration<'_>) -> [RunRecord; N] {
    simulate_lanes_on(Kernel::detect(), lanes, integration)
}

/// [`simulate_lanes`] on a chosen compiled copy of the loop (the results do not depend on it).
pub fn simulate_lanes_on<const N: usize>(
    kernel: Kernel,
    lanes: [Lane<'_, '_>; N],
    integration: Integration<'_>,
) -> [RunRecord; N] {
    match integration {
        Integration::Exact(table) => {
            let (built, which) = per_model(&lanes, ExactPlant::shared);
            let plants: [&ExactPlant; N] = which.map(|m| &*built[m]);
            let samples = integration.samples();
            let states = plants.map(ExactPlant::at_rest);
            match kernel {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `Kernel::Avx2` is only chosen where the processor has AVX2.
                Kernel::Avx2 => unsafe {
                    let advance = ExactLanes::<N, true> { plants, table, states };
                    sample_loop_avx2(lanes, samples, advance)
                },
                _ => {
                    let advance = ExactLanes::<N, false> { plants, table, states };
                    sample_loop(lanes, samples, advance)
                }
            }
        }
        Integration::Rk4(table) => {
            let (built, which) = per_model(&lanes, Plant::new);
            let plants: [&Plant; N] = which.map(|m| &built[m]);
            let advance = Rk4Lanes { plants, table, states: [PlantState::zeros(); N] };
            sample_loop(lanes, integration.samples(), advance)
        }
    }
}

/// `build` once per distinct model among the lanes (a run and its companion, or one model's
/// noise seeds, share one), and which of those each lane is on.
fn per_model<T, const N: usize>(lanes: &[Lane<'_, '_>; N], build: impl Fn(&PlantParameters) -> T) -> (Vec<T>, [usize; N]) {
    let mut built = Vec::with_capacity(N);
    let mut which = [0; N];
    for i in 0..N {
        which[i] = match (0..i).find(|&j| lanes[j].parameters.bits() == lanes[i].parameters.bits()) {
            Some(j) => which[j],
            None => {
                built.push(build(lanes[i].parameters));
                built.len() - 1
            }
        };
    }
    (built, which)
}

/// `N` lanes' plants: what each shows at the current sample instant, and the step over sample
/// `k` with the held torques (after the loop gain); lanes that ended (`live` false) are left
/// alone.
trait Advance<const N: usize> {
    /// Lane `i`'s motor angle qm (rad), tool position z (mm) and gear deflection (rad).
    fn observe(&self, i: usize) -> [f64; 3];
    fn advance(&mut self, k: usize, held_nm: &[f64; N], live: [bool; N]);
}

/// The exact step, each lane's state in its segment's modal coordinates; with `AVX2`, its
/// AVX2 arithmetic (made only where the processor has it).
struct ExactLanes<'a, const N: usize, const AVX2: bool> {
    plants: [&'a ExactPlant; N],
    table: &'a HeldDisturbanceTable,
    states: [ModalState; N],
}

impl<const N: usize, const AVX2: bool> Advance<N> for ExactLanes<'_, N, AVX2> {
    #[inline(always)]
    fn observe(&self, i: usize) -> [f64; 3] {
        let s = &self.states[i];
        [s.motor_angle_rad(), s.tool_position_mm(), s.gear_deflection_rad()]
    }

    #[inline(always)]
    fn advance(&mut self, k: usize, held_nm: &[f64; N], live: [bool; N]) {
        let d = self.table.interval(k);
        for i in 0..N {
            if live[i] {
                // SAFETY: `ExactLanes::<_, true>` is only made where the processor has AVX2.
                unsafe { self.plants[i].step_avx2::<AVX2>(&mut self.states[i], held_nm[i], d) };
            }
        }
    }
}

/// RK4 on the table's sub-steps; two live lanes on one model are stepped stage by stage together.
struct Rk4Lanes<'a, const N: usize> {
    plants: [&'a Plant; N],
    table: &'a DisturbanceTable,
    states: [PlantState; N],
}

impl<const N: usize> Advance<N> for Rk4Lanes<'_, N> {
    #[inline(always)]
    fn observe(&self, i: usize) -> [f64; 3] {
        let x = &self.states[i];
        [Plant::motor_angle_rad(x), self.plants[i].tool_position_mm(x), Plant::gear_deflection_rad(x)]
    }

    #[inline(always)]
    fn advance(&mut self, k: usize, held_nm: &[f64; N], live: [bool; N]) {
        let (plants, substeps, states) = (self.plants, self.table.substeps(), &mut self.states);
        let h_s = SAMPLE_TIME_S / substeps as f64;
        // Zero-order hold: the torque is constant over [t_k, t_k+1); the disturbances are not.
        let dist = self.table.interval(k);
        let inputs = |j: usize, motor_torque_nm: f64| PlantInputs {
            motor_torque_nm,
            motor_disturbance_nm: dist[j].0,
            tool_disturbance_nm: dist[j].1,
        };
        for s in 0..substeps {
            let (j0, j1, j2) = (2 * s, 2 * s + 1, 2 * s + 2);
            if N == 2 && live[0] && live[1] && std::ptr::eq(plants[0], plants[1]) {
                let (u0, u1) = (held_nm[0], held_nm[1]);
                let (a, b) = plants[0].rk4_step_pair(
                    &states[0],
                    &states[1],
                    h_s,
                    (&inputs(j0, u0), &inputs(j0, u1)),
                    (&inputs(j1, u0), &inputs(j1, u1)),
                    (&inputs(j2, u0), &inputs(j2, u1)),
                );
                states[0] = a;
                states[1] = b;
                continue;
            }
            for i in 0..N {
                if live[i] {
                    let u = held_nm[i];
                    states[i] = plants[i].rk4_step(&states[i], h_s, &inputs(j0, u), &inputs(j1, u), &inputs(j2, u));
                }
            }
        }
    }
}

/// [`sample_loop`] compiled with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sample_loop_avx2<const N: usize>(
    lanes: [Lane<'_, '_>; N],
    samples: usize,
    advance: impl Advance<N>,
) -> [RunRecord; N] {
    sample_loop(lanes, samples, advance)
}

/// The loop of SPEC §3 for `N` lanes: at each sample instant, log the state, record the noisy
/// measurement, hand the controller its delayed reading, clamp its torque; then `advance` the
/// plants over the sample with the held torques after the loop gain (only the lanes still live).
#[inline(always)]
fn sample_loop<const N: usize>(
    lanes: [Lane<'_, '_>; N],
    samples: usize,
    mut advance: impl Advance<N>,
) -> [RunRecord; N] {
    let delays: [MeasurementDelay; N] = std::array::from_fn(|i| MeasurementDelay::new(lanes[i].parameters.measurement_delay_s));
    let loop_gains: [f64; N] = std::array::from_fn(|i| lanes[i].parameters.loop_gain);

    let mut traces: [Trace; N] = std::array::from_fn(|_| Trace::with_capacity(samples));
    // A live lane logs sample k at index k of each signal: written through pointers into the
    // reserved capacity, without a length to load and store every time; the lengths are set
    // once the loop ends (`logged`: samples whose state was logged, `held`: torques).
    let signals: [[*mut f64; 4]; N] = std::array::from_fn(|i| {
        let t = &mut traces[i];
        debug_assert!([&t.tool_position_mm, &t.motor_angle_rad, &t.gear_deflection_rad, &t.motor_torque_nm]
            .iter()
            .all(|v| v.is_empty() && v.capacity() >= samples));
        [
            t.tool_position_mm.as_mut_ptr(),
            t.motor_angle_rad.as_mut_ptr(),
            t.gear_deflection_rad.as_mut_ptr(),
            t.motor_torque_nm.as_mut_ptr(),
        ]
    });
    // Each lane's noise at sample k is `noise[k & stride]`: its own sequence, or (noise-free)
    // the one zero that `qm + 0.0` adds, read the same way without a branch.
    const NO_NOISE: [f64; 1] = [0.0];
    let noise: [(&[f64], usize); N] = std::array::from_fn(|i| match lanes[i].noise_rad {
        Some(n) => {
            assert!(n.len() >= samples, "{} noise samples for a run of {samples}", n.len());
            (n, usize::MAX)
        }
        None => (&NO_NOISE[..], 0),
    });
    let mut measured: [RecentRecords; N] = std::array::from_fn(|i| RecentRecords::new(&delays[i]));
    let mut ends: [Option<RunEnd>; N] = std::array::from_fn(|_| None);
    let mut torques_nm = [0.0; N];
    // Where a failing step puts its fault (`FallibleController::step_or_fault`); taken at once.
    let mut fault = None;

    for k in 0..samples {
        for i in 0..N {
            if ends[i].is_some() {
                continue;
            }
            let [qm, z, deflection_rad] = advance.observe(i);
            // Every state feeds qm or z within a step, so checking these two catches any NaN.
            // One test for both cases on the way of every sample: `qm - qm` is 0 exactly when
            // qm is finite, and a NaN or infinite z fails the comparison.
            if !(z.abs() <= UNBOUNDED_TOOL_POSITION_MM && qm - qm == 0.0) {
                let reason = if qm.is_finite() && z.is_finite() { Divergence::Unbounded } else { Divergence::NonFinite };
                ends[i] = Some(RunEnd::Diverged { sample: k, reason });
                continue;
            }
            // SAFETY: `k < samples`, and every buffer has room for `samples` values.
            unsafe {
                signals[i][0].add(k).write(z);
                signals[i][1].add(k).write(qm);
                signals[i][2].add(k).write(deflection_rad);
            }

            let (sequence, stride) = noise[i];
            // SAFETY: `k & stride` is `k < samples <= sequence.len()` or 0 (`NO_NOISE`).
            measured[i].push(k, qm + unsafe { *sequence.get_unchecked(k & stride) });
            let y = measured[i].read(&delays[i], k);
            let request_nm = lanes[i].controller.step_or_fault(y, &mut fault);
            if !request_nm.is_finite() {
                // A step that failed reports its fault; one that did not returned this value.
                let fault = fault.take().unwrap_or(ControllerFault::NonFiniteOutput { value: request_nm });
                ends[i] = Some(RunEnd::ControllerFailed { sample: Some(k), fault });
                continue;
            }
            let torque_nm = request_nm.clamp(-TORQUE_LIMIT_NM, TORQUE_LIMIT_NM);
            // SAFETY: as above.
            unsafe { signals[i][3].add(k).write(torque_nm) };
            torques_nm[i] = torque_nm;
        }
        if k + 1 == samples || ends.iter().all(Option::is_some) {
            break;
        }
        let held_nm: [f64; N] = std::array::from_fn(|i| torques_nm[i] * loop_gains[i]);
        advance.advance(k, &held_nm, std::array::from_fn(|i| ends[i].is_none()));
    }

    for (t, end) in traces.iter_mut().zip(&ends) {
        // What a lane logged follows from how it ended: a diverged state at k is not logged, a
        // controller that failed at k had its state logged but held no torque.
        let (logged, held) = match *end {
            None | Some(RunEnd::Completed) => (samples, samples),
            Some(RunEnd::Diverged { sample, .. }) => (sample, sample),
            Some(RunEnd::ControllerFailed { sample: Some(k), .. }) => (k + 1, k),
            Some(RunEnd::ControllerFailed { sample: None, .. }) => unreachable!("the loop ends a run at a sample"),
        };
        // SAFETY: the first `logged` (`held`) values of each signal were written above, within
        // its capacity.
        unsafe {
            t.tool_position_mm.set_len(logged);
            t.motor_angle_rad.set_len(logged);
            t.gear_deflection_rad.set_len(logged);
            t.motor_torque_nm.set_len(held);
        }
    }
    let mut traces = traces.into_iter();
    let mut ends = ends.into_iter();
    std::array::from_fn(|i| RunRecord {
        end: ends.next().flatten().unwrap_or(RunEnd::Completed),
        trace: traces.next().expect("one trace per lane"),
        step_cost: lanes[i].controller.step_cost(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_half_sample_delay_reads_the_previous_record() {
        let d = MeasurementDelay::new(0.5e-3);
        let y = [1.0, 2.0, 3.0];
        assert_eq!(d.read(&y, 0), 0.0);
        assert_eq!(d.read(&y, 1), 1.0);
        assert_eq!(d.read(&y, 2), 2.0);
    }

    #[test]
    fn a_0_55_ms_delay_interpolates_0_9_and_0_1() {
        let d = MeasurementDelay::new(0.5e-3 * 1.1);
        let y = [1.0, 2.0, 3.0, 4.0];
        // Nothing has arrived before t = Td = 0.55 ms: t_1 = 0.5 ms still reads 0.
        assert_eq!(d.read(&y, 1), 0.0);
        assert!((d.read(&y, 2) - (0.9 * 2.0 + 0.1 * 1.0)).abs() < 1e-15);
        assert!((d.read(&y, 3) - (0.9 * 3.0 + 0.1 * 2.0)).abs() < 1e-15);
    }

    #[test]
    fn a_2_ms_delay_reads_four_records_back_exactly() {
        let d = MeasurementDelay::new(0.5e-3 * 4.0);
        let y = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert_eq!(d.read(&y, 3), 0.0);
        assert_eq!(d.read(&y, 4), 1.0);
        assert_eq!(d.read(&y, 5), 2.0);
    }

    #[test]
    fn a_run_that_ends_keeps_what_it_logged_before() {
        /// The example PID for `ok` steps, then NaN; or 1 Nm open loop (the tool runs away).
        struct Scripted {
            pid: Option<armbench_sdk::ExamplePid>,
            steps: usize,
            ok: usize,
        }
        impl crate::controller::Controller for Scripted {
            fn step(&mut self, y: f64) -> f64 {
                self.steps += 1;
                match &mut self.pid {
                    _ if self.steps > self.ok => f64::NAN,
                    Some(pid) => pid.step(y),
                    None => 1.0,
                }
            }
        }
        let pid = |ok| Scripted { pid: Some(armbench_sdk::ExamplePid::new()), steps: 0, ok };
        let table = HeldDisturbanceTable::new();
        let setup = LoopSetup { integration: Integration::Exact(&table), noise_rad: None };
        let lengths = |t: &Trace| [t.tool_position_mm.len(), t.motor_angle_rad.len(), t.gear_deflection_rad.len(), t.motor_torque_nm.len()];
        for _ in 0..2 {
            // The second time on buffers the first gave back, longer than the ended runs need.
            let p = PlantParameters::nominal();
            let failed = simulate(&p, &mut pid(500), setup);
            assert!(matches!(failed.end, RunEnd::ControllerFailed { sample: Some(500), .. }), "{:?}", failed.end);
            assert_eq!(lengths(&failed.trace), [501, 501, 501, 500]);
            let complete = simulate(&p, &mut pid(usize::MAX), setup);
            assert_eq!(complete.end, RunEnd::Completed);
            assert_eq!(lengths(&complete.trace), [table.samples(); 4]);
            assert_eq!(&complete.trace.motor_torque_nm[..500], &failed.trace.motor_torque_nm[..]);
            assert_eq!(&complete.trace.tool_position_mm[..501], &failed.trace.tool_position_mm[..]);
            let away = simulate(&p, &mut Scripted { pid: None, steps: 0, ok: usize::MAX }, setup);
            let RunEnd::Diverged { sample, reason: Divergence::Unbounded } = away.end else { panic!("{:?}", away.end) };
            assert_eq!(lengths(&away.trace), [sample; 4]);
            for record in [failed, complete, away] {
                record.trace.recycle();
            }
        }
    }

    /// Lanes of one pass share the place where a failing step puts its fault: each lane still
    /// ends with its own fault, at its own sample, and the others run on.
    #[test]
    fn each_lane_ends_with_its_own_fault() {
        use crate::controller::FallibleController;
        /// The example PID, then at `at`: a trap, or a NaN torque.
        struct Failing {
            pid: armbench_sdk::ExamplePid,
            steps: usize,
            at: usize,
            trap: bool,
        }
        impl FallibleController for Failing {
            fn try_step(&mut self, y: f64) -> Result<f64, ControllerFault> {
                self.steps += 1;
                match (self.steps > self.at, self.trap) {
                    (true, true) => Err(ControllerFault::Trap(format!("unreachable at step {}", self.steps))),
                    (true, false) => Ok(f64::NAN),
                    _ => Ok(crate::controller::Controller::step(&mut self.pid, y)),
                }
            }
        }
        let failing = |at, trap| Failing { pid: armbench_sdk::ExamplePid::new(), steps: 0, at, trap };
        let p = PlantParameters::nominal();
        let table = HeldDisturbanceTable::new();
        for kernel in Kernel::available() {
            let (mut trapping, mut nan, mut fine) = (failing(300, true), failing(700, false), failing(usize::MAX, false));
            let [trapped, not_finite, completed] = simulate_lanes_on(
                kernel,
                [&mut trapping as &mut dyn FallibleController, &mut nan, &mut fine]
                    .map(|controller| Lane { parameters: &p, controller, noise_rad: None }),
                Integration::Exact(&table),
            );
            let trap = ControllerFault::Trap("unreachable at step 301".into());
            assert_eq!(trapped.end, RunEnd::ControllerFailed { sample: Some(300), fault: trap });
            let RunEnd::ControllerFailed { sample: Some(700), fault: ControllerFault::NonFiniteOutput { value } } = not_finite.end else {
                panic!("{:?}", not_finite.end)
            };
            assert!(value.is_nan());
            assert_eq!(completed.end, RunEnd::Completed);
            assert_eq!(not_finite.trace.motor_torque_nm.len(), 700);
        }
    }

    #[test]
    fn the_recent_records_read_what_the_whole_record_reads() {
        for factor in [0.3, 1.0, 1.1, 2.3, 3.0, 4.0, 7.5] {
            let d = MeasurementDelay::new(0.5e-3 * factor);
            let mut ring = RecentRecords::new(&d);
            let mut all = Vec::new();
            for k in 0..40 {
                let y = (k as f64 * 0.7).sin();
                all.push(y);
                ring.push(k, y);
                assert_eq!(ring.read(&d, k).to_bits(), d.read(&all, k).to_bits(), "delay x{factor}, k {k}");
            }
        }
    }
}
