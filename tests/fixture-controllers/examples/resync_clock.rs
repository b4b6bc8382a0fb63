//! The rule-breaker [`ResyncClock`] as a WebAssembly module: a fixture for the judge's
//! audit, not an entry. `cargo build --release --target wasm32-unknown-unknown
//! -p armbench-fixture-controllers --example resync_clock`.
#![cfg_attr(target_arch = "wasm32", no_std)]

use armbench_fixture_controllers::rule_breakers::ResyncClock;

armbench_sdk::export_controller!(ResyncClock, ResyncClock::new());
