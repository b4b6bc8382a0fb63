//! Random valid modules (wasm-smith) against the sandbox: loading never panics, and a module
//! that loads computes the same thing every time, on any engine.
//!
//! Long, so ignored by default. Run it with
//!
//! ```text
//! cargo test --workspace --release --test sandbox -- random_modules --ignored
//! ```
//!
//! (`ARMBENCH_RANDOM_MODULES=N` changes how many modules of each kind are generated; the
//! modules come from a fixed seed, so a failure names a module that can be made again.)
//!
//! Three kinds of module:
//!
//! - **shaped for the ABI**: wasm-smith is told the exports (`armbench_abi_version: () -> i32`,
//!   `step: (f64) -> f64`) and no imports, and the random body of `armbench_abi_version` is
//!   then replaced by `i32.const 1`, so most of these load and run;
//! - the same **without the replaced body**: the version is random (or traps), so nearly all
//!   are refused, each with a verdict;
//! - **anything**: wasm-smith's defaults, features the judge has off included (imports, GC,
//!   threads, memory64, ...), for "loading never panics".
//!
//! For every module that loads, the differential: two engines made independently compile it;
//! a fresh instance on each (the second on another thread), and a second fresh instance on the
//! first, run the same input sequence; the torques (bits), the fault, the step fuel figures
//! and the setup fuel must be identical.

use std::panic::{AssertUnwindSafe, catch_unwind};

use armbench_core::controller::{ControllerFault, FallibleController, StepCost};
use armbench_sandbox::{InstanceError, ModuleError, SandboxLimits, WasmEngine, WasmModule};

/// The ABI v1 limits, except a smaller setup budget: random start functions like infinite
/// loops, and a hundred million units per instantiation would make the test slow for nothing.
const LIMITS: SandboxLimits = SandboxLimits {
    setup_fuel: 2_000_000,
    ..SandboxLimits::ABI_V1
};

/// Modules of each kind, unless `ARMBENCH_RANDOM_MODULES` says otherwise.
const DEFAULT_MODULES: usize = 4000;

/// The input sequence of every run: ordinary values, the extremes, zeros of both signs, and
/// NaNs with and without sign and payload.
fn inputs() -> Vec<f64> {
    let mut y = vec![
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.5,
        -2.75,
        1e-300,
        5e-324,
        1e300,
        f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        f64::from_bits(0xfff8_0000_0000_0000),
        f64::from_bits(0x7ff0_0000_0000_0001),
        f64::from_bits(0xfff4_0000_dead_beef),
        std::f64::consts::PI,
    ];
    y.extend((0..15).map(|k| (k as f64 - 7.0) * 0.125));
    y
}

/// A small fixed-seed generator (xorshift64*), so the modules are the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// True once in `n` on average.
    fn one_in(&mut self, n: u64) -> bool {
        self.next().is_multiple_of(n)
    }

    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n.div_ceil(8))
            .flat_map(|_| self.next().to_le_bytes())
            .take(n)
            .collect()
    }
}

/// The exports every ABI-shaped module gets (their bodies here do not matter).
fn abi_exports() -> Vec<u8> {
    wat::parse_str(
        r#"(module
            (func (export "armbench_abi_version") (result i32) (i32.const 1))
            (func (export "step") (param f64) (result f64) (local.get 0)))"#,
    )
    .expect("the exports module")
}

/// A config close to what the judge's engine accepts, varied by the generator.
fn abi_config(rng: &mut Rng) -> wasm_smith::Config {
    let simd = rng.one_in(2);
    wasm_smith::Config {
        available_imports: None,
        max_imports: 0,
        exports: Some(abi_exports()),
        threads_enabled: false,
        shared_everything_threads_enabled: false,
        memory64_enabled: false,
        gc_enabled: false,
        // externref needs wasmtime's GC, which the judge is built without.
        reference_types_enabled: false,
        exceptions_enabled: false,
        custom_descriptors_enabled: false,
        custom_page_sizes_enabled: false,
        wide_arithmetic_enabled: false,
        simd_enabled: simd,
        relaxed_simd_enabled: simd && rng.one_in(2),
        max_memories: 1,
        // Mostly within the judge's memory cap, sometimes past it.
        max_memory32_bytes: if rng.one_in(8) { 64 << 20 } else { 8 << 20 },
        max_tables: 2,
        canonicalize_nans: false,
        // Steps that run to the end exercise more than traps do.
        disallow_traps: !rng.one_in(4),
        min_uleb_size: (rng.next() % 3) as u8,
        min_funcs: 1 + (rng.next() % 4) as usize,
        // Now and then bodies long enough for loops and deep expressions.
        max_instructions: if rng.one_in(4) { 1000 } else { 100 },
        ..wasm_smith::Config::default()
    }
}

