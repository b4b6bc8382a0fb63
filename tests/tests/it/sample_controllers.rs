//! The sample controllers as contestants hand them in: the wasm PIDs must give exactly the
//! native PID's results, bit for bit, and report their fuel.

use armbench::evaluation::{Entry, Evaluation, Judge, JudgeOptions};
use armbench::sandbox::{WasmEngine, WasmModule};
use armbench_e2e::sample_module;
use armbench_sdk::ExamplePid;

fn judge() -> Judge {
    Judge::new(JudgeOptions { keep_traces: true, ..Default::default() })
}

/// Everything a run produced except the fuel figures, which only wasm has.
fn physics(e: &Evaluation) -> Vec<String> {
    e.runs
        .iter()
        .map(|r| {
            let t = r.trace.as_ref().unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).fold(0u64, |h, b| h.rotate_left(5) ^ b);
            format!(
                "{} {:?} {:?} {:?} z{:x} u{:x} q{:x}",
                r.model,
                r.end,
                r.stability,
                r.criteria.map(|c| c.values().map(f64::to_bits)),
                bits(&t.tool_position_mm),
                bits(&t.motor_torque_nm),
                bits(&t.motor_angle_rad)
            )
        })
        .collect()
}

fn assert_bit_identical_to_native(file: &str) {
    let j = judge();
    let native = j.evaluate(Entry::single(&ExamplePid::new));
    let engine = WasmEngine::new().unwrap();
    let module = WasmModule::from_file(&engine, sample_module(file)).unwrap();
    let wasm = j.evaluate(Entry::single(&module));
    assert_eq!(physics(&native), physics(&wasm));
    assert_eq!(native.k_total().map(f64::to_bits), wasm.k_total().map(f64::to_bits));
    assert_eq!(native.requirements, wasm.requirements);
    assert!(wasm.valid());
    let fuel = wasm.fuel_r1.expect("wasm reports fuel");
    assert!(fuel.mean_fuel() > 0.0 && fuel.max_fuel as f64 >= fuel.mean_fuel());
    // With the noise on, every run has a noise-free companion (see armbench_core::stability).
    assert_eq!(fuel.steps, 2 * 23 * 110_001, "every step of every run and companion is metered");
    // Probing gives the same responses, so the same identified model and margins.
    assert_eq!(native.analysis, wasm.analysis);
    assert_eq!(native.fuel_r1, None);
}

#[test]
fn the_rust_sdk_pid_as_wasm_is_bit_identical_to_the_native_pid() {
    assert_bit_identical_to_native("sample_pid.wasm");
}

#[test]
fn the_hand_written_wat_pid_is_bit_identical_to_the_native_pid() {
    assert_bit_identical_to_native("pid.wat");
}

#[test]
fn r1_and_r2_as_two_modules_are_judged_separately() {
    let engine = WasmEngine::new().unwrap();
    let a = WasmModule::from_file(&engine, sample_module("sample_pid.wasm")).unwrap();
    let b = WasmModule::from_file(&engine, sample_module("pid.wat")).unwrap();
    let j = judge();
    let pair = j.evaluate(Entry::pair(&a, &b));
    let single = j.evaluate(Entry::single(&ExamplePid::new));
    assert_eq!(pair.runs.len(), 26);
    // The same PID either way: the scores agree with the single-controller evaluation.
    assert_eq!(pair.k_total(), single.k_total());
    assert!(pair.r2_nominal.is_some() && pair.valid());
}
