//! The honest time-varying controller [`StartupRamp`] (the example PID with its gains ramped
//! up over its own first 0.25 s) as a WebAssembly module: a fixture that calibrates the
//! judge's audit, not an entry. `cargo build --release --target wasm32-unknown-unknown
//! -p armbench-fixture-controllers --example startup_ramp`.
#![cfg_attr(target_arch = "wasm32", no_std)]

use armbench_fixture_controllers::honest::StartupRamp;

armbench_sdk::export_controller!(StartupRamp, StartupRamp::new());
