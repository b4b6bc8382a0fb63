//! `pid-wat/pid.wat` is the organisers' PID written by hand: it must give bit-identical
//! torques to `ExamplePid` (the judge's built-in PID), and meet the ABI.

use armbench_sdk::{Controller, ExamplePid};
use wasmtime::{Config, Engine, ExternType, Instance, Module, Store, TypedFunc, ValType};

const PID_WAT: &str = include_str!("../../pid-wat/pid.wat");

struct WatPid {
    store: Store<()>,
    init: TypedFunc<(), ()>,
    step: TypedFunc<f64, f64>,
}

impl WatPid {
    fn new(engine: &Engine, module: &Module) -> Self {
        let mut store = Store::new(engine, ());
        store.set_fuel(u64::MAX).unwrap();
        let instance = Instance::new(&mut store, module, &[]).unwrap();
        let version =
            instance.get_typed_func::<(), i32>(&mut store, "armbench_abi_version").unwrap();
        assert_eq!(version.call(&mut store, ()).unwrap(), armbench_sdk::abi::ABI_VERSION);
        let init = instance.get_typed_func::<(), ()>(&mut store, "armbench_init").unwrap();
        let step = instance.get_typed_func::<f64, f64>(&mut store, "step").unwrap();
        init.call(&mut store, ()).unwrap();
        WatPid { store, init, step }
    }

    fn step(&mut self, y: f64) -> f64 {
        self.step.call(&mut self.store, y).unwrap()
    }

    fn fuel(&self) -> u64 {
        self.store.get_fuel().unwrap()
    }
}

fn engine() -> Engine {
    let mut config = Config::new();
    config.consume_fuel(true).cranelift_nan_canonicalization(true);
    Engine::new(&config).unwrap()
}

/// Measurements like the judge's: a slow swing plus held Gaussian-ish noise of 3e-4 rad,
/// from a fixed-seed xorshift, with a few awkward values mixed in.
fn measurements(n: usize) -> Vec<f64> {
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut ys: Vec<f64> = (0..n)
        .map(|k| {
            let noise = (uniform() + uniform() + uniform()) * 6e-4;
            2e-3 * (k as f64 * 7.3e-4).sin() + noise
        })
        .collect();
    for (k, special) in [(3, -0.0), (10, 0.0), (20, 5e-324), (30, -1e300), (31, 1e300), (40, 1e-3)]
    {
        ys[k] = special;
    }
    ys
}

#[test]
fn is_bit_identical_to_example_pid_over_a_whole_run() {
    let engine = engine();
    let module = Module::new(&engine, PID_WAT).unwrap();
    let mut wat = WatPid::new(&engine, &module);
    let mut native = ExamplePid::new();
    for (k, y) in measurements(armbench_sdk::abi::SAMPLES_PER_RUN as usize).into_iter().enumerate()
    {
        let (a, b) = (wat.step(y), native.step(y));
        assert_eq!(a.to_bits(), b.to_bits(), "sample {k}, y = {y:e}: wat {a:e}, ExamplePid {b:e}");
    }
}

#[test]
fn init_resets_every_state() {
    let engine = engine();
    let module = Module::new(&engine, PID_WAT).unwrap();
    let mut wat = WatPid::new(&engine, &module);
    let ys = measurements(1000);
    let first: Vec<u64> = ys.iter().map(|&y| wat.step(y).to_bits()).collect();
    wat.init.call(&mut wat.store, ()).unwrap();
    let again: Vec<u64> = ys.iter().map(|&y| wat.step(y).to_bits()).collect();
    assert_eq!(first, again);
}

#[test]
fn meets_the_abi() {
    let engine = engine();
    let module = Module::new(&engine, PID_WAT).unwrap();
    assert_eq!(module.imports().len(), 0, "the ABI forbids imports");
    let func = |name: &str| match module.get_export(name) {
        Some(ExternType::Func(f)) => (
            f.params().map(|t| t.to_string()).collect::<Vec<_>>(),
            f.results().map(|t| t.to_string()).collect::<Vec<_>>(),
        ),
        other => panic!("{name}: {other:?}"),
    };
    let f64_ = ValType::F64.to_string();
    assert_eq!(func("step"), (vec![f64_.clone()], vec![f64_]));
    assert_eq!(func("armbench_abi_version"), (vec![], vec![ValType::I32.to_string()]));
    assert_eq!(func("armbench_init"), (vec![], vec![]));
}

#[test]
fn a_step_costs_a_few_tens_of_fuel_units() {
    let engine = engine();
    let module = Module::new(&engine, PID_WAT).unwrap();
    let mut wat = WatPid::new(&engine, &module);
    let before = wat.fuel();
    wat.step(1e-3);
    let cost = before - wat.fuel();
    assert!(cost > 10 && cost < 100, "{cost}");
    assert!(cost < armbench_sdk::abi::limits::STEP_FUEL);
}
