//! The integration tests of this crate, in one binary: one module per concern, so the
//! crate's dependencies (wasmtime among them) are linked once, not once per file.

mod anti_windup;
mod bit_exact;
mod schema;
mod validation;
