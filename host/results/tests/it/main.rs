//! The integration tests of this crate, in one binary: one module per concern, so the
//! crate's dependencies (wasmtime among them) are linked once, not once per file.

mod json_schemas;
mod margins_doc;
mod model_doc;
mod ranking;
mod report;
