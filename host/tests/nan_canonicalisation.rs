//! NaN canonicalisation, both ways the sandbox does it (`host/src/sandbox/nan_canonicalisation.rs`):
//! a scalar module is rewritten to canonicalise where a NaN's bits can be observed; a module
//! using SIMD (or one loaded with `from_bytes_canonicalising_everywhere`) is canonicalised by
//! the engine after every float instruction. Either way a NaN the module observes as bits is
//! canonical, and the rewrite changes neither results nor fuel.

use armbench::controller::{ControllerFault, FallibleController};
use armbench::sandbox::{NanCanonicalisation, WasmEngine, WasmModule};
use proptest::prelude::*;
use std::sync::LazyLock;

static ENGINE: LazyLock<WasmEngine> = LazyLock::new(|| WasmEngine::new().unwrap());

/// Both ways of loading `wat`, checked to be what they claim.
fn both_ways(wat: &str) -> [WasmModule; 2] {
    let rewritten = WasmModule::from_bytes(&ENGINE, wat.as_bytes()).unwrap();
    let everywhere =
        WasmModule::from_bytes_canonicalising_everywhere(&ENGINE, wat.as_bytes()).unwrap();
    assert_eq!(
        everywhere.nan_canonicalisation(),
        NanCanonicalisation::AfterEveryInstruction
    );
    [rewritten, everywhere]
}

/// Each step shows one way of observing the bits of a NaN computed at run time (0/0 from the
/// input, so no compiler can fold it): x86 makes that NaN negative, so without
/// canonicalisation the reinterpretations read 0xfff8... and the copysigns give -1.
const OBSERVER: &str = r#"(module
  (memory 1)
  (global $case (mut i32) (i32.const 0))
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  ;; The upper 32 bits of an f64's bits, as a number.
  (func $high (param i64) (result f64)
    (f64.convert_i64_u (i64.shr_u (local.get 0) (i64.const 32))))
  (func (export "step") (param $y f64) (result f64)
    (local $zero f64) (local $nan f64) (local $nan32 f32) (local $c i32)
    (local.set $zero (f64.sub (local.get $y) (local.get $y)))
    (local.set $nan (f64.div (local.get $zero) (local.get $zero)))
    (local.set $nan32 (f32.div (f32.demote_f64 (local.get $zero)) (f32.demote_f64 (local.get $zero))))
    (local.set $c (global.get $case))
    (global.set $case (i32.add (local.get $c) (i32.const 1)))
    (block $b5 (block $b4 (block $b3 (block $b2 (block $b1 (block $b0
      (br_table $b0 $b1 $b2 $b3 $b4 $b5 (local.get $c)))
      ;; 0: i64.reinterpret_f64
      (return (call $high (i64.reinterpret_f64 (local.get $nan)))))
      ;; 1: the sign of a NaN, through copysign
      (return (f64.copysign (f64.const 1) (local.get $nan))))
      ;; 2: f64.store, then an integer load
      (f64.store (i32.const 16) (local.get $nan))
      (return (call $high (i64.load (i32.const 16)))))
      ;; 3: i32.reinterpret_f32
      (return (f64.convert_i32_u (i32.reinterpret_f32 (local.get $nan32)))))
      ;; 4: f32.store, then an integer load
      (f32.store (i32.const 32) (local.get $nan32))
      (return (f64.convert_i32_u (i32.load (i32.const 32)))))
    ;; 5: the sign of an f32 NaN
    (f64.promote_f32 (f32.copysign (f32.const 1) (local.get $nan32)))))"#;

const EXPECTED: [(&str, f64); 6] = [
    ("i64.reinterpret_f64", 0x7ff8_0000_u32 as f64),
    ("f64.copysign", 1.0),
    ("f64.store", 0x7ff8_0000_u32 as f64),
    ("i32.reinterpret_f32", 0x7fc0_0000_u32 as f64),
    ("f32.store", 0x7fc0_0000_u32 as f64),
    ("f32.copysign", 1.0),
];

