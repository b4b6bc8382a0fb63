//! The organisers' example PID (benchmark SPEC §7) as an armbench controller module.
//!
//! `cargo build -p sample-pid --release --target wasm32-unknown-unknown` gives
//! `sample_pid.wasm`, which exports `armbench_abi_version`, `armbench_init` and `step` and
//! imports nothing. Its torques are bit-identical to the judge's built-in PID, which runs the
//! same [`armbench_sdk::ExamplePid`] natively.
#![cfg_attr(target_arch = "wasm32", no_std)]

armbench_sdk::export_controller!(armbench_sdk::ExamplePid, armbench_sdk::ExamplePid::new());
