//! The integration tests of this crate, in one binary: one module per concern, so the
//! crate's dependencies (wasmtime among them) are linked once, not once per file.

#[allow(dead_code)]
#[path = "../common/mod.rs"]
mod common;
mod batch;
mod batch_hardening;
mod build_controller;
mod cli;
mod compile_isolation;
mod judge_controller_document;
mod model_export;
mod shard;
mod trace_csv;
mod walkthrough;
