//! `armbench build-controller`: the organisers' PID rebuilt from its state space and from its
//! transfer function as JSON, judged as WebAssembly through the sandbox, scores what the native
//! `ExamplePid` scores (to the precision its coefficients carry) and what the Rust reference of
//! the module's arithmetic scores natively (bit for bit); and the command end to end with its
//! exit codes.

use std::path::Path;
use std::process::Command;

use armbench::evaluation::{Entry, Judge, JudgeOptions};
use armbench::exit_code;
use armbench::sandbox::{WasmEngine, WasmModule};
use armbench_core::identification::DiscreteStateSpace;
use armbench_sdk::ExamplePid;

const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/codegen/examples");

/// `DiscreteStateSpace::example_pid()` (from y, exactly) as an armbench-controller/v1 document;
/// serde_json writes each f64 so that it reads back to the same bits.
fn example_pid_state_space_json() -> String {
    let ss = DiscreteStateSpace::example_pid();
    let n = ss.order();
    let a: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| ss.a[(i, j)]).collect()).collect();
    serde_json::json!({
        "schema": "armbench-controller/v1",
        "sample_time_s": 0.0005,
        "input": "y",
        "state_space": {
            "a": a,
            "b": ss.b.iter().collect::<Vec<_>>(),
            "c": ss.c.iter().collect::<Vec<_>>(),
            "d": ss.d,
        },
    })
    .to_string()
}

/// K_total of a module built from `json`, judged as WebAssembly with the noise on, and of the
/// module's Rust reference judged natively.
fn judged_k_total(json: &str) -> (f64, f64) {
    let controller = armbench_codegen::parse(json).unwrap();
    let engine = WasmEngine::new().unwrap();
    let module = WasmModule::from_bytes(&engine, &controller.to_wasm()).unwrap();
    let judge = Judge::new(JudgeOptions::default());
    let evaluation = judge.evaluate(Entry::single(&module));
    assert!(evaluation.valid(), "{:?}", evaluation.failed_requirements().collect::<Vec<_>>());
    let reference = judge.evaluate(Entry::single(&|| controller.reference()));
    (evaluation.k_total().unwrap(), reference.k_total().unwrap())
}

fn native_k_total() -> f64 {
    let evaluation = Judge::new(JudgeOptions::default()).evaluate(Entry::single(&ExamplePid::new));
    evaluation.k_total().unwrap()
}

/// The state space is `DiscreteStateSpace::example_pid()` to the bit, so only the order of the
/// arithmetic differs from `ExamplePid`: 1e-12 relative. The transfer function's coefficients
/// cannot carry the PID that closely: its integral gain is `(num₀ + num₁ + num₂)/(1 − FF)`, a
/// sum of 0.0075 from terms near 2400, so even the nearest f64 coefficients are 8.5e-12 off in
/// K_I (1.5e-12 in K_total); that form is held to 1e-11. Either way the module scores exactly
/// what its Rust reference scores natively: every difference from `ExamplePid` is the
/// document's numbers and the documented arithmetic, none is the WebAssembly.
#[test]
fn the_example_pid_from_its_state_space_and_its_transfer_function_scores_as_the_native_one() {
    let native = native_k_total();
    let tf = std::fs::read_to_string(format!("{EXAMPLES}/example-pid-transfer-function.json")).unwrap();
    for (form, json, tolerance) in
        [("state space", example_pid_state_space_json(), 1e-12), ("transfer function", tf, 1e-11)]
    {
        let (k, reference) = judged_k_total(&json);
        let relative = (k - native).abs() / native;
        eprintln!("{form}: K_total {k:.15} vs native ExamplePid {native:.15}, relative difference {relative:.3e}");
        assert!(relative < tolerance, "{form}: K_total {k} vs native {native} ({relative:e} relative)");
        assert_eq!(k.to_bits(), reference.to_bits(), "{form}: module {k} vs its reference judged natively {reference}");
    }
}

