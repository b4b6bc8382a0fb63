//! The organisers' example controller (benchmark SPEC §7).

use crate::Controller;

/// `u_k = KP e_k + KI Ts sum_{j<=k} e_j + D_k`, `D_k = FF D_{k-1} + (1-FF) KD (e_k - e_{k-1}) / Ts`,
/// with `e = 0 - y` and every state zero at the start.
///
/// The judge's built-in PID and the sample WebAssembly PID both run this code, so the order of
/// the floating-point operations here is part of the bit-identity test between the two.
#[derive(Debug, Clone, Default)]
pub struct ExamplePid {
    error_sum: f64,
    derivative: f64,
    previous_error: f64,
}

impl ExamplePid {
    /// Proportional gain, Nm/rad.
    pub const KP: f64 = 12.0;
    /// Integral gain, Nm/(rad s).
    pub const KI: f64 = 30.0;
    /// Derivative gain, Nm s/rad.
    pub const KD: f64 = 1.2;
    /// Derivative filter factor (pole of the filtered difference quotient).
    pub const FF: f64 = 0.5;
    /// Sample time, s.
    pub const TS: f64 = 0.5e-3;

    /// Every state zero, as at the start of a run.
    pub const fn new() -> Self {
        ExamplePid { error_sum: 0.0, derivative: 0.0, previous_error: 0.0 }
    }
}

impl Controller for ExamplePid {
    #[inline]
    fn step(&mut self, y: f64) -> f64 {
        let e = 0.0 - y;
        self.error_sum += e;
        self.derivative = Self::FF * self.derivative
            + (1.0 - Self::FF) * Self::KD * (e - self.previous_error) / Self::TS;
        self.previous_error = e;
        Self::KP * e + Self::KI * Self::TS * self.error_sum + self.derivative
    }
}
