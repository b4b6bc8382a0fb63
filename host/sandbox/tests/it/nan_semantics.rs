//! One engine, one rule: what a module sees of a NaN is what the WebAssembly spec says, plus
//! one thing the spec leaves open and the judge fixes.
//!
//! - The spec defines bit-exactly the operations that only move bits or a sign: `neg`, `abs`,
//!   `copysign`, the reinterpretations, loads, stores, constants, `select`, locals and globals.
//!   The judge leaves them alone, so these tests read like the spec's own examples.
//! - The spec leaves open only the bits of a NaN that *arithmetic* produces (`0/0` is negative
//!   on x86, positive on Arm). The engine (`cranelift_nan_canonicalization`) makes every such
//!   NaN the canonical positive NaN, `0x7ff8000000000000` (`f64`) / `0x7fc00000` (`f32`), in
//!   scalar code and in SIMD lanes alike.
//!
//! Every module is tested as submitted and with one extra, never-called function that returns
//! a `v128`: whether a module contains SIMD changes neither what it computes nor its fuel.

use std::sync::LazyLock;

use armbench_core::controller::{ControllerFault, FallibleController, StepCost};
use armbench_sandbox::{WasmEngine, WasmModule};

/// One engine for the whole test binary, as in the judge.
static ENGINE: LazyLock<WasmEngine> = LazyLock::new(|| WasmEngine::new().expect("engine"));

const CANONICAL_F64: u64 = 0x7ff8_0000_0000_0000;
const CANONICAL_F32: u32 = 0x7fc0_0000;

/// A function no one calls, that makes the module a SIMD module.
const DEAD_SIMD_FUNC: &str = r#"
  (func $unused_simd (result v128)
    (f64x2.add (v128.const f64x2 1 2) (v128.const f64x2 3 4)))"#;

/// The module `body` (the fields after the ABI version export), as submitted or with the dead
/// SIMD function appended.
fn module_text(body: &str, with_simd: bool) -> String {
    format!(
        r#"(module
  (memory 1)
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
{body}{simd})"#,
        simd = if with_simd { DEAD_SIMD_FUNC } else { "" }
    )
}

fn load(body: &str, with_simd: bool) -> WasmModule {
    let wat = module_text(body, with_simd);
    match WasmModule::from_bytes(&ENGINE, wat.as_bytes()) {
        Ok(module) => module,
        Err(e) => panic!("the module should load ({e}):\n{wat}"),
    }
}

/// Both ways: as submitted, then with the dead SIMD function.
const BOTH: [bool; 2] = [false, true];

fn label(with_simd: bool) -> &'static str {
    if with_simd {
        "with an unused SIMD function"
    } else {
        "as submitted"
    }
}

// ---------------------------------------------------------------------------------------------
// (a) The sign of a negated NaN is the spec's: `f64.neg` flips it, `f64.copysign` reads it.

/// Traps if `copysign(1, -nan)` is negative, which by the spec it is.
const COPYSIGN_OF_NEGATED_NAN: &str = r#"
  (func (export "step") (param $y f64) (result f64)
    (if (f64.lt (f64.copysign (f64.const 1) (f64.neg (f64.const nan))) (f64.const 0))
      (then (unreachable)))
    (f64.const 0))"#;

#[test]
fn copysign_sees_the_sign_that_f64_neg_gives_a_nan() {
    for with_simd in BOTH {
        let module = load(COPYSIGN_OF_NEGATED_NAN, with_simd);
        let mut c = module.instantiate_controller().unwrap();
        let fault = c.try_step(0.0).unwrap_err();
        let ControllerFault::Trap(message) = &fault else {
            panic!("{}: expected a trap, got {fault:?}", label(with_simd))
        };
        assert!(
            message.contains("wasm `unreachable` instruction executed"),
            "{}: {message}",
            label(with_simd)
        );
    }
}

// ---------------------------------------------------------------------------------------------
// (b) A NaN's payload survives `f64.store`: a store writes the value's bits.

/// Stores the bits 0x7ff8000000000001 as an `f64`, traps unless `i64.load` reads them back.
const STORED_PAYLOAD: &str = r#"
  (func (export "step") (param $y f64) (result f64)
    (f64.store (i32.const 0) (f64.reinterpret_i64 (i64.const 0x7ff8000000000001)))
    (if (i64.ne (i64.load (i32.const 0)) (i64.const 0x7ff8000000000001))
      (then (unreachable)))
    (f64.const 0))"#;