/// The documented state-space example is the example PID from the error: the same A and C as
/// `DiscreteStateSpace::example_pid()` (from y), B and D of the opposite sign.
#[test]
fn the_documented_state_space_example_is_the_example_pid() {
    let text = std::fs::read_to_string(format!("{EXAMPLES}/example-pid-state-space.json")).unwrap();
    let k = armbench_codegen::parse(&text).unwrap();
    let ss = DiscreteStateSpace::example_pid();
    assert_eq!(k.input, armbench_codegen::Input::Error);
    assert_eq!(k.order(), ss.order());
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(k.a(i, j), ss.a[(i, j)], "a[{i}][{j}]");
        }
        assert_eq!(k.b[i], -ss.b[i], "b[{i}]");
        assert_eq!(k.c[i], ss.c[i], "c[{i}]");
    }
    assert_eq!(k.d, -ss.d);
    // And its module gives the native PID's torques, to rounding, on a noisy ramp.
    let mut reference = k.reference();
    let mut native = ExamplePid::new();
    for i in 0..5000 {
        let y = 1e-5 * i as f64 + 1e-4 * ((i * 7919 % 13) as f64 - 6.0);
        let (u, v) = (reference.step(y), armbench_sdk::Controller::step(&mut native, y));
        assert!((u - v).abs() <= 1e-9 * v.abs().max(1.0), "sample {i}: {u} vs {v}");
    }
}

fn armbench(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_armbench")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn the_command_writes_a_module_that_inspect_accepts_and_judge_judges() {
    let dir = tempfile::tempdir().unwrap();
    let wasm = dir.path().join("pid.wasm");
    let input = format!("{EXAMPLES}/example-pid-state-space.json");
    let (code, out, err) = armbench(&["build-controller", &input, "-o", path(&wasm)]);
    assert_eq!(code, exit_code::VALID, "{err}");
    assert!(out.contains("state space, 3 states, input error, no output clamp"), "{out}");
    let bytes = std::fs::read(&wasm).unwrap();
    assert_eq!(bytes, armbench_codegen::build(&std::fs::read_to_string(&input).unwrap()).unwrap());

    let (code, out, _) = armbench(&["inspect", path(&wasm)]);
    assert_eq!(code, exit_code::VALID, "{out}");

    // Noise off: the deterministic figures, which the built-in PID's test pins at 80.0034.
    let (code, out, err) = armbench(&["judge", path(&wasm), "--json", "--no-noise"]);
    assert_eq!(code, exit_code::VALID, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["k_nom"].as_f64().unwrap() - 80.0034).abs() < 0.01, "{}", v["k_nom"]);
}

#[test]
fn a_refused_document_exits_not_judged_with_one_line_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(
        &bad,
        r#"{"schema": "armbench-controller/v1", "sample_time_s": 0.001, "input": "y",
            "transfer_function": {"num": [1.0], "den": [1.0]}}"#,
    )
    .unwrap();
    let wasm = dir.path().join("bad.wasm");
    let (code, _, err) = armbench(&["build-controller", path(&bad), "-o", path(&wasm)]);
    assert_eq!(code, exit_code::NOT_JUDGED);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.starts_with("armbench: ") && err.contains("bad.json: sample_time_s: must be 0.0005"), "{err}");
    assert!(!wasm.exists(), "nothing is written for a refused document");

    let (code, _, err) = armbench(&["build-controller", "/no/such/ctrl.json", "-o", path(&wasm)]);
    assert_eq!(code, exit_code::NOT_JUDGED);
    assert!(err.contains("/no/such/ctrl.json") && err.trim().lines().count() == 1, "{err}");

    let input = format!("{EXAMPLES}/example-pid-transfer-function.json");
    let nowhere = dir.path().join("no-such-dir").join("x.wasm");
    let (code, _, err) = armbench(&["build-controller", &input, "-o", path(&nowhere)]);
    assert_eq!(code, exit_code::NOT_JUDGED);
    assert!(err.contains("writing") && err.trim().lines().count() == 1, "{err}");

    let (code, _, err) = armbench(&["build-controller", &input]);
    assert_eq!(code, exit_code::NOT_JUDGED, "clap's usage error is exit code 2 as well: {err}");
}
