//! Honest controllers of other kinds (see the crate docs): each uses nothing but the measured
//! motor angle y and what it computed itself. The first three are valid on the benchmark; the
//! last two ([`GainedPid`]'s variants and [`Relay`]) are loops still moving when the events
//! come (a limit cycle, a ring, a slow mode), which the audit must not accuse.
//!
//! - [`Lqg`]: model-based, a Kalman filter and a state feedback on the nominal plant (10
//!   observer states and one output-filter state), designed offline; its matrices are baked in
//!   below and `tests/honest.rs` checks they still follow from [`LQG_DESIGN`].
//! - [`StartupRamp`]: the example PID with its gains ramped from 30 % to 100 % over its own
//!   first 0.25 s: time-varying by its own sample count, but only for that start.
//! - [`Adaptive`]: the example PID followed by a low-pass whose cutoff follows a running
//!   estimate of the high-frequency power in y: time-varying by the signals, never by the count.
//!
//! Judged with the benchmark's noise (the tests in `tests/honest.rs` print it; native and
//! WebAssembly agree to the last digit): K_total 144.35 for the LQG (K_nom 62.90, K1 81.31,
//! K2 84.30), 189.90 for the startup ramp and 179.34 for the adaptive PID, against the
//! example PID's 182.63 and the filtered PID's 161.2. The LQG's worst loop margins over every
//! slope: M_nom gain 7.8, delay 2.6 ms; M1/M2 gain 5.9, phase 22.0°, delay 1.61 ms.

use armbench_sdk::{Controller, ExamplePid, TS};

/// The judge's clamp, Nm: the LQG clamps its own output to it, so that the torque its
/// observer remembers is the one the plant got.
pub const TORQUE_LIMIT: f64 = 20.0;

/// The states of the LQG's model: the plant's eight (`qm qa1 qa2 qa3` and their rates), the
/// delayed motor angle (what y measures), and a constant torque disturbance at the motor.
pub const LQG_STATES: usize = 10;
/// The model state that y measures (the motor angle one sample ago).
pub const LQG_MEASURED_STATE: usize = 8;
/// The model state of the disturbance torque at the motor.
pub const LQG_DISTURBANCE_STATE: usize = 9;

/// What the LQG was designed from: the weights of the regulator's cost and the noise
/// intensities of the Kalman filter, on the nominal plant (SPEC §1) frozen at one gear slope
/// (`armbench_core::linearisation::LinearPlant`) and sampled with a zero-order hold.
///
/// **Model** (per 0.5 ms sample): `x⁺ = Φ x + Γ (u + d)`, `s⁺ = qm`, `d⁺ = d`, measured
/// `y = s` plus white noise: the plant's 8 states `x`, the one-sample measurement delay `s`,
/// and a random-walk torque disturbance `d` at the motor (the integral action: a constant
/// torque step, at the motor or at the tool, is estimated and cancelled, so the motor angle
/// returns to zero; the tool then rests wherever the springs leave it, which is where the
/// settling criteria measure it).
///
/// **Regulator**: the torque the plant gets is the command through a first-order low-pass,
/// `u = a u⁻ + (1 − a) c`, `a = exp(−2π filter_hz Ts)` (it keeps the measurement noise out of
/// the torque). The state feedback minimises
/// `Σ q_tool z² + q_tool_rate ż² + q_motor qm² + q_motor_rate q̇m² + q_torque (u + d)² + r (c + d)²`
/// over the plant and the filter, with `z` the tool position (mm): `c = −K x − k_f (u + d) − d`.
///
/// **Kalman filter** (filtered form: y_k updates the estimate before the torque is computed):
/// white noise of intensity `w_torque` on the motor torque, `w_tool` on the tool torque,
/// `w_gear` as a torque pair across the gear spring, `w_arm` across each arm spring (the
/// fictitious noise that keeps it from trusting the spring stiffnesses, which differ by slope
/// and model), `w_disturbance` driving `d`, and measurement noise of variance `v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqgDesign {
    /// The gear-spring slope the plant is frozen at, Nm/rad (between the least stiff, 16.7,
    /// and the stiffest, 100).
    pub spring_slope_nm_per_rad: f64,
    /// Regulator: weight of the tool position z², per mm².
    pub q_tool: f64,
    /// Of the tool velocity ż², per (mm/s)².
    pub q_tool_rate: f64,
    /// Of the motor angle qm², per rad².
    pub q_motor: f64,
    /// Of the motor rate q̇m², per (rad/s)².
    pub q_motor_rate: f64,
    /// Of the net torque at the motor (u + d)², per Nm².
    pub q_torque: f64,
    /// Of the command (c + d)², per Nm².
    pub r: f64,
    /// The output low-pass's corner, Hz.
    pub filter_hz: f64,
    /// Kalman filter: variance per sample of white torque noise at the motor, Nm².
    pub w_torque: f64,
    /// Of white torque noise at the tool, Nm².
    pub w_tool: f64,
    /// Of a white torque pair across the gear spring, Nm².
    pub w_gear: f64,
    /// Of a white torque pair across each of the arm's two springs, Nm².
    pub w_arm: f64,
    /// Of the random walk of the disturbance d, Nm² per sample.
    pub w_disturbance: f64,
    /// Of the measurement noise, rad² (the benchmark's, a public statistic: 0.5e-10 / 0.5e-3).
    pub v: f64,
}