#[test]
fn a_stored_nan_keeps_its_payload() {
    let mut fuel = Vec::new();
    for with_simd in BOTH {
        let module = load(STORED_PAYLOAD, with_simd);
        let mut c = module.instantiate_controller().unwrap();
        for k in 0..10 {
            let u = c.try_step(k as f64);
            assert_eq!(u, Ok(0.0), "{}: step {k}", label(with_simd));
        }
        fuel.push(c.step_cost().unwrap());
    }
    assert_same_fuel(&fuel, "STORED_PAYLOAD");
}

fn assert_same_fuel(fuel: &[StepCost], what: &str) {
    assert!(
        fuel[0].steps > 0 && fuel[0].total_fuel > 0,
        "{what}: {fuel:?}"
    );
    assert_eq!(
        fuel[0], fuel[1],
        "{what}: the dead SIMD function changes no fuel figure"
    );
}

// ---------------------------------------------------------------------------------------------
// (c) A NaN made by arithmetic at run time is the canonical positive NaN, however it is looked
// at. The NaN comes from the input (`y - y` is 0 for the finite y given), so no compiler can
// fold it into a constant.

/// A module whose `$observe` computes an `i64` from `$y` (the bits of something), and whose
/// `step` returns its high word for a negative input and its low word otherwise, as an exact
/// (non-NaN) `f64`.
fn observer(observe: &str) -> String {
    format!(
        r#"
  (global $g (mut f64) (f64.const 0))
  (func $observe (param $y f64) (result i64)
    (local $zero f64) (local $zero32 f32)
    (local.set $zero (f64.sub (local.get $y) (local.get $y)))
    (local.set $zero32 (f32.demote_f64 (local.get $zero)))
    {observe})
  (func (export "step") (param $y f64) (result f64)
    (local $bits i64)
    (local.set $bits (call $observe (local.get $y)))
    (if (result f64) (f64.lt (local.get $y) (f64.const 0))
      (then (f64.convert_i64_u (i64.shr_u (local.get $bits) (i64.const 32))))
      (else (f64.convert_i64_u (i64.and (local.get $bits) (i64.const 0xffffffff))))))"#
    )
}

/// The 64 bits `$observe` computes, from two calls of `step`, and the fuel of those calls.
fn observe(observe: &str, with_simd: bool) -> (u64, StepCost) {
    let module = load(&observer(observe), with_simd);
    let mut c = module.instantiate_controller().unwrap();
    let mut word = |y: f64| {
        let u = c
            .try_step(y)
            .unwrap_or_else(|f| panic!("{}: {f}\n{observe}", label(with_simd)));
        assert!(u.fract() == 0.0 && (0.0..4294967296.0).contains(&u), "{u}");
        u as u64
    };
    let high = word(-1.5);
    let low = word(2.5);
    (high << 32 | low, c.step_cost().unwrap())
}

/// Each observation with the bits the rule says it sees, checked both ways with the same fuel.
fn check(cases: &[(&str, &str, u64)]) {
    for &(what, code, expected) in cases {
        let mut fuel = Vec::new();
        for with_simd in BOTH {
            let (bits, cost) = observe(code, with_simd);
            assert_eq!(
                bits,
                expected,
                "{what}, {}: got {bits:#018x}, expected {expected:#018x}",
                label(with_simd)
            );
            fuel.push(cost);
        }
        assert_same_fuel(&fuel, what);
    }
}

/// `0/0` computed from the input: on x86 the hardware gives the negative NaN 0xfff8...
const NAN_F64: &str = "(f64.div (local.get $zero) (local.get $zero))";
const NAN_F32: &str = "(f32.div (local.get $zero32) (local.get $zero32))";

