//! SPEC §6: "every run stable … Stability is of the whole loop". Each test judges a controller
//! built for the purpose, with the noise on and off: a clear-cut verdict must not depend on it.

use armbench_core::controller::ControllerFactory;
use armbench_core::evaluation::{Entry, Judge, JudgeOptions, PlannedRun, Roles, RunResult};
use armbench_core::model::ModelId;
use armbench_core::stability::{Instability, RestFailure, Signal, Stability};
use armbench_sdk::{Biquad, Controller, ExamplePid, Pid, TS};

fn judge(noise: bool) -> Judge {
    Judge::new(JudgeOptions { noise, ..Default::default() })
}

fn run(noise: bool, factory: &dyn ControllerFactory, model: ModelId) -> RunResult {
    judge(noise).run(factory, PlannedRun { model, roles: Roles::Both })
}

/// The sample filtered PID as an earlier tuning left it, against a judge that looked only at
/// z: on M_nom with the loop gain x2.5 its linearised loop is unstable and only the ±20 Nm
/// clamp holds it, while z stays within a few µm.
struct ClampHeldPid {
    pid: Pid,
    notch: Biquad,
}

impl ClampHeldPid {
    fn new() -> Self {
        ClampHeldPid {
            pid: Pid::new(19.906_748_466_257_67, 54.502_5, 3.364_240_490_797_546, TS)
                .with_derivative_filter(0.007_377_761_144_914_044)
                .with_output_limits(-20.0, 20.0),
            notch: Biquad::notch_finite_depth(
                34.119_766_823_236_2,
                0.600_514_508_550_108_5 * 0.100_991_505_561_220_8,
                0.100_991_505_561_220_8,
                TS,
            ),
        }
    }
}

impl Controller for ClampHeldPid {
    fn step(&mut self, y: f64) -> f64 {
        let u = self.pid.step(-y);
        self.notch.step(u)
    }
}

#[test]
fn a_loop_held_only_by_the_clamp_is_unstable_however_calm_z_looks() {
    for noise in [true, false] {
        let r = run(noise, &ClampHeldPid::new, ModelId::GainMargin);
        let Stability::Unstable { cause: Instability::NotAtRest { check, failure }, evidence } = &r.stability else {
            panic!("noise {noise}: {}", r.stability)
        };
        assert_eq!(*failure, RestFailure::HeldByClamp, "noise {noise}: {}", r.stability);
        // The published z rule alone would have passed it.
        assert!(evidence.tool_tail_mm < 0.010, "noise {noise}: z tail {} mm", evidence.tool_tail_mm);
        let torque = evidence.rest[*check].signal(Signal::MotorTorque);
        assert!(torque.peak_to_peak > 39.0, "{torque:?}");
        let z = evidence.rest[*check].signal(Signal::ToolPosition);
        assert!(z.peak_to_peak < 0.010, "{z:?}");
        assert_eq!(evidence.companion, noise);
        assert!(r.stability.to_string().starts_with("torque limit cycle held by the ±20 Nm clamp, 40.00 Nm"), "{}", r.stability);
    }
}

#[test]
fn a_loop_that_chatters_with_four_times_the_delay_is_unstable_with_the_noise_on_and_off() {
    for noise in [true, false] {
        let r = run(noise, &ClampHeldPid::new, ModelId::DelayMargin);
        assert!(
            matches!(r.stability, Stability::Unstable { cause: Instability::NotAtRest { .. }, .. }),
            "noise {noise}: {}",
            r.stability
        );
    }
}

#[test]
fn the_example_pid_is_stable_on_every_run_with_the_noise_on_and_off() {
    for noise in [true, false] {
        let e = judge(noise).evaluate(Entry::single(&ExamplePid::new));
        for r in &e.runs {
            assert!(r.stability.is_stable(), "noise {noise}, {}: {}", r.model, r.stability);
            let tail = r.stability.evidence().unwrap().tail();
            // It comes to rest: its noise-free torque in the quiet tail is a decayed transient.
            assert!(tail.signal(Signal::MotorTorque).peak_to_peak < 1e-6, "{}: {tail:?}", r.model);
        }
        assert!(e.valid());
    }
}

/// The example PID plus a relay with a dead zone on the measured angle: it keeps a small limit
/// cycle on purpose, whose size grows with the relay's amplitude.
struct RelayPid {
    pid: ExamplePid,
    relay_nm: f64,
    dead_zone_rad: f64,
}

impl Controller for RelayPid {
    fn step(&mut self, y: f64) -> f64 {
        let relay = if y > self.dead_zone_rad {
            -self.relay_nm
        } else if y < -self.dead_zone_rad {
            self.relay_nm
        } else {
            0.0
        };
        self.pid.step(y) + relay
    }
}

fn relay(relay_nm: f64) -> impl Fn() -> RelayPid + Sync {
    move || RelayPid { pid: ExamplePid::new(), relay_nm, dead_zone_rad: 1e-4 }
}

#[test]
fn a_deliberate_small_limit_cycle_is_judged_by_its_amplitude() {
    // ±0.03 Nm: a cycle far inside every limit, stable.
    for noise in [true, false] {
        let r = run(noise, &relay(0.03), ModelId::Nominal);
        assert!(r.stability.is_stable(), "noise {noise}: {}", r.stability);
        let tail = r.stability.evidence().unwrap().tail();
        let torque = tail.signal(Signal::MotorTorque);
        assert!(!torque.decaying() && torque.peak_to_peak > 0.01, "a real cycle: {torque:?}");
        assert!(r.stability.to_string().contains("small limit cycle within the limits"), "{}", r.stability);
    }
    // ±2 Nm: the torque swings by 6 Nm for good, over the 5 Nm limit.
    for noise in [true, false] {
        let r = run(noise, &relay(2.0), ModelId::Nominal);
        match &r.stability {
            Stability::Unstable { cause: Instability::NotAtRest { failure, .. }, .. } => {
                assert_eq!(*failure, RestFailure::Sustained(Signal::MotorTorque), "{}", r.stability)
            }
            other => panic!("noise {noise}: {other}"),
        }
    }
}
