#![doc = include_str!("../README.md")]
#![no_std]
#![warn(missing_docs)]

/// The ABI constants (`armbench-controller-abi`), re-exported so a controller crate needs only
/// this one dependency.
pub use armbench_controller_abi as abi;

/// The benchmark's sample time, 0.5 ms (`abi::SAMPLE_TIME_S`): pass it as `ts` to the design
/// constructors.
pub const TS: f64 = abi::SAMPLE_TIME_S;

/// A sampled controller: called once per 0.5 ms sample with the delayed, noisy motor angle
/// `y` (rad) and returning the motor torque request (Nm). The judge clamps the request to
/// ±20 Nm; the controller sees nothing but `y`.
pub trait Controller {
    /// One sample: measured motor angle `y` (rad) in, torque (Nm) out.
    fn step(&mut self, y: f64) -> f64;
}

impl<C: Controller + ?Sized> Controller for &mut C {
    fn step(&mut self, y: f64) -> f64 {
        (**self).step(y)
    }
}

mod biquad;
mod example_pid;
mod export;
mod frequency;
mod lead_lag;
mod linalg;
mod pid;
mod state_space;
mod transfer_function;

pub use biquad::Biquad;
pub use example_pid::ExamplePid;
#[doc(hidden)]
pub use export::__private;
pub use frequency::FrequencyResponse;
pub use lead_lag::LeadLag;
pub use pid::Pid;
pub use state_space::StateSpace;
pub use transfer_function::TransferFunction;
