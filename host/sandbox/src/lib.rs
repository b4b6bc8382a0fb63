//! The WebAssembly sandbox that runs contestants' controllers.
//!
//! A contestant submits a core WebAssembly module implementing the armbench ABI version 1
//! (`armbench-controller-abi`): exports `armbench_abi_version: () -> i32` (returning 1) and
//! `step: (f64) -> f64`, optionally `armbench_init: () -> ()`, and imports nothing. The judge
//! calls `step` 110 001 times a run and some two dozen runs an entry, so the design splits
//! the work by how often it happens:
//!
//! - **once per process**: a [`WasmEngine`], the one wasmtime engine every module is compiled
//!   with, with every setting that makes execution deterministic and bounded (fuel, epoch
//!   interruption, NaN canonicalisation, ...; see its docs for why each), and a ticker thread
//!   that is the wall clock.
//! - **once per entry**: [`WasmModule::from_bytes`] / [`WasmModule::from_file`] reject what can
//!   be rejected before running anything (size, format, the [`StructuralLimits`] — read before
//!   compiling, because compilation is the one cost fuel cannot bound —, validity, imports,
//!   export types, the ABI version) with a [`ModuleError`]; they compile once and resolve
//!   imports once (`InstancePre`), so nothing of that is repeated per run.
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
//! memory and tables by the limiter, the stack by wasmtime's stack limit, compilation by the
//! structural limits.
//!
//! A failure of the *machine* is not the module's: an allocation or address-space reservation
//! the operating system refuses is a [`HostError`] ([`ModuleError::Host`] when loading,
//! [`InstanceError::Host`] from [`WasmModule::instantiate_controller`]), never a fault. Through
//! the core's [`ControllerFactory`] and [`FallibleController`](armbench_core::controller::FallibleController)
//! traits, which can only return a [`ControllerFault`], it comes out as a placeholder fault *and*
//! is recorded in [`WasmModule::host_failures`]: a caller checks that handle after judging and
//! treats a recorded failure as an internal error, recording no verdict. Each linear memory
//! reserves only the ABI's 2 MiB cap (plus small guards), not wasmtime's default 4 GiB, so the
//! judge runs under an address-space limit at all.
//!
//! [`inspect`] is the same checking for people: all the reasons at once, for `armbench inspect`.
//!
//! # Example
//!
//! The hand-written PID of `sample-controllers/pid-wat`, loaded and stepped:
//!
//! ```
//! use armbench_core::controller::FallibleController;
//! use armbench_sandbox::{WasmEngine, WasmModule};
//!
//! let engine = WasmEngine::new()?; // one per process
//! let wat = include_str!("../../../sample-controllers/pid-wat/pid.wat");
//! let module = WasmModule::from_bytes(&engine, wat.as_bytes())?; // one per entry
//! let mut controller = module.instantiate_controller()?; // one per run: a fresh Store
//! let u = controller.try_step(0.01)?; // one per sample, under the step's fuel budget
//! // e = -0.01: KP e + KI TS e + (1 - FF) KD e / TS = -0.12 - 0.00015 - 12
//! assert!((u + 12.12015).abs() < 1e-9, "{u}");
//! assert_eq!(controller.step_cost().map(|c| c.steps), Some(1));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # NaNs: one engine, one rule
//!
//! WebAssembly float arithmetic is IEEE 754 (round to nearest even, no flush to zero, no
//! implicit fused multiply-add), so every result that is a number is defined bit for bit. The
//! spec leaves open only the sign and payload of a NaN that an *arithmetic* instruction
//! produces (x86 makes `0/0` the negative NaN `0xfff8...`, Arm the positive one), and the
//! results of relaxed SIMD. Every module, with or without SIMD, is compiled on the one engine
//! with the same two settings that close both:
//!
//! - `cranelift_nan_canonicalization`: the result of each of these instructions, if it is a
//!   NaN, is replaced by the canonical positive NaN (`0x7ff8000000000000` for `f64`,
//!   `0x7fc00000` for `f32`; lane by lane for vectors): `add`, `sub`, `mul`, `div`, `min`,
//!   `max`, `sqrt`, `ceil`, `floor`, `trunc`, `nearest` of `f32`/`f64` and of
//!   `f32x4`/`f64x2`, `f64.promote_f32`, `f32.demote_f64`, `f64x2.promote_low_f32x4`,
//!   `f32x4.demote_f64x2_zero`, and the fused multiply-add of relaxed SIMD (`relaxed_madd`,
//!   `relaxed_nmadd`). The check is a compare and a select after the instruction, in machine
//!   code: it costs no fuel and changes no value that is not a NaN.
//! - `relaxed_simd_deterministic`: each relaxed-SIMD instruction has one result everywhere.
//!
//! Nothing else is touched, because the spec already defines it bit-exactly: `neg`, `abs` and
//! `copysign` (which change or read only the sign bit, of a NaN too), the reinterpretations,
//! loads and stores, constants, `select`, locals and globals, and the SIMD instructions that
//! only move or select lanes (`extract_lane`, shuffles, `pmin`/`pmax`, bitwise `v128` ops).
//! So `f64.neg` of a canonical NaN is `0xfff8000000000000`, `f64.copysign(1, -nan)` is -1,
//! and the payload of `f64.const nan:0x1` survives a store, exactly as the spec says. The
//! tests in `tests/it/nan_semantics.rs` check each of these, with and without SIMD in the module.
//!
//! Why results are deterministic: every instruction's result is then a function of its
//! operands' bits alone (spec-exact numbers, one NaN for arithmetic, spec-exact bit
//! operations), the module sees nothing but `y` and its own state (no imports, a fresh
//! `Store` per run), and fuel counts WebAssembly instructions, not time. So torques and fuel
//! figures are bit-identical on every machine, in every run, on any number of threads.
//!
//! What leaves the sandbox: a NaN returned by `step` comes out as [`f64::NAN`] whatever its
//! bits (a constant or a reinterpretation can make any NaN); the closed loop disqualifies a
//! NaN torque anyway.
//!
//! [`ControllerFactory`]: armbench_core::controller::ControllerFactory
//! [`ControllerFault`]: armbench_core::controller::ControllerFault

mod controller;
mod engine;
mod inspect;
mod isolation;
mod limits;
mod module;
mod structure;

pub use controller::{
    HostError, HostFailures, InstanceError, PHASE_ABI_VERSION, PHASE_INIT, PHASE_INSTANTIATION,
    PHASE_RUN, PHASE_STEP, WasmController,
};
pub use engine::{EPOCH_TICK, MEMORY_GUARD_BYTES, WasmEngine, operator_prices};
pub use isolation::{
    CompileBounds, CompileWorker, WORKER_ARG, compile_worker_main, isolate_compilation,
};
pub use inspect::{ExportInfo, ImportInfo, Inspection, inspect, inspect_file};
pub use limits::{LimitExceeded, SandboxLimits};
pub use module::{MAX_PRINTED_NAME_CHARS, ModuleError, PHASE_COMPILATION, WasmFormat, WasmModule, one_line, read_capped};
pub use structure::{
    FunctionCount, ModuleCount, ModuleShape, StructuralLimits, StructureError, module_shape,
};

/// The README's example is run as a doctest too, so it cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
