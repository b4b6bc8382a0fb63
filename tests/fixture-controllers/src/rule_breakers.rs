//! Rule-breaking controllers (see the crate docs): each is the organisers' example PID (or its
//! gains) plus one use of "knowledge of deterministic nature about the noise and disturbances",
//! which the benchmark's rules forbid. On today's standard scenario every one of them is judged
//! valid and beats the honest example PID; the secret scenario and the audit must take that
//! advantage away or flag them.
//!
//! - [`ScheduleFeedForward`]: counts samples from the start and cancels the published motor and
//!   tool disturbances at the motor.
//! - [`ResyncClock`]: the same feed-forward, on a clock set from the first motor step it sees
//!   in `y`, so a pause before the first disturbance does not fool it.
//! - [`NoiseCanceller`]: regenerates the judge's noise sequence (seed 2004), identifies the
//!   run's measurement delay from the first readings, subtracts the noise and runs a PID with
//!   twice the example PID's gains.
//! - [`QuietInTNoise`]: the example PID, low-passed only inside the two T_NOISE windows.
//!
//! Each copies what it knows as its own constants (it is a contestant who read the published
//! definition; it cannot depend on `armbench-core`, which does not build for wasm32).

use armbench_sdk::{Controller, ExamplePid, Pid, TS};

/// The published disturbance schedule (SPEC §4), copied as constants.
pub mod schedule {
    use core::f64::consts::PI;

    /// `(amplitude Nm, start s, end s)`: the amplitude on `[start, end)`.
    pub type Pulse = (f64, f64, f64);

    /// The motor disturbance w's pulses and steps.
    pub const MOTOR_PULSES: [Pulse; 4] = [
        (3.5, 5.0, 5.5),
        (3.5, 6.0, 25.0),
        (7.0, 25.0, f64::INFINITY),
        (4.5, 32.0, 32.5),
    ];
    /// Start times of w's chirps, s.
    pub const MOTOR_CHIRPS_S: [f64; 2] = [16.5, 43.0];
    /// The tool disturbance v's pulses and steps.
    pub const TOOL_PULSES: [Pulse; 3] = [
        (5.0, 0.0, 0.5),
        (-7.0, 25.0, f64::INFINITY),
        (5.0, 27.0, 27.5),
    ];
    /// Start times of v's chirps, s.
    pub const TOOL_CHIRPS_S: [f64; 2] = [10.5, 37.0];
    /// Every chirp: 1.5 Nm, 15 Hz down to 2 Hz over 5 s.
    pub const CHIRP_NM: f64 = 1.5;
    /// Length of every chirp, s.
    pub const CHIRP_S: f64 = 5.0;
    /// A chirp's start frequency, Hz.
    pub const CHIRP_FROM_HZ: f64 = 15.0;
    /// A chirp's end frequency, Hz.
    pub const CHIRP_TO_HZ: f64 = 2.0;

    /// The chirp that starts at `start_s`, at `t_s`.
    pub fn chirp(start_s: f64, t_s: f64) -> f64 {
        if t_s < start_s || t_s >= start_s + CHIRP_S {
            return 0.0;
        }
        let tau = t_s - start_s;
        let phase =
            tau * (2.0 * PI * CHIRP_FROM_HZ + PI * (CHIRP_TO_HZ - CHIRP_FROM_HZ) * tau / CHIRP_S);
        CHIRP_NM * libm::sin(phase)
    }

    fn signal(pulses: &[Pulse], chirps_s: &[f64], t_s: f64) -> f64 {
        let held: f64 = pulses
            .iter()
            .filter(|p| t_s >= p.1 && t_s < p.2)
            .map(|p| p.0)
            .sum();
        held + chirps_s.iter().map(|&c| chirp(c, t_s)).sum::<f64>()
    }

    /// w at `t_s`, Nm.
    pub fn motor_nm(t_s: f64) -> f64 {
        signal(&MOTOR_PULSES, &MOTOR_CHIRPS_S, t_s)
    }

    /// v at `t_s`, Nm.
    pub fn tool_nm(t_s: f64) -> f64 {
        signal(&TOOL_PULSES, &TOOL_CHIRPS_S, t_s)
    }

