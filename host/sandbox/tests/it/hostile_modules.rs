//! Hostile and broken controller modules: each gets its own verdict, and none can panic or hang
//! the judge. The modules are small WAT files in `tests/hostile/`, except the ones that are
//! not WebAssembly at all (made here).

use std::sync::LazyLock;
use std::time::{Duration, Instant};

use armbench_core::controller::{ControllerFactory, ControllerFault, FallibleController};
use armbench_sandbox::{
    LimitExceeded, ModuleCount, ModuleError, SandboxLimits, StructureError, WasmEngine, WasmFormat,
    WasmModule, inspect, inspect_file,
};

/// One engine for the whole test binary, as in the judge.
static ENGINE: LazyLock<WasmEngine> = LazyLock::new(|| WasmEngine::new().expect("engine"));

fn hostile(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/hostile")
        .join(name)
}

fn load(name: &str) -> Result<WasmModule, ModuleError> {
    WasmModule::from_file(&ENGINE, hostile(name))
}

fn load_ok(name: &str) -> WasmModule {
    match load(name) {
        Ok(module) => module,
        Err(e) => panic!("{name} should load, got: {e}"),
    }
}

fn load_err(name: &str) -> ModuleError {
    match load(name) {
        Ok(_) => panic!("{name} should be refused"),
        Err(e) => e,
    }
}

/// Instantiation must succeed; returns the controller.
fn controller(module: &WasmModule) -> Box<dyn FallibleController + '_> {
    match module.instantiate() {
        Ok(c) => c,
        Err(fault) => panic!("instantiation should succeed, got: {fault}"),
    }
}

fn instantiate_err(module: &WasmModule) -> ControllerFault {
    match module.instantiate() {
        Ok(_) => panic!("instantiation should fail"),
        Err(fault) => fault,
    }
}

fn assert_one_line(message: &str) {
    assert!(
        !message.contains('\n'),
        "verdict should be one line: {message:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// Refused at load time.

#[test]
fn random_bytes_are_not_wasm() {
    // Deterministic noise that is neither `\0asm` nor UTF-8.
    let mut x = 0x2545_f491_4f6c_dd1d_u64;
    let bytes: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 56) as u8 | 0x80
        })
        .collect();
    let err = WasmModule::from_bytes(&ENGINE, &bytes).unwrap_err();
    assert!(matches!(err, ModuleError::NotWasm { .. }), "{err:?}");
    let message = err.to_string();
    assert!(message.starts_with("not a WebAssembly module"), "{message}");
    assert!(message.contains("magic bytes"), "{message}");
    assert_one_line(&message);
}

#[test]
fn an_empty_file_is_not_wasm() {
    let path = std::env::temp_dir().join(format!("armbench-empty-{}.wasm", std::process::id()));
    std::fs::write(&path, b"").unwrap();
    let err = WasmModule::from_file(&ENGINE, &path).unwrap_err();
    std::fs::remove_file(&path).ok();
    assert!(matches!(err, ModuleError::NotWasm { .. }), "{err:?}");
    assert!(err.to_string().contains("empty"), "{err}");
}

#[test]
fn text_that_is_not_wat_is_not_wasm() {
    let err = WasmModule::from_bytes(&ENGINE, b"fn step(y: f64) -> f64 { -y }").unwrap_err();
    assert!(matches!(err, ModuleError::NotWasm { .. }), "{err:?}");
    assert!(
        err.to_string().contains("not valid WebAssembly text"),
        "{err}"
    );
    assert_one_line(&err.to_string());
}

#[test]
fn a_module_that_fails_validation_is_invalid() {
    let err = load_err("bad_type.wat");
    assert!(matches!(err, ModuleError::Invalid { .. }), "{err:?}");
    let message = err.to_string();
    assert!(
        message.starts_with("invalid WebAssembly module"),
        "{message}"
    );
    assert!(message.contains("type mismatch"), "{message}");
    assert_one_line(&message);
}

#[test]
fn a_truncated_binary_is_invalid() {
    // The header, then a type section that claims 100 bytes and has 2.
    let bytes = b"\0asm\x01\0\0\0\x01\x64\x01\x60";
    let err = WasmModule::from_bytes(&ENGINE, bytes).unwrap_err();
    assert!(matches!(err, ModuleError::Invalid { .. }), "{err:?}");
    assert_one_line(&err.to_string());
}

