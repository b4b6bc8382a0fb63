//! How a controller plugs into the closed loop.
//!
//! Native Rust controllers implement [`Controller`] (re-exported from the SDK, so a contestant's
//! crate and the judge share one trait). A WebAssembly module can fail mid-run (trap, fuel,
//! memory), so the loop itself drives [`FallibleController`], which every [`Controller`] is.
//! A [`ControllerFactory`] makes a fresh controller for every run: no state survives from one
//! run to the next.

pub use armbench_sdk::Controller;

/// Why a controller could not produce a torque. Callers match on the case: a trap is a
/// contestant's bug, fuel is the compute budget, the wall clock is the judge's backstop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerFault {
    #[error("could not be instantiated: {0}")]
    Instantiation(String),
    #[error("trapped: {0}")]
    Trap(String),
    #[error("ran out of fuel in {phase} (budget {budget} units)")]
    FuelExhausted { phase: &'static str, budget: u64 },
    #[error("exceeded the wall-clock limit of {limit_s} s for one run")]
    WallClock { limit_s: f64 },
    #[error("memory grew past the cap of {cap_bytes} bytes")]
    MemoryCap { cap_bytes: u64 },
    #[error("a table grew past the cap of {cap_elements} elements")]
    TableCap { cap_elements: u64 },
    #[error("overflowed the stack")]
    StackOverflow,
    #[error("returned a non-finite torque ({value})")]
    NonFiniteOutput { value: f64 },
}

/// Compute spent per call of `step`, in the sandbox's deterministic fuel units.
///
/// `steps`, `total_fuel` and `max_fuel` count every call. On a schedule with pauses the judge
/// also counts the calls at the pauses' samples apart (`pause_steps`, `pause_fuel`): how many
/// there are is the sum of a secret schedule's pauses, so what a document publishes before the
/// reveal is counted at the benchmark's samples only ([`StepCost::benchmark_steps`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepCost {
    pub steps: u64,
    pub total_fuel: u64,
    pub max_fuel: u64,
    /// Of `steps`, the calls at the samples of a schedule's pauses (0 on the standard one).
    pub pause_steps: u64,
    /// Of `total_fuel`, what those calls spent.
    pub pause_fuel: u64,
}

impl StepCost {
    /// Mean fuel per call, over every call.
    pub fn mean_fuel(&self) -> f64 {
        if self.steps == 0 { 0.0 } else { self.total_fuel as f64 / self.steps as f64 }
    }

    /// Calls at the benchmark's samples: the same number on every schedule for a run that
    /// completes (110 001 a run), so it tells nothing of the pauses.
    pub fn benchmark_steps(&self) -> u64 {
        self.steps - self.pause_steps
    }

    /// Mean fuel per call at the benchmark's samples (every call on the standard schedule).
    /// The mean over every call would not do on a secret schedule: the exact quotient of two
    /// integers gives its denominator, the calls, back by continued fractions.
    pub fn benchmark_mean_fuel(&self) -> f64 {
        let steps = self.benchmark_steps();
        if steps == 0 { 0.0 } else { (self.total_fuel - self.pause_fuel) as f64 / steps as f64 }
    }

    pub fn merge(self, other: StepCost) -> StepCost {
        StepCost {
            steps: self.steps + other.steps,
            total_fuel: self.total_fuel + other.total_fuel,
            max_fuel: self.max_fuel.max(other.max_fuel),
            pause_steps: self.pause_steps + other.pause_steps,
            pause_fuel: self.pause_fuel + other.pause_fuel,
        }
    }
}

/// A controller as the closed loop drives it.
pub trait FallibleController {
    fn try_step(&mut self, y: f64) -> Result<f64, ControllerFault>;

    /// [`try_step`](Self::try_step) as the sample loop calls it: the torque, or, when the step
    /// failed, NaN with the fault put in `fault`. One non-finite test on the torque covers both
    /// ways a step can fail, and the torque comes back in a register rather than through the
    /// `Result` in memory (a store and a load on every sample's chain from y to the next step).
    #[inline]
    fn step_or_fault(&mut self, y: f64, fault: &mut Option<ControllerFault>) -> f64 {
        match self.try_step(y) {
            Ok(u) => u,
            Err(f) => {
                *fault = Some(f);
                f64::NAN
            }
        }
    }

    /// Fuel spent so far, for controllers that meter it (WebAssembly); `None` for native code.
    fn step_cost(&self) -> Option<StepCost> {
        None
    }
}

impl<C: Controller> FallibleController for C {
    #[inline]
    fn try_step(&mut self, y: f64) -> Result<f64, ControllerFault> {
        Ok(self.step(y))
    }

    #[inline]
    fn step_or_fault(&mut self, y: f64, _: &mut Option<ControllerFault>) -> f64 {
        self.step(y)
    }
}

/// Makes a fresh controller for every run.
pub trait ControllerFactory: Sync {
    fn instantiate(&self) -> Result<Box<dyn FallibleController + '_>, ControllerFault>;
}

impl<F, C> ControllerFactory for F
where
    F: Fn() -> C + Sync,
    C: Controller + 'static,
{
    fn instantiate(&self) -> Result<Box<dyn FallibleController + '_>, ControllerFault> {
        Ok(Box::new(self()))
    }
}
