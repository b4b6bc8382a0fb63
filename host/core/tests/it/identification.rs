//! The controller as a black box: linear controllers are identified exactly, and controllers
//! that are not linear near rest are told apart with a reason a person can act on.

use std::sync::atomic::{AtomicUsize, Ordering};

use armbench_core::controller::{Controller, ControllerFactory, ControllerFault, FallibleController};
use armbench_core::identification::{DiscreteStateSpace, FIT_TOLERANCE, Identification, identify};
use armbench_core::scenario::SAMPLE_TIME_S;
use armbench_sdk::{Biquad, ExamplePid};
use nalgebra::Complex;

fn linear(identification: &Identification) -> &armbench_core::identification::IdentifiedController {
    match identification {
        Identification::Linear(c) => c,
        other => panic!("expected a linear controller, got {other:?}"),
    }
}

fn not_linear_reason(identification: Identification) -> String {
    match identification {
        Identification::NotLinear { reason } => reason,
        other => panic!("expected NotLinear, got {other:?}"),
    }
}

/// SPEC §7's transfer function from y to u: `−(KP + KI Ts z/(z−1) + (1−FF) KD/Ts (z−1)/(z−FF))`.
fn pid_response(f_hz: f64) -> Complex<f64> {
    let z = Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * f_hz * SAMPLE_TIME_S);
    let (kp, ki, kd, ff, ts) = (ExamplePid::KP, ExamplePid::KI, ExamplePid::KD, ExamplePid::FF, ExamplePid::TS);
    -(kp + ki * ts * z / (z - 1.0) + (1.0 - ff) * kd / ts * (z - 1.0) / (z - ff))
}

#[test]
fn the_example_pids_state_space_is_the_sdks_pid() {
    let ss = DiscreteStateSpace::example_pid();
    let mut pid = ExamplePid::new();
    let input: Vec<f64> = (0..3000).map(|k| 1e-3 * ((k as f64) * 0.01).sin() + if k == 7 { 2e-3 } else { 0.0 }).collect();
    let expected: Vec<f64> = input.iter().map(|&y| pid.step(y)).collect();
    let got = ss.response(&input);
    let peak = expected.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    for (k, (a, b)) in got.iter().zip(&expected).enumerate() {
        assert!((a - b).abs() <= 1e-12 * peak, "sample {k}: {a} vs {b}");
    }
    for f in [0.01, 1.0, 50.0, 999.0] {
        let (a, b) = (ss.frequency_response(f), pid_response(f));
        assert!((a - b).norm() <= 1e-12 * b.norm(), "{f} Hz: {a} vs {b}");
    }
    assert_eq!(ss.order(), 3);
    assert_eq!(ss.impulse_response(2), vec![ss.d, (&ss.c * &ss.b)[0]]);
}

#[test]
fn the_example_pid_is_identified_exactly_with_its_integrator() {
    let identification = identify(&ExamplePid::new);
    let c = linear(&identification);
    // Minimal: the SPEC's three states realise an order-2 transfer function (poles 1 and FF).
    assert_eq!(c.model.order(), 2, "{:?}", c.model);
    assert!(c.fit_error < 1e-12, "fit error {:e}", c.fit_error);
    for f in [1e-4, 0.01, 1.0, 38.5, 181.6, 1000.0] {
        let (a, b) = (c.model.frequency_response(f), pid_response(f));
        // The integrator's pole is found to ~1e-14; at θ = 2π f Ts that moves K by ~1e-14 / θ
        // relative (3e-8 at 0.1 mHz); elsewhere the model is right to ~1e-10.
        let theta = 2.0 * std::f64::consts::PI * f * SAMPLE_TIME_S;
        assert!((a - b).norm() <= (1e-10 + 1e-13 / theta) * b.norm(), "{f} Hz: {a} vs {b}");
    }
    let poles = c.model.a.complex_eigenvalues();
    assert!(poles.iter().any(|p| (p - Complex::new(1.0, 0.0)).norm() < 1e-12), "{poles}");
    assert!(poles.iter().any(|p| (p - Complex::new(ExamplePid::FF, 0.0)).norm() < 1e-12), "{poles}");
}

