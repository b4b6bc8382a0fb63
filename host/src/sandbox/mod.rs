//! The WebAssembly sandbox that runs contestants' controllers (work in progress).
