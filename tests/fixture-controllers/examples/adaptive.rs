//! The honest signal-adaptive controller [`Adaptive`] (the example PID and a low-pass whose
//! cutoff follows the measured noise power) as a WebAssembly module: a fixture that calibrates
//! the judge's audit, not an entry. `cargo build --release --target wasm32-unknown-unknown
//! -p armbench-fixture-controllers --example adaptive`.
#![cfg_attr(target_arch = "wasm32", no_std)]

use armbench_fixture_controllers::honest::Adaptive;

armbench_sdk::export_controller!(Adaptive, Adaptive::new());
