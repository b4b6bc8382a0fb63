//! The integration tests of this crate, in one binary: one module per concern, so the
//! crate's dependencies (wasmtime among them) are linked once, not once per file.

mod benchmark_core;
mod discretisation;
mod identification;
mod linearisation;
mod loop_margins;
mod portable_math;
mod shared_work;
mod stability_verdicts;