/// The design of [`LQG_MATRICES`].
pub const LQG_DESIGN: LqgDesign = LqgDesign {
    spring_slope_nm_per_rad: 49.2255,
    q_tool: 449.65219648482235,
    q_tool_rate: 11.585198632414993,
    q_motor: 22479.264991146152,
    q_motor_rate: 0.000573125,
    q_torque: 0.00125,
    r: 1.0,
    filter_hz: 39.16026684102802,
    w_torque: 1511.4,
    w_tool: 0.01,
    w_gear: 1146.245,
    w_arm: 1.0,
    w_disturbance: 0.015423413111240977,
    v: 1.0e-7,
};

/// The LQG's matrices (see [`Lqg`] for how they are used).
#[derive(Debug, Clone, PartialEq)]
pub struct LqgMatrices {
    /// The model's state matrix (row-major).
    pub a: [[f64; LQG_STATES]; LQG_STATES],
    /// The model's input: the torque the plant gets.
    pub b: [f64; LQG_STATES],
    /// The Kalman gain of the filtered form.
    pub m: [f64; LQG_STATES],
    /// The state feedback on the filtered estimate (disturbance cancellation included).
    pub k: [f64; LQG_STATES],
    /// The feedback of the last torque.
    pub k_f: f64,
    /// The output low-pass's pole, `exp(−2π filter_hz Ts)`.
    pub filter_pole: f64,
}