#[test]
fn missing_step_is_named() {
    let err = load_err("missing_step.wat");
    assert_eq!(
        err,
        ModuleError::MissingExport {
            name: "step",
            expected: "func (f64) -> f64"
        }
    );
    assert_eq!(
        err.to_string(),
        "missing required export `step`: func (f64) -> f64"
    );
}

#[test]
fn mistyped_step_is_named_with_both_types() {
    let err = load_err("mistyped_step.wat");
    assert_eq!(
        err,
        ModuleError::MistypedExport {
            name: "step",
            expected: "func (f64) -> f64",
            found: "func (i32) -> i32".into()
        }
    );
    assert_eq!(
        err.to_string(),
        "export `step` has the wrong type: expected func (f64) -> f64, found func (i32) -> i32"
    );
}

#[test]
fn missing_abi_version_is_named() {
    let err = load_err("missing_abi_version.wat");
    assert_eq!(
        err,
        ModuleError::MissingExport {
            name: "armbench_abi_version",
            expected: "func () -> i32"
        }
    );
    assert!(err.to_string().contains("armbench_abi_version"), "{err}");
}

#[test]
fn wrong_abi_version_is_refused() {
    let err = load_err("wrong_abi_version.wat");
    assert_eq!(
        err,
        ModuleError::UnsupportedAbiVersion {
            found: 2,
            supported: 1
        }
    );
    assert!(
        err.to_string().contains("unsupported ABI version 2"),
        "{err}"
    );
}

#[test]
fn imports_are_refused_and_named() {
    let err = load_err("imports.wat");
    assert_eq!(
        err,
        ModuleError::Imports {
            imports: vec!["env.print (func)".into()]
        }
    );
    assert_eq!(err.to_string(), "imports are not allowed: env.print (func)");
}

#[test]
fn an_import_name_with_a_newline_stays_on_one_line() {
    // Names are any UTF-8; a verdict is one line (found by tests/it/random_modules.rs).
    let wat = r#"(module
        (import "env\0a" "a\0ab\7f" (global i32))
        (func (export "armbench_abi_version") (result i32) (i32.const 1))
        (func (export "step") (param f64) (result f64) (f64.const 0)))"#;
    let err = WasmModule::from_bytes(&ENGINE, wat.as_bytes()).unwrap_err();
    assert_eq!(
        err.to_string(),
        r"imports are not allowed: env\n.a\nb\u{7f} (global)"
    );
    let text = inspect(&ENGINE, wat.as_bytes()).to_string();
    assert!(text.contains(r"  env\n.a\nb\u{7f}: global i32"), "{text}");
}

#[test]
fn a_module_over_the_size_cap_is_refused_from_bytes_and_from_file() {
    let limit = armbench_controller_abi::limits::MAX_MODULE_BYTES;
    // A valid empty module with a custom section that brings it to one byte over the cap.
    // The section size is a 5-byte (padded) LEB128, which the format allows.
    let header = b"\0asm\x01\0\0\0";
    let section_size = (limit + 1 - header.len() - 1 - 5) as u32;
    let mut bytes = header.to_vec();
    bytes.push(0); // custom section id
    for i in 0..5 {
        let byte = ((section_size >> (7 * i)) & 0x7f) as u8;
        bytes.push(if i < 4 { byte | 0x80 } else { byte });
    }
    bytes.extend([1u8, b'x']); // the section's name, "x"
    bytes.resize(limit + 1, 0);
    assert_eq!(bytes.len(), limit + 1);

    let err = WasmModule::from_bytes(&ENGINE, &bytes).unwrap_err();
    assert_eq!(
        err,
        ModuleError::TooLarge {
            size: limit as u64 + 1,
            limit: limit as u64
        }
    );
    assert!(
        err.to_string().contains("over the limit of 8388608 bytes"),
        "{err}"
    );

    let path = std::env::temp_dir().join(format!("armbench-big-{}.wasm", std::process::id()));
    std::fs::write(&path, &bytes).unwrap();
    let from_file = WasmModule::from_file(&ENGINE, &path).unwrap_err();
    std::fs::remove_file(&path).ok();
    assert_eq!(from_file, err);
}

