//! The honest model-based controller [`Lqg`] as a WebAssembly module: a fixture that
//! calibrates the judge's audit, not an entry. `cargo build --release --target
//! wasm32-unknown-unknown -p armbench-fixture-controllers --example lqg`.
#![cfg_attr(target_arch = "wasm32", no_std)]

use armbench_fixture_controllers::honest::Lqg;

armbench_sdk::export_controller!(Lqg, Lqg::new());