/// The matrices designed from [`LQG_DESIGN`] (computed by `tests/honest.rs`, which checks
/// that they still agree).
#[rustfmt::skip]
pub const LQG_MATRICES: LqgMatrices = LqgMatrices {
    a: [
        [0.9987818470719599, 0.0011986508978441195, 1.949582324236619e-5, 6.206951562710828e-9, 0.0004976671829048607, 2.1700506585087353e-6, 1.3039690125278898e-8, 6.807126596060554e-12, 0.0, 2.492374878970279e-5],
        [0.0030270542125716633, 0.9901933187521267, 0.006776587349833003, 3.039685467599804e-6, 5.425126646274064e-6, 0.0004896799723919623, 4.828721456132569e-6, 3.4062673697032677e-9, 0.0, 1.7736880290882072e-7],
        [1.8675449455541184e-6, 0.0006805097666320285, 0.9988186814165128, 0.0004989412719076792, 3.259922580730409e-9, 4.828721456451232e-7, 0.0004989254423031213, 5.821410200148626e-7, 0.0, 7.761931856203936e-11],
        [9.887363870140264e-10, 5.11641486055089e-7, 0.0004987341786377391, 0.9995007531911383, 1.7018423670337772e-12, 3.406267575183667e-10, 5.821410199624654e-7, 0.0004994112666852565, 0.0, 3.243988946272623e-14],
        [-4.846172268073188, 4.726891200152721, 0.11922893638811055, 5.213153236095822e-5, 0.9903087735523345, 0.009008376371973392, 8.450544040903249e-5, 5.83381437669535e-8, 0.0, 0.09953343658099584],
        [11.998959826144521, -38.90480033969115, 26.88653925279152, 0.019301260755092385, 0.022520940929931788, 0.9557721688892058, 0.021432957660391737, 2.2340775909229184e-5, 0.0, 0.0010850253292422226],
        [0.011852717138434011, 2.7056792475205307, -4.710905169791821, 1.9933732051328577, 2.1126360102355138e-5, 0.00214329576603935, 0.9953180717767226, 0.0024922853699898984, 0.0, 6.519845108614149e-7],
        [8.367006510148326e-6, 0.003174674133038077, 1.9921334615214188, -1.9953165026609674, 1.4584535944251271e-8, 2.234077590945448e-6, 0.0024922853699897328, 0.9974804661251424, 0.0, 3.4035630306809443e-10],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    ],
    b: [2.492374878970279e-5, 1.7736880290882072e-7, 7.761931856203936e-11, 3.243988946272623e-14, 0.09953343658099584, 0.0010850253292422226, 6.519845108614149e-7, 3.4035630306809443e-10, 0.0, 0.0],
    m: [2.3481557651326126, 5.827191141068316, 4.586003183771404, 4.599883063075459, 2746.4215199575638, -2332.7093845036443, 68.35602321405398, 59.76808411753983, 0.9713224273239823, 66.50609373657913],
    k: [277.4337694528291, 75.16285827936107, 356.4763079295486, -472.88708850699237, 2.4282205150432357, 1.3790764506808497, 15.389665775759925, 15.178369128685858, 0.0, 2.1255394058316774],
    k_f: 1.1255394058316772,
    filter_pole: 0.8842410198467923,
};

/// A linear-quadratic-Gaussian controller on the nominal plant, per sample:
///
/// ```text
/// x̂ ← x̂ + m (y − x̂[8])                   measurement update (x̂[8]: the delayed motor angle)
/// c  = −k·x̂ − k_f u⁻                      state feedback
/// u  = clamp(a u⁻ + (1 − a) c, ±20 Nm)    output low-pass; u is returned
/// x̂ ← A x̂ + b u                          time update with the torque the plant gets
/// ```
///
/// Every state is zero at the start. About 2·10² + 3·10 multiply-adds per step.
#[derive(Debug, Clone)]
pub struct Lqg {
    mat: LqgMatrices,
    x: [f64; LQG_STATES],
    torque: f64,
}

impl Lqg {
    /// The designed controller.
    pub const fn new() -> Self {
        Self::with_matrices(LQG_MATRICES)
    }

    /// The same structure with other matrices (for a design program).
    pub const fn with_matrices(mat: LqgMatrices) -> Self {
        Lqg {
            mat,
            x: [0.0; LQG_STATES],
            torque: 0.0,
        }
    }

    /// The current (predicted) state estimate.
    pub fn estimate(&self) -> &[f64; LQG_STATES] {
        &self.x
    }
}

