//! The integration tests of this crate, in one binary: one module per concern, so the
//! crate's dependencies (wasmtime among them) are linked once, not once per file.

mod fuzz_inputs;