#[test]
fn a_computed_nan_is_canonical_through_every_bit_observation() {
    let f64_bits = CANONICAL_F64;
    let f32_bits = CANONICAL_F32 as u64;
    check(&[
        (
            "i64.reinterpret_f64 of 0/0",
            &format!("(i64.reinterpret_f64 {NAN_F64})"),
            f64_bits,
        ),
        (
            "f64.store of 0/0, then i64.load",
            &format!("(f64.store (i32.const 8) {NAN_F64}) (i64.load (i32.const 8))"),
            f64_bits,
        ),
        (
            "f64.copysign(1, 0/0) is +1",
            &format!("(i64.reinterpret_f64 (f64.copysign (f64.const 1) {NAN_F64}))"),
            1.0f64.to_bits(),
        ),
        (
            "i32.reinterpret_f32 of 0/0",
            &format!("(i64.extend_i32_u (i32.reinterpret_f32 {NAN_F32}))"),
            f32_bits,
        ),
        (
            "f32.store of 0/0, then i32.load",
            &format!(
                "(f32.store (i32.const 8) {NAN_F32}) (i64.extend_i32_u (i32.load (i32.const 8)))"
            ),
            f32_bits,
        ),
        (
            "f32.copysign(1, 0/0) is +1",
            &format!("(i64.extend_i32_u (i32.reinterpret_f32 (f32.copysign (f32.const 1) {NAN_F32})))"),
            1.0f32.to_bits() as u64,
        ),
        (
            "f64x2.div lane 0",
            "(i64x2.extract_lane 0 (f64x2.div (f64x2.splat (local.get $zero)) (f64x2.splat (local.get $zero))))",
            f64_bits,
        ),
        (
            "f64x2.div lane 1, through v128.store and i64.load",
            "(v128.store (i32.const 16) (f64x2.div (f64x2.splat (local.get $zero)) (f64x2.splat (local.get $zero))))
             (i64.load (i32.const 24))",
            f64_bits,
        ),
        (
            "f32x4.div lane 3",
            "(i64.extend_i32_u (i32x4.extract_lane 3 (f32x4.div (f32x4.splat (local.get $zero32)) (f32x4.splat (local.get $zero32)))))",
            f32_bits,
        ),
    ]);
}

#[test]
fn every_arithmetic_way_to_make_a_nan_gives_the_canonical_one() {
    // The input is finite, so each of these is a NaN made by the instruction itself.
    let inf = "(f64.div (f64.const 1) (local.get $zero))";
    let inf32 = "(f32.div (f32.const 1) (local.get $zero32))";
    let bits64 = |e: String| format!("(i64.reinterpret_f64 {e})");
    let bits32 = |e: String| format!("(i64.extend_i32_u (i32.reinterpret_f32 {e}))");
    let f64_bits = CANONICAL_F64;
    let f32_bits = CANONICAL_F32 as u64;
    check(&[
        (
            "inf - inf",
            &bits64(format!("(f64.sub {inf} {inf})")),
            f64_bits,
        ),
        (
            "-inf + inf",
            &bits64(format!("(f64.add (f64.neg {inf}) {inf})")),
            f64_bits,
        ),
        (
            "0 * inf",
            &bits64(format!("(f64.mul (local.get $zero) {inf})")),
            f64_bits,
        ),
        (
            "sqrt(-1)",
            &bits64("(f64.sqrt (f64.sub (local.get $zero) (f64.const 1)))".into()),
            f64_bits,
        ),
        // An operand NaN with the sign set and a payload does not come through arithmetic.
        (
            "-nan:0x4 + 0",
            &bits64("(f64.add (f64.const -nan:0x4) (local.get $zero))".into()),
            f64_bits,
        ),
        (
            "min(-nan, 1)",
            &bits64(format!("(f64.min (f64.neg {NAN_F64}) (f64.const 1))")),
            f64_bits,
        ),
        (
            "max(-nan, 1)",
            &bits64(format!("(f64.max (f64.neg {NAN_F64}) (f64.const 1))")),
            f64_bits,
        ),
        (
            "floor(-nan)",
            &bits64(format!("(f64.floor (f64.neg {NAN_F64}))")),
            f64_bits,
        ),
        (
            "nearest(-nan)",
            &bits64(format!("(f64.nearest (f64.neg {NAN_F64}))")),
            f64_bits,
        ),
        (
            "promote(-nan f32)",
            &bits64(format!("(f64.promote_f32 (f32.neg {NAN_F32}))")),
            f64_bits,
        ),
        (
            "demote(-nan)",
            &bits32(format!("(f32.demote_f64 (f64.neg {NAN_F64}))")),
            f32_bits,
        ),
        (
            "f32 inf - inf",
            &bits32(format!("(f32.sub {inf32} {inf32})")),
            f32_bits,
        ),
        (
            "f32 sqrt(-1)",
            &bits32("(f32.sqrt (f32.sub (local.get $zero32) (f32.const 1)))".into()),
            f32_bits,
        ),
        (
            "f64x2.sqrt lane 1 of -1",
            "(i64x2.extract_lane 1 (f64x2.sqrt (f64x2.splat (f64.sub (local.get $zero) (f64.const 1)))))",
            f64_bits,
        ),
        (
            "f64.trunc(-nan)",
            &bits64(format!("(f64.trunc (f64.neg {NAN_F64}))")),
            f64_bits,
        ),
        (
            "f32.ceil(-nan)",
            &bits32(format!("(f32.ceil (f32.neg {NAN_F32}))")),
            f32_bits,
        ),
        (
            "f64x2.ceil lane 0 of -nan",
            &format!("(i64x2.extract_lane 0 (f64x2.ceil (f64x2.splat (f64.neg {NAN_F64}))))"),
            f64_bits,
        ),
        (
            "f64x2.relaxed_madd lane 1 of (-nan) * 1 + 0",
            &format!(
                "(i64x2.extract_lane 1 (f64x2.relaxed_madd (f64x2.splat (f64.neg {NAN_F64})) (f64x2.splat (f64.const 1)) (f64x2.splat (local.get $zero))))"
            ),
            f64_bits,
        ),
        (
            "f32x4.demote_f64x2_zero lane 1 of -nan",
            &format!(
                "(i64.extend_i32_u (i32x4.extract_lane 1 (f32x4.demote_f64x2_zero (f64x2.splat (f64.neg {NAN_F64})))))"
            ),
            f32_bits,
        ),
        (
            "f64x2.promote_low_f32x4 of -nan",
            &format!(
                "(i64x2.extract_lane 0 (f64x2.promote_low_f32x4 (f32x4.splat (f32.neg {NAN_F32}))))"
            ),
            f64_bits,
        ),
    ]);
}