#[test]
fn every_way_of_observing_a_nan_sees_the_canonical_one() {
    let [rewritten, everywhere] = both_ways(OBSERVER);
    assert_eq!(
        rewritten.nan_canonicalisation(),
        NanCanonicalisation::AtObservationPoints
    );
    for module in [rewritten, everywhere] {
        let mut c = module.instantiate_controller().unwrap();
        for (observation, expected) in EXPECTED {
            let seen = c.try_step(0.25).unwrap();
            assert_eq!(
                seen,
                expected,
                "{observation} ({:?}): saw {seen:#x?}",
                module.nan_canonicalisation()
            );
        }
    }
}

#[test]
fn a_module_using_simd_is_canonicalised_by_the_engine() {
    // 0/0 in a vector lane, read back as an integer lane: vector ops can reinterpret lanes in
    // dozens of ways, so the rewrite leaves SIMD modules to the engine.
    let simd = r#"(module
      (func (export "armbench_abi_version") (result i32) (i32.const 1))
      (func (export "step") (param $y f64) (result f64) (local $z v128)
        (local.set $z (f64x2.splat (f64.sub (local.get $y) (local.get $y))))
        (f64.convert_i64_u (i64.shr_u
          (i64x2.extract_lane 0 (f64x2.div (local.get $z) (local.get $z)))
          (i64.const 32)))))"#;
    let module = WasmModule::from_bytes(&ENGINE, simd.as_bytes()).unwrap();
    assert_eq!(
        module.nan_canonicalisation(),
        NanCanonicalisation::AfterEveryInstruction
    );
    let mut c = module.instantiate_controller().unwrap();
    assert_eq!(c.try_step(0.5).unwrap(), 0x7ff8_0000_u32 as f64);
}

/// Float arithmetic that makes NaNs and infinities from ordinary inputs, with state kept in
/// memory, a global and locals, and every observation point on the way to the output.
const FLOAT_WORKOUT: &str = r#"(module
  (memory 1)
  (global $acc (mut f64) (f64.const 0))
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func $mix (param $a f64) (param $b f64) (result f64)
    (f64.add (f64.mul (local.get $a) (f64.const 1.5)) (f64.div (local.get $b) (local.get $a))))
  (func (export "step") (param $y f64) (result f64)
    (local $x f64) (local $s f32) (local $i i32) (local $bits i64)
    (local.set $x (call $mix (local.get $y) (f64.load (i32.const 8))))
    (local.set $x (f64.min (local.get $x) (f64.sqrt (local.get $y))))
    (local.set $s (f32.demote_f64 (f64.mul (local.get $x) (f64.load (i32.const 16)))))
    (f64.store (i32.const 8) (f64.sub (local.get $x) (global.get $acc)))
    (f64.store (i32.const 16) (f64.div (local.get $y) (f64.load (i32.const 8))))
    (f32.store (i32.const 24) (f32.mul (local.get $s) (f32.const 3)))
    (global.set $acc (f64.add (global.get $acc) (f64.copysign (f64.const 0.5) (local.get $x))))
    ;; every observation kept apart, so no two of them can cancel
    (local.set $bits (i64.add (i64.shr_u (i64.reinterpret_f64 (local.get $x)) (i64.const 1))
                              (i64.shr_u (i64.load (i32.const 8)) (i64.const 3))))
    (local.set $i (i32.add (i32.shr_u (i32.reinterpret_f32 (local.get $s)) (i32.const 1))
                           (i32.shr_u (i32.load (i32.const 24)) (i32.const 2))))
    ;; the output is never a NaN itself (the host would canonicalise that), only numbers made
    ;; from observed bits
    ;; a loop whose length depends on the data, so fuel does too
    (block $done (loop $again
      (br_if $done (i32.ge_u (i32.and (local.get $i) (i32.const 15)) (i32.const 7)))
      (local.set $i (i32.add (local.get $i) (i32.const 1)))
      (br $again)))
    (f64.add
      (f64.convert_i64_u (i64.shr_u (local.get $bits) (i64.const 20)))
      (f64.add (f64.convert_i32_u (local.get $i))
               (global.get $acc)))))"#;

fn outputs_and_fuel(module: &WasmModule, inputs: &[f64]) -> (Vec<u64>, Option<(u64, u64, u64)>) {
    let mut c = module.instantiate_controller().unwrap();
    let outputs = inputs
        .iter()
        .map(|&y| c.try_step(y).map_or(u64::MAX, f64::to_bits))
        .collect();
    let cost = c
        .step_cost()
        .map(|cost| (cost.steps, cost.total_fuel, cost.max_fuel));
    (outputs, cost)
}

