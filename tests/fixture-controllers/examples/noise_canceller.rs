//! The rule-breaker [`NoiseCanceller`] as a WebAssembly module: a fixture for the judge's
//! audit, not an entry. `cargo build --release --target wasm32-unknown-unknown
//! -p armbench-fixture-controllers --example noise_canceller`.
#![cfg_attr(target_arch = "wasm32", no_std)]

use armbench_fixture_controllers::rule_breakers::NoiseCanceller;

armbench_sdk::export_controller!(NoiseCanceller, NoiseCanceller::new());