#[test]
fn a_nan_input_comes_out_of_arithmetic_canonical_and_out_of_neg_untouched() {
    // The host passes `y` as it is. Traps unless `y + 0` is the canonical NaN and `neg y` is
    // `y` with the sign cleared.
    let body = r#"
  (func (export "step") (param $y f64) (result f64)
    (if (i64.ne (i64.reinterpret_f64 (f64.add (local.get $y) (f64.const 0)))
                (i64.const 0x7ff8000000000000))
      (then (unreachable)))
    (f64.store (i32.const 8) (f64.neg (local.get $y)))
    (if (i64.ne (i64.load (i32.const 8)) (i64.const 0x7ff0000000000001))
      (then (unreachable)))
    (f64.const 0))"#;
    for with_simd in BOTH {
        let module = load(body, with_simd);
        let mut c = module.instantiate_controller().unwrap();
        // A negative signalling NaN with payload 1.
        let y = f64::from_bits(0xfff0_0000_0000_0001);
        assert_eq!(c.try_step(y), Ok(0.0), "{}", label(with_simd));
    }
}

// ---------------------------------------------------------------------------------------------
// (d) The sign operations on a canonical NaN give exactly the spec's bits.

#[test]
fn neg_abs_and_copysign_of_a_canonical_nan_are_bit_exact() {
    let bits64 = |e: String| format!("(i64.reinterpret_f64 {e})");
    let bits32 = |e: String| format!("(i64.extend_i32_u (i32.reinterpret_f32 {e}))");
    check(&[
        (
            "f64.neg(nan)",
            &bits64(format!("(f64.neg {NAN_F64})")),
            0xfff8_0000_0000_0000,
        ),
        (
            "f64.neg(f64.neg(nan))",
            &bits64(format!("(f64.neg (f64.neg {NAN_F64}))")),
            CANONICAL_F64,
        ),
        (
            "f64.abs(f64.neg(nan))",
            &bits64(format!("(f64.abs (f64.neg {NAN_F64}))")),
            CANONICAL_F64,
        ),
        (
            "f64.abs(nan)",
            &bits64(format!("(f64.abs {NAN_F64})")),
            CANONICAL_F64,
        ),
        (
            "f64.copysign(nan, -1)",
            &bits64(format!("(f64.copysign {NAN_F64} (f64.const -1))")),
            0xfff8_0000_0000_0000,
        ),
        (
            "f64.copysign(nan, -0 from the input)",
            &bits64(format!(
                "(f64.copysign {NAN_F64} (f64.neg (local.get $zero)))"
            )),
            0xfff8_0000_0000_0000,
        ),
        (
            "f64.copysign(-1, nan)",
            &bits64(format!("(f64.copysign (f64.const -1) {NAN_F64})")),
            1.0f64.to_bits(),
        ),
        (
            "f64.copysign(1, f64.neg(nan))",
            &bits64(format!("(f64.copysign (f64.const 1) (f64.neg {NAN_F64}))")),
            (-1.0f64).to_bits(),
        ),
        (
            "f32.neg(nan)",
            &bits32(format!("(f32.neg {NAN_F32})")),
            0xffc0_0000,
        ),
        (
            "f32.abs(f32.neg(nan))",
            &bits32(format!("(f32.abs (f32.neg {NAN_F32}))")),
            CANONICAL_F32 as u64,
        ),
        (
            "f32.copysign(nan, -1)",
            &bits32(format!("(f32.copysign {NAN_F32} (f32.const -1))")),
            0xffc0_0000,
        ),
        (
            "f64x2.neg lane 0 of nan",
            &format!("(i64x2.extract_lane 0 (f64x2.neg (f64x2.splat {NAN_F64})))"),
            0xfff8_0000_0000_0000,
        ),
        (
            "f64x2.abs lane 1 of -nan",
            &format!("(i64x2.extract_lane 1 (f64x2.abs (f64x2.splat (f64.neg {NAN_F64}))))"),
            CANONICAL_F64,
        ),
    ]);
}