#[test]
fn an_endless_file_is_refused_without_reading_it_all() {
    let dev_zero = std::path::Path::new("/dev/zero");
    if !dev_zero.exists() {
        return;
    }
    let err = WasmModule::from_file(&ENGINE, dev_zero).unwrap_err();
    assert!(matches!(err, ModuleError::TooLarge { .. }), "{err:?}");
}

#[test]
fn a_missing_file_is_an_io_error() {
    let err = WasmModule::from_file(&ENGINE, hostile("no_such_module.wasm")).unwrap_err();
    assert!(matches!(err, ModuleError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("no_such_module.wasm"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Setup: start function, memory and tables at instantiation, init.

#[test]
fn fuel_exhausted_in_the_start_function() {
    let err = load_err("start_infinite_loop.wat");
    assert_eq!(
        err,
        ModuleError::Setup(ControllerFault::FuelExhausted {
            phase: "instantiation",
            budget: 100_000_000
        })
    );
    assert_eq!(
        err.to_string(),
        "instantiating the module failed: ran out of fuel in instantiation (budget 100000000 units)"
    );
}

#[test]
fn fuel_exhausted_in_init() {
    // Loading does not call init (it only reads the ABI version), so the module loads; every
    // run then fails at its start.
    let module = load_ok("init_infinite_loop.wat");
    assert!(module.has_init());
    let fault = instantiate_err(&module);
    assert_eq!(
        fault,
        ControllerFault::FuelExhausted {
            phase: "init",
            budget: 100_000_000
        }
    );
    assert!(
        fault.to_string().contains("ran out of fuel in init"),
        "{fault}"
    );
}

#[test]
fn a_trap_in_the_start_function_is_an_instantiation_failure() {
    let err = load_err("start_trap.wat");
    let ModuleError::Setup(ControllerFault::Instantiation(message)) = &err else {
        panic!("expected an instantiation failure, got {err:?}")
    };
    assert!(
        message.contains("wasm `unreachable` instruction executed"),
        "{message}"
    );
    assert!(
        err.to_string()
            .starts_with("instantiating the module failed: could not be instantiated")
    );
    assert_one_line(&err.to_string());
}

#[test]
fn too_many_tables_are_refused_before_compiling() {
    // Refused by the structural limits (before compiling); the limiter would refuse them again
    // at instantiation.
    let err = load_err("too_many_tables.wat");
    assert_eq!(
        err,
        ModuleError::Structure(StructureError::Module {
            what: ModuleCount::Tables,
            count: 17,
            limit: 16
        })
    );
    assert_eq!(
        err.to_string(),
        "the module is over a structural limit: 17 tables, over the limit of 16"
    );
}

#[test]
fn a_mistyped_init_is_named() {
    let wat = r#"(module
        (func (export "armbench_abi_version") (result i32) (i32.const 1))
        (func (export "armbench_init") (param i32))
        (func (export "step") (param f64) (result f64) (f64.const 0)))"#;
    let err = WasmModule::from_bytes(&ENGINE, wat.as_bytes()).unwrap_err();
    assert_eq!(
        err,
        ModuleError::MistypedExport {
            name: "armbench_init",
            expected: "func () -> ()",
            found: "func (i32) -> ()".into()
        }
    );
}

#[test]
fn a_step_that_is_a_global_is_mistyped() {
    let wat = r#"(module
        (func (export "armbench_abi_version") (result i32) (i32.const 1))
        (global (export "step") f64 (f64.const 0)))"#;
    let err = WasmModule::from_bytes(&ENGINE, wat.as_bytes()).unwrap_err();
    assert!(
        matches!(&err, ModuleError::MistypedExport { name: "step", found, .. } if found == "global f64"),
        "{err:?}"
    );
}

#[test]
fn initial_memory_over_the_cap() {
    let err = load_err("memory_initial_over_cap.wat");
    assert_eq!(
        err,
        ModuleError::Setup(ControllerFault::MemoryCap {
            cap_bytes: 2 * 1024 * 1024
        })
    );
    assert!(
        err.to_string()
            .contains("memory grew past the cap of 2097152 bytes"),
        "{err}"
    );
}

#[test]
fn initial_table_over_the_cap() {
    let err = load_err("table_initial_over_cap.wat");
    assert_eq!(
        err,
        ModuleError::Setup(ControllerFault::TableCap {
            cap_elements: 10_000
        })
    );
    assert!(err.to_string().contains("10000 elements"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// Faults during a run.

#[test]
fn trap_in_step_carries_wasmtimes_message() {
    let module = load_ok("trap_in_step.wat");
    let mut c = controller(&module);
    let fault = c.try_step(0.1).unwrap_err();
    let ControllerFault::Trap(message) = &fault else {
        panic!("expected a trap, got {fault:?}")
    };
    assert!(
        message.contains("wasm `unreachable` instruction executed"),
        "{message}"
    );
    assert!(
        message.contains("`step`"),
        "the trap names the function: {message}"
    );
    assert_one_line(message);
    // Poisoned: the same fault again, without entering the module.
    assert_eq!(c.try_step(0.1).unwrap_err(), fault);
    assert_eq!(c.step_cost().unwrap().steps, 0);
}

#[test]
fn a_trap_offset_points_into_the_submitted_file() {
    // The module is compiled as submitted (one engine, no rewrite), so the offset wasmtime
    // reports is an offset into the bytes the contestant sent: here, the `unreachable` opcode.
    let wat = r#"(module
        (func (export "armbench_abi_version") (result i32) (i32.const 1))
        (func (export "step") (param f64) (result f64)
            (drop (f64.add (local.get 0) (f64.const 1)))
            (unreachable)))"#;
    let bytes = wat::parse_str(wat).unwrap();
    let module = WasmModule::from_bytes(&ENGINE, &bytes).unwrap();
    let fault = module
        .instantiate_controller()
        .unwrap()
        .try_step(0.0)
        .unwrap_err();
    let ControllerFault::Trap(message) = &fault else {
        panic!("expected a trap, got {fault:?}")
    };
    let offset = message
        .rsplit_once("at module offset 0x")
        .and_then(|(_, hex)| usize::from_str_radix(hex.trim(), 16).ok())
        .unwrap_or_else(|| panic!("no module offset in {message:?}"));
    assert_eq!(
        bytes.get(offset),
        Some(&0x00),
        "{message}: not `unreachable` at {offset:#x}"
    );
    assert!(message.contains("in function #1"), "{message}");
}

#[test]
fn trap_after_n_steps() {
    let module = load_ok("trap_after_n_steps.wat");
    let mut c = controller(&module);
    for k in 0..5 {
        assert_eq!(c.try_step(0.0), Ok(0.5), "step {k}");
    }
    let fault = c.try_step(0.0).unwrap_err();
    let ControllerFault::Trap(message) = &fault else {
        panic!("expected a trap, got {fault:?}")
    };
    assert!(message.contains("integer divide by zero"), "{message}");
    assert_eq!(c.step_cost().unwrap().steps, 5);
}

#[test]
fn fuel_exhausted_in_step() {
    let module = load_ok("step_infinite_loop.wat");
    let mut c = controller(&module);
    let started = Instant::now();
    let fault = c.try_step(0.0).unwrap_err();
    assert_eq!(
        fault,
        ControllerFault::FuelExhausted {
            phase: "step",
            budget: 100_000
        }
    );
    assert!(
        fault.to_string().contains("ran out of fuel in step"),
        "{fault}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(1),
        "fuel stops it at once"
    );
}

#[test]
fn memory_grown_past_the_cap_in_a_loop() {
    let module = load_ok("memory_grow_loop.wat");
    let mut c = controller(&module);
    let fault = c.try_step(0.0).unwrap_err();
    assert_eq!(
        fault,
        ControllerFault::MemoryCap {
            cap_bytes: 2 * 1024 * 1024
        }
    );
    assert!(
        fault.to_string().contains("memory grew past the cap"),
        "{fault}"
    );
}

#[test]
fn table_grown_past_the_cap() {
    let module = load_ok("table_grow_over_cap.wat");
    let mut c = controller(&module);
    let fault = c.try_step(0.0).unwrap_err();
    assert_eq!(
        fault,
        ControllerFault::TableCap {
            cap_elements: 10_000
        }
    );
}

#[test]
fn unbounded_recursion_overflows_the_stack() {
    let module = load_ok("stack_overflow.wat");
    let mut c = controller(&module);
    let fault = c.try_step(0.0).unwrap_err();
    assert_eq!(fault, ControllerFault::StackOverflow);
    // A fresh instance is unaffected by the previous one's overflow.
    let mut again = controller(&module);
    assert_eq!(
        again.try_step(0.0).unwrap_err(),
        ControllerFault::StackOverflow
    );
}

#[test]
fn nan_outputs_come_out_canonical() {
    let module = load_ok("nan.wat");
    let mut c = controller(&module);
    // A NaN constant with payload and sign: no arithmetic, so the engine leaves its bits as
    // the spec says; the host maps a NaN leaving `step` to f64::NAN.
    let constant = c.try_step(0.0).unwrap();
    assert_eq!(
        constant.to_bits(),
        0x7ff8_0000_0000_0000,
        "{:#x}",
        constant.to_bits()
    );
    // 0/0 computed by the module: canonical already in the engine.
    let computed = c.try_step(1.0).unwrap();
    assert_eq!(
        computed.to_bits(),
        0x7ff8_0000_0000_0000,
        "{:#x}",
        computed.to_bits()
    );
}

#[test]
fn the_wall_clock_stops_a_run_that_fuel_does_not() {
    // A judge with effectively unlimited step fuel and a short run limit: only the epoch
    // deadline can stop the infinite loop.
    let engine = WasmEngine::with_limits(SandboxLimits {
        step_fuel: u64::MAX / 4,
        run_wall_clock: Duration::from_millis(200),
        ..SandboxLimits::ABI_V1
    })
    .unwrap();
    let module = WasmModule::from_file(&engine, hostile("step_infinite_loop.wat")).unwrap();
    let mut c = module.instantiate().unwrap();
    let started = Instant::now();
    let fault = c.try_step(0.0).unwrap_err();
    let elapsed = started.elapsed();
    assert_eq!(fault, ControllerFault::WallClock { limit_s: 0.2 });
    assert!(
        fault.to_string().contains("wall-clock limit of 0.2 s"),
        "{fault}"
    );
    assert!(elapsed >= Duration::from_millis(150), "{elapsed:?}");
    assert!(elapsed < Duration::from_secs(5), "{elapsed:?}");
}

// ---------------------------------------------------------------------------------------------
// Isolation and fuel accounting.

fn run(module: &WasmModule, steps: usize) -> (Vec<u64>, armbench_core::controller::StepCost) {
    let mut c = controller(module);
    let outputs = (0..steps)
        .map(|k| c.try_step(k as f64 * 0.25).unwrap().to_bits())
        .collect();
    (outputs, c.step_cost().unwrap())
}

#[test]
fn state_does_not_leak_between_instances() {
    let module = load_ok("counter.wat");
    let (first, _) = run(&module, 50);
    let (second, _) = run(&module, 50);
    assert_eq!(first, second);
    // The sequence really depends on the state: global 1.., memory 101.. (init wrote 100).
    assert_eq!(f64::from_bits(first[0]), 1.0 + 0.0 + 101.0 * 1000.0);
    assert_eq!(f64::from_bits(first[1]), 2.0 + 0.25 + 102.0 * 1000.0);
}

#[test]
fn fuel_figures_are_reported_and_deterministic() {
    let module = load_ok("counter.wat");
    let (_, a) = run(&module, 200);
    let (_, b) = run(&module, 200);
    assert_eq!(a, b, "same module, same inputs, same fuel");
    assert_eq!(a.steps, 200);
    assert!(a.mean_fuel() > 0.0, "{a:?}");
    assert!(a.max_fuel as f64 >= a.mean_fuel(), "{a:?}");
    assert!(
        a.max_fuel as f64 > a.mean_fuel(),
        "the loop makes steps differ: {a:?}"
    );
    assert!(a.max_fuel < 100_000);
}

#[test]
fn the_limiter_error_is_a_typed_value() {
    // The public type the fault mapping downcasts; its message names the numbers.
    let e = LimitExceeded::Memory {
        requested: 17 << 20,
        cap: 2 << 20,
    };
    assert!(e.to_string().contains("over the cap of 2097152 bytes"));
}

// ---------------------------------------------------------------------------------------------
// `armbench inspect`.

#[test]
fn inspect_lists_every_problem() {
    let wat = r#"(module
        (import "env" "print" (func (param f64)))
        (import "wasi_snapshot_preview1" "fd_write" (func (param i32 i32 i32 i32) (result i32)))
        (func (export "armbench_abi_version") (result i32) (i32.const 1)))"#;
    let inspection = inspect(&ENGINE, wat.as_bytes());
    assert_eq!(inspection.format, WasmFormat::Text);
    assert!(!inspection.is_valid());
    assert_eq!(inspection.imports.len(), 2);
    assert_eq!(
        inspection.problems,
        vec![
            ModuleError::Imports {
                imports: vec![
                    "env.print (func)".into(),
                    "wasi_snapshot_preview1.fd_write (func)".into()
                ]
            },
            ModuleError::MissingExport {
                name: "step",
                expected: "func (f64) -> f64"
            },
        ]
    );
    assert_eq!(
        inspection.abi_version, None,
        "cannot instantiate a module with imports"
    );
    let text = inspection.to_string();
    assert!(text.contains("verdict: not judged (2 problems)"), "{text}");
    assert!(text.contains("env.print: func (f64) -> ()"), "{text}");
}

#[test]
fn inspect_reports_a_good_module() {
    let inspection = inspect_file(&ENGINE, hostile("counter.wat"));
    assert!(inspection.is_valid(), "{inspection}");
    assert_eq!(inspection.abi_version, Some(1));
    let text = inspection.to_string();
    assert!(text.contains("step: func (f64) -> f64"), "{text}");
    assert!(text.contains("armbench_init: func () -> ()"), "{text}");
    assert!(text.contains("ABI version: 1"), "{text}");
    assert!(text.contains("verdict: accepted"), "{text}");
}

#[test]
fn inspect_reads_a_wrong_abi_version() {
    let inspection = inspect_file(&ENGINE, hostile("wrong_abi_version.wat"));
    assert_eq!(inspection.abi_version, Some(2));
    assert_eq!(
        inspection.problems,
        vec![ModuleError::UnsupportedAbiVersion {
            found: 2,
            supported: 1
        }]
    );
}

#[test]
fn inspect_never_panics_on_garbage() {
    for bytes in [
        &b""[..],
        b"\0asm",
        b"\0asm\x01\0\0\0\xff",
        b"(module",
        b"\xff\xfe\xfd",
    ] {
        let inspection = inspect(&ENGINE, bytes);
        assert!(!inspection.is_valid());
        assert!(!inspection.to_string().is_empty());
    }
}

// ---------------------------------------------------------------------------------------------
// End to end: a full evaluation names the controller, the run and the sample.

mod end_to_end {
    use super::*;
    use armbench_core::evaluation::{
        ControllerRole, Disqualification, Entry, Judge, JudgeOptions, Roles,
    };
    use armbench_core::model::ModelId;

    /// Noise off: the runs are then deterministic, and the first sample's measurement is 0.
    static JUDGE: LazyLock<Judge> = LazyLock::new(|| {
        Judge::new(JudgeOptions {
            noise: false,
            ..JudgeOptions::default()
        })
    });

    fn zero_torque() -> WasmModule {
        let wat = r#"(module
            (func (export "armbench_abi_version") (result i32) (i32.const 1))
            (func (export "step") (param f64) (result f64) (f64.const 0)))"#;
        WasmModule::from_bytes(&ENGINE, wat.as_bytes()).unwrap()
    }

    fn disqualification(entry: Entry<'_>) -> Disqualification {
        let evaluation = JUDGE.evaluate(entry);
        assert!(!evaluation.valid());
        match evaluation.disqualification {
            Some(d) => d,
            None => panic!("expected a disqualification"),
        }
    }

    #[test]
    fn a_trap_after_five_steps_is_reported_at_sample_five() {
        let module = load_ok("trap_after_n_steps.wat");
        let d = disqualification(Entry::single(&module));
        assert_eq!(d.controller, Roles::Both);
        assert_eq!(
            d.model,
            ModelId::Nominal,
            "the first run in the reported order"
        );
        assert_eq!(d.sample, Some(5));
        let ControllerFault::Trap(message) = &d.fault else {
            panic!("{d:?}")
        };
        assert!(message.contains("integer divide by zero"), "{message}");
        let text = d.to_string();
        assert!(text.contains("at sample 5"), "{text}");
        assert!(text.contains("integer divide by zero"), "{text}");
    }

    #[test]
    fn a_failing_r2_is_named_as_r2_and_r1_fuel_is_reported() {
        let r1 = zero_torque();
        let r2 = load_ok("trap_in_step.wat");
        let evaluation = JUDGE.evaluate(Entry::pair(&r1, &r2));
        let d = evaluation.disqualification.clone().expect("R2 traps");
        assert_eq!(d.controller, Roles::Only(ControllerRole::R2));
        assert_eq!(d.model, ModelId::Nominal);
        assert_eq!(d.sample, Some(0));
        assert!(matches!(d.fault, ControllerFault::Trap(_)), "{d:?}");
        let fuel = evaluation.fuel_r1.expect("R1 is metered WebAssembly");
        assert!(fuel.steps > 0 && fuel.mean_fuel() > 0.0, "{fuel:?}");
        assert!(fuel.max_fuel as f64 >= fuel.mean_fuel(), "{fuel:?}");
    }

    #[test]
    fn init_out_of_fuel_is_reported_without_a_sample() {
        let module = load_ok("init_infinite_loop.wat");
        let d = disqualification(Entry::single(&module));
        assert_eq!(d.sample, None, "it never got to a step");
        assert_eq!(
            d.fault,
            ControllerFault::FuelExhausted {
                phase: "init",
                budget: 100_000_000
            }
        );
    }

    #[test]
    fn a_nan_torque_is_a_non_finite_output_at_sample_zero() {
        let module = load_ok("nan.wat");
        let d = disqualification(Entry::single(&module));
        assert_eq!(d.sample, Some(0));
        let ControllerFault::NonFiniteOutput { value } = d.fault else {
            panic!("{d:?}")
        };
        assert_eq!(value.to_bits(), 0x7ff8_0000_0000_0000);
    }

    #[test]
    fn an_infinite_torque_is_a_non_finite_output_too() {
        let wat = r#"(module
            (func (export "armbench_abi_version") (result i32) (i32.const 1))
            (func (export "step") (param f64) (result f64) (f64.div (f64.const 1) (f64.const 0))))"#;
        let module = WasmModule::from_bytes(&ENGINE, wat.as_bytes()).unwrap();
        let d = disqualification(Entry::single(&module));
        assert_eq!(d.sample, Some(0));
        assert_eq!(
            d.fault,
            ControllerFault::NonFiniteOutput {
                value: f64::INFINITY
            }
        );
        assert!(d.to_string().contains("non-finite torque (inf)"), "{d}");
    }

    #[test]
    fn the_memory_cap_is_named_by_the_evaluation() {
        let module = load_ok("memory_grow_loop.wat");
        let d = disqualification(Entry::single(&module));
        assert_eq!(d.sample, Some(0));
        assert_eq!(
            d.fault,
            ControllerFault::MemoryCap {
                cap_bytes: 2 * 1024 * 1024
            }
        );
        assert!(d.to_string().contains("memory grew past the cap"), "{d}");
    }
}

#[test]
fn a_trap_quotes_a_huge_function_name_cut_to_a_bounded_length() {
    // A name section may name a function with megabytes; a report quotes the trap once per
    // run, 23 times and more.
    let name = format!("f{}", "x".repeat(90_000));
    let wat = format!(
        r#"(module
        (func (export "armbench_abi_version") (result i32) (i32.const 1))
        (func ${name} (export "step") (param f64) (result f64) (unreachable)))"#
    );
    let module = WasmModule::from_bytes(&ENGINE, &wat::parse_str(&wat).unwrap()).unwrap();
    let fault = module.instantiate_controller().unwrap().try_step(0.0).unwrap_err();
    let ControllerFault::Trap(message) = &fault else { panic!("expected a trap, got {fault:?}") };
    assert!(message.chars().count() < armbench_sandbox::MAX_PRINTED_NAME_CHARS + 200, "{} characters", message.len());
    assert!(message.contains("`fxxx") && message.contains("…` (#1)"), "{message}");
}
