//! armbench: the judge of the ABB flexible-arm regulator benchmark.
//!
//! This crate is the `armbench` command line and a facade over the crates that do the work,
//! each along one of the invariants in `ARCHITECTURE.md`:
//!
//! - [`armbench_core`] — physics and scoring (no I/O, no serde, no WebAssembly);
//! - [`armbench_sandbox`] — the WebAssembly sandbox;
//! - [`armbench_results`] — the documents armbench writes, their JSON Schemas, the text report;
//! - [`armbench_batch`] — loading entries and judging many of them.
//!
//! The facade keeps one path for everything (`armbench::evaluation::Judge`,
//! `armbench::sandbox::WasmModule`, ...) for tools that want the whole judge; a crate that
//! needs less depends on less (a contestant's tests on `armbench-core` alone).
//!
//! ```
//! use armbench::evaluation::{Entry, Judge, JudgeOptions};
//!
//! let judge = Judge::new(JudgeOptions { noise: false, ..Default::default() });
//! let engine = armbench::sandbox::WasmEngine::new()?;
//! let wat = include_str!("../../sample-controllers/pid-wat/pid.wat");
//! let module = armbench::sandbox::WasmModule::from_bytes(&engine, wat.as_bytes())?;
//! let evaluation = judge.evaluate(Entry::single(&module));
//! assert!(evaluation.valid());
//! # Ok::<(), anyhow::Error>(())
//! ```
pub use armbench_core::SCORING_REVISION;
pub use armbench_core::{
    Entry, Evaluation, Judge, JudgeOptions, audit, closed_loop, controller, criteria, evaluation,
    full_trace, gear_spring, identification, judge_native, linearisation, margins, model, model_sets, noise,
    noise_spread, plant, scenario, schedule, secret, stability,
};
pub use armbench_batch as batch;
pub use armbench_results as output;
pub use armbench_results::report;
pub use armbench_sandbox as sandbox;
pub use armbench_batch::submission;

pub mod error_line;
pub mod exit_code;
