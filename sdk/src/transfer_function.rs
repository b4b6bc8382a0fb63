//! A discrete transfer function in direct form II transposed.

use crate::frequency::{self, FrequencyResponse};

/// A discrete SISO transfer function
///
/// ```text
///          b0 + b1 z^-1 + … + b(N-1) z^-(N-1)
/// H(z) = ------------------------------------
///          a0 + a1 z^-1 + … + a(N-1) z^-(N-1)
/// ```
///
/// realised in direct form II transposed (`N - 1` states, the form with the best numerical
/// behaviour for a single section). `N` is the number of coefficients, the order plus one;
/// numerator and denominator have `N` each: pad the shorter one with trailing zeros (a
/// numerator `b0 + b1 z^-1` of a second-order filter is `[b0, b1, 0.0]`). The coefficients are
/// stored divided by `a0`.
///
/// This is MATLAB's `tf(num, den, Ts)` with equal-length vectors. For order 2 prefer
/// [`Biquad`](crate::Biquad), which has the filter-design constructors; for higher orders a
/// cascade of biquads is numerically safer than one long transfer function.
///
/// ```
/// use armbench_sdk::TransferFunction;
/// // A one-sample delay: y_k = x_(k-1).
/// let mut delay = TransferFunction::new([0.0, 1.0], [1.0, 0.0]);
/// assert_eq!(delay.step(3.0), 0.0);
/// assert_eq!(delay.step(5.0), 3.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction<const N: usize> {
    b: [f64; N],
    a: [f64; N],
    /// `state[..N-1]` are the DF-II-T states; `state[N-1]` is always 0.
    state: [f64; N],
}

impl<const N: usize> TransferFunction<N> {
    /// From the coefficients of `z^0, z^-1, …` of numerator and denominator.
    ///
    /// # Panics
    /// If `N == 0` or `den[0] == 0`.
    pub const fn new(num: [f64; N], den: [f64; N]) -> Self {
        assert!(N > 0, "a transfer function needs at least one coefficient");
        let a0 = den[0];
        assert!(a0 != 0.0, "the leading denominator coefficient must not be zero");
        let mut b = [0.0; N];
        let mut a = [0.0; N];
        let mut i = 0;
        while i < N {
            b[i] = num[i] / a0;
            a[i] = den[i] / a0;
            i += 1;
        }
        TransferFunction { b, a, state: [0.0; N] }
    }

    /// The Tustin (bilinear) discretisation of the continuous `num_s(s) / den_s(s)`, both in
    /// descending powers of `s` (MATLAB order) and of length `N`: pad the numerator with
    /// leading zeros (`1 / (s + 1)` is `[0.0, 1.0], [1.0, 1.0]`). Same as MATLAB's
    /// `c2d(tf(num, den), ts, 'tustin')`.
    pub fn tustin(num_s: [f64; N], den_s: [f64; N], ts: f64) -> Self {
        Self::bilinear(num_s, den_s, frequency::tustin_constant(ts))
    }

    /// As [`tustin`](Self::tustin), pre-warped so that the discrete response at `freq_hz`
    /// equals the continuous one exactly (MATLAB's `'PrewarpFrequency'`). `freq_hz` must lie
    /// strictly between 0 and the Nyquist frequency `1 / (2 ts)`.
    pub fn tustin_prewarped(num_s: [f64; N], den_s: [f64; N], ts: f64, freq_hz: f64) -> Self {
        Self::bilinear(num_s, den_s, frequency::prewarped_constant(ts, freq_hz))
    }

    /// The bilinear substitution `s = k (z - 1) / (z + 1)` with a constant of your choice
    /// (`k = 2 / ts` is Tustin's).
    ///
    /// # Panics
    /// If the result's leading denominator coefficient, which is `den_s(k)`, is zero.
    pub fn bilinear(num_s: [f64; N], den_s: [f64; N], k: f64) -> Self {
        let (num, den) = frequency::bilinear(num_s, den_s, k);
        Self::new(num, den)
    }

