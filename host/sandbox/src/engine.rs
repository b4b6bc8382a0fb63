//! The one wasmtime [`Engine`] of a judge process, and the thread that gives it a clock.

use std::time::Duration;

use wasmtime::{Config, Engine, OperatorCost, WasmBacktraceDetails};

use super::isolation::{CompileWorker, registered_worker};
use super::limits::SandboxLimits;

/// How often the epoch ticker advances the engine's epoch. The wall-clock backstop is counted
/// in these ticks, so it fires within one tick of its limit. Ten milliseconds is far below any
/// limit worth having and costs the process a hundred wake-ups a second, nothing per step.
pub const EPOCH_TICK: Duration = Duration::from_millis(10);

/// The guard region after (and before) each linear memory's reservation. Small: with a
/// reservation of only the memory cap, bounds are checked in code anyway; the guard only lets
/// accesses with a small constant offset share one check.
pub const MEMORY_GUARD_BYTES: u64 = 64 * 1024;

/// The compilation and execution settings every contestant's module runs under, plus the
/// limits that are checked outside the engine (size, fuel budgets, caps, wall clock).
///
/// Make one per judge process and share it (it is cheap to clone): compiled modules belong to
/// an engine, and every engine has its own ticker thread.
///
/// Why each setting:
/// - **fuel**: the per-step compute budget must be the same on every machine, so it is counted
///   in instructions (fuel), not time; it also makes a step's cost a deterministic figure.
///   The operators that call into the runtime are priced by what they cost ([`operator_prices`]),
///   so that a unit of fuel costs about as much time whatever a module spends it on.
/// - **epoch interruption**: fuel alone cannot stop a module that the host keeps calling
///   slowly, and a fuel bug must not hang the judge; a per-run deadline on a clock that ticks
///   in another thread costs one compare at loop heads and function entries, nothing per step
///   on the host side.
/// - **NaN canonicalisation**: the bits of a NaN produced by float arithmetic are left open by
///   the WebAssembly spec and differ between CPUs; wasmtime's canonicalisation replaces the
///   result of every arithmetic float instruction that is a NaN by the canonical positive NaN,
///   so results are bit-identical everywhere. What it does not touch is what the spec already
///   defines bit-exactly (sign operations, reinterpretations, loads, stores, constants): see
///   the crate docs for the exact list.
/// - **deterministic relaxed SIMD**: same reason, for the relaxed-SIMD instructions.
/// - **threads, multi-memory, memory64 off**: a controller needs none of them; without
///   multi-memory the memory cap is simply the cap on the one memory.
/// - **max_wasm_stack**: the ABI's stack limit, so deep recursion is a `StackOverflow` verdict
///   rather than a crash of the judge.
/// - **backtrace details off**: trap messages must not depend on an environment variable
///   (`WASMTIME_BACKTRACE_DETAILS`) of whoever runs the judge.
/// - **memory reservation = the memory cap**: wasmtime's default reserves 4 GiB of address
///   space per linear memory (plus 32 MiB guards on each side) so that compiled code needs no
///   bounds checks. The ABI caps memory at 2 MiB, so the judge reserves exactly the cap plus a
///   small guard ([`MEMORY_GUARD_BYTES`]) on each side, nothing for growth past it, and compiled
///   code checks bounds explicitly (one compare per access; results, traps and fuel are the
///   same). With the default, every instance needed about 4.1 GiB of address space, and under
///   an address-space limit (`ulimit -v`) every instantiation failed.
#[derive(Clone)]
pub struct WasmEngine {
    engine: Engine,
    limits: SandboxLimits,
    /// Where modules are compiled: `None` in this process, or in a child process under bounds.
    worker: Option<CompileWorker>,
}

impl std::fmt::Debug for WasmEngine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WasmEngine")
            .field("limits", &self.limits)
            .field("worker", &self.worker)
            .finish_non_exhaustive()
    }
}

impl WasmEngine {
    /// An engine enforcing the ABI v1 limits, compiling where this process compiles: in a child
    /// process if one was registered with [`isolate_compilation`](super::isolate_compilation)
    /// (the `armbench` command line does), in this process otherwise.
    pub fn new() -> anyhow::Result<Self> {
        Self::with_limits(SandboxLimits::ABI_V1)
    }

    /// An engine enforcing other limits (tests; an experimental league), compiling where this
    /// process compiles (see [`WasmEngine::new`]).
    pub fn with_limits(limits: SandboxLimits) -> anyhow::Result<Self> {
        Self::with_worker(limits, registered_worker().cloned())
    }

