//! First-order lead and lag compensators.

use core::f64::consts::PI;

use crate::TransferFunction;
use crate::frequency::{self, FrequencyResponse};

/// A first-order lead or lag compensator `K (s/ωz + 1) / (s/ωp + 1)`, discretised by Tustin's
/// method pre-warped at the geometric mean `√(fz fp)` (where a lead has its largest phase, so
/// the discrete compensator has exactly the continuous one's peak phase and gain there).
///
/// A zero below the pole (`zero_hz < pole_hz`) is a lead: phase advance around the geometric
/// mean, high-frequency gain `K fp/fz`. A zero above the pole is a lag.
///
/// ```
/// use armbench_sdk::{LeadLag, TS};
/// // 40 degrees of phase lead at 15 Hz, unit gain there.
/// let lead = LeadLag::with_phase_at(15.0, 40f64.to_radians(), TS);
/// let r = lead.frequency_response(15.0, TS);
/// assert!((r.phase().to_degrees() - 40.0).abs() < 1e-9);
/// assert!((r.magnitude() - 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LeadLag {
    tf: TransferFunction<2>,
}

impl LeadLag {
    /// `gain (s/ωz + 1) / (s/ωp + 1)` with `ωz = 2π zero_hz`, `ωp = 2π pole_hz`; `gain` is
    /// the DC gain. Both frequencies must lie strictly between 0 and the Nyquist frequency.
    pub fn new(gain: f64, zero_hz: f64, pole_hz: f64, ts: f64) -> Self {
        frequency::assert_design_frequency(zero_hz, ts, "the zero frequency");
        frequency::assert_design_frequency(pole_hz, ts, "the pole frequency");
        let (wz, wp) = (2.0 * PI * zero_hz, 2.0 * PI * pole_hz);
        let centre = libm::sqrt(zero_hz * pole_hz);
        LeadLag {
            tf: TransferFunction::tustin_prewarped([gain / wz, gain], [1.0 / wp, 1.0], ts, centre),
        }
    }

    /// The compensator with the phase `phase_rad` at `centre_hz` (positive: lead, negative:
    /// lag, `|phase_rad| < π/2`) and unit gain there: zero and pole placed geometrically
    /// symmetric about `centre_hz` with `fp / fz = (1 + sin φ) / (1 − sin φ)`.
    pub fn with_phase_at(centre_hz: f64, phase_rad: f64, ts: f64) -> Self {
        assert!(phase_rad.abs() < PI / 2.0, "a first-order compensator gives less than 90 degrees");
        let sin = libm::sin(phase_rad);
        let ratio = (1.0 + sin) / (1.0 - sin); // fp / fz
        let root = libm::sqrt(ratio);
        Self::new(1.0 / root, centre_hz / root, centre_hz * root, ts)
    }

    /// One sample: input `x_k`, output `y_k`.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.tf.step(x)
    }

    /// Zeroes the state.
    pub fn reset(&mut self) {
        self.tf.reset();
    }

    /// The gain for a constant input (the `gain` of [`new`](Self::new)).
    pub fn dc_gain(&self) -> f64 {
        self.tf.dc_gain()
    }

    /// `H(e^{j 2π f ts})`.
    pub fn frequency_response(&self, freq_hz: f64, ts: f64) -> FrequencyResponse {
        self.tf.frequency_response(freq_hz, ts)
    }

    /// The compensator as a plain transfer function.
    pub fn transfer_function(&self) -> &TransferFunction<2> {
        &self.tf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TS: f64 = 0.5e-3;

    #[test]
    fn lead_has_its_dc_gain_and_the_continuous_peak_phase() {
        let lead = LeadLag::new(2.0, 10.0, 40.0, TS);
        assert!((lead.dc_gain() - 2.0).abs() < 1e-12);
        // At √(10·40) = 20 Hz: phase atan(2) - atan(1/2), gain 2 · √(1+4)/√(1+1/4) = 4.
        let r = lead.frequency_response(20.0, TS);
        assert!((r.phase() - (libm::atan(2.0) - libm::atan(0.5))).abs() < 1e-12);
        assert!((r.magnitude() - 4.0).abs() < 1e-12);
        // Towards Nyquist the gain approaches the high-frequency gain K fp / fz = 8.
        let hf = lead.frequency_response(999.0, TS).magnitude();
        assert!((hf - 8.0).abs() < 0.01, "{hf}");
    }

    #[test]
    fn lead_step_response_jumps_then_settles_to_the_dc_gain() {
        // Continuous step response of K (s/ωz + 1)/(s/ωp + 1): starts at K ωp/ωz, decays to K.
        let mut lead = LeadLag::new(1.0, 5.0, 50.0, TS);
        let first = lead.step(1.0);
        // Tustin's first sample is the average of the jump and the next value: just under 10.
        assert!(first > 9.0 && first < 10.0, "{first}");
        let mut y = first;
        for _ in 0..4000 {
            let next = lead.step(1.0);
            assert!(next <= y + 1e-12, "monotone decay");
            y = next;
        }
        assert!((y - 1.0).abs() < 1e-9);
    }

    #[test]
    fn lag_from_a_negative_phase() {
        let lag = LeadLag::with_phase_at(2.0, -0.5, TS);
        let r = lag.frequency_response(2.0, TS);
        assert!((r.phase() + 0.5).abs() < 1e-9);
        assert!((r.magnitude() - 1.0).abs() < 1e-12);
        assert!(lag.dc_gain() > 1.0); // a lag raises the low-frequency gain
    }

    #[test]
    fn with_phase_at_places_zero_and_pole_by_the_textbook_formula() {
        // φ = 30°: sin φ = 1/2, fp/fz = 3, so fz = f/√3, fp = f√3, DC gain 1/√3.
        let lead = LeadLag::with_phase_at(10.0, PI / 6.0, TS);
        let same =
            LeadLag::new(1.0 / libm::sqrt(3.0), 10.0 / libm::sqrt(3.0), 10.0 * libm::sqrt(3.0), TS);
        for (a, b) in
            lead.transfer_function().numerator().iter().zip(same.transfer_function().numerator())
        {
            assert!((a - b).abs() < 1e-15);
        }
        assert!((lead.dc_gain() - 1.0 / libm::sqrt(3.0)).abs() < 1e-12);
    }
}