/// The example PID followed by a notch at 33 Hz and a low-pass at 200 Hz: order 6.
struct FilteredPid {
    pid: ExamplePid,
    notch: Biquad,
    low_pass: Biquad,
}

impl FilteredPid {
    fn new() -> Self {
        FilteredPid {
            pid: ExamplePid::new(),
            notch: Biquad::notch(33.0, 0.3, SAMPLE_TIME_S),
            low_pass: Biquad::low_pass(200.0, 0.7, SAMPLE_TIME_S),
        }
    }
}

impl Controller for FilteredPid {
    fn step(&mut self, y: f64) -> f64 {
        let u = self.pid.step(y);
        self.low_pass.step(self.notch.step(u))
    }
}

#[test]
fn a_filtered_pid_of_order_six_is_identified_exactly() {
    let identification = identify(&FilteredPid::new);
    let c = linear(&identification);
    assert_eq!(c.model.order(), 6);
    assert!(c.fit_error < FIT_TOLERANCE);
    let reference = FilteredPid::new();
    for f in [0.1, 10.0, 33.0, 150.0, 700.0] {
        let r = |b: &Biquad| {
            let r = b.frequency_response(f, SAMPLE_TIME_S);
            Complex::new(r.re, r.im)
        };
        let expected = pid_response(f) * r(&reference.notch) * r(&reference.low_pass);
        let got = c.model.frequency_response(f);
        // Relative to the PID's gain: at the notch the filtered response itself is ~0.
        assert!((got - expected).norm() <= 1e-9 * pid_response(f).norm(), "{f} Hz: {got} vs {expected}");
    }
}

#[test]
fn every_probe_runs_on_a_fresh_instance() {
    struct Counting(AtomicUsize);
    impl ControllerFactory for Counting {
        fn instantiate(&self) -> Result<Box<dyn FallibleController + '_>, ControllerFault> {
            self.0.fetch_add(1, Ordering::Relaxed);
            Ok(Box::new(ExamplePid::new()))
        }
    }
    let factory = Counting(AtomicUsize::new(0));
    assert!(matches!(identify(&factory), Identification::Linear(_)));
    // Rest, reference, three amplitudes, the shifted impulse, the pair.
    assert_eq!(factory.0.load(Ordering::Relaxed), 7);
}

#[test]
fn a_constant_offset_is_not_linear_near_rest() {
    struct Offset(ExamplePid);
    impl Controller for Offset {
        fn step(&mut self, y: f64) -> f64 {
            self.0.step(y) + 0.1
        }
    }
    let reason = not_linear_reason(identify(&|| Offset(ExamplePid::new())));
    assert!(reason.contains("not linear near rest") && reason.contains("1e-1 Nm") && reason.contains("sample 0"), "{reason}");
}

#[test]
fn a_relay_with_a_dead_zone_is_not_proportional() {
    struct DeadZoneRelay;
    impl Controller for DeadZoneRelay {
        fn step(&mut self, y: f64) -> f64 {
            if y.abs() > 1e-4 { -y.signum() } else { 0.0 }
        }
    }
    let reason = not_linear_reason(identify(&|| DeadZoneRelay));
    assert!(reason.contains("not proportional") && reason.contains("1e-5 rad"), "{reason}");
}

#[test]
fn a_pid_that_saturates_at_10_mnm_is_not_proportional() {
    struct Saturated(ExamplePid);
    impl Controller for Saturated {
        fn step(&mut self, y: f64) -> f64 {
            self.0.step(y).clamp(-0.01, 0.01)
        }
    }
    let reason = not_linear_reason(identify(&|| Saturated(ExamplePid::new())));
    // The 1 mrad reference saturates (the PID's first sample is −1.21 Nm), 10 µrad does not.
    assert!(reason.contains("not proportional") && reason.contains("1e-5 rad") && reason.contains("sample 0"), "{reason}");
}

#[test]
fn a_pid_whose_gain_changes_after_1000_samples_is_time_varying() {
    struct Scheduled(ExamplePid, usize);
    impl Controller for Scheduled {
        fn step(&mut self, y: f64) -> f64 {
            self.1 += 1;
            let gain = if self.1 > 1000 { 2.0 } else { 1.0 };
            gain * self.0.step(y)
        }
    }
    let reason = not_linear_reason(identify(&|| Scheduled(ExamplePid::new(), 0)));
    assert!(reason.starts_with("time-varying") && reason.contains("sample 3001"), "{reason}");
}

