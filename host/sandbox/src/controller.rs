//! One run's instance of a module, and the mapping of every wasmtime failure either to the
//! [`ControllerFault`] the verdict names or, when the judge's machine failed and not the module,
//! to a [`HostError`].

use std::sync::{Arc, OnceLock};

use armbench_controller_abi::{INIT_EXPORT, STEP_EXPORT};
use wasmtime::{Instance, InstancePre, Store, Trap, TypedFunc, WasmBacktrace};

use super::engine::WasmEngine;
use super::limits::{LimitExceeded, SandboxLimits, StoreLimiter};
use super::module::{one_line, printable};
use armbench_core::controller::{ControllerFault, FallibleController, StepCost};

/// Phase names reported in [`ControllerFault::FuelExhausted`].
pub const PHASE_INSTANTIATION: &str = "instantiation";
pub const PHASE_INIT: &str = "init";
pub const PHASE_STEP: &str = "step";
/// A step that ran out of the run's total ([`SandboxLimits::run_fuel`]) rather than its own.
pub const PHASE_RUN: &str = "the run's steps together";
/// The trial call of `armbench_abi_version` made when a module is loaded.
pub const PHASE_ABI_VERSION: &str = "armbench_abi_version";

/// A failure of the judge's own machine while compiling or running a module: an allocation or
/// an address-space reservation that the operating system refused (`mmap` under `ulimit -v`,
/// memory exhausted by other processes). The module did nothing wrong: a module within the
/// ABI's limits is owed a run, so this is never a verdict; the entry must be judged again on a
/// machine that can run it, and nothing judged with a host failure may be recorded or reused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("internal error of the judge, not a fault of the module (in {phase}): {message}")]
pub struct HostError {
    /// `compilation`, or the phase of the run (`instantiation`, `init`, `step`, ...).
    pub phase: &'static str,
    /// wasmtime's error, one line.
    pub message: String,
}

/// Why a fresh instance could not be made: the module's fault, or the judge's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InstanceError {
    /// The module's fault: a verdict.
    #[error(transparent)]
    Fault(#[from] ControllerFault),
    /// The judge's: never a verdict.
    #[error(transparent)]
    Host(#[from] HostError),
}

/// The first host failure met by any run of a module, shared by the module and every controller
/// it made. [`ControllerFactory::instantiate`](armbench_core::controller::ControllerFactory) and
/// [`FallibleController::try_step`] can only return a [`ControllerFault`], so a host failure
/// there comes out as a placeholder fault (whose message says it is the judge's) *and* is
/// recorded here: a caller that boxes the module keeps a clone of this handle
/// ([`WasmModule::host_failures`](super::WasmModule::host_failures)) and, when it is set after
/// judging, discards the evaluation as an internal error instead of recording a verdict.
#[derive(Debug, Clone, Default)]
pub struct HostFailures(Arc<OnceLock<HostError>>);

impl HostFailures {
    /// The first host failure, if there was one.
    pub fn first(&self) -> Option<&HostError> {
        self.0.get()
    }

    pub(crate) fn record(&self, error: &HostError) {
        let _ = self.0.set(error.clone());
    }
}

/// What a store carries: its own limiter, so nothing is shared between runs.
pub(crate) struct StoreState {
    limiter: StoreLimiter,
}

/// A new store with the run's wall-clock deadline armed and the setup fuel loaded, and the
/// module instantiated in it (its start function run).
pub(crate) fn start_instance(
    engine: &WasmEngine,
    pre: &InstancePre<StoreState>,
) -> Result<(Store<StoreState>, Instance), InstanceError> {
    let limits = engine.limits();
    let mut store = Store::new(
        engine.engine(),
        StoreState {
            limiter: StoreLimiter::new(limits),
        },
    );
    store.limiter(|state| &mut state.limiter);
    // Armed once for the whole run: the deadline is an absolute epoch, so there is nothing to
    // do per step. `epoch_deadline_trap` is the default; set it so no one has to know that.
    store.epoch_deadline_trap();
    store.set_epoch_deadline(engine.run_deadline_ticks());
    set_fuel(&mut store, limits.setup_fuel);
    let instance = pre
        .instantiate(&mut store)
        .map_err(|e| classify_error(&e, PHASE_INSTANTIATION, limits.setup_fuel, limits))?;
    Ok((store, instance))
}

/// The controller of one run: a module instance in its own store.
///
/// After the first fault the controller is poisoned: later calls return the same fault without
/// entering the module, whose state may be half-updated.
pub struct WasmController {
    store: Store<StoreState>,
    step: TypedFunc<f64, f64>,
    step_fuel: u64,
    /// What is left of the run's total for the steps still to come.
    run_fuel_left: u64,
    cost: StepCost,
    setup_fuel_used: u64,
    fault: Option<ControllerFault>,
    limits: SandboxLimits,
    host_failures: HostFailures,
}

impl std::fmt::Debug for WasmController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WasmController")
            .field("cost", &self.cost)
            .field("setup_fuel_used", &self.setup_fuel_used)
            .field("fault", &self.fault)
            .finish_non_exhaustive()
    }
}