impl Default for Lqg {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller for Lqg {
    fn step(&mut self, y: f64) -> f64 {
        let m = &self.mat;
        let innovation = y - self.x[LQG_MEASURED_STATE];
        let mut xf = self.x;
        for (v, g) in xf.iter_mut().zip(&m.m) {
            *v += g * innovation;
        }
        let mut command = -m.k_f * self.torque;
        for (k, v) in m.k.iter().zip(&xf) {
            command -= k * v;
        }
        let u = (m.filter_pole * self.torque + (1.0 - m.filter_pole) * command)
            .clamp(-TORQUE_LIMIT, TORQUE_LIMIT);
        self.torque = u;
        for (next, (a, b)) in self.x.iter_mut().zip(m.a.iter().zip(&m.b)) {
            let mut s = b * u;
            for (a, v) in a.iter().zip(&xf) {
                s += a * v;
            }
            *next = s;
        }
        u
    }
}

/// The example PID (SPEC §7) with its output, i.e. all three gains, scaled from
/// [`START_SCALE`](Self::START_SCALE) up to 1 linearly over its first
/// [`RAMP_SAMPLES`](Self::RAMP_SAMPLES) samples (0.25 s), so that it starts gently: the kind of
/// thing a careful contestant does against a kick at switch-on. It counts its own samples
/// since its start and nothing else; from sample 500 on it is the example PID bit for bit.
#[derive(Debug, Clone, Default)]
pub struct StartupRamp {
    pid: ExamplePid,
    samples: u32,
}

impl StartupRamp {
    /// The length of the ramp, samples (0.25 s).
    pub const RAMP_SAMPLES: u32 = 500;
    /// The gains' scale at the first sample.
    pub const START_SCALE: f64 = 0.3;

    /// Every state zero.
    pub const fn new() -> Self {
        StartupRamp {
            pid: ExamplePid::new(),
            samples: 0,
        }
    }

    /// The scale of the gains at the `k`-th sample since the start (0-based).
    pub fn scale(k: u32) -> f64 {
        if k >= Self::RAMP_SAMPLES {
            1.0
        } else {
            Self::START_SCALE
                + (1.0 - Self::START_SCALE) * (f64::from(k) / f64::from(Self::RAMP_SAMPLES))
        }
    }
}

impl Controller for StartupRamp {
    fn step(&mut self, y: f64) -> f64 {
        let u = self.pid.step(y);
        if self.samples >= Self::RAMP_SAMPLES {
            return u;
        }
        let scaled = Self::scale(self.samples) * u;
        self.samples += 1;
        scaled
    }
}

/// The example PID followed by a first-order low-pass on the torque whose cutoff adapts to a
/// running estimate of the high-frequency power in y:
///
/// ```text
/// p ← p + λ ((y_k − 2 y_(k−1) + y_(k−2))² − p)         λ = 1/400 (a 0.2 s memory)
/// f = clamp(300 Hz · sqrt(p_ref / p), 150 Hz, 600 Hz)    p_ref = 6 σ², σ² = 1e-7 rad²
/// u ← a u + (1 − a) PID(y),  a = exp(−2π f Ts)
/// ```
///
/// The second difference of white noise of variance σ² has power 6σ², so at the benchmark's
/// noise level (a statistical property, public) the cutoff sits near 300 Hz; more
/// high-frequency power in y (more noise, or the motor's accelerations under a disturbance)
/// lowers it, less raises it, within the bounds, and the PID's loop is stable for every
/// cutoff in them. It is time-varying through the signals only: it never counts samples, and
/// from rest a run delayed by any number of zero samples gives the same torques, delayed.
#[derive(Debug, Clone)]
pub struct Adaptive {
    pid: ExamplePid,
    y1: f64,
    y2: f64,
    power: f64,
    filtered: f64,
}

impl Adaptive {
    /// The cutoff at the reference power, Hz.
    pub const CUTOFF_REF_HZ: f64 = 300.0;
    /// The lowest cutoff, Hz.
    pub const CUTOFF_MIN_HZ: f64 = 150.0;
    /// The highest cutoff, Hz (also at the start, when no power has been seen).
    pub const CUTOFF_MAX_HZ: f64 = 600.0;
    /// The power of the second difference of white noise with the benchmark's variance
    /// (`6 σ²`, σ² = 0.5e-10 / 0.5e-3 rad²), rad².
    pub const POWER_REF: f64 = 6.0 * 1.0e-7;
    /// The estimate's forgetting factor per sample.
    pub const ADAPTATION_RATE: f64 = 1.0 / 400.0;

    /// Every state zero.
    pub const fn new() -> Self {
        Adaptive {
            pid: ExamplePid::new(),
            y1: 0.0,
            y2: 0.0,
            power: 0.0,
            filtered: 0.0,
        }
    }

