//! What one unit of fuel costs in time, per kind of work a module can do: the calibration
//! behind the operator prices of `engine.rs` and the judging-time bound of the ABI (§5).
//!
//! ```text
//! cargo run --release -p armbench-sandbox --example fuel_prices [-- --repeat 7]
//! ```
//!
//! Each kind is a module whose `step` loops forever over one operation (and the loop's own
//! `br`): a fresh instance's first step runs until its fuel is gone, and the time of that step
//! divided by the fuel it burned is the price of a unit for that kind of work. The figure
//! printed is the median over the repeats, in nanoseconds per unit, and the worst run it
//! allows: a run's total fuel budget spent on that kind of work.

use std::time::Instant;

use armbench_core::controller::{ControllerFault, FallibleController};
use armbench_sandbox::{WasmEngine, WasmModule};

/// (name, extra module fields, the loop body, the setup in `armbench_init`).
const KINDS: &[(&str, &str, &str, &str)] = &[
    ("f64 add chain", "", "(local.set $x (f64.add (local.get $x) (f64.const 1)))", ""),
    ("f64 div chain", "", "(local.set $x (f64.div (local.get $x) (f64.const 1.0000001)))", ""),
    ("f64 sqrt chain", "", "(local.set $x (f64.sqrt (local.get $x)))", ""),
    ("f64 nearest chain", "", "(local.set $x (f64.nearest (local.get $x)))", ""),
    ("i64 div chain", "", "(local.set $i (i64.or (i64.div_u (local.get $i) (i64.const 3)) (i64.const 0x7fff_ffff_ffff_ffff)))", ""),
    ("i32 load, sequential", "", "(local.set $p (i32.and (i32.add (local.get $p) (i32.const 4)) (i32.const 0xffff)))
        (drop (i32.load (local.get $p)))", ""),
    ("i32 load, pointer chase over the memory", "", "(local.set $p (i32.load (local.get $p)))", "(call $build_chase)"),
    // The dearest unit there is: one unit a load, each load's address the last one's value.
    ("i32 load, nested chase over the memory", "", NESTED_CHASE, "(call $build_chase)"),
    ("i32 store, random lines over the memory", "",
        "(local.set $p (i32.and (i32.add (i32.mul (local.get $p) (i32.const 1103515245)) (i32.const 12345)) (i32.const LINE_MASK)))
         (i32.store (local.get $p) (local.get $p))", "(call $build_chase)"),
    ("memory.size", "", "(drop (memory.size))", ""),
    ("memory.grow 0", "", "(drop (memory.grow (i32.const 0)))", ""),
    ("memory.fill 0 bytes", "", "(memory.fill (i32.const 0) (i32.const 0) (i32.const 0))", ""),
    ("memory.fill 4 KiB", "", "(memory.fill (i32.const 0) (i32.const 7) (i32.const 4096))", ""),
    ("memory.copy 0 bytes", "", "(memory.copy (i32.const 0) (i32.const 64) (i32.const 0))", ""),
    ("memory.copy 4 KiB", "", "(memory.copy (i32.const 0) (i32.const 8192) (i32.const 4096))", ""),
    ("memory.init 0 bytes", "(data $d \"abcdefgh\")", "(memory.init $d (i32.const 0) (i32.const 0) (i32.const 0))", ""),
    ("data.drop", "(data $d \"abcdefgh\")", "(data.drop $d)", ""),
    ("table.size", "", "(drop (table.size $t))", ""),
    ("table.grow 0", "", "(drop (table.grow $t (ref.null func) (i32.const 0)))", ""),
    ("table.get", "", "(drop (table.get $t (i32.const 0)))", ""),
    ("table.set", "", "(table.set $t (i32.const 0) (ref.func $nop))", ""),
    ("table.fill 0 elements", "", "(table.fill $t (i32.const 0) (ref.null func) (i32.const 0))", ""),
    ("table.fill 64 elements", "", "(table.fill $t (i32.const 0) (ref.func $nop) (i32.const 64))", ""),
    ("table.copy 0 elements", "", "(table.copy $t $t (i32.const 0) (i32.const 1) (i32.const 0))", ""),
    ("table.init 0 elements", "(elem $e func $nop)", "(table.init $t $e (i32.const 0) (i32.const 0) (i32.const 0))", ""),
    ("elem.drop", "(elem $e func $nop)", "(elem.drop $e)", ""),
    ("ref.func", "", "(drop (ref.func $nop))", ""),
    ("call", "", "(call $nop)", ""),
    ("call_indirect", "", "(call_indirect $t (type $v) (i32.const 0))", ""),
    ("global.set", "", "(global.set $g (i32.add (global.get $g) (i32.const 1)))", ""),
    ("br_table", "", "(block $a (block $b (br_table $a $b $a (i32.and (local.get $p) (i32.const 1)))))", ""),
];

/// 32 loads nested in one expression: 32 units of chase for 3 of loop.
const NESTED_CHASE: &str = "(local.set $p
    (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load 
    (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load 
    (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load 
    (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load (i32.load
    (local.get $p))))))))))))))))))))))))))))))))))";