#[test]
fn moves_and_selections_keep_every_bit_of_a_nan() {
    let bits64 = |e: String| format!("(i64.reinterpret_f64 {e})");
    check(&[
        (
            "f64x2.pmin(-nan, 1) selects the operand -nan",
            &format!(
                "(i64x2.extract_lane 0 (f64x2.pmin (f64x2.splat (f64.neg {NAN_F64})) (f64x2.splat (f64.const 1))))"
            ),
            0xfff8_0000_0000_0000,
        ),
        (
            "f64.const -nan:0x4, stored and loaded",
            "(f64.store (i32.const 8) (f64.const -nan:0x4)) (i64.load (i32.const 8))",
            0xfff0_0000_0000_0004,
        ),
        (
            "f64.neg(f64.const nan:0x4) through a global",
            "(global.set $g (f64.neg (f64.const nan:0x4))) (i64.reinterpret_f64 (global.get $g))",
            0xfff0_0000_0000_0004,
        ),
        (
            "select keeps f64.neg(nan)",
            &bits64(format!(
                "(select (f64.neg {NAN_F64}) (f64.const 0) (i32.const 1))"
            )),
            0xfff8_0000_0000_0000,
        ),
        (
            "f64.neg(nan), stored and loaded",
            &format!("(f64.store (i32.const 8) (f64.neg {NAN_F64})) (i64.load (i32.const 8))"),
            0xfff8_0000_0000_0000,
        ),
    ]);
}

// ---------------------------------------------------------------------------------------------
// What leaves the sandbox.

#[test]
fn a_returned_nan_leaves_the_sandbox_as_f64_nan() {
    // Negated, so without the host's mapping it would come out as 0xfff8...
    let body = format!(
        r#"
  (func (export "step") (param $y f64) (result f64)
    (local $zero f64)
    (local.set $zero (f64.sub (local.get $y) (local.get $y)))
    (f64.neg {NAN_F64}))"#
    );
    for with_simd in BOTH {
        let module = load(&body, with_simd);
        let mut c = module.instantiate_controller().unwrap();
        let u = c.try_step(1.0).unwrap();
        assert_eq!(
            u.to_bits(),
            f64::NAN.to_bits(),
            "{}: {:#x}",
            label(with_simd),
            u.to_bits()
        );
    }
}
