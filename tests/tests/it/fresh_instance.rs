//! Every run starts from a fresh instance: whatever an earlier instance of the same module did,
//! a new one behaves as if it were the first (so R2 starts from the same state on every model).

use armbench::controller::{ControllerFactory, FallibleController};
use armbench::sandbox::{WasmEngine, WasmModule};
use proptest::prelude::*;
use std::sync::OnceLock;

/// Keeps state in a global, in linear memory and in a table-free accumulator: its output
/// depends on everything it has seen since instantiation.
const STATEFUL: &str = r#"(module
  (memory 1)
  (global $calls (mut f64) (f64.const 0))
  (func (export "armbench_abi_version") (result i32) i32.const 1)
  (func (export "step") (param $y f64) (result f64)
    (global.set $calls (f64.add (global.get $calls) (f64.const 1)))
    (f64.store (i32.const 8) (f64.add (f64.load (i32.const 8)) (local.get $y)))
    (f64.add (global.get $calls) (f64.load (i32.const 8)))))"#;

fn module() -> &'static WasmModule {
    static M: OnceLock<WasmModule> = OnceLock::new();
    M.get_or_init(|| WasmModule::from_bytes(&WasmEngine::new().unwrap(), STATEFUL.as_bytes()).unwrap())
}

fn outputs(c: &mut dyn FallibleController, inputs: &[f64]) -> Vec<u64> {
    inputs.iter().map(|&y| c.try_step(y).unwrap().to_bits()).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn a_new_instance_ignores_what_earlier_instances_did(
        earlier in proptest::collection::vec(proptest::collection::vec(-1.0f64..1.0, 0..200), 0..4),
        probe in proptest::collection::vec(-1.0f64..1.0, 1..50),
    ) {
        let reference = outputs(module().instantiate().unwrap().as_mut(), &probe);
        // Use other instances in between, and keep one alive while the new one runs.
        let mut kept = Vec::new();
        for inputs in &earlier {
            let mut c = module().instantiate().unwrap();
            outputs(c.as_mut(), inputs);
            kept.push(c);
        }
        let again = outputs(module().instantiate().unwrap().as_mut(), &probe);
        prop_assert_eq!(reference, again);
    }
}
