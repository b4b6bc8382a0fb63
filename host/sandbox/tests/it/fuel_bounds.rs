//! Fuel means time (controller-abi README §5): the runtime operators cost their price, a run
//! has a total, and a module that spends it is stopped at the same sample on every machine.

use std::time::Instant;

use armbench_core::controller::{ControllerFault, FallibleController};
use armbench_sandbox::{
    PHASE_RUN, PHASE_STEP, SandboxLimits, WasmEngine, WasmModule, operator_prices,
};

fn controller(wat: &str, limits: SandboxLimits) -> armbench_sandbox::WasmController {
    let engine = WasmEngine::with_worker(limits, None).unwrap();
    WasmModule::from_bytes(&engine, wat.as_bytes())
        .unwrap()
        .instantiate_controller()
        .unwrap()
}

/// A module whose `step` runs `body` once, with a table and memory to work on.
fn one_op(body: &str) -> String {
    format!(
        r#"(module
  (memory 1 4) (table $t 4 8 funcref) (elem declare func $nop) (data $d "ab") (elem $e func $nop)
  (func $nop)
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64) {body} (local.get 0)))"#
    )
}

/// Fuel of one step of `one_op(body)`.
fn step_fuel(body: &str) -> u64 {
    let mut c = controller(&one_op(body), SandboxLimits::ABI_V1);
    c.try_step(0.0).unwrap();
    c.step_cost().unwrap().total_fuel
}

#[test]
fn each_runtime_operator_costs_its_price_and_arithmetic_costs_one() {
    let prices = operator_prices();
    // Each operator against one-unit operators with the same operands and stack effect; the
    // difference is the price less what the baseline's extra operators cost.
    let price = |p: u8| i64::from(p);
    for (op, baseline, extra) in [
        (
            "(drop (memory.grow (i32.const 0)))",
            "(drop (i32.eqz (i32.const 0)))",
            price(prices.MemoryGrow) - 1,
        ),
        (
            "(drop (table.grow $t (ref.null func) (i32.const 0)))",
            "(drop (i32.add (ref.is_null (ref.null func)) (i32.const 0)))",
            price(prices.TableGrow) - 2,
        ),
        (
            "(drop (ref.func $nop))",
            "(drop (ref.null func))",
            price(prices.RefFunc) - 1,
        ),
        (
            "(table.set $t (i32.const 0) (ref.null func))",
            "(drop (i32.add (i32.const 0) (ref.is_null (ref.null func))))",
            price(prices.TableSet) - 2,
        ),
        (
            "(memory.fill (i32.const 0) (i32.const 0) (i32.const 0))",
            "(drop (i32.add (i32.add (i32.const 0) (i32.const 0)) (i32.const 0)))",
            price(prices.MemoryFill) - 2,
        ),
        ("(elem.drop $e)", "(nop)", price(prices.ElemDrop)),
        ("(data.drop $d)", "(nop)", price(prices.DataDrop)),
    ] {
        let measured = step_fuel(op) as i64 - step_fuel(baseline) as i64;
        assert_eq!(measured, extra, "{op} against {baseline}");
        assert!(extra > 1, "{op} is priced above arithmetic");
    }
    assert_eq!(
        step_fuel("(drop (f64.sqrt (f64.const 2)))") - step_fuel("(drop (f64.neg (f64.const 2)))"),
        0
    );
    // Growing by pages costs per page on top.
    let grow = |pages: u32| step_fuel(&format!("(drop (memory.grow (i32.const {pages})))"));
    assert_eq!(
        grow(3) - grow(0),
        3 * u64::from(prices.variable.memory_grow_per_page)
    );
}

/// `step` burns about `units` fuel in a loop.
fn burner(units: u32) -> String {
    // Five units an iteration: local.get, i32.const, i32.sub, local.tee, br_if.
    let iterations = units / 5;
    format!(
        r#"(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param $y f64) (result f64) (local $i i32)
    (local.set $i (i32.const {iterations}))
    (loop $l (br_if $l (local.tee $i (i32.sub (local.get $i) (i32.const 1)))))
    (local.get $y)))"#
    )
}

