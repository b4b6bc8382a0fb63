//! The WebAssembly sandbox that runs contestants' controllers.
//!
//! A contestant submits a core WebAssembly module implementing the armbench ABI version 1
//! (`armbench-controller-abi`): exports `armbench_abi_version: () -> i32` (returning 1) and
//! `step: (f64) -> f64`, optionally `armbench_init: () -> ()`, and imports nothing. The judge
//! calls `step` 110 001 times a run and some two dozen runs an entry, so the design splits
//! the work by how often it happens:
//!
//! - **once per process**: a [`WasmEngine`], the wasmtime engines with every setting that makes
//!   execution deterministic and bounded (fuel, epoch interruption, NaN canonicalisation, ...;
//!   see its docs for why each), and a ticker thread that is the wall clock.
//! - **once per entry**: [`WasmModule::from_bytes`] / [`WasmModule::from_file`] reject what can
//!   be rejected before running anything (size, format, validity, imports, export types, the
//!   ABI version) with a [`ModuleError`]; they compile once and resolve imports once
//!   (`InstancePre`), so nothing of that is repeated per run.
//! - **once per run**: [`WasmModule`] is a [`ControllerFactory`]; each `instantiate()` makes a
//!   new `Store` (so no global, memory or limiter state survives from one run to the next),
//!   runs the start function and `armbench_init` under one setup fuel budget, and arms the
//!   run's wall-clock deadline.
//! - **once per step**: [`WasmController::try_step`](armbench_core::controller::FallibleController)
//!   refills the step's fuel, makes the typed call and records the fuel used: no allocation,
//!   no lookup, a few tens of nanoseconds on top of the module's own work.
//!
//! Every way a module can fail maps to its own [`ControllerFault`] variant (trap with
//! wasmtime's message, fuel per phase, wall clock, memory cap, table cap, stack overflow,
//! instantiation), so a verdict says what happened instead of "it crashed". Nothing a module
//! does can panic or hang the judge: compute is bounded by fuel, time by the epoch deadline,
//! memory and tables by the limiter, the stack by wasmtime's stack limit.
//!
//! [`inspect`] is the same checking for people: all the reasons at once, for `armbench inspect`.
//!
//! [`ControllerFactory`]: armbench_core::controller::ControllerFactory
//! [`ControllerFault`]: armbench_core::controller::ControllerFault

mod controller;
mod engine;
mod inspect;
mod limits;
mod module;

pub use controller::{
    PHASE_ABI_VERSION, PHASE_INIT, PHASE_INSTANTIATION, PHASE_STEP, WasmController,
};
pub use engine::{EPOCH_TICK, WasmEngine};
pub use inspect::{ExportInfo, ImportInfo, Inspection, inspect, inspect_file};
pub use limits::{LimitExceeded, SandboxLimits};
pub use module::{ModuleError, WasmFormat, WasmModule, read_capped};
