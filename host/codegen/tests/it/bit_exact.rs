//! The generated module computes what `Reference` computes, bit for bit, run in the judge's own
//! sandbox: controllers of several orders and inputs, with and without the clamp, over a few
//! thousand samples of varied y (zeros of both signs, subnormals, large values, noise-like
//! values, steps).

use armbench_codegen::{LinearController, parse};
use armbench_core::controller::FallibleController;
use armbench_sandbox::{WasmEngine, WasmModule};

/// A fixed xorshift generator: the test is the same every time.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// Uniform in [-1, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// y values: special ones first, then a mix of small noise, steps and large excursions.
fn inputs(count: usize) -> Vec<f64> {
    let mut y = vec![0.0, -0.0, 1e-310, -1e-310, f64::MIN_POSITIVE, 1.0, -1.0, 3.5, 1e-3, -2e-4];
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    while y.len() < count {
        let k = y.len();
        let value = match k % 4 {
            0 => 1e-4 * rng.uniform(),
            1 => 0.02 * rng.uniform(),
            2 => if (k / 400) % 2 == 0 { 5e-3 } else { -5e-3 },
            _ => rng.uniform() * 10f64.powi((rng.next() % 7) as i32 - 5),
        };
        y.push(value);
    }
    y
}

/// A stable-ish random state space of order `n` as a document (coefficients with full
/// mantissas, so any change of the order of operations shows in the bits).
fn random_state_space(n: usize, input: &str, limits: Option<(f64, f64)>, seed: u64) -> String {
    random_state_space_with(n, input, limits, false, seed)
}

/// [`random_state_space`], with a random anti-windup gain when `anti_windup` is set.
fn random_state_space_with(n: usize, input: &str, limits: Option<(f64, f64)>, anti_windup: bool, seed: u64) -> String {
    let mut rng = Rng(seed);
    let scale = 0.9 / (n.max(1) as f64).sqrt();
    let a: Vec<Vec<f64>> = (0..n).map(|_| (0..n).map(|_| scale * rng.uniform()).collect()).collect();
    let b: Vec<f64> = (0..n).map(|_| 100.0 * rng.uniform()).collect();
    let c: Vec<f64> = (0..n).map(|_| 3.0 * rng.uniform()).collect();
    let d = 40.0 * rng.uniform();
    let mut doc = serde_json::json!({
        "schema": "armbench-controller/v1",
        "sample_time_s": 0.0005,
        "input": input,
        "state_space": { "a": a, "b": b, "c": c, "d": d },
    });
    if let Some((lo, hi)) = limits {
        doc["output_limits_nm"] = serde_json::json!([lo, hi]);
    }
    if anti_windup {
        let gain: Vec<f64> = (0..n).map(|_| 0.05 * rng.uniform()).collect();
        doc["anti_windup_gain"] = serde_json::json!(gain);
    }
    doc.to_string()
}

/// Runs `controller`'s module and its reference side by side and compares every torque's bits.
fn assert_bit_exact(name: &str, controller: &LinearController, samples: usize) -> u64 {
    let engine = WasmEngine::new().unwrap();
    let module = WasmModule::from_bytes(&engine, &controller.to_wasm())
        .unwrap_or_else(|e| panic!("{name}: the sandbox refused the module: {e}"));
    let mut wasm = module.instantiate_controller().unwrap();
    let mut reference = controller.reference();
    let mut nonzero = 0;
    for (k, y) in inputs(samples).into_iter().enumerate() {
        let got = wasm.try_step(y).unwrap_or_else(|e| panic!("{name}: sample {k}: {e}"));
        let want = reference.step(y);
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "{name}: sample {k} (y = {y:e}): module {got:e}, reference {want:e}"
        );
        nonzero += u64::from(got != 0.0);
    }
    assert!(nonzero > samples as u64 / 2, "{name}: the test says little if the torque is mostly 0");
    wasm.step_cost().unwrap().max_fuel
}

