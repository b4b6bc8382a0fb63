//! The integration tests of this crate, in one binary: one module per concern, so the
//! crate's dependencies (wasmtime among them) are linked once, not once per file.

mod fuel_bounds;
mod host_failures;
mod hostile_modules;
mod nan_semantics;
mod random_modules;
mod structural_limits;
