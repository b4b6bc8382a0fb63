//! Frequency responses sampled on a grid, for whoever draws them or writes them down: the
//! plant's (the benchmark paper's Figures 4–6), an identified controller's and its loop's.
//!
//! This is the one log-frequency grid of the judge. The site, the model document and the
//! Python package sample their curves here and only draw or store them, so that the figure on
//! a page, in `armbench model --json` and in a notebook is the same number at the same
//! frequency (python-control's split: `*_response` computes, `*_plot` draws).

use nalgebra::Complex;

use crate::identification::DiscreteStateSpace;
use crate::linearisation::LinearPlant;
use crate::margins::LoopResponse;

/// `points` frequencies evenly spaced on a log axis from `from_hz` to `to_hz`, both ends exact
/// (a plot's axis and a document's range then start and stop on the numbers they name).
///
/// Interior points are `10^(lg from + (lg to − lg from) · i / (points − 1))`: powers of ten,
/// so a grid over whole decades hits each decade exactly.
pub fn log_frequency_grid_hz(from_hz: f64, to_hz: f64, points: usize) -> Vec<f64> {
    let (lo, hi) = (from_hz.log10(), to_hz.log10());
    (0..points)
        .map(|i| match i {
            0 => from_hz,
            i if i + 1 == points => to_hz,
            i => 10f64.powf(lo + (hi - lo) * i as f64 / (points - 1) as f64),
        })
        .collect()
}

/// A complex response at each frequency of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyResponse {
    /// The grid, Hz, increasing.
    pub frequency_hz: Vec<f64>,
    /// The response at each frequency.
    pub response: Vec<Complex<f64>>,
}

impl FrequencyResponse {
    /// `response_at` sampled at every frequency of `frequency_hz`.
    pub fn sample(frequency_hz: &[f64], response_at: impl FnMut(f64) -> Complex<f64>) -> Self {
        FrequencyResponse {
            frequency_hz: frequency_hz.to_vec(),
            response: frequency_hz.iter().copied().map(response_at).collect(),
        }
    }

    /// `(f, 20 lg |H(f)|)`, dB re the response's unit.
    pub fn magnitude_db(&self) -> Vec<(f64, f64)> {
        self.frequency_hz.iter().zip(&self.response).map(|(&f, h)| (f, 20.0 * h.norm().log10())).collect()
    }

    /// `(f, arg H(f))` in degrees, unwrapped along increasing frequency: each point within
    /// 180° of the last finite one, so a phase that keeps falling is drawn falling instead of
    /// jumping back by 360°. A non-finite point is passed through and does not move the
    /// reference.
    pub fn phase_unwrapped_deg(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(self.response.len());
        let mut offset = 0.0;
        let mut last: Option<f64> = None;
        for (&f, h) in self.frequency_hz.iter().zip(&self.response) {
            let raw = h.im.atan2(h.re).to_degrees();
            let phase = match last {
                Some(prev) if raw.is_finite() => {
                    let mut p = raw + offset;
                    while p - prev > 180.0 {
                        offset -= 360.0;
                        p -= 360.0;
                    }
                    while p - prev < -180.0 {
                        offset += 360.0;
                        p += 360.0;
                    }
                    last = Some(p);
                    p
                }
                _ => {
                    if raw.is_finite() {
                        last = Some(raw);
                    }
                    raw
                }
            };
            out.push((f, phase));
        }
        out
    }

    /// `(Re H(f), Im H(f))`, the points of a Nyquist plot.
    pub fn re_im(&self) -> Vec<(f64, f64)> {
        self.response.iter().map(|h| (h.re, h.im)).collect()
    }
}

/// The plant's motor acceleration per motor torque `s² Qm(s)/U(s)`, (rad/s²)/Nm: the amplitude
/// of the benchmark paper's Figures 4–6. Frequencies must be positive.
pub fn plant_motor_acceleration_response(plant: &LinearPlant, frequency_hz: &[f64]) -> FrequencyResponse {
    FrequencyResponse::sample(frequency_hz, |f| plant.motor_acceleration_per_torque(f))
}

/// The controller from the control error `e = −y` to the torque u, `K = −C`, Nm/rad: the
/// transfer function a designer tunes (SPEC §9), up to the Nyquist frequency.
pub fn controller_response(controller: &DiscreteStateSpace, frequency_hz: &[f64]) -> FrequencyResponse {
    let form = controller.hessenberg();
    FrequencyResponse::sample(frequency_hz, |f| -form.at_hz(f))
}

/// The loop `L = Gain · K · Dly · G` (SPEC §9) of `controller` on `plant` frozen at its slope,
/// broken at the torque, negative feedback (−1 is the critical point).
pub fn loop_response(plant: &LinearPlant, controller: &DiscreteStateSpace, frequency_hz: &[f64]) -> FrequencyResponse {
    let mut l = LoopResponse::new(plant, controller);
    FrequencyResponse::sample(frequency_hz, |f| l.at_hz(f))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelId;

    #[test]
    fn the_grid_ends_on_its_bounds_and_hits_whole_decades() {
        let g = log_frequency_grid_hz(0.1, 1000.0, 5);
        assert_eq!(g, vec![0.1, 1.0, 10.0, 100.0, 1000.0]);
        let g = log_frequency_grid_hz(1.0, 500.0, 1200);
        assert_eq!((g.len(), g[0], g[1199]), (1200, 1.0, 500.0));
        assert!(g.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(log_frequency_grid_hz(2.0, 3.0, 1), vec![2.0]);
        assert!(log_frequency_grid_hz(2.0, 3.0, 0).is_empty());
    }

    #[test]
    fn a_falling_phase_is_unwrapped_and_a_gap_passes_through() {
        let f: Vec<f64> = (0..20).map(|i| i as f64 + 1.0).collect();
        let mut h: Vec<Complex<f64>> = (0..20).map(|i| Complex::from_polar(1.0, -(i as f64) * 0.5)).collect();
        h[5] = Complex::new(f64::NAN, 0.0);
        let p = FrequencyResponse { frequency_hz: f, response: h }.phase_unwrapped_deg();
        assert!((p[19].1 + 9.5f64.to_degrees()).abs() < 1e-9, "{p:?}");
        assert!(p[5].1.is_nan() && (p[6].1 + 3.0f64.to_degrees()).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn the_example_pid_is_an_integrator_below_its_zeros_and_the_loop_is_its_product() {
        let pid = DiscreteStateSpace::example_pid();
        let k = controller_response(&pid, &[0.001, 0.01]);
        // K = −C: the controller from e = −y, not from y.
        assert_eq!(k.response[1], -pid.frequency_response(0.01));
        // An integrator: −20 dB per decade and −90° at low frequency.
        let db = k.magnitude_db();
        assert!((db[0].1 - db[1].1 - 20.0).abs() < 0.1, "{db:?}");
        assert!((k.phase_unwrapped_deg()[0].1 + 90.0).abs() < 1.0, "{:?}", k.phase_unwrapped_deg());
        let plant = LinearPlant::new(&ModelId::Nominal.parameters(), 100.0);
        let l = loop_response(&plant, &pid, &[1.0]);
        let mut direct = LoopResponse::new(&plant, &pid);
        assert_eq!(l.response[0], direct.at_hz(1.0));
        let g = plant_motor_acceleration_response(&plant, &[1.0]);
        assert_eq!(g.response[0], plant.motor_acceleration_per_torque(1.0));
    }
}