#[test]
fn state_spaces_of_several_orders_and_inputs() {
    for (i, (n, input, limits)) in [
        (1, "y", None),
        (3, "error", None),
        (5, "y", Some((-2.5, 7.25))),
        (12, "error", Some((-20.0, 20.0))),
    ]
    .into_iter()
    .enumerate()
    {
        let doc = random_state_space(n, input, limits, 0x1234_5678 + i as u64);
        let controller = parse(&doc).unwrap();
        assert_bit_exact(&format!("order {n}, input {input}, limits {limits:?}"), &controller, 4000);
    }
}

#[test]
fn state_spaces_with_an_anti_windup_that_is_often_active() {
    // Tight limits: the clamp acts on a good share of the samples, so the L·(u − u_raw) term
    // is exercised with both signs and is zero on the others.
    for (i, (n, input, limits)) in
        [(1, "error", (-0.05, 0.05)), (4, "y", (-0.5, 0.25)), (12, "error", (-2.0, 3.0))].into_iter().enumerate()
    {
        let doc = random_state_space_with(n, input, Some(limits), true, 0x5eed_0000 + i as u64);
        let controller = parse(&doc).unwrap();
        assert!(controller.anti_windup_gain.is_some());
        assert_bit_exact(&format!("order {n}, input {input}, limits {limits:?}, anti-windup"), &controller, 4000);
    }
}

#[test]
fn a_static_gain_has_no_state() {
    let doc = random_state_space(0, "error", None, 7);
    let controller = parse(&doc).unwrap();
    assert_eq!(controller.order(), 0);
    assert_bit_exact("order 0", &controller, 2000);
}

#[test]
fn the_largest_order_fits_the_step_fuel_with_room() {
    let doc = random_state_space(armbench_codegen::MAX_ORDER, "y", Some((-20.0, 20.0)), 99);
    let controller = parse(&doc).unwrap();
    let fuel = assert_bit_exact("order 64", &controller, 1000);
    let limit = armbench_controller_abi::limits::STEP_FUEL;
    assert!(fuel < limit / 4, "order 64 costs {fuel} fuel a step (limit {limit})");
}

#[test]
fn transfer_functions() {
    for (num, den, input) in [
        (vec![0.5, -0.3, 0.02], vec![2.0, -1.1, 0.37, 0.0], "y"),
        (vec![1212.015, -2418.0075, 1206.0], vec![1.0, -1.5, 0.5], "error"),
        (vec![0.0, 0.0, 0.7], vec![1.0, -0.25], "error"),
    ] {
        let doc = serde_json::json!({
            "schema": "armbench-controller/v1", "sample_time_s": 0.0005, "input": input,
            "transfer_function": { "num": num, "den": den },
        });
        let controller = parse(&doc.to_string()).unwrap();
        assert_bit_exact(&format!("tf {num:?} / {den:?}"), &controller, 3000);
    }
}

/// The reference itself is the documented arithmetic, spelt out for an order-2 system.
#[test]
fn the_reference_follows_the_documented_order() {
    let doc = r#"{"schema": "armbench-controller/v1", "sample_time_s": 0.0005, "input": "error",
        "state_space": {"a": [[0.1, 0.7], [0.3, 0.9]], "b": [0.11, 0.13], "c": [1.7, 1.9], "d": 2.3}}"#;
    let controller = parse(doc).unwrap();
    let mut reference = controller.reference();
    let mut x = [0.0f64; 2];
    for y in [0.3, -0.7, 1.1, 0.0, 2.9] {
        let v = 0.0 - y;
        let u = (1.7 * x[0] + 1.9 * x[1]) + 2.3 * v;
        x = [(0.1 * x[0] + 0.7 * x[1]) + 0.11 * v, (0.3 * x[0] + 0.9 * x[1]) + 0.13 * v];
        assert_eq!(reference.step(y).to_bits(), u.to_bits());
        assert_eq!(reference.state(), x);
    }
}