#[test]
fn a_run_that_spends_its_total_is_stopped_at_the_same_sample_every_time() {
    let limits = SandboxLimits {
        run_fuel: 1_000_000,
        ..SandboxLimits::ABI_V1
    };
    let run = || {
        let mut c = controller(&burner(30_000), limits.clone());
        let per_step = {
            c.try_step(0.0).unwrap();
            c.step_cost().unwrap().total_fuel
        };
        let mut k = 1;
        let fault = loop {
            match c.try_step(0.0) {
                Ok(_) => k += 1,
                Err(fault) => break fault,
            }
        };
        (per_step, k, fault, c.step_cost().unwrap())
    };
    let (per_step, k, fault, cost) = run();
    assert!((30_000..30_100).contains(&per_step), "{per_step}");
    // Every step before the fault got its whole need; the one that did not fit was stopped.
    assert_eq!(k as u64, 1_000_000 / per_step, "fault at step {k}");
    assert_eq!(
        fault,
        ControllerFault::FuelExhausted {
            phase: PHASE_RUN,
            budget: 1_000_000
        }
    );
    assert_eq!(
        fault.to_string(),
        "ran out of fuel in the run's steps together (budget 1000000 units)"
    );
    assert_eq!(
        cost.total_fuel,
        k as u64 * per_step,
        "the faulted step is not counted"
    );
    assert_eq!(run().1, k, "the same sample on a second run");

    // A step over its own budget is still the step's fault, with the run's total far from spent.
    let mut c = controller(&burner(150_000), SandboxLimits::ABI_V1);
    assert_eq!(
        c.try_step(0.0),
        Err(ControllerFault::FuelExhausted {
            phase: PHASE_STEP,
            budget: 100_000
        })
    );
}

#[test]
fn the_abi_s_run_total_leaves_room_for_a_step_of_twenty_thousand_units_at_every_sample() {
    let l = SandboxLimits::ABI_V1;
    assert_eq!(
        l.run_fuel,
        20_000 * u64::from(armbench_controller_abi::SAMPLES_PER_RUN)
    );
    assert!(l.run_fuel < l.step_fuel * u64::from(armbench_controller_abi::SAMPLES_PER_RUN) / 4);
}

/// The dearest unit there is: a random cycle through the whole memory the ABI allows (built in
/// `armbench_init`), followed by nested loads, one unit each, every address the last load's
/// value. About 19 500 units a step, so within the step's budget and the run's average.
fn chase() -> String {
    let pages = armbench_controller_abi::limits::MAX_MEMORY_BYTES / 65_536;
    let loads = "(i32.load ".repeat(32);
    let closing = ")".repeat(32);
    format!(
        r#"(module
  (memory {pages} {pages})
  (global $p (mut i32) (i32.const 0))
  {}
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "armbench_init") (call $build_chase))
  (func (export "step") (param $y f64) (result f64) (local $p i32) (local $n i32)
    (local.set $p (global.get $p))
    (local.set $n (i32.const 500))
    (loop $l
      (local.set $p {loads}(local.get $p){closing})
      (br_if $l (local.tee $n (i32.sub (local.get $n) (i32.const 1)))))
    (global.set $p (local.get $p))
    (local.get $y)))"#,
        include_str!("../../examples/build_chase.wat")
    )
}

/// The run's total of the chase below: a fraction of the ABI's, so that the test takes seconds.
const CHASE_RUN_FUEL: u64 = 40_000_000;

/// Runs the chase until its run's total is spent, under the ABI's limits scaled down to
/// [`CHASE_RUN_FUEL`]: the wall clock shrinks with the run's fuel, so that the time a unit may
/// take before the clock fires is the ABI's own (`RUN_WALL_CLOCK_S` over `RUN_FUEL`). Prints
/// the sample and the fault: one line the parent compares.
fn chase_until_the_total_is_spent() -> String {
    let abi = SandboxLimits::ABI_V1;
    let limits = SandboxLimits {
        run_fuel: CHASE_RUN_FUEL,
        run_wall_clock: abi.run_wall_clock.mul_f64(CHASE_RUN_FUEL as f64 / abi.run_fuel as f64),
        ..abi
    };
    let mut c = controller(&chase(), limits);
    let mut k = 0u32;
    loop {
        match c.try_step(f64::from(k)) {
            Ok(_) => k += 1,
            Err(fault) => {
                return format!(
                    "sample {k}: {fault} (fuel of the steps {})",
                    c.step_cost().unwrap().total_fuel
                );
            }
        }
    }
}

const CHILD_ENV: &str = "ARMBENCH_CHASE_CHILD_CGROUP";

