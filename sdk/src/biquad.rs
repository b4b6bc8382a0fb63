//! Second-order sections with the usual filter-design constructors.

use core::f64::consts::PI;

use crate::TransferFunction;
use crate::frequency::{self, FrequencyResponse};

/// A second-order section `(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)` in direct
/// form II transposed (a [`TransferFunction<3>`] with filter-design constructors).
///
/// The continuous-time designs are discretised by Tustin's method pre-warped at the design
/// frequency, so the discrete filter has exactly the continuous filter's response there: a
/// notch's zero lies exactly at its frequency, a low-pass is exactly `1/(2ζ)` (−3 dB for
/// ζ = 1/√2) at its corner. Design frequencies must lie strictly between 0 and the Nyquist
/// frequency `1 / (2 ts)` (1 kHz at the benchmark's 0.5 ms).
///
/// ```
/// use armbench_sdk::{Biquad, TS};
/// // Take out the arm's first resonance at about 33 Hz.
/// let notch = Biquad::notch(33.0, 0.3, TS);
/// assert!(notch.frequency_response(33.0, TS).magnitude() < 1e-12);
/// assert!((notch.dc_gain() - 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Biquad {
    tf: TransferFunction<3>,
}

impl Biquad {
    /// From discrete coefficients of `z^0, z^-1, z^-2`; normalised by `den[0]`.
    pub const fn new(num: [f64; 3], den: [f64; 3]) -> Self {
        Biquad { tf: TransferFunction::new(num, den) }
    }

    /// Tustin discretisation of `(n0 s² + n1 s + n2) / (d0 s² + d1 s + d2)` given as
    /// `num_s = [n0, n1, n2]`, `den_s = [d0, d1, d2]` (descending powers of `s`).
    pub fn tustin(num_s: [f64; 3], den_s: [f64; 3], ts: f64) -> Self {
        Biquad { tf: TransferFunction::tustin(num_s, den_s, ts) }
    }

    /// As [`tustin`](Self::tustin), pre-warped at `freq_hz`.
    pub fn tustin_prewarped(num_s: [f64; 3], den_s: [f64; 3], ts: f64, freq_hz: f64) -> Self {
        Biquad { tf: TransferFunction::tustin_prewarped(num_s, den_s, ts, freq_hz) }
    }

    /// Second-order low-pass `ω² / (s² + 2ζω s + ω²)`, `ω = 2π freq_hz`: unit DC gain,
    /// gain `1/(2ζ)` at `freq_hz` (ζ = 1/√2 is Butterworth, −3 dB there).
    pub fn low_pass(freq_hz: f64, damping: f64, ts: f64) -> Self {
        frequency::assert_design_frequency(freq_hz, ts, "the low-pass frequency");
        assert!(damping > 0.0, "the damping must be positive");
        let w = 2.0 * PI * freq_hz;
        Self::tustin_prewarped([0.0, 0.0, w * w], [1.0, 2.0 * damping * w, w * w], ts, freq_hz)
    }

    /// Notch `(s² + ω²) / (s² + 2ζω s + ω²)`, `ω = 2π freq_hz`: zero gain at `freq_hz`,
    /// unit gain at DC and far from it. `damping` sets the width: the gain is −3 dB at
    /// `ω (√(1 + ζ²) ± ζ)`, a band `2ζω` wide.
    pub fn notch(freq_hz: f64, damping: f64, ts: f64) -> Self {
        Self::notch_finite_depth(freq_hz, 0.0, damping, ts)
    }

    /// Notch of finite depth `(s² + 2ζz ω s + ω²) / (s² + 2ζp ω s + ω²)`: gain
    /// `ζz / ζp` at `freq_hz` (so `zero_damping = 0.1 * pole_damping` is −20 dB), unit gain at
    /// DC and far from it. A shallow notch costs less phase below its frequency than a full
    /// one, which matters when the resonance it damps moves between models.
    pub fn notch_finite_depth(freq_hz: f64, zero_damping: f64, pole_damping: f64, ts: f64) -> Self {
        frequency::assert_design_frequency(freq_hz, ts, "the notch frequency");
        assert!(zero_damping >= 0.0, "the zero damping must not be negative");
        assert!(pole_damping > 0.0, "the pole damping must be positive");
        let w = 2.0 * PI * freq_hz;
        Self::tustin_prewarped(
            [1.0, 2.0 * zero_damping * w, w * w],
            [1.0, 2.0 * pole_damping * w, w * w],
            ts,
            freq_hz,
        )
    }

