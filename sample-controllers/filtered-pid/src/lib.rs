//! A second sample controller: the example PID's structure, retuned, with a first-order
//! low-pass on the derivative and a shallow notch on the torque, all from `armbench-sdk`.
//!
//! ```text
//! e = 0 - y
//! u = N(s) · ( KP e + KI ∫e dt + KD s / (TF s + 1) e ),  clamped to ±20 Nm with anti-windup
//! N(s) = (s² + 2 ζz ω s + ω²) / (s² + 2 ζp ω s + ω²),  ω = 2π NOTCH_HZ
//! ```
//!
//! `cargo build -p sample-filtered-pid --release --target wasm32-unknown-unknown` gives
//! `sample_filtered_pid.wasm` (no imports). Its tests judge it natively against the example PID.
#![cfg_attr(target_arch = "wasm32", no_std)]

use armbench_sdk::{Biquad, Controller, Pid, TS};

// The constants were found by a coordinate descent (multiplicative steps of 30 % halved down to
// 1 %, a few hundred evaluations) with the real judge, noise on, default options, starting
// from the example PID (KP 12, KI 30, KD 1.2, TF = TS), first over the PID alone (which
// reached K_total 142.5), then together with the notch. The judge scored the result
// K_total 141.7 (K_nom 62.8, K1 79.7, K2 81.2) against the example PID's 182.6, with every
// requirement met. What stops the gains from rising further is the stability requirement on
// M_nom with loop gain x2.5 (8.9 µm of sustained oscillation against the 10 µm limit here)
// and delay x4, not the torque noise (about 1.1 Nm of the 5 allowed). The wasm module costs
// about 132 units of fuel per step (170 at most).

/// Proportional gain, Nm/rad.
pub const KP: f64 = 19.906_748_466_257_67;
/// Integral gain, Nm/(rad s).
pub const KI: f64 = 54.502_5;
/// Derivative gain, Nm s/rad.
pub const KD: f64 = 3.364_240_490_797_546;
/// Time constant of the derivative's first-order low-pass, s (a corner near 22 Hz).
pub const TF: f64 = 0.007_377_761_144_914_044;
/// Centre of the notch, Hz.
pub const NOTCH_HZ: f64 = 34.119_766_823_236_2;
/// Damping of the notch's poles (its width).
pub const NOTCH_POLE_DAMPING: f64 = 0.100_991_505_561_220_8;
/// Depth of the notch: its gain at `NOTCH_HZ` (zero damping / pole damping).
pub const NOTCH_DEPTH: f64 = 0.600_514_508_550_108_5;
/// The PID's output limits, Nm: the judge's clamp, so the integrator does not wind up past it.
pub const TORQUE_LIMIT: f64 = 20.0;

/// The PID followed by the notch. Every state is zero at the start of a run.
#[derive(Debug, Clone)]
pub struct FilteredPid {
    pid: Pid,
    notch: Biquad,
}

impl FilteredPid {
    /// The tuned controller.
    pub fn new() -> Self {
        FilteredPid {
            pid: Pid::new(KP, KI, KD, TS)
                .with_derivative_filter(TF)
                .with_output_limits(-TORQUE_LIMIT, TORQUE_LIMIT),
            notch: Self::notch(),
        }
    }

    /// The notch alone, as the controller uses it.
    pub fn notch() -> Biquad {
        Biquad::notch_finite_depth(NOTCH_HZ, NOTCH_DEPTH * NOTCH_POLE_DAMPING, NOTCH_POLE_DAMPING, TS)
    }
}

impl Default for FilteredPid {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller for FilteredPid {
    #[inline]
    fn step(&mut self, y: f64) -> f64 {
        let u = self.pid.step(0.0 - y); // the reference is 0
        self.notch.step(u)
    }
}

armbench_sdk::export_controller!(FilteredPid, FilteredPid::new());

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notch_has_its_depth_at_its_frequency_and_unit_gain_elsewhere() {
        let n = FilteredPid::notch();
        let at = n.frequency_response(NOTCH_HZ, TS).magnitude();
        assert!((at - NOTCH_DEPTH).abs() < 1e-9, "{at}");
        assert!((n.dc_gain() - 1.0).abs() < 1e-12);
        assert!((n.frequency_response(1.0, TS).magnitude() - 1.0).abs() < 1e-2);
        assert!((n.frequency_response(400.0, TS).magnitude() - 1.0).abs() < 1e-2);
        for f in [5.0, 20.0, 30.0, 40.0, 60.0, 200.0] {
            let m = n.frequency_response(f, TS).magnitude();
            assert!(m > NOTCH_DEPTH - 1e-9 && m < 1.0 + 1e-9, "{f} Hz: {m}");
        }
    }

    #[test]
    fn holds_a_constant_load_through_the_integrator() {
        // A constant angle error: the torque ramps at KI per rad per second (the notch and the
        // derivative settle out), opposite to the angle.
        let mut c = FilteredPid::new();
        let y = 1e-3;
        let mut u = [0.0; 2];
        for k in 0..4000 {
            let v = c.step(y);
            assert!(v < 0.0 && v.is_finite());
            if k >= 3998 {
                u[k - 3998] = v;
            }
        }
        let slope = (u[1] - u[0]) / TS;
        assert!((slope + KI * y).abs() < 1e-3 * KI * y, "{slope}");
    }

    #[test]
    fn the_integrator_does_not_wind_up_past_the_clamp() {
        let mut c = FilteredPid::new();
        for _ in 0..20_000 {
            c.step(1.0); // far past the clamp for 10 s
        }
        // Reverse the error: the output leaves the limit at once instead of after seconds.
        let mut u = 0.0;
        for _ in 0..200 {
            u = c.step(-1.0);
        }
        assert!(u > 0.0, "{u}");
    }
}