/// Finite inputs and infinities (the judge never passes a NaN: it stops a run whose state is
/// not finite), zeros of both signs among them so that 0/0 and inf-inf happen.
fn input() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>().prop_filter("finite", |y| y.is_finite()),
        Just(0.0),
        Just(-0.0),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        -2.0..2.0f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_rewrite_changes_neither_outputs_nor_fuel(
        inputs in prop::collection::vec(input(), 1..40)
    ) {
        let [rewritten, everywhere] = both_ways(FLOAT_WORKOUT);
        prop_assert_eq!(
            rewritten.nan_canonicalisation(),
            NanCanonicalisation::AtObservationPoints
        );
        prop_assert_eq!(
            outputs_and_fuel(&rewritten, &inputs),
            outputs_and_fuel(&everywhere, &inputs)
        );
    }
}

#[test]
fn a_step_runs_out_of_fuel_at_the_same_step_both_ways() {
    // Step k runs a loop of 1000 k iterations, heavy in local.get/local.tee (whose fuel the
    // rewrite moves to an inserted i32.const): it exceeds the 100 000 budget at the same step.
    let growing = r#"(module
      (global $k (mut i32) (i32.const 0))
      (func (export "armbench_abi_version") (result i32) (i32.const 1))
      (func (export "step") (param $y f64) (result f64) (local $n i32) (local $acc f64)
        (global.set $k (i32.add (global.get $k) (i32.const 1)))
        (local.set $n (i32.mul (global.get $k) (i32.const 1000)))
        (block $done (loop $again
          (br_if $done (i32.eqz (local.tee $n (i32.sub (local.get $n) (i32.const 1)))))
          (local.set $acc (f64.add (local.get $acc) (local.get $y)))
          (br $again)))
        (local.get $acc)))"#;
    let results = both_ways(growing).map(|module| {
        let mut c = module.instantiate_controller().unwrap();
        let mut steps = 0;
        let fault = loop {
            match c.try_step(1e-3) {
                Ok(_) => steps += 1,
                Err(fault) => break fault,
            }
        };
        let cost = c.step_cost().unwrap();
        (steps, fault, cost.total_fuel, cost.max_fuel)
    });
    assert!(
        matches!(results[0].1, ControllerFault::FuelExhausted { .. }),
        "{:?}",
        results[0]
    );
    assert!(results[0].0 > 5, "{:?}", results[0]);
    assert_eq!(results[0], results[1]);
}

#[test]
fn a_trap_names_the_offset_in_the_submitted_file() {
    // The trap is after a store and several local.gets, where the rewrite has inserted code:
    // the offset reported must still be the `unreachable` of the file as submitted.
    let wat = r#"(module (memory 1)
      (func (export "armbench_abi_version") (result i32) (i32.const 1))
      (func (export "step") (param $y f64) (result f64)
        (f64.store (i32.const 0) (local.get $y))
        (f64.store (i32.const 8) (f64.mul (local.get $y) (local.get $y)))
        (unreachable)))"#;
    let binary = wat::parse_str(wat).unwrap();
    let unreachable_at = wasmparser::Parser::new(0)
        .parse_all(&binary)
        .filter_map(|payload| match payload.unwrap() {
            wasmparser::Payload::CodeSectionEntry(body) => Some(body),
            _ => None,
        })
        .flat_map(|body| {
            let mut ops = body.get_operators_reader().unwrap();
            let mut found = Vec::new();
            while !ops.eof() {
                let (op, offset) = ops.read_with_offset().unwrap();
                if matches!(op, wasmparser::Operator::Unreachable) {
                    found.push(offset);
                }
            }
            found
        })
        .next()
        .unwrap();
    let expected = format!("at module offset {unreachable_at:#x}");
    for module in both_ways(wat) {
        let mut c = module.instantiate_controller().unwrap();
        let ControllerFault::Trap(message) = c.try_step(0.5).unwrap_err() else {
            panic!("expected a trap")
        };
        assert!(message.contains(&expected), "{message} (expected {expected})");
    }
}