    /// One sample: input `x_k`, output `y_k`.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.tf.step(x)
    }

    /// Zeroes the states.
    pub fn reset(&mut self) {
        self.tf.reset();
    }

    /// `[b0, b1, b2]`.
    pub fn numerator(&self) -> &[f64; 3] {
        self.tf.numerator()
    }

    /// `[1, a1, a2]`.
    pub fn denominator(&self) -> &[f64; 3] {
        self.tf.denominator()
    }

    /// The gain for a constant input.
    pub fn dc_gain(&self) -> f64 {
        self.tf.dc_gain()
    }

    /// `H(e^{j 2π f ts})`.
    pub fn frequency_response(&self, freq_hz: f64, ts: f64) -> FrequencyResponse {
        self.tf.frequency_response(freq_hz, ts)
    }

    /// The section as a plain transfer function.
    pub fn transfer_function(&self) -> &TransferFunction<3> {
        &self.tf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TS: f64 = 0.5e-3;

    fn sine_amplitude_after_transient(filter: &mut Biquad, freq_hz: f64) -> f64 {
        let n = 40_000; // 20 s
        let mut peak = 0.0_f64;
        for k in 0..n {
            let y = filter.step(libm::sin(2.0 * PI * freq_hz * k as f64 * TS));
            if k > n / 2 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn notch_has_zero_gain_at_its_centre_and_unit_gain_elsewhere() {
        let f = 33.0;
        let notch = Biquad::notch(f, 0.2, TS);
        assert!(notch.frequency_response(f, TS).magnitude() < 1e-12);
        assert!((notch.dc_gain() - 1.0).abs() < 1e-12);
        // Nyquist: z = -1 is the image of s = ∞, where the continuous notch has gain 1.
        assert!((notch.frequency_response(1000.0, TS).magnitude() - 1.0).abs() < 1e-9);
        // The zeros are on the unit circle at exactly ±2π f ts: b0 = b2 and
        // b1 / b0 = -2 cos(2π f ts).
        let [b0, b1, b2] = *notch.numerator();
        assert!((b2 - b0).abs() < 1e-15);
        assert!((b1 / b0 + 2.0 * libm::cos(2.0 * PI * f * TS)).abs() < 1e-12);
    }

    #[test]
    fn notch_removes_a_sinusoid_at_its_frequency_in_the_time_domain() {
        let f = 33.0;
        let mut notch = Biquad::notch(f, 0.2, TS);
        assert!(sine_amplitude_after_transient(&mut notch, f) < 1e-6);
        let mut notch = Biquad::notch(f, 0.2, TS);
        // An octave away it passes most of the signal.
        let passed = sine_amplitude_after_transient(&mut notch, 2.0 * f);
        assert!(passed > 0.8 && passed < 1.0, "{passed}");
    }

    #[test]
    fn notch_bandwidth_is_two_zeta_omega() {
        let (f, zeta) = (100.0, 0.25);
        let notch = Biquad::notch(f, zeta, TS);
        // The continuous notch is −3 dB at f (√(1+ζ²) ± ζ); pre-warping at f keeps the
        // edges close to that at 0.1 of the Nyquist frequency.
        for edge in
            [f * (libm::sqrt(1.0 + zeta * zeta) - zeta), f * (libm::sqrt(1.0 + zeta * zeta) + zeta)]
        {
            let g = notch.frequency_response(edge, TS).magnitude();
            assert!((g - core::f64::consts::FRAC_1_SQRT_2).abs() < 0.01, "{edge} Hz: {g}");
        }
    }

    #[test]
    fn finite_depth_notch_has_the_ratio_of_dampings_at_its_centre() {
        let notch = Biquad::notch_finite_depth(40.0, 0.05, 0.5, TS);
        let r = notch.frequency_response(40.0, TS);
        assert!((r.magnitude() - 0.1).abs() < 1e-12);
        assert!(r.phase().abs() < 1e-12); // real at the centre, like the continuous filter
        assert!((notch.dc_gain() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn low_pass_has_unit_dc_gain_and_one_over_two_zeta_at_its_corner() {
        let f = 150.0;
        let lp = Biquad::low_pass(f, core::f64::consts::FRAC_1_SQRT_2, TS);
        assert!((lp.dc_gain() - 1.0).abs() < 1e-12);
        let r = lp.frequency_response(f, TS);
        assert!((r.magnitude() - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert!((r.phase() + PI / 2.0).abs() < 1e-12);
        // Tustin puts the continuous filter's zeros at s = ∞ onto z = -1: zero at Nyquist.
        assert!(lp.frequency_response(1000.0, TS).magnitude() < 1e-12);
        let lp = Biquad::low_pass(f, 0.1, TS);
        assert!((lp.frequency_response(f, TS).magnitude() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn low_pass_step_response_overshoot_matches_the_continuous_damping() {
        // Continuous overshoot of a second-order system: exp(-ζπ/√(1-ζ²)); ζ = 0.5 gives 16.3 %.
        // At 20 Hz the section is heavily oversampled, so the discrete peak is within 0.1 %.
        let mut lp = Biquad::low_pass(20.0, 0.5, TS);
        let peak = (0..4000).map(|_| lp.step(1.0)).fold(f64::MIN, f64::max);
        let expected = 1.0 + libm::exp(-0.5 * PI / libm::sqrt(0.75));
        assert!((peak - expected).abs() < 1e-3, "{peak} vs {expected}");
        assert!((lp.step(1.0) - 1.0).abs() < 1e-6); // settled after 2 s
    }

    #[test]
    fn tustin_biquad_by_hand() {
        // (s + 1)/(s + 2) padded to second order with K = 2/ts = 4000:
        // num: (1-q)(1+q) K + (1+q)^2 ... only when leading zeros: [0, 1, 1] -> K(1-q)(1+q) + (1+q)^2
        let bq = Biquad::tustin([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], TS);
        let k = 4000.0;
        let num = [k + 1.0, 2.0, 1.0 - k];
        let den = [k + 2.0, 4.0, 2.0 - k];
        for i in 0..3 {
            assert!((bq.numerator()[i] - num[i] / den[0]).abs() < 1e-15);
            assert!((bq.denominator()[i] - den[i] / den[0]).abs() < 1e-15);
        }
        assert!((bq.dc_gain() - 0.5).abs() < 1e-12);
    }

    #[test]
    #[should_panic(expected = "Nyquist")]
    fn rejects_a_design_frequency_above_nyquist() {
        let _ = Biquad::notch(1200.0, 0.2, TS);
    }
}