/// The child's half of the next test: joins the cgroup it is given (if any), then chases.
#[test]
#[ignore = "run by the CPU-quota test in a child process"]
fn chase_child() {
    let Ok(cgroup) = std::env::var(CHILD_ENV) else {
        return;
    };
    if !cgroup.is_empty() {
        std::fs::write(
            format!("{cgroup}/cgroup.procs"),
            std::process::id().to_string(),
        )
        .expect("join the cgroup");
    }
    println!("VERDICT {}", chase_until_the_total_is_spent());
}

/// A cgroup (v2, or v1's cpu controller) that allows a quarter of one CPU, or why not.
fn quarter_cpu_cgroup() -> Result<std::path::PathBuf, String> {
    let name = format!("armbench-quota-{}", std::process::id());
    let v2 = std::path::Path::new("/sys/fs/cgroup/cgroup.controllers");
    let (dir, write): (std::path::PathBuf, Vec<(&str, &str)>) = if v2.is_file() {
        (
            format!("/sys/fs/cgroup/{name}").into(),
            vec![("cpu.max", "25000 100000")],
        )
    } else {
        (
            format!("/sys/fs/cgroup/cpu/{name}").into(),
            vec![
                ("cpu.cfs_period_us", "100000"),
                ("cpu.cfs_quota_us", "25000"),
            ],
        )
    };
    std::fs::create_dir(&dir).map_err(|e| format!("cannot make {}: {e}", dir.display()))?;
    for (file, value) in write {
        std::fs::write(dir.join(file), value).map_err(|e| format!("cannot set {file}: {e}"))?;
    }
    Ok(dir)
}

/// `test`'s name as the harness knows it: this module's path in the test binary, then the name.
fn qualified(test: &str) -> String {
    let module = module_path!().split_once("::").map_or("", |(_, m)| m);
    format!("{module}::{test}")
}

fn chase_in_child(cgroup: &str) -> (String, f64) {
    let start = Instant::now();
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            &qualified("chase_child"),
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, cgroup)
        .output()
        .unwrap();
    let elapsed = start.elapsed().as_secs_f64();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let verdict = stdout
        .lines()
        .find_map(|l| l.split_once("VERDICT ").map(|(_, v)| v))
        .unwrap_or_else(|| {
            panic!(
                "no verdict from the child: {stdout} {}",
                String::from_utf8_lossy(&out.stderr)
            )
        })
        .to_owned();
    (verdict, elapsed)
}

/// The wall clock never decides a legal entry: a controller that spends every unit of its run on
/// cache-missing loads ends by its fuel, at the same sample, on this machine and on one four
/// times slower (a quarter of a CPU), with the clock's allowance per unit the ABI's.
#[test]
fn a_cache_missing_chase_ends_by_fuel_at_the_same_sample_on_a_machine_four_times_slower() {
    let (free, free_s) = chase_in_child("");
    assert!(free.starts_with("sample "), "{free}");
    assert!(
        free.contains("ran out of fuel in the run's steps together"),
        "{free}"
    );
    let cgroup = match quarter_cpu_cgroup() {
        Ok(dir) => dir,
        Err(why) if std::env::var_os("ARMBENCH_REQUIRE_CPU_QUOTA").is_none() => {
            eprintln!("skipping the CPU-quota half: {why}");
            return;
        }
        Err(why) => panic!("{why}"),
    };
    let (quota, quota_s) = chase_in_child(cgroup.to_str().unwrap());
    // Whether the quota held the child back, from the kernel's own count (a ratio of wall
    // times says little on a machine that other work already slows).
    let throttled = std::fs::read_to_string(cgroup.join("cpu.stat"))
        .ok()
        .and_then(|stat| {
            stat.lines()
                .find_map(|l| l.strip_prefix("nr_throttled ").map(|n| n.trim().parse::<u64>()))
        })
        .and_then(Result::ok);
    let _ = std::fs::remove_dir(&cgroup);
    eprintln!(
        "nested chase to its run total: {free_s:.1} s free, {quota_s:.1} s at a quarter CPU \
         (the clock's allowance {:.1} s): {free}",
        SandboxLimits::ABI_V1
            .run_wall_clock
            .mul_f64(CHASE_RUN_FUEL as f64 / SandboxLimits::ABI_V1.run_fuel as f64)
            .as_secs_f64()
    );
    assert_eq!(quota, free, "the same verdict at the same sample");
    // That the quota took effect.
    assert!(
        throttled.is_some_and(|n| n > 0),
        "the quota never throttled the child ({throttled:?} periods; {quota_s:.1} s under it, {free_s:.1} s without)"
    );
}