/// `$build_chase`: shared with the test that runs the chase under a CPU quota.
const BUILD_CHASE: &str = include_str!("build_chase.wat");

/// A module of `memory_bytes` (a whole number of 64 KiB pages) whose step loops over `body`.
fn module(memory_bytes: usize, fields: &str, body: &str, init: &str) -> String {
    let build_chase = BUILD_CHASE;
    let pages = memory_bytes / 65_536;
    // The last 64-byte line's address, as a mask over the memory.
    let body = body.replace("LINE_MASK", &format!("{:#x}", (memory_bytes - 1) & !63));
    format!(
        r#"(module
  (type $v (func))
  (memory {pages} {pages})
  (table $t 100 100 funcref)
  (global $g (mut i32) (i32.const 0))
  (elem declare func $nop)
  (elem (table $t) (i32.const 0) func $nop)
  {fields}
  (func $nop)
  {build_chase}
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "armbench_init") {init})
  (func (export "step") (param $y f64) (result f64) (local $x f64) (local $i i64) (local $p i32)
    (local.set $x (f64.const 1e300))
    (local.set $i (i64.const -1))
    (loop $l {body} (br $l))
    (local.get $x)))"#
    )
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let repeat = args
        .iter()
        .position(|a| a == "--repeat")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(7usize);
    // `--memory-mib N` prices the units as if the cap were N MiB (how the dearest unit depends on
    // the memory a module may have); the default is the ABI's cap.
    let memory_bytes = args
        .iter()
        .position(|a| a == "--memory-mib")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.parse::<usize>().map(|mib| mib << 20))
        .transpose()?
        .unwrap_or(armbench_sandbox::SandboxLimits::ABI_V1.max_memory_bytes);
    let engine = WasmEngine::with_worker(
        armbench_sandbox::SandboxLimits {
            max_memory_bytes: memory_bytes,
            ..armbench_sandbox::SandboxLimits::ABI_V1
        },
        None,
    )?;
    let limits = engine.limits().clone();
    // The worst run: its setup and its steps' total, all spent on one kind of work.
    let run_fuel = limits.setup_fuel + limits.run_fuel;
    println!(
        "memory {} MiB; fuel per step {}, per run {}; median of {repeat} steps that burn a whole step's fuel",
        memory_bytes >> 20,
        limits.step_fuel,
        run_fuel
    );
    println!(
        "{:<40} {:>10} {:>14} {:>16}",
        "kind of work", "ns/unit", "ms per step", "s per run"
    );
    let mut worst = (0.0, "");
    for &(name, fields, body, init) in KINDS {
        let module = match WasmModule::from_bytes(&engine, module(memory_bytes, fields, body, init).as_bytes()) {
            Ok(m) => m,
            Err(e) => {
                println!("{name:<40} refused: {e}");
                continue;
            }
        };
        let mut per_unit = Vec::new();
        for _ in 0..repeat {
            let mut controller = module.instantiate_controller()?;
            let start = Instant::now();
            match controller.try_step(0.0) {
                Err(ControllerFault::FuelExhausted { .. }) => {}
                other => {
                    anyhow::bail!("{name}: expected the step's fuel to run out, got {other:?}")
                }
            }
            per_unit.push(start.elapsed().as_secs_f64() * 1e9 / limits.step_fuel as f64);
        }
        let ns = median(per_unit);
        if ns > worst.0 {
            worst = (ns, name);
        }
        println!(
            "{name:<40} {ns:>10.3} {:>14.3} {:>16.1}",
            ns * limits.step_fuel as f64 * 1e-6,
            ns * run_fuel as f64 * 1e-9
        );
    }
    println!("dearest: {} at {:.3} ns per unit", worst.1, worst.0);
    // What a fresh instance pays once, whatever its fuel: the first touch of each 4 KiB page of
    // its memory (the kinds above touch theirs in `armbench_init`, before the timed step).
    let touch = WasmModule::from_bytes(
        &engine,
        // Page after page, round and round until the step's fuel is gone: 10 units a 4 KiB
        // page, so every page of the cap's memory is touched within the step.
        module(
            memory_bytes,
            "",
            &format!(
                "(local.set $p (i32.and (i32.add (local.get $p) (i32.const 4096)) (i32.const {:#x})))
                 (i32.store (local.get $p) (local.get $p))",
                (memory_bytes - 1) & !4095
            ),
            "",
        )
        .as_bytes(),
    )?;
    let mut first_touch = Vec::new();
    for _ in 0..repeat {
        let mut controller = touch.instantiate_controller()?;
        let start = Instant::now();
        let _ = controller.try_step(0.0);
        first_touch.push(start.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "first touch of all {} MiB of a fresh instance's memory: {:.1} ms",
        memory_bytes >> 20,
        median(first_touch)
    );
    Ok(())
}