/// The transfer function's realisation is the documented observable canonical form.
#[test]
fn the_transfer_function_realisation_is_the_documented_one() {
    let doc = r#"{"schema": "armbench-controller/v1", "sample_time_s": 0.0005, "input": "y",
        "transfer_function": {"num": [2.0, 6.0, 0.0], "den": [2.0, -1.0, 0.5, 0.0]}}"#;
    let k = parse(doc).unwrap();
    assert_eq!(k.order(), 2);
    assert_eq!(k.a, [0.5, 1.0, -0.25, 0.0]);
    assert_eq!(k.b, [3.0 - (-0.5) * 1.0, 0.0 - 0.25 * 1.0]);
    assert_eq!(k.c, [1.0, 0.0]);
    assert_eq!(k.d, 1.0);
}

/// With an anti-windup the reference is the documented arithmetic too: the clamped output is
/// what the state is told, the difference rounded once.
#[test]
fn the_reference_with_an_anti_windup_follows_the_documented_order() {
    let doc = r#"{"schema": "armbench-controller/v1", "sample_time_s": 0.0005, "input": "error",
        "state_space": {"a": [[0.1, 0.7], [0.3, 0.9]], "b": [0.11, 0.13], "c": [1.7, 1.9], "d": 2.3},
        "output_limits_nm": [-1.5, 1.25], "anti_windup_gain": [0.37, -0.41]}"#;
    let controller = parse(doc).unwrap();
    let mut reference = controller.reference();
    let mut x = [0.0f64; 2];
    let mut clamped = 0;
    for y in [0.3, -0.7, 1.1, 0.0, 2.9, -0.2, -1.3, 0.05] {
        let v = 0.0 - y;
        let u_raw = (1.7 * x[0] + 1.9 * x[1]) + 2.3 * v;
        let u = u_raw.clamp(-1.5, 1.25);
        clamped += usize::from(u != u_raw);
        let delta = u - u_raw;
        x = [
            ((0.1 * x[0] + 0.7 * x[1]) + 0.11 * v) + 0.37 * delta,
            ((0.3 * x[0] + 0.9 * x[1]) + 0.13 * v) + -0.41 * delta,
        ];
        assert_eq!(reference.step(y).to_bits(), u.to_bits());
        assert_eq!(reference.state(), x);
    }
    assert!(clamped >= 3, "the clamp acted on {clamped} samples only");
}

/// The examples' modules, byte for byte: a module's bytes are its fuel per step and its
/// torques, so an encoder that reordered an instruction, added a section or wrote a longer
/// LEB128 would change figures that the tests above (module against reference) cannot see.
/// A deliberate change of the arithmetic changes these and is a new scoring revision.
#[test]
fn the_examples_modules_are_the_pinned_bytes() {
    use sha2::{Digest, Sha256};
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/examples");
    let anti_windup = r#"{"schema": "armbench-controller/v1", "sample_time_s": 0.0005, "input": "error",
        "state_space": {"a": [[0.1, 0.7], [0.3, 0.9]], "b": [0.11, 0.13], "c": [1.7, 1.9], "d": 2.3},
        "output_limits_nm": [-1.5, 1.25], "anti_windup_gain": [0.37, -0.41]}"#;
    let static_gain = r#"{"schema": "armbench-controller/v1", "sample_time_s": 0.0005, "input": "y",
        "state_space": {"a": [], "b": [], "c": [], "d": -12.0}}"#;
    let read = |name: &str| std::fs::read_to_string(format!("{dir}/{name}")).unwrap();
    for (name, doc, sha256) in [
        (
            "example-pid-state-space.json",
            read("example-pid-state-space.json"),
            "0640c18f0945230486bbf6d0881eadf7c4f842d0c600a5177865435bfdde0dd7",
        ),
        (
            "example-pid-transfer-function.json",
            read("example-pid-transfer-function.json"),
            "7111c7d6283d60561885f274fae610684c888b76fef9da906a8aa388a95922df",
        ),
        ("an anti-windup", anti_windup.to_string(), "ec06b48b3d351b371ba90ce1890b1faf91b330773662099516218536c2fff2e5"),
        ("a static gain", static_gain.to_string(), "b31fba7088fba600ebe234d81095178a65010b097ed25c52d1da6ab54b480842"),
    ] {
        let module = parse(&doc).unwrap().to_wasm();
        let got: String = Sha256::digest(&module).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(got, sha256, "{name}: the module's bytes changed ({} bytes)", module.len());
    }
}
