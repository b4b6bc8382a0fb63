//! The integration tests of this crate, in one binary: one module per concern, so the
//! crate's dependencies (wasmtime among them) are linked once, not once per file.

mod benchmark_doc;
mod copies_batch;
mod crate_boundaries;
mod fresh_instance;
mod integrity;
mod integrity_batch;
mod language_examples;
mod sample_controllers;
mod scoring_revision;
mod secret_pauses;