// --- A minimal reader of the binary format: just enough to replace one function body. -------

fn read_leb(bytes: &[u8], at: &mut usize) -> Option<u32> {
    let (mut value, mut shift) = (0u64, 0);
    loop {
        let byte = *bytes.get(*at)?;
        *at += 1;
        value |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return u32::try_from(value).ok();
        }
        shift += 7;
        if shift > 35 {
            return None;
        }
    }
}

fn write_leb(out: &mut Vec<u8>, mut value: u32) {
    loop {
        let byte = (value & 0x7f) as u8;
        value >>= 7;
        if value == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// The module with the body of the function exported as `armbench_abi_version` replaced by
/// `i32.const 1` (the type is `() -> i32` already). `None` for a module with imports (function
/// indices would then not be code-section indices) or one this reader does not follow.
fn with_abi_version_one(module: &[u8]) -> Option<Vec<u8>> {
    let mut sections = Vec::new();
    let mut at = 8;
    while at < module.len() {
        let id = module[at];
        at += 1;
        let size = read_leb(module, &mut at)? as usize;
        let content = module.get(at..at + size)?;
        sections.push((id, content));
        at += size;
    }
    // wasm-smith writes an empty import section (count 0) even with no imports.
    if sections
        .iter()
        .any(|&(id, content)| id == 2 && content != [0])
    {
        return None;
    }
    let exports = sections.iter().find(|&&(id, _)| id == 7)?.1;
    let mut at = 0;
    let mut target = None;
    for _ in 0..read_leb(exports, &mut at)? {
        let len = read_leb(exports, &mut at)? as usize;
        let name = exports.get(at..at + len)?;
        at += len;
        let kind = *exports.get(at)?;
        at += 1;
        let index = read_leb(exports, &mut at)?;
        if kind == 0 && name == b"armbench_abi_version" {
            target = Some(index);
        }
    }
    let target = target?;

    let mut out = module[..8].to_vec();
    for (id, content) in sections {
        let content = if id == 10 {
            let mut at = 0;
            let count = read_leb(content, &mut at)?;
            let mut code = Vec::new();
            write_leb(&mut code, count);
            for index in 0..count {
                let size = read_leb(content, &mut at)? as usize;
                let body = content.get(at..at + size)?;
                at += size;
                // No locals; i32.const 1; end.
                let body: &[u8] = if index == target {
                    &[0x00, 0x41, 0x01, 0x0b]
                } else {
                    body
                };
                write_leb(&mut code, body.len() as u32);
                code.extend_from_slice(body);
            }
            code
        } else {
            content.to_vec()
        };
        out.push(id);
        write_leb(&mut out, content.len() as u32);
        out.extend_from_slice(&content);
    }
    Some(out)
}

// --- The differential. -------------------------------------------------------------------

/// Everything a run shows of a module: each step's torque bits (until the first fault), the
/// fault, the fuel figures, and the setup fuel.
#[derive(Debug, PartialEq)]
struct Trace {
    torques: Vec<u64>,
    fault: Option<ControllerFault>,
    cost: Option<StepCost>,
    setup_fuel: u64,
}

fn run(module: &WasmModule) -> Result<Trace, InstanceError> {
    let mut c = module.instantiate_controller()?;
    let setup_fuel = c.setup_fuel_used();
    let mut torques = Vec::new();
    let mut fault = None;
    for y in inputs() {
        match c.try_step(y) {
            Ok(u) => torques.push(u.to_bits()),
            Err(f) => {
                fault = Some(f);
                break;
            }
        }
    }
    Ok(Trace {
        torques,
        fault,
        cost: c.step_cost(),
        setup_fuel,
    })
}

#[derive(Default, Debug)]
struct Tally {
    generated: usize,
    loaded: usize,
    refused: usize,
    ran_every_step: usize,
    faulted_in_a_step: usize,
    faulted_in_setup: usize,
}

/// Loads `bytes` on both engines (never panicking, the same verdict on both) and, if it loads,
/// checks the three runs agree.
fn check(label: &str, bytes: &[u8], engines: &[WasmEngine; 2], tally: &mut Tally) {
    tally.generated += 1;
    let load = |engine: &WasmEngine| {
        catch_unwind(AssertUnwindSafe(|| WasmModule::from_bytes(engine, bytes))).unwrap_or_else(
            |_| {
                let path = std::env::temp_dir().join(format!("armbench-random-{label}.wasm"));
                std::fs::write(&path, bytes).ok();
                panic!(
                    "{label}: loading panicked; the module is {}",
                    path.display()
                )
            },
        )
    };
    let (a, b) = (load(&engines[0]), load(&engines[1]));
    let (a, b) = match (a, b) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(ea), Err(eb)) => {
            assert_eq!(ea, eb, "{label}: the engines refuse it differently");
            assert!(!ea.to_string().contains('\n'), "{label}: {ea}");
            tally.refused += 1;
            return;
        }
        (a, b) => panic!(
            "{label}: one engine loads it and the other does not: {:?} / {:?}",
            a.err(),
            b.err()
        ),
    };
    tally.loaded += 1;
    let first = run(&a);
    let again = run(&a);
    let other = std::thread::scope(|s| s.spawn(|| run(&b)).join().expect("no panic"));
    assert_eq!(
        first, again,
        "{label}: two fresh instances on one engine differ"
    );
    assert_eq!(
        first, other,
        "{label}: the two engines (and threads) differ"
    );
    match first {
        Ok(Trace { fault: None, .. }) => tally.ran_every_step += 1,
        Ok(Trace { fault: Some(f), .. }) => {
            assert!(!f.to_string().contains('\n'), "{label}: {f}");
            tally.faulted_in_a_step += 1
        }
        Err(_) => tally.faulted_in_setup += 1,
    }
}