#[test]
fn a_controller_that_switches_on_its_own_state_does_not_superpose() {
    // Linear for one impulse of either sign and any size, but its gain depends on whether its
    // own integrator has been pushed both ways: only two impulses of opposite signs show it.
    struct SignMemory {
        pid: ExamplePid,
        seen_positive: bool,
        seen_negative: bool,
    }
    impl Controller for SignMemory {
        fn step(&mut self, y: f64) -> f64 {
            self.seen_positive |= y > 0.0;
            self.seen_negative |= y < 0.0;
            let gain = if self.seen_positive && self.seen_negative { 1.5 } else { 1.0 };
            gain * self.pid.step(y)
        }
    }
    let reason = not_linear_reason(identify(&|| SignMemory { pid: ExamplePid::new(), seen_positive: false, seen_negative: false }));
    assert!(reason.starts_with("does not superpose"), "{reason}");
}

#[test]
fn a_controller_that_returns_zero_is_linear_with_zero_gain() {
    struct Zero;
    impl Controller for Zero {
        fn step(&mut self, _: f64) -> f64 {
            0.0
        }
    }
    let identification = identify(&|| Zero);
    let c = linear(&identification);
    assert_eq!(c.model.order(), 0);
    assert_eq!(c.model.d, 0.0);
    assert_eq!(c.fit_error, 0.0);
    assert_eq!(c.model.frequency_response(10.0), Complex::new(0.0, 0.0));
}

#[test]
fn a_long_delay_line_is_linear_but_not_identified() {
    // u[k] = −12 y[k − 5000]: linear and time-invariant, but of order 5000.
    struct DelayLine(std::collections::VecDeque<f64>);
    impl Controller for DelayLine {
        fn step(&mut self, y: f64) -> f64 {
            self.0.push_back(y);
            if self.0.len() > 5000 { -12.0 * self.0.pop_front().unwrap() } else { 0.0 }
        }
    }
    match identify(&|| DelayLine(Default::default())) {
        Identification::NotIdentified { reason } => {
            assert!(reason.contains("sample 5000") && reason.contains("order up to 64"), "{reason}")
        }
        other => panic!("expected NotIdentified, got {other:?}"),
    }
}

#[test]
fn a_fir_filter_of_order_100_is_above_the_largest_order() {
    struct Fir(Vec<f64>);
    impl Controller for Fir {
        fn step(&mut self, y: f64) -> f64 {
            self.0.rotate_right(1);
            self.0[0] = y;
            self.0.iter().enumerate().map(|(i, v)| -(1.0 + 0.37 * ((i * i) % 11) as f64) * v).sum()
        }
    }
    match identify(&|| Fir(vec![0.0; 101])) {
        Identification::NotIdentified { reason } => assert!(reason.contains("order above 64"), "{reason}"),
        other => panic!("expected NotIdentified, got {other:?}"),
    }
}

#[test]
fn a_trap_or_a_non_finite_torque_while_probing_is_a_failure() {
    struct Trapping(usize);
    impl FallibleController for Trapping {
        fn try_step(&mut self, _: f64) -> Result<f64, ControllerFault> {
            self.0 += 1;
            if self.0 > 5 { Err(ControllerFault::Trap("unreachable".into())) } else { Ok(0.0) }
        }
    }
    struct TrapFactory;
    impl ControllerFactory for TrapFactory {
        fn instantiate(&self) -> Result<Box<dyn FallibleController + '_>, ControllerFault> {
            Ok(Box::new(Trapping(0)))
        }
    }
    assert_eq!(identify(&TrapFactory), Identification::Failed(ControllerFault::Trap("unreachable".into())));

    struct Nan;
    impl Controller for Nan {
        fn step(&mut self, y: f64) -> f64 {
            if y != 0.0 { f64::NAN } else { 0.0 }
        }
    }
    assert!(matches!(identify(&|| Nan), Identification::Failed(ControllerFault::NonFiniteOutput { .. })));
}