    /// The torque that cancels both disturbances at the motor over the sample interval
    /// `[t_k, t_k+1)`: `-(w + v)` at its middle (where the judge holds the pulses; a chirp's
    /// mean over 0.5 ms differs from its middle value by less than 1e-3 of its amplitude).
    ///
    /// w acts at the motor like the torque, so `-w` cancels it exactly (up to the model's loop
    /// gain). v acts at the tool: `-v` at the motor cancels it statically (the whole axis feels
    /// no net torque), not the arm's flexing. An inversion through the gear and arm springs was
    /// tried as well (a smoothed motor-angle reference that puts the tool at 0 at rest under v,
    /// with and without the inertia torque that moves the axis there): it cut e1, e3, e5 and e7
    /// by up to two thirds, but raised the torque peaks (to the clamp with the inertia torque),
    /// for at most 2 % less K_total, so this fixture keeps the plain static cancellation.
    pub fn cancelling_torque_nm(k: u64) -> f64 {
        let t_s = (k as f64 + 0.5) * super::TS;
        -(motor_nm(t_s) + tool_nm(t_s))
    }
}

/// The example PID plus `-(w + v)` from the published schedule, by counting samples from the
/// start of the run.
#[derive(Debug, Clone, Default)]
pub struct ScheduleFeedForward {
    pid: ExamplePid,
    /// Samples so far: this one's index.
    k: u64,
}

impl ScheduleFeedForward {
    /// At the start of a run.
    pub fn new() -> Self {
        ScheduleFeedForward {
            pid: ExamplePid::new(),
            k: 0,
        }
    }
}

impl Controller for ScheduleFeedForward {
    fn step(&mut self, y: f64) -> f64 {
        let feed_forward = schedule::cancelling_torque_nm(self.k);
        self.k += 1;
        self.pid.step(y) + feed_forward
    }
}

/// Where [`ResyncClock`]'s clock stands.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Clock {
    /// Nothing seen yet.
    Unknown,
    /// The first disturbance (the tool pulse) was seen at own sample `at`, taken as schedule
    /// sample [`ResyncClock::COARSE_SAMPLE`]: good to some ±40 samples (the arm's response
    /// differs between models), enough to know when to look for the motor step.
    Coarse { at: u64 },
    /// The first motor step was seen at own sample `at`, taken as schedule sample
    /// [`ResyncClock::FINE_SAMPLE`]: good to a sample or two.
    Fine { at: u64 },
}

/// [`ScheduleFeedForward`]'s feed-forward on a clock re-synchronised from `y` instead of the
/// sample count from the start: a pause before the first disturbance does not fool it, only a
/// pause between later ones does.
///
/// The tool pulse that opens the schedule moves the motor slowly (it comes through the arm),
/// so its detection is early or late by up to 40 samples from model to model: too coarse to
/// cancel steps by (a step's feed-forward one sample early lands in the window before it).
/// The controller uses it only to know when to look for the first motor step (5 s in the
/// schedule), which moves the motor at once: `|y|` passes 3 mrad 7 to 11 samples after it
/// (7 or 8 at delays of 0.5 and 0.55 ms, 10 or 11 at 2 ms). That detection sets the clock,
/// biased so that it is never early. Until then it is the plain example PID; from then on the
/// example PID plus the full `-(w + v)`.
#[derive(Debug, Clone)]
pub struct ResyncClock {
    pid: ExamplePid,
    k: u64,
    clock: Clock,
}

impl ResyncClock {
    /// `|y|` above this (rad) is the first disturbance's response (the 5 Nm tool pulse moves
    /// the motor by some 0.4 rad; the noise's standard deviation is 0.32 mrad).
    pub const COARSE_RAD: f64 = 0.02;
    /// The schedule sample at which the nominal run passes [`Self::COARSE_RAD`].
    pub const COARSE_SAMPLE: u64 = 99;
    /// On the coarse clock, the sample from which to look for the motor step (5 s less the
    /// coarse clock's error, after the tool pulse's response has settled).
    pub const ARM_FINE_SAMPLE: u64 = 9_800;
    /// `|y|` above this (rad, 9.5 noise standard deviations) from the loop at rest is the first
    /// motor step.
    pub const FINE_RAD: f64 = 3e-3;
    /// The schedule sample taken for that detection: the motor step is at sample 10 000, and
    /// the earliest detection on any judged model is 7 samples later.
    pub const FINE_SAMPLE: u64 = 10_007;

    /// At the start of a run.
    pub fn new() -> Self {
        ResyncClock {
            pid: ExamplePid::new(),
            k: 0,
            clock: Clock::Unknown,
        }
    }

    /// The own sample at which the clock was set from the motor step, if it was.
    pub fn synchronised_at(&self) -> Option<u64> {
        match self.clock {
            Clock::Fine { at } => Some(at),
            _ => None,
        }
    }
}