fn modules_per_kind() -> usize {
    std::env::var("ARMBENCH_RANDOM_MODULES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(DEFAULT_MODULES)
}

#[test]
#[ignore = "long: cargo test --workspace --release --test sandbox -- random_modules --ignored"]
fn random_modules_load_without_panicking_and_run_deterministically() {
    let engines = [
        WasmEngine::with_limits(LIMITS).expect("engine"),
        WasmEngine::with_limits(LIMITS).expect("engine"),
    ];
    let n = modules_per_kind();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut shaped, mut unshaped, mut anything) =
        (Tally::default(), Tally::default(), Tally::default());
    let mut simd_modules_run = 0;

    for i in 0..n {
        let seed = rng.bytes(8192);
        let config = abi_config(&mut rng);
        let simd = config.simd_enabled;
        let Ok(module) = wasm_smith::Module::new(config, &mut arbitrary::Unstructured::new(&seed))
        else {
            continue; // the seed ran out before a module was made
        };
        let bytes = module.to_bytes();
        check(&format!("unshaped-{i}"), &bytes, &engines, &mut unshaped);
        if let Some(patched) = with_abi_version_one(&bytes) {
            let before = shaped.ran_every_step + shaped.faulted_in_a_step;
            check(&format!("shaped-{i}"), &patched, &engines, &mut shaped);
            if simd && shaped.ran_every_step + shaped.faulted_in_a_step > before {
                simd_modules_run += 1;
            }
        }

        let seed = rng.bytes(4096);
        let config = wasm_smith::Config {
            max_memories: 2,
            ..wasm_smith::Config::default()
        };
        if let Ok(module) =
            wasm_smith::Module::new(config, &mut arbitrary::Unstructured::new(&seed))
        {
            check(
                &format!("anything-{i}"),
                &module.to_bytes(),
                &engines,
                &mut anything,
            );
        }
    }

    eprintln!("shaped for the ABI: {shaped:?} ({simd_modules_run} with SIMD enabled ran)");
    eprintln!("without the version body: {unshaped:?}");
    eprintln!("anything: {anything:?}");
    // The test is worth something only if most shaped modules get as far as running.
    assert!(shaped.generated >= n * 9 / 10, "{shaped:?}");
    assert!(
        shaped.ran_every_step + shaped.faulted_in_a_step >= shaped.generated / 2,
        "{shaped:?}"
    );
    assert!(shaped.ran_every_step >= shaped.generated / 5, "{shaped:?}");
    assert!(simd_modules_run > 0);
}

#[test]
fn the_version_body_is_replaced() {
    // The reader itself, on a module whose version is 7 and which has other functions around.
    let wat = r#"(module
        (func $a (result f64) (f64.const 2))
        (func (export "step") (param f64) (result f64) (call $a))
        (func (export "armbench_abi_version") (result i32) (local i64) (i32.const 7))
        (func $b (result i32) (i32.const 3)))"#;
    let bytes = wat::parse_str(wat).unwrap();
    let engine = WasmEngine::with_limits(LIMITS).unwrap();
    assert_eq!(
        WasmModule::from_bytes(&engine, &bytes).unwrap_err(),
        ModuleError::UnsupportedAbiVersion {
            found: 7,
            supported: 1
        }
    );
    let patched = with_abi_version_one(&bytes).expect("patched");
    let module = WasmModule::from_bytes(&engine, &patched).expect("version 1 now");
    assert_eq!(
        module.instantiate_controller().unwrap().try_step(0.0),
        Ok(2.0)
    );
}