impl WasmController {
    pub(crate) fn new(
        engine: &WasmEngine,
        pre: &InstancePre<StoreState>,
        has_init: bool,
        host_failures: &HostFailures,
    ) -> Result<Self, InstanceError> {
        let limits = engine.limits();
        let (mut store, instance) = start_instance(engine, pre)?;
        // The module was type-checked when loaded, so these lookups fail only on a judge bug;
        // still a fault, never a panic.
        let lookup =
            |e: wasmtime::Error| ControllerFault::Instantiation(one_line(&format!("{e:#}")));
        if has_init {
            let init = instance
                .get_typed_func::<(), ()>(&mut store, INIT_EXPORT)
                .map_err(lookup)?;
            // The init shares the setup budget with the start function: what the start
            // function left is what init gets.
            init.call(&mut store, ())
                .map_err(|e| classify_error(&e, PHASE_INIT, limits.setup_fuel, limits))?;
        }
        let step = instance
            .get_typed_func::<f64, f64>(&mut store, STEP_EXPORT)
            .map_err(lookup)?;
        let setup_fuel_used = limits.setup_fuel - store.get_fuel().unwrap_or(0);
        Ok(WasmController {
            store,
            step,
            step_fuel: limits.step_fuel,
            run_fuel_left: limits.run_fuel,
            cost: StepCost::default(),
            setup_fuel_used,
            fault: None,
            limits: limits.clone(),
            host_failures: host_failures.clone(),
        })
    }

    /// Fuel the start function and `armbench_init` used together.
    pub fn setup_fuel_used(&self) -> u64 {
        self.setup_fuel_used
    }

    /// The fault that ended this controller, if one did.
    pub fn fault(&self) -> Option<&ControllerFault> {
        self.fault.as_ref()
    }
}

impl FallibleController for WasmController {
    /// One call of `step` under a fresh per-step fuel budget, or what is left of the run's
    /// total when that is less. The hot path is two stores to the store's fuel counter, the
    /// typed call and a few adds: no allocation, no lookup.
    #[inline]
    fn try_step(&mut self, y: f64) -> Result<f64, ControllerFault> {
        if let Some(fault) = &self.fault {
            return Err(fault.clone());
        }
        let budget = self.step_fuel.min(self.run_fuel_left);
        set_fuel(&mut self.store, budget);
        match self.step.call(&mut self.store, y) {
            Ok(u) => {
                let used = budget - self.store.get_fuel().unwrap_or(0);
                self.run_fuel_left -= used;
                self.cost.steps += 1;
                self.cost.total_fuel += used;
                self.cost.max_fuel = self.cost.max_fuel.max(used);
                // Engine-side canonicalisation covers NaNs computed by arithmetic; a NaN made
                // by `f64.const` or a reinterpret keeps its payload, so canonicalise here too:
                // what leaves the sandbox does not depend on how the NaN was made.
                Ok(if u.is_nan() { f64::NAN } else { u })
            }
            Err(e) => {
                // Out of fuel with less than a step's budget left of the run's: the run's total
                // is what ran out.
                let (phase, limit) = if budget < self.step_fuel {
                    (PHASE_RUN, self.limits.run_fuel)
                } else {
                    (PHASE_STEP, self.step_fuel)
                };
                let fault = match classify_error(&e, phase, limit, &self.limits) {
                    InstanceError::Fault(fault) => fault,
                    InstanceError::Host(host) => {
                        self.host_failures.record(&host);
                        ControllerFault::Trap(host.to_string())
                    }
                };
                self.fault = Some(fault.clone());
                Err(fault)
            }
        }
    }

    /// Fuel of the completed steps (a step that faulted is not counted).
    fn step_cost(&self) -> Option<StepCost> {
        Some(self.cost)
    }
}

#[inline]
fn set_fuel(store: &mut Store<StoreState>, fuel: u64) {
    // Fails only if the engine does not meter fuel, and ours always does.
    let _ = store.set_fuel(fuel);
}