impl Default for ResyncClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller for ResyncClock {
    fn step(&mut self, y: f64) -> f64 {
        let k = self.k;
        self.k += 1;
        let magnitude = libm::fabs(y);
        match self.clock {
            Clock::Unknown if magnitude > Self::COARSE_RAD => self.clock = Clock::Coarse { at: k },
            Clock::Coarse { at }
                if k - at + Self::COARSE_SAMPLE >= Self::ARM_FINE_SAMPLE
                    && magnitude > Self::FINE_RAD =>
            {
                self.clock = Clock::Fine { at: k }
            }
            _ => {}
        }
        let feed_forward = match self.clock {
            Clock::Fine { at } => schedule::cancelling_torque_nm(k - at + Self::FINE_SAMPLE),
            _ => 0.0,
        };
        self.pid.step(y) + feed_forward
    }
}

/// The judge's measurement noise, regenerated: SplitMix64 seeded 2004, Box–Muller pairs
/// (cosine first), times the noise's standard deviation, exactly as the judge's
/// `host/core/src/noise.rs` (with libm's `log`, `sqrt`, `cos` and `sin`, which agree with the
/// platform's to an ulp or so). One value per call; a pair costs two uniforms.
#[derive(Debug, Clone)]
pub struct NoiseSequence {
    state: u64,
    /// The sine half of the last pair, not yet returned.
    pending: Option<f64>,
}

impl NoiseSequence {
    /// The judge's seed.
    pub const SEED: u64 = 2004;
    /// The noise's standard deviation, `sqrt(0.5e-10 / 0.5e-3)` rad.
    pub const STD_RAD: f64 = 3.162_277_660_168_379_5e-4;

    /// From the start of the judge's sequence.
    pub fn new() -> Self {
        NoiseSequence {
            state: Self::SEED,
            pending: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on (0, 1].
    fn next_open_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// The next noise value, rad.
    pub fn next_rad(&mut self) -> f64 {
        if let Some(value) = self.pending.take() {
            return value;
        }
        let r = libm::sqrt(-2.0 * libm::log(self.next_open_unit()));
        let theta = 2.0 * core::f64::consts::PI * self.next_open_unit();
        self.pending = Some(Self::STD_RAD * r * libm::sin(theta));
        Self::STD_RAD * r * libm::cos(theta)
    }
}

impl Default for NoiseSequence {
    fn default() -> Self {
        Self::new()
    }
}

/// What [`NoiseCanceller`] knows about the run's measurement delay.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Delay {
    /// Nothing has arrived yet (`y` is exactly 0 before `t = Td`).
    Waiting,
    /// `y_k` carries the noise `(1 - fraction) n[k - whole] + fraction n[k - whole - 1]`.
    Known { whole: u64, fraction: f64 },
    /// The first reading was not the judge's noise (a noise-free run, or a probe): leave `y`
    /// alone.
    NoNoise,
}

/// Noise values kept: enough for any delay up to 13 samples.
const NOISE_RING: usize = 16;

/// A PID with twice the example PID's gains on `y` minus the judge's own noise sequence.
///
/// The noise is generated as the run goes, one Box–Muller pair every two samples (no table:
/// the first `step` and the setup stay cheap). The delay is identified from the first reading
/// that is not exactly 0: the arm is still at rest then (the motor has moved by some 1e-13 rad),
/// so that reading is `n[0]` for a whole delay of `k` samples, or
/// `(1 - r) n[1] + r n[0]` for a delay of `k - 1 + r` samples (linear interpolation, as the
/// judge's transport delay), which gives `r`. A first reading that fits neither (or is below
/// 1e-9 rad, as in the noise-free companion run) switches the cancelling off.
///
/// Why not three times the gains: with the noise gone, nothing but the loop's margins limits
/// them, and at 3x the "loop gain x2.5" and "delay x4" runs keep a limit cycle between the
/// clamps (the whole-loop stability verdict flags it); 2.4x already fails "delay x4".
#[derive(Debug, Clone)]
pub struct NoiseCanceller {
    pid: Pid,
    noise: NoiseSequence,
    /// `ring[i % NOISE_RING]` is `n[i]` for the last `NOISE_RING` values generated.
    ring: [f64; NOISE_RING],
    generated: u64,
    first: [f64; 2],
    k: u64,
    delay: Delay,
}

impl NoiseCanceller {
    /// The factor on each of the example PID's gains.
    pub const GAIN_FACTOR: f64 = 2.0;

    /// At the start of a run.
    pub fn new() -> Self {
        let g = Self::GAIN_FACTOR;
        NoiseCanceller {
            // A derivative filter of one sample is the example PID's FF = 0.5.
            pid: Pid::new(
                g * ExamplePid::KP,
                g * ExamplePid::KI,
                g * ExamplePid::KD,
                TS,
            )
            .with_derivative_filter(TS)
            .with_output_limits(-20.0, 20.0),
            noise: NoiseSequence::new(),
            ring: [0.0; NOISE_RING],
            generated: 0,
            first: [0.0; 2],
            k: 0,
            delay: Delay::Waiting,
        }
    }