    /// One sample: input `x_k`, output `y_k` (direct feed-through).
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.state[0];
        for i in 1..N {
            self.state[i - 1] = self.b[i] * x - self.a[i] * y + self.state[i];
        }
        y
    }

    /// Zeroes the states, as at the start.
    pub fn reset(&mut self) {
        self.state = [0.0; N];
    }

    /// Numerator coefficients (of `z^0, z^-1, …`), divided by the original `a0`.
    pub fn numerator(&self) -> &[f64; N] {
        &self.b
    }

    /// Denominator coefficients, divided by the original `a0` (so the first is 1).
    pub fn denominator(&self) -> &[f64; N] {
        &self.a
    }

    /// `H(1)`, the gain for a constant input: `Σ b / Σ a`. Infinite or NaN for a pole at
    /// `z = 1` (an integrator).
    pub fn dc_gain(&self) -> f64 {
        self.b.iter().sum::<f64>() / self.a.iter().sum::<f64>()
    }

    /// `H(e^{j 2π f ts})`, the response to a sinusoid of `freq_hz` sampled every `ts`.
    pub fn frequency_response(&self, freq_hz: f64, ts: f64) -> FrequencyResponse {
        frequency::ratio_on_unit_circle(&self.b, &self.a, freq_hz, ts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    const TS: f64 = 0.5e-3;

    #[test]
    fn normalises_by_a0_and_runs_the_difference_equation() {
        // 2 y_k - y_(k-1) = 4 x_k  ->  y_k = 0.5 y_(k-1) + 2 x_k
        let mut tf = TransferFunction::new([4.0, 0.0], [2.0, -1.0]);
        assert_eq!(tf.numerator(), &[2.0, 0.0]);
        assert_eq!(tf.denominator(), &[1.0, -0.5]);
        let ys: [f64; 4] = core::array::from_fn(|_| tf.step(1.0));
        assert_eq!(ys, [2.0, 3.0, 3.5, 3.75]);
        assert_eq!(tf.dc_gain(), 4.0);
        tf.reset();
        assert_eq!(tf.step(1.0), 2.0);
    }

    #[test]
    fn second_order_matches_the_direct_form_i_recursion() {
        let b = [0.2, 0.3, -0.1];
        let a = [1.0, -1.1, 0.3];
        let mut tf = TransferFunction::new(b, a);
        let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..200 {
            let x = libm::sin(k as f64 * 0.37) + if k % 7 == 0 { 1.0 } else { 0.0 };
            let expected = b[0] * x + b[1] * x1 + b[2] * x2 - a[1] * y1 - a[2] * y2;
            let y = tf.step(x);
            assert!((y - expected).abs() < 1e-12, "sample {k}: {y} vs {expected}");
            (x2, x1, y2, y1) = (x1, x, y1, expected);
        }
    }

    #[test]
    fn tustin_first_order_low_pass_by_hand() {
        // 1/(tau s + 1), K = 2/ts: (1 + q) / ((1 + K tau) + (1 - K tau) q)
        let tau = 0.01;
        let tf = TransferFunction::tustin([0.0, 1.0], [tau, 1.0], TS);
        let k = 2.0 / TS;
        let a0 = 1.0 + k * tau;
        let expected_b = [1.0 / a0, 1.0 / a0];
        let expected_a = [1.0, (1.0 - k * tau) / a0];
        for i in 0..2 {
            assert!((tf.numerator()[i] - expected_b[i]).abs() < 1e-15);
            assert!((tf.denominator()[i] - expected_a[i]).abs() < 1e-15);
        }
        assert!((tf.dc_gain() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn tustin_step_response_follows_the_continuous_one() {
        // 1/(tau s + 1): y(t) = 1 - exp(-t/tau); Tustin's error is O(ts^2) and the response
        // at the sample instants is within a fraction of a percent for tau = 40 ts.
        let tau = 0.02;
        let mut tf = TransferFunction::tustin([0.0, 1.0], [tau, 1.0], TS);
        for k in 0..400 {
            let y = tf.step(1.0);
            let t = k as f64 * TS;
            let exact = 1.0 - libm::exp(-t / tau);
            // Tustin's step response lags by ts/2 (the trapezoid sees half of the first sample)
            assert!((y - exact).abs() < 0.013, "t = {t}: {y} vs {exact}");
        }
        for _ in 0..4000 {
            tf.step(1.0);
        }
        assert!((tf.step(1.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn frequency_response_of_the_tustin_integrator() {
        // (ts/2)(1+q)/(1-q) at θ: (ts/2) cot(θ/2) / j  -> magnitude (ts/2) cot(θ/2), phase -π/2
        let tf = TransferFunction::tustin([0.0, 1.0], [1.0, 0.0], TS);
        let f = 50.0;
        let theta = 2.0 * PI * f * TS;
        let r = tf.frequency_response(f, TS);
        assert!((r.magnitude() - TS / 2.0 / libm::tan(theta / 2.0)).abs() < 1e-12);
        assert!((r.phase() + PI / 2.0).abs() < 1e-9);
        assert!(tf.dc_gain().is_infinite());
    }

    #[test]
    fn third_order_tustin_preserves_dc_gain_and_prewarped_frequency() {
        // H(s) = 6 / ((s+1)(s+2)(s+3)) = 6 / (s^3 + 6 s^2 + 11 s + 6): DC gain 1.
        let num = [0.0, 0.0, 0.0, 6.0];
        let den = [1.0, 6.0, 11.0, 6.0];
        let f = 200.0;
        let tf = TransferFunction::tustin_prewarped(num, den, TS, f);
        // Poles at 1-3 rad/s sampled at 2 kHz sit within 0.0015 of z = 1: Σa is 8e-10, left
        // after cancelling terms of order 1, so DC is good to about 1e-16 / 8e-10. This is
        // why long transfer functions of slow systems are better split into biquads.
        assert!((tf.dc_gain() - 1.0).abs() < 1e-5, "{}", tf.dc_gain());
        // Continuous response at ω: 6 / ((jω+1)(jω+2)(jω+3)).
        let w = 2.0 * PI * f;
        let mag = 6.0 / (libm::hypot(1.0, w) * libm::hypot(2.0, w) * libm::hypot(3.0, w));
        let phase = -(libm::atan(w) + libm::atan(w / 2.0) + libm::atan(w / 3.0));
        let r = tf.frequency_response(f, TS);
        assert!((r.magnitude() / mag - 1.0).abs() < 1e-6, "{} vs {mag}", r.magnitude());
        let dphase = libm::remainder(r.phase() - phase, 2.0 * PI);
        assert!(dphase.abs() < 1e-6, "{} vs {phase}", r.phase());
    }

    #[test]
    #[should_panic(expected = "leading denominator")]
    fn rejects_a_zero_leading_denominator() {
        let _ = TransferFunction::new([1.0, 0.0], [0.0, 1.0]);
    }

    #[test]
    fn is_const_constructible() {
        const GAIN: TransferFunction<1> = TransferFunction::new([3.0], [2.0]);
        let mut g = GAIN;
        assert_eq!(g.step(2.0), 3.0);
    }
}
