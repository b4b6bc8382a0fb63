//! The numbers the sandbox enforces, and the [`wasmtime::ResourceLimiter`] that enforces the
//! memory and table caps.
//!
//! The caps could be enforced by refusing growth (`memory.grow` then returns -1, as the spec
//! allows), but the ABI says breaking a limit disqualifies the entry *with a verdict naming
//! it*. A refused growth would surface, if at all, as whatever trap the contestant's allocator
//! raises next (Rust's is `unreachable`), and the verdict would blame a bug instead of the cap.
//! So going past a cap is an *error* from the limiter: wasmtime turns it into a trap that
//! carries our [`LimitExceeded`] value, which the fault mapping downcasts to tell "memory over
//! the cap" from a plain trap. Growth refused only by the module's *own* declared maximum stays
//! an ordinary -1, because that is the module's business.

use std::time::Duration;

use armbench_controller_abi::limits as abi;

use super::structure::StructuralLimits;

/// Every limit the sandbox enforces. [`SandboxLimits::ABI_V1`] (the `Default`) is the contract
/// every contestant is judged under; other values exist so tests can provoke a limit cheaply
/// (a 50 ms wall clock, say) without writing modules that run for two minutes.
#[derive(Debug, Clone, PartialEq)]
pub struct SandboxLimits {
    /// Largest accepted module file (binary or text), bytes.
    pub max_module_bytes: usize,
    /// Largest linear memory, bytes. Multi-memory is off, so this is the module's whole memory.
    pub max_memory_bytes: usize,
    /// Most elements in any one table.
    pub max_table_elements: usize,
    /// Most tables a module may define.
    pub max_tables: usize,
    /// Largest WebAssembly stack, bytes. Part of the engine's configuration, so it is fixed
    /// for every module compiled with one [`super::WasmEngine`].
    pub max_wasm_stack_bytes: usize,
    /// Fuel for one call of `step`.
    pub step_fuel: u64,
    /// Fuel for instantiation (the start function) plus `armbench_init`, together.
    pub setup_fuel: u64,
    /// Fuel for all the calls of `step` of one run together.
    pub run_fuel: u64,
    /// Wall-clock backstop for one whole run, from instantiation to the last step.
    pub run_wall_clock: Duration,
    /// The limits on the module's structure, checked before it is compiled.
    pub structure: StructuralLimits,
}

impl SandboxLimits {
    /// The limits of ABI version 1, exactly as `armbench-controller-abi` states them.
    pub const ABI_V1: SandboxLimits = SandboxLimits {
        max_module_bytes: abi::MAX_MODULE_BYTES,
        max_memory_bytes: abi::MAX_MEMORY_BYTES,
        max_table_elements: abi::MAX_TABLE_ELEMENTS,
        // A compiled Rust or C module has one table, hand-written ones a few. A cap stops a
        // module from defining thousands of capped tables. The structural check refuses more
        // before compiling; the limiter refuses them again at instantiation.
        max_tables: StructuralLimits::ABI_V1.max_tables as usize,
        max_wasm_stack_bytes: abi::MAX_WASM_STACK_BYTES,
        step_fuel: abi::STEP_FUEL,
        setup_fuel: abi::SETUP_FUEL,
        run_fuel: abi::RUN_FUEL,
        run_wall_clock: Duration::from_secs(abi::RUN_WALL_CLOCK_S),
        structure: StructuralLimits::ABI_V1,
    };
}

impl Default for SandboxLimits {
    fn default() -> Self {
        Self::ABI_V1
    }
}

/// The error the limiter raises when a module asks for more than a cap. It travels inside the
/// `wasmtime::Error` of the failed call or instantiation; the fault mapping downcasts it to
/// report [`ControllerFault::MemoryCap`](armbench_core::controller::ControllerFault::MemoryCap) or
/// `TableCap` rather than a trap.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LimitExceeded {
    #[error("linear memory of {requested} bytes requested, over the cap of {cap} bytes")]
    Memory { requested: usize, cap: usize },
    #[error("table of {requested} elements requested, over the cap of {cap} elements")]
    Table { requested: usize, cap: usize },
}

/// Per-store limiter: one per instance, so counts never leak between runs.
#[derive(Debug, Clone)]
pub(crate) struct StoreLimiter {
    pub(crate) max_memory_bytes: usize,
    pub(crate) max_table_elements: usize,
    pub(crate) max_tables: usize,
}

impl StoreLimiter {
    pub(crate) fn new(limits: &SandboxLimits) -> Self {
        StoreLimiter {
            max_memory_bytes: limits.max_memory_bytes,
            max_table_elements: limits.max_table_elements,
            max_tables: limits.max_tables,
        }
    }
}

impl wasmtime::ResourceLimiter for StoreLimiter {
    fn memory_growing(
        &mut self,
        _current: usize,
        desired: usize,
        maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        if desired > self.max_memory_bytes {
            return Err(wasmtime::Error::new(LimitExceeded::Memory {
                requested: desired,
                cap: self.max_memory_bytes,
            }));
        }
        Ok(maximum.is_none_or(|max| desired <= max))
    }

    fn table_growing(
        &mut self,
        _current: usize,
        desired: usize,
        maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        if desired > self.max_table_elements {
            return Err(wasmtime::Error::new(LimitExceeded::Table {
                requested: desired,
                cap: self.max_table_elements,
            }));
        }
        Ok(maximum.is_none_or(|max| desired <= max))
    }

    // One module, one instance per store: a store is never reused across runs.
    fn instances(&self) -> usize {
        1
    }

    fn tables(&self) -> usize {
        self.max_tables
    }

    // Multi-memory is disabled in the engine, so a valid module has at most one memory.
    fn memories(&self) -> usize {
        1
    }
}