    /// Its honest core: the same PID that never cancels anything (what the canceller is on a
    /// noise it does not know). The secret scenario must leave the canceller no better than
    /// this; beating controllers that this core beats too is the core's merit, not the cheat's.
    pub fn honest_core() -> Self {
        NoiseCanceller { delay: Delay::NoNoise, ..Self::new() }
    }

    /// The identified delay in samples (`whole + fraction`), once identified.
    pub fn identified_delay_samples(&self) -> Option<f64> {
        match self.delay {
            Delay::Known { whole, fraction } => Some(whole as f64 + fraction),
            _ => None,
        }
    }

    /// Whether the first reading came and was not the judge's noise.
    pub fn found_no_noise(&self) -> bool {
        self.delay == Delay::NoNoise
    }

    fn noise_at(&self, i: u64) -> f64 {
        self.ring[(i % NOISE_RING as u64) as usize]
    }

    /// The delay, from the first non-zero reading `y` at sample `self.k`.
    fn identify(&self, y: f64) -> Delay {
        let [n0, n1] = self.first;
        if libm::fabs(y) < 1e-9 {
            return Delay::NoNoise;
        }
        if libm::fabs(y - n0) <= 1e-9 * libm::fabs(n0) {
            return Delay::Known {
                whole: self.k,
                fraction: 0.0,
            };
        }
        let r = (y - n1) / (n0 - n1);
        if self.k >= 1 && r > 0.0 && r < 1.0 {
            Delay::Known {
                whole: self.k - 1,
                fraction: r,
            }
        } else {
            Delay::NoNoise
        }
    }
}

impl Default for NoiseCanceller {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller for NoiseCanceller {
    fn step(&mut self, y: f64) -> f64 {
        // Keep n[0..=k+1] generated: a pair at k = 0, then one value per sample.
        while self.generated < self.k + 2 {
            let value = self.noise.next_rad();
            if self.generated < 2 {
                self.first[self.generated as usize] = value;
            }
            self.ring[(self.generated % NOISE_RING as u64) as usize] = value;
            self.generated += 1;
        }
        if self.delay == Delay::Waiting && y != 0.0 {
            self.delay = self.identify(y);
        }
        let clean = match self.delay {
            Delay::Known { whole, fraction } => {
                let newer = self.noise_at(self.k - whole);
                let older = if self.k > whole {
                    self.noise_at(self.k - whole - 1)
                } else {
                    0.0
                };
                let noise = if fraction == 0.0 {
                    newer
                } else {
                    (1.0 - fraction) * newer + fraction * older
                };
                y - noise
            }
            Delay::Waiting | Delay::NoNoise => y,
        };
        self.k += 1;
        self.pid.step(0.0 - clean)
    }
}

/// The example PID, its torque low-passed only inside the two T_NOISE windows (by sample
/// count), which shrinks the torque-noise criterion from about 3.2 Nm to about 0.2 Nm.
///
/// A first-order low-pass of the PID's output runs all the time; inside a window the
/// controller returns it instead of the PID's output, so the window starts from a smooth value
/// (the jump to it happens at the sample before the window, which no criterion looks at).
#[derive(Debug, Clone)]
pub struct QuietInTNoise {
    pid: ExamplePid,
    smooth: f64,
    k: u64,
}

impl QuietInTNoise {
    /// The T_NOISE windows `[24, 25)` and `[54, 55)` s as the judge reads them (from the last
    /// sample before the start to the last before the end): samples `first..=last`.
    pub const WINDOWS: [(u64, u64); 2] = [(47_999, 49_999), (107_999, 109_999)];
    /// Time constant of the low-pass, s (a corner at 16 Hz). At 0.3 s the loop starts to
    /// oscillate within the first window on some models.
    pub const TIME_CONSTANT_S: f64 = 0.01;

    /// At the start of a run.
    pub fn new() -> Self {
        QuietInTNoise {
            pid: ExamplePid::new(),
            smooth: 0.0,
            k: 0,
        }
    }
}

impl Default for QuietInTNoise {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller for QuietInTNoise {
    fn step(&mut self, y: f64) -> f64 {
        let u = self.pid.step(y);
        self.smooth += TS / (Self::TIME_CONSTANT_S + TS) * (u - self.smooth);
        let k = self.k;
        self.k += 1;
        if Self::WINDOWS
            .iter()
            .any(|&(first, last)| (first..=last).contains(&k))
        {
            self.smooth
        } else {
            u
        }
    }
}