    /// An engine that compiles in `worker`'s child processes (`None`: in this process).
    pub fn with_worker(
        limits: SandboxLimits,
        worker: Option<CompileWorker>,
    ) -> anyhow::Result<Self> {
        let engine = Engine::new(&Self::config(&limits))?;
        spawn_epoch_ticker(&engine)?;
        Ok(WasmEngine {
            engine,
            limits,
            worker,
        })
    }

    /// Where this engine's modules are compiled (`None`: in this process).
    pub fn worker(&self) -> Option<&CompileWorker> {
        self.worker.as_ref()
    }

    /// The one configuration every module is compiled with (also by the compile worker, whose
    /// compiled modules this engine must accept).
    pub(crate) fn config(limits: &SandboxLimits) -> Config {
        let mut config = Config::new();
        config
            .consume_fuel(true)
            .operator_cost(operator_prices())
            .epoch_interruption(true)
            .cranelift_nan_canonicalization(true)
            .relaxed_simd_deterministic(true)
            .max_wasm_stack(limits.max_wasm_stack_bytes)
            .wasm_multi_memory(false)
            .wasm_memory64(false)
            .wasm_features(wasmtime::WasmFeatures::THREADS, false)
            .wasm_features(wasmtime::WasmFeatures::SHARED_EVERYTHING_THREADS, false)
            .wasm_backtrace_details(WasmBacktraceDetails::Disable)
            .memory_reservation(limits.max_memory_bytes as u64)
            .memory_reservation_for_growth(0)
            .memory_guard_size(MEMORY_GUARD_BYTES);
        config
    }

    pub fn limits(&self) -> &SandboxLimits {
        &self.limits
    }

    /// The wasmtime engine every module is compiled with (for benchmarks and tools).
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// The run's wall-clock limit in epoch ticks. One extra tick because the first one may
    /// come at any moment after the deadline is set.
    pub(crate) fn run_deadline_ticks(&self) -> u64 {
        let ticks = self
            .limits
            .run_wall_clock
            .as_nanos()
            .div_ceil(EPOCH_TICK.as_nanos());
        u64::try_from(ticks)
            .unwrap_or(u64::MAX - 1)
            .saturating_add(1)
    }
}

/// The fuel price of each operator that does not cost what arithmetic costs: ABI version 1's
/// table (`controller-abi/README.md` §5), calibrated by `examples/fuel_prices.rs`.
///
/// wasmtime charges 1 unit per operator (structural ones free) and, for the bulk operations, 1
/// per byte or element on top. Measured on the judge's machine, a unit of arithmetic costs
/// 0.2–3 ns, but a unit spent on an operator that calls into the runtime cost up to 80 ns
/// (`ref.func`, which makes a function reference on first use, 160 ns a call), so a step within
/// its budget could take 40 times as long as another. Each of these is priced at about its time
/// in units of 1 ns, so a unit spent on it costs no more than a unit of arithmetic. Loads and
/// stores stay at 1: every controller uses them, and what makes one slow (a cache or TLB miss)
/// depends on the data, not the operator; the run's total budget bounds them instead
/// (`controller-abi/README.md` §5 states the resulting bound).
pub fn operator_prices() -> OperatorCost {
    let mut cost = OperatorCost::new();
    // Each of these is a call out of the compiled code into wasmtime's runtime.
    cost.MemoryGrow = 32;
    cost.TableGrow = 32;
    cost.TableSet = 16;
    cost.RefFunc = 255;
    cost.ElemDrop = 16;
    cost.DataDrop = 4;
    cost.TableInit = 16;
    cost.TableFill = 8;
    cost.TableCopy = 8;
    cost.MemoryFill = 8;
    cost.MemoryInit = 8;
    cost.MemoryCopy = 8;
    // Growing commits address space a page at a time; the pages' first use is paid by the
    // run's total (a fresh instance faults each 4 KiB page in once).
    cost.variable.memory_grow_per_page = 16;
    // Table elements are function references: writing one costs about two units.
    cost.variable.table_fill_per_element = 2;
    cost.variable.table_init_per_element = 2;
    cost.variable.table_copy_per_element = 2;
    cost.variable.table_grow_per_element = 2;
    cost
}

/// Starts the thread that advances the epoch every [`EPOCH_TICK`]. It holds only a weak
/// reference, so it ends within one tick of the last clone of the engine being dropped (the
/// [`WasmEngine`], and every module and store compiled or made with it).
fn spawn_epoch_ticker(engine: &Engine) -> std::io::Result<()> {
    let weak = engine.weak();
    std::thread::Builder::new()
        .name("armbench-epoch".into())
        .stack_size(64 * 1024)
        .spawn(move || {
            loop {
                std::thread::sleep(EPOCH_TICK);
                match weak.upgrade() {
                    Some(engine) => engine.increment_epoch(),
                    None => break,
                }
            }
        })?;
    Ok(())
}