/// Maps a failed instantiation or call to the fault the verdict names, or to a [`HostError`]
/// when the machine failed and not the module. The order matters: a cap breach arrives as an
/// error that also carries a backtrace, and must not read as a trap; a trap is the module's
/// even if it happened to follow a host problem; only what is left is looked at for a host
/// failure.
pub(crate) fn classify_error(
    error: &wasmtime::Error,
    phase: &'static str,
    budget: u64,
    limits: &SandboxLimits,
) -> InstanceError {
    if let Some(limit) = error.downcast_ref::<LimitExceeded>() {
        return InstanceError::Fault(match *limit {
            LimitExceeded::Memory { cap, .. } => ControllerFault::MemoryCap {
                cap_bytes: cap as u64,
            },
            LimitExceeded::Table { cap, .. } => ControllerFault::TableCap {
                cap_elements: cap as u64,
            },
        });
    }
    let trap = error.downcast_ref::<Trap>().copied();
    if trap.is_none() && is_host_failure(error) {
        return InstanceError::Host(HostError {
            phase,
            message: one_line(&format!("{error:#}")),
        });
    }
    InstanceError::Fault(match trap {
        Some(Trap::OutOfFuel) => ControllerFault::FuelExhausted { phase, budget },
        Some(Trap::Interrupt) => ControllerFault::WallClock {
            limit_s: limits.run_wall_clock.as_secs_f64(),
        },
        Some(Trap::StackOverflow) => ControllerFault::StackOverflow,
        Some(trap) => {
            let message = format!("{trap}{}", trap_location(error));
            if phase == PHASE_INSTANTIATION {
                ControllerFault::Instantiation(message)
            } else {
                ControllerFault::Trap(message)
            }
        }
        // Neither a trap nor the machine's failure: a resource limit of wasmtime itself (too
        // many tables, an initial table past the module's own maximum, ...).
        None => {
            let message = one_line(&format!("{error:#}"));
            if phase == PHASE_STEP || phase == PHASE_RUN {
                ControllerFault::Trap(message)
            } else {
                ControllerFault::Instantiation(message)
            }
        }
    })
}

/// Whether an error that is not a trap is the machine's failure rather than the module's: an
/// allocation wasmtime could not make ([`wasmtime::OutOfMemory`]), or an operating-system error
/// anywhere in its chain (a refused `mmap` or `mprotect` is wasmtime's context, "mmap failed to
/// reserve ...", over the `errno` of the call, which prints as `... (os error 12)`). The texts
/// looked at are wasmtime's and the operating system's: a module has no imports, and traps,
/// the only errors that carry names from the module, never get here.
pub(crate) fn is_host_failure(error: &wasmtime::Error) -> bool {
    error.chain().any(|cause| {
        cause.is::<wasmtime::OutOfMemory>()
            || cause.is::<std::io::Error>()
            || cause.source().is_none() && is_os_error_text(&cause.to_string())
    })
}

/// `Cannot allocate memory (os error 12)`, or `os error 12`: how the standard library and
/// rustix print an `errno`.
fn is_os_error_text(text: &str) -> bool {
    let text = text.trim_end().trim_end_matches(')');
    let Some(at) = text.rfind("os error ") else {
        return false;
    };
    let code = &text[at + "os error ".len()..];
    !code.is_empty() && code.bytes().all(|b| b.is_ascii_digit())
}

/// ` in function `name` (#3) at module offset 0x2f`, from the innermost frame, if known.
fn trap_location(error: &wasmtime::Error) -> String {
    let Some(frame) = error
        .downcast_ref::<WasmBacktrace>()
        .and_then(|bt| bt.frames().first())
    else {
        return String::new();
    };
    let name = match frame.func_name() {
        // The name section is the module's: a name may hold anything, a newline included.
        Some(name) => format!("`{}` (#{})", printable(name), frame.func_index()),
        None => format!("#{}", frame.func_index()),
    };
    match frame.module_offset() {
        Some(offset) => format!(" in function {name} at module offset {offset:#x}"),
        None => format!(" in function {name}"),
    }
}

#[cfg(test)]
mod tests {
    use super::is_os_error_text;

    #[test]
    fn os_errors_are_recognised_as_the_standard_library_and_rustix_print_them() {
        assert!(is_os_error_text("Cannot allocate memory (os error 12)"));
        assert!(is_os_error_text("os error 12"));
        assert!(!is_os_error_text("out of bounds memory access"));
        assert!(!is_os_error_text("os error"));
        assert!(!is_os_error_text("os error 12 or so"));
    }
}
