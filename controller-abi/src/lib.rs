//! The contract between the armbench judge and a controller module, version 1.
//!
//! The full text for people writing controllers in any language is this crate's README; the
//! constants here are what the judge and the SDK compile against, so the two cannot drift.
#![no_std]

/// The ABI version this crate describes. A module declares the version it was written for by
/// exporting [`ABI_VERSION_EXPORT`] returning this number.
pub const ABI_VERSION: i32 = 1;

/// `() -> i32`: required; returns the ABI version the module implements.
pub const ABI_VERSION_EXPORT: &str = "armbench_abi_version";
/// `(f64) -> f64`: required; one sample: delayed noisy motor angle (rad) in, torque (Nm) out.
pub const STEP_EXPORT: &str = "step";
/// `() -> ()`: optional; called once per run after instantiation and before the first `step`.
pub const INIT_EXPORT: &str = "armbench_init";

/// The sample time the module is called at, s.
pub const SAMPLE_TIME_S: f64 = 0.5e-3;
/// The judge clamps every returned torque to ±this, Nm.
pub const TORQUE_LIMIT_NM: f64 = 20.0;

/// Limits the judge enforces. Breaking one disqualifies the entry with a verdict naming it.
pub mod limits {
    /// Largest accepted module file, bytes.
    pub const MAX_MODULE_BYTES: usize = 8 * 1024 * 1024;
    /// Largest linear memory, bytes (256 pages of 64 KiB).
    pub const MAX_MEMORY_BYTES: usize = 16 * 1024 * 1024;
    /// Most elements in any table.
    pub const MAX_TABLE_ELEMENTS: usize = 10_000;
    /// Largest WebAssembly stack, bytes.
    pub const MAX_WASM_STACK_BYTES: usize = 512 * 1024;
    /// Fuel (about one unit per WebAssembly instruction) for one call of `step`.
    pub const STEP_FUEL: u64 = 100_000;
    /// Fuel for instantiation (the start function) plus the optional init export, together.
    pub const SETUP_FUEL: u64 = 100_000_000;
    /// Wall-clock backstop for one whole run (110 001 steps), seconds.
    pub const RUN_WALL_CLOCK_S: u64 = 120;
}
