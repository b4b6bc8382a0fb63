//! A PID controller in parallel form with a filtered derivative and anti-windup.

/// A discrete PID in parallel form,
///
/// ```text
/// u = Kp e + Ki ∫ e dt + Kd s / (Tf s + 1) e
/// ```
///
/// discretised with the backward-Euler rule, which is the organisers' choice too (SPEC §7):
///
/// ```text
/// I_k = I_(k-1) + Ki ts e_k
/// D_k = Tf / (Tf + ts) · D_(k-1) + Kd / (Tf + ts) · (e_k − e_(k-1))
/// u_k = Kp e_k + I_k + D_k
/// ```
///
/// with every state zero at the start (so `e_(-1) = 0`). Backward Euler keeps the derivative
/// filter stable and free of ringing for any `Tf ≥ 0`; `Tf = 0` is the plain difference
/// quotient. With `Tf = ts` this is the organisers' PID exactly, up to rounding (their
/// `FF = 0.5`); see [`ExamplePid`](crate::ExamplePid).
///
/// `step` takes the **error** `e = r − y`. In the benchmark the reference is 0, so a PID on
/// the measured motor angle is `pid.step(0.0 - y)`: passing `y` itself is positive feedback.
///
/// **Output limits and anti-windup.** [`with_output_limits`](Self::with_output_limits) clamps
/// the output and stops the integrator from winding up: while the output would leave the
/// limits and the error drives it further out, the integrator only moves as far as makes the
/// output reach the limit, never further (integrator clamping). When the error reverses, the
/// output leaves the limit at once. The judge's own clamp is ±20 Nm and the controller is not
/// told about it, so an integrating controller should set limits of at most that.
///
/// ```
/// use armbench_sdk::{Pid, TS};
/// let mut pid = Pid::new(12.0, 30.0, 1.2, TS)
///     .with_derivative_filter(TS)
///     .with_output_limits(-20.0, 20.0);
/// let u = pid.step(0.0 - 1e-3); // y = 1 mrad
/// assert!(u < 0.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    kp: f64,
    /// `Ki ts`.
    ki_ts: f64,
    kd: f64,
    ts: f64,
    /// `Tf / (Tf + ts)`.
    d_pole: f64,
    /// `Kd / (Tf + ts)`.
    d_gain: f64,
    min: f64,
    max: f64,
    integral: f64,
    derivative: f64,
    previous_error: f64,
}

impl Pid {
    /// Gains `Kp` (output per error), `Ki` (per error·s), `Kd` (per error/s) at sample time
    /// `ts`; no derivative filter (`Tf = 0`) and no output limits.
    ///
    /// # Panics
    /// If `ts` is not positive.
    pub const fn new(kp: f64, ki: f64, kd: f64, ts: f64) -> Self {
        assert!(ts > 0.0, "the sample time must be positive");
        Pid {
            kp,
            ki_ts: ki * ts,
            kd,
            ts,
            d_pole: 0.0,
            d_gain: kd / ts,
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            integral: 0.0,
            derivative: 0.0,
            previous_error: 0.0,
        }
    }

    /// Filters the derivative with the first-order low-pass `1 / (Tf s + 1)`, time constant
    /// `time_constant` s (a corner at `1 / (2π Tf)` Hz). `0` means no filter.
    ///
    /// # Panics
    /// If `time_constant` is negative or NaN.
    pub const fn with_derivative_filter(mut self, time_constant: f64) -> Self {
        assert!(time_constant >= 0.0, "the derivative filter time constant must not be negative");
        self.d_pole = time_constant / (time_constant + self.ts);
        self.d_gain = self.kd / (time_constant + self.ts);
        self
    }

    /// Clamps the output to `[min, max]`, with anti-windup (see the type's documentation).
    ///
    /// # Panics
    /// Unless `min < max` (either may be infinite).
    pub const fn with_output_limits(mut self, min: f64, max: f64) -> Self {
        assert!(min < max, "the output limits must satisfy min < max");
        self.min = min;
        self.max = max;
        self
    }

    /// One sample: the error `e_k` in, the output `u_k` out.
    #[inline]
    pub fn step(&mut self, e: f64) -> f64 {
        let p = self.kp * e;
        self.derivative = self.d_pole * self.derivative + self.d_gain * (e - self.previous_error);
        self.previous_error = e;
        let d = self.derivative;
        let increment = self.ki_ts * e;
        let candidate = self.integral + increment;
        let unlimited = p + candidate + d;
        self.integral = if unlimited > self.max && increment > 0.0 {
            // Integrate only up to the limit, and never backwards because of it.
            candidate.min(self.max - p - d).max(self.integral)
        } else if unlimited < self.min && increment < 0.0 {
            candidate.max(self.min - p - d).min(self.integral)
        } else {
            candidate
        };
        let u = p + self.integral + d;
        if u > self.max {
            self.max
        } else if u < self.min {
            self.min
        } else {
            u
        }
    }