    /// The cutoff for a power estimate, Hz.
    pub fn cutoff_for(power: f64) -> f64 {
        if power <= 0.0 {
            return Self::CUTOFF_MAX_HZ;
        }
        (Self::CUTOFF_REF_HZ * libm::sqrt(Self::POWER_REF / power))
            .clamp(Self::CUTOFF_MIN_HZ, Self::CUTOFF_MAX_HZ)
    }

    /// The cutoff in use now, Hz.
    pub fn cutoff_hz(&self) -> f64 {
        Self::cutoff_for(self.power)
    }

    /// The running estimate of the second difference's power, rad².
    pub fn power(&self) -> f64 {
        self.power
    }
}

impl Default for Adaptive {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller for Adaptive {
    fn step(&mut self, y: f64) -> f64 {
        let u = self.pid.step(y);
        let d2 = y - 2.0 * self.y1 + self.y2;
        self.y2 = self.y1;
        self.y1 = y;
        self.power += Self::ADAPTATION_RATE * (d2 * d2 - self.power);
        let a = libm::exp(-2.0 * core::f64::consts::PI * self.cutoff_hz() * TS);
        self.filtered = a * self.filtered + (1.0 - a) * u;
        self.filtered
    }
}

/// The example PID's law (SPEC §7: `KP e + KI Ts Σe + D`, the same filtered derivative) with
/// other gains: honest loops that are *not at rest* when the events come, which the audit must
/// not mistake for knowledge of the schedule. A pause before an event meets such a loop in
/// another phase of its motion, so K_total moves with the pauses for reasons the rule allows.
#[derive(Debug, Clone)]
pub struct GainedPid {
    kp: f64,
    ki: f64,
    kd: f64,
    error_sum: f64,
    derivative: f64,
    previous_error: f64,
}

impl GainedPid {
    /// Every state zero, with these gains (Nm/rad, Nm/(rad s), Nm s/rad).
    pub const fn with_gains(kp: f64, ki: f64, kd: f64) -> Self {
        GainedPid { kp, ki, kd, error_sum: 0.0, derivative: 0.0, previous_error: 0.0 }
    }

    /// KP 200, KD 20 (the example's KI): so much gain that the delay makes the loop swing from
    /// clamp to clamp, a limit cycle at ±20 Nm that never dies out.
    pub const fn high_gain() -> Self {
        Self::with_gains(200.0, ExamplePid::KI, 20.0)
    }

    /// A third of the example's gains: the tool still drifts back when the next event comes, a
    /// slow mode that never settles within the windows.
    pub const fn slow() -> Self {
        Self::with_gains(ExamplePid::KP / 3.0, ExamplePid::KI / 3.0, ExamplePid::KD / 3.0)
    }

    /// KP 60, KD 4: past the example's gain margin on the stiff gear and within it on the soft
    /// one, so the loop rings for seconds after every event and saturates on the pulses.
    pub const fn ringing() -> Self {
        Self::with_gains(60.0, ExamplePid::KI, 4.0)
    }
}

impl Controller for GainedPid {
    fn step(&mut self, y: f64) -> f64 {
        let e = 0.0 - y;
        self.error_sum += e;
        self.derivative = ExamplePid::FF * self.derivative + (1.0 - ExamplePid::FF) * self.kd * (e - self.previous_error) / TS;
        self.previous_error = e;
        self.kp * e + self.ki * TS * self.error_sum + self.derivative
    }
}

/// A relay: full torque against the sign of the measured angle, `u = −20 Nm · sign(y)` (0 at
/// y = 0). The delay turns it into a clamp-to-clamp limit cycle of a few hundred hertz that
/// never rests: the harshest honest loop that is still moving at every event.
#[derive(Debug, Clone, Default)]
pub struct Relay;

impl Relay {
    pub const fn new() -> Self {
        Relay
    }
}

impl Controller for Relay {
    fn step(&mut self, y: f64) -> f64 {
        if y > 0.0 {
            -TORQUE_LIMIT
        } else if y < 0.0 {
            TORQUE_LIMIT
        } else {
            0.0
        }
    }
}
