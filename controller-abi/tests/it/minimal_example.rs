//! The README's minimal controller (examples/minimal.wat) is a valid module that meets the
//! contract it describes.

use armbench_controller_abi::{ABI_VERSION, ABI_VERSION_EXPORT, INIT_EXPORT, STEP_EXPORT};
use wasmtime::{Engine, ExternType, Instance, Module, Store, ValType};

const MINIMAL_WAT: &str = include_str!("../../examples/minimal.wat");

#[test]
fn has_no_imports_and_the_required_exports_with_their_types() {
    let engine = Engine::default();
    let module = Module::new(&engine, MINIMAL_WAT).unwrap();
    assert_eq!(module.imports().len(), 0);
    let signature = |name: &str| match module.get_export(name) {
        Some(ExternType::Func(f)) => {
            let list = |types: &mut dyn Iterator<Item = ValType>| {
                types.map(|t| t.to_string()).collect::<Vec<_>>()
            };
            (list(&mut f.params()), list(&mut f.results()))
        }
        other => panic!("{name}: {other:?}"),
    };
    let (f64_, i32_) = (ValType::F64.to_string(), ValType::I32.to_string());
    assert_eq!(signature(STEP_EXPORT), (vec![f64_.clone()], vec![f64_]));
    assert_eq!(signature(ABI_VERSION_EXPORT), (vec![], vec![i32_]));
    assert!(module.get_export(INIT_EXPORT).is_none(), "the minimal example has no init");
}

#[test]
fn is_the_proportional_controller_it_claims_to_be() {
    let engine = Engine::default();
    let module = Module::new(&engine, MINIMAL_WAT).unwrap();
    let mut store = Store::new(&engine, ());
    let instance = Instance::new(&mut store, &module, &[]).unwrap();
    let version = instance.get_typed_func::<(), i32>(&mut store, ABI_VERSION_EXPORT).unwrap();
    assert_eq!(version.call(&mut store, ()).unwrap(), ABI_VERSION);
    let step = instance.get_typed_func::<f64, f64>(&mut store, STEP_EXPORT).unwrap();
    for y in [0.0, -0.0, 1e-3, -0.5, 2.0, 1e-310] {
        let u = step.call(&mut store, y).unwrap();
        assert_eq!(u.to_bits(), (12.0 * (0.0 - y)).to_bits(), "y = {y}");
    }
}
