//! The armbench controller SDK (`no_std`).
#![no_std]

/// A sampled controller: called once per 0.5 ms sample with the delayed, noisy motor angle
/// `y` (rad) and returning the motor torque request (Nm). The judge clamps the request to
/// ±20 Nm; the controller sees nothing but `y`.
pub trait Controller {
    fn step(&mut self, y: f64) -> f64;
}

impl<C: Controller + ?Sized> Controller for &mut C {
    fn step(&mut self, y: f64) -> f64 {
        (**self).step(y)
    }
}

mod example_pid;
pub use example_pid::ExamplePid;