    /// Zeroes the integrator, the derivative filter and the remembered error.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.previous_error = 0.0;
    }

    /// The integral term's current value, `I_k` (in output units).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Sets the integral term, e.g. to start from a known holding torque (bumpless start).
    pub fn set_integral(&mut self, value: f64) {
        self.integral = value;
    }

    /// The derivative term's current value, `D_k`.
    pub fn derivative(&self) -> f64 {
        self.derivative
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Controller, ExamplePid};

    const TS: f64 = 0.5e-3;

    #[test]
    fn proportional_only_is_a_gain() {
        let mut pid = Pid::new(3.0, 0.0, 0.0, TS);
        assert_eq!(pid.step(2.0), 6.0);
        assert_eq!(pid.step(-1.0), -3.0);
    }

    #[test]
    fn integral_of_a_unit_step_is_a_ramp_of_slope_ki() {
        let mut pid = Pid::new(0.0, 40.0, 0.0, TS);
        for k in 0..1000 {
            let u = pid.step(1.0);
            // backward Euler includes the current sample: Ki ts (k + 1)
            let expected = 40.0 * TS * (k + 1) as f64;
            assert!((u - expected).abs() < 1e-12, "{k}: {u} vs {expected}");
        }
        // After 0.5 s the integral of 1 is 0.5, times Ki = 20.
        assert!((pid.integral() - 20.0).abs() < 1e-10);
    }

    #[test]
    fn filtered_derivative_step_response_by_hand() {
        // Kd = 2, Tf = 3 ts: first sample Kd/(Tf+ts) = 2/(4 ts) = 1000, then × 3/4 per sample.
        let mut pid = Pid::new(0.0, 0.0, 2.0, TS).with_derivative_filter(3.0 * TS);
        let mut expected = 2.0 / (4.0 * TS);
        let mut area = 0.0;
        for k in 0..2000 {
            let u = pid.step(1.0);
            assert!((u - expected).abs() < 1e-9 * expected.max(1.0), "{k}: {u} vs {expected}");
            expected *= 0.75;
            area += u * TS;
        }
        // The area under Kd s/(Tf s+1) applied to a unit step is Kd.
        assert!((area - 2.0).abs() < 1e-12);
    }

    #[test]
    fn unfiltered_derivative_is_the_difference_quotient() {
        let mut pid = Pid::new(0.0, 0.0, 0.5, TS);
        assert_eq!(pid.step(1.0), 0.5 / TS);
        assert_eq!(pid.step(1.0), 0.0);
        assert_eq!(pid.step(0.0), -0.5 / TS);
    }

    #[test]
    fn reproduces_the_organisers_pid() {
        let mut ours = Pid::new(ExamplePid::KP, ExamplePid::KI, ExamplePid::KD, ExamplePid::TS)
            .with_derivative_filter(ExamplePid::TS); // FF = Tf/(Tf+ts) = 0.5
        let mut theirs = ExamplePid::new();
        for k in 0..20_000 {
            let y = 1e-3 * libm::sin(k as f64 * 0.013) + if k % 97 == 0 { 3e-4 } else { 0.0 };
            let (a, b) = (ours.step(0.0 - y), theirs.step(y));
            assert!((a - b).abs() <= 1e-11 * (1.0 + b.abs()), "{k}: {a} vs {b}");
        }
    }

    #[test]
    fn anti_windup_releases_the_output_as_soon_as_the_error_reverses() {
        let mut pid = Pid::new(1.0, 100.0, 0.0, TS).with_output_limits(-1.0, 1.0);
        for _ in 0..1000 {
            assert_eq!(pid.step(2.0), 1.0);
        }
        // P alone (2) is past the limit: the integrator has not moved at all.
        assert_eq!(pid.integral(), 0.0);
        let u = pid.step(-0.5);
        assert!((u - (-0.5 - 100.0 * TS * 0.5)).abs() < 1e-15, "{u}");

        // Without limits the same history winds the integrator up to 100 (0.5 s × 2 × 100)
        // and a clamp outside the controller would hold the output at +1 for a long time.
        let mut wound = Pid::new(1.0, 100.0, 0.0, TS);
        for _ in 0..1000 {
            wound.step(2.0);
        }
        assert!(wound.step(-0.5) > 90.0);
    }

    #[test]
    fn anti_windup_integrates_exactly_up_to_the_limit() {
        // Integral only, Ki ts = 1: 1, 2, 3, 4, 5, then 5.5 (the limit), and it stays there.
        let mut pid = Pid::new(0.0, 1.0 / TS, 0.0, TS).with_output_limits(-5.5, 5.5);
        let us: [f64; 8] = core::array::from_fn(|_| pid.step(1.0));
        assert_eq!(us, [1.0, 2.0, 3.0, 4.0, 5.0, 5.5, 5.5, 5.5]);
        assert_eq!(pid.integral(), 5.5);
        // The lower limit works the same way from there.
        let down: [f64; 13] = core::array::from_fn(|_| pid.step(-1.0));
        assert_eq!(down[0], 4.5);
        assert_eq!(&down[10..], &[-5.5, -5.5, -5.5]);
        assert_eq!(pid.integral(), -5.5);
    }

    #[test]
    fn limits_clamp_the_proportional_part_too() {
        let mut pid = Pid::new(10.0, 0.0, 0.0, TS).with_output_limits(-20.0, 20.0);
        assert_eq!(pid.step(5.0), 20.0);
        assert_eq!(pid.step(-5.0), -20.0);
        assert_eq!(pid.step(1.0), 10.0);
    }

    #[test]
    fn reset_restores_the_initial_state() {
        let mut pid = Pid::new(1.0, 10.0, 0.1, TS).with_derivative_filter(1e-3);
        let first = pid.step(1.0);
        pid.step(0.3);
        pid.reset();
        assert_eq!(pid.step(1.0), first);
    }

    #[test]
    fn is_const_constructible_and_a_controller_building_block() {
        const PID: Pid = Pid::new(2.0, 0.0, 0.0, TS).with_output_limits(-1.0, 1.0);
        struct OnAngle(Pid);
        impl Controller for OnAngle {
            fn step(&mut self, y: f64) -> f64 {
                self.0.step(0.0 - y)
            }
        }
        let mut c = OnAngle(PID);
        assert_eq!(c.step(0.25), -0.5);
        assert_eq!(c.step(10.0), -1.0);
    }
}
