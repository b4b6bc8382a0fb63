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
//! `sample_filtered_pid.wasm` (no imports). Its tests judge it natively against the example PID,
//! with the noise on and off, and check its loop margins on every model (SPEC §9); the comment
//! above the constants says how they were found and what limits them.
#![cfg_attr(target_arch = "wasm32", no_std)]

use armbench_sdk::{Biquad, Controller, Pid, TS};

// How the constants were found. A coordinate descent (`examples/tune.rs`, `cargo run --release
// -p sample-filtered-pid --example tune -- tune`: multiplicative steps of 20 % halved down to
// about 1 %, along each constant and along three combined directions, a step taken only if it
// lowers K_total by at least 0.01) on K_total with the real judge, noise on, default options,
// under constraints checked for every candidate:
// - on every model of M_nom, M1 and M2, with the gear spring frozen at each of its slopes
//   (`armbench_core::margins::analyse`, SPEC §9's conventions): closed loop stable, gain margin
//   ≥ 3.5 (so the "loop gain x2.5" run keeps a factor 1.4), delay margin ≥ 2 ms (the "delay
//   x4" run adds 1.5 ms), phase margin ≥ 30° (checked first: it costs milliseconds);
// - valid with the noise on and with the noise off (every run stable under the whole-loop
//   verdict of `armbench_core::stability`, every requirement met);
// - a notch of at least 5 % damping, depth at least 0.2, within 5–300 Hz (without these bounds
//   the search wore the notch down to a needle at 54 Hz, 0.01 % damping, whose poles take
//   tens of seconds to decay and which did nothing measurable).
// A first search from the example PID (KP 12, KI 30, KD 1.2, TF = TS) with a 0.9-deep notch at
// 34 Hz reached K_total 163.3 (304 candidates judged); from its PID with a 0.7-deep notch at
// 35 Hz the second reached these constants (103 judged; a restart from them with the combined
// directions found no step). A third start, with a notch at 25 Hz, ended at 161.5.
//
// The figures. The judge scores this controller K_total 161.2 (K_nom 74.4, K1 89.2, K2 91.4)
// with the noise on and 157.5 (72.3, 87.2, 89.6) with it off, every requirement met both ways,
// against the example PID's 182.6 (171.9 without noise). Its worst loop margins over every
// slope: M_nom gain margin 4.78, phase margin 41.8°, delay margin 3.02 ms, sensitivity peak
// 1.69; M1 3.57, 35.1°, 2.14 ms, 2.02; M2 3.60, 31.0°, 2.00 ms, 1.99 (the example PID: M_nom
// 6.12, 53.7°, 4.99 ms; M1 4.75, 45.6°, 2.95 ms; M2 4.77, 32.1°, 3.11 ms). Without noise the
// torque's peak-to-peak falls over the last 1.5 s of every quiet interval by a factor of about
// 20 in the "loop gain x2.5" run and 180 in the "delay x4" run (to 1e-14 Nm by 55 s in both);
// the slowest decay of any run is M2 #7's with the gear in its softest segment (a factor 3.7,
// not oscillating; the example PID's is 4.9 there). With noise the torque noise is about
// 1.1 Nm peak-to-peak of the 5 allowed, in the margin runs too.
//
// What limits the gains. The margins, not the judge's verdict and not the noise: at the end
// of the search three floors are within a few per cent: the delay margin at the high gain
// crossover (M2 #6, stiffest segment, 49 Hz: 2.002 ms, where the motor alone is moving against
// the derivative's high-frequency gain KD / (TF + TS)), the phase margin at the low crossover
// (M2 #7, least stiff segment, 1.4 Hz: 31.0°) and the gain margin at the phase crossover near
// 100 Hz (M1 #6, stiffest: 3.57). An earlier tuning of this controller (K_total 141.7) was
// found against a judge that looked only at the tool position: it had gain margin 1.66 and
// delay margin 0.53 ms on M1/M2, and on "M_nom, loop gain x2.5" and "M_nom, delay x4" it kept
// a 40 Nm (clamp to clamp) and a 30 Nm peak-to-peak torque limit cycle while the tool stayed
// within a few µm. The wasm module costs about 131 units of fuel per step (133 at most).

/// Proportional gain, Nm/rad.
pub const KP: f64 = 14.885_268_75;
/// Integral gain, Nm/(rad s).
pub const KI: f64 = 44.1045;
/// Derivative gain, Nm s/rad.
pub const KD: f64 = 1.44;
/// Time constant of the derivative's first-order low-pass, s (a corner near 60 Hz).
pub const TF: f64 = 0.002_644_401_6;
/// Centre of the notch, Hz.
pub const NOTCH_HZ: f64 = 50.4;
/// Damping of the notch's poles (its width).
pub const NOTCH_POLE_DAMPING: f64 = 0.122_88;
/// Depth of the notch: its gain at `NOTCH_HZ` (zero damping / pole damping).
pub const NOTCH_DEPTH: f64 = 0.882;
/// The PID's output limits, Nm: the judge's clamp, so the integrator does not wind up past it.
pub const TORQUE_LIMIT: f64 = 20.0;

/// The seven constants of the controller, so that a tuning program can try others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub tf: f64,
    pub notch_hz: f64,
    pub notch_pole_damping: f64,
    pub notch_depth: f64,
}

impl Tuning {
    /// The constants above.
    pub const TUNED: Tuning = Tuning {
        kp: KP,
        ki: KI,
        kd: KD,
        tf: TF,
        notch_hz: NOTCH_HZ,
        notch_pole_damping: NOTCH_POLE_DAMPING,
        notch_depth: NOTCH_DEPTH,
    };

    /// The notch with these constants.
    pub fn notch(&self) -> Biquad {
        Biquad::notch_finite_depth(
            self.notch_hz,
            self.notch_depth * self.notch_pole_damping,
            self.notch_pole_damping,
            TS,
        )
    }
}

/// The PID followed by the notch. Every state is zero at the start of a run.
#[derive(Debug, Clone)]
pub struct FilteredPid {
    pid: Pid,
    notch: Biquad,
}

impl FilteredPid {
    /// The tuned controller.
    pub fn new() -> Self {
        Self::with_tuning(&Tuning::TUNED)
    }

    /// The same structure with other constants.
    pub fn with_tuning(t: &Tuning) -> Self {
        FilteredPid {
            pid: Pid::new(t.kp, t.ki, t.kd, TS)
                .with_derivative_filter(t.tf)
                .with_output_limits(-TORQUE_LIMIT, TORQUE_LIMIT),
            notch: t.notch(),
        }
    }

    /// The notch alone, as the controller uses it.
    pub fn notch() -> Biquad {
        Tuning::TUNED.notch()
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
