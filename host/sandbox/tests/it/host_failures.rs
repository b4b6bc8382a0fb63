//! A failure of the judge's machine is not the module's fault (issue 11, defect 3).
//!
//! Under an address-space limit (`ulimit -v`), wasmtime's default 4 GiB reservation per linear
//! memory made every instantiation fail, and the failure was reported as the module's
//! (`ControllerFault::Instantiation`): the organisers' own PID was "disqualified". Now the
//! reservation is the ABI's memory cap, so the judge works under such a limit, and a
//! reservation the machine refuses is a `HostError`, never a fault.
//!
//! Each check runs in a child process (this test binary again, one ignored test selected by
//! name) started by `sh -c 'ulimit -v …; exec …'`, so the limit applies to that process only.

use std::process::Command;

use armbench_core::controller::{ControllerFactory, ControllerFault, FallibleController};
use armbench_sandbox::{
    InstanceError, ModuleError, PHASE_INSTANTIATION, SandboxLimits, WasmEngine, WasmModule,
};

/// Set in the child's environment, so the child tests do nothing when run by hand with
/// `--ignored` outside their parent.
const CHILD: &str = "ARMBENCH_SANDBOX_CHILD_UNDER_ULIMIT";

/// `test`'s name as the harness knows it: this module's path in the test binary, then the name.
fn qualified(test: &str) -> String {
    let module = module_path!().split_once("::").map_or("", |(_, m)| m);
    format!("{module}::{test}")
}

/// Runs the ignored test `test` of this binary in a child process limited to `limit_kib` KiB of
/// address space, and returns its output after checking that it passed.
fn run_in_child(test: &str, limit_kib: u64) -> String {
    let exe = std::env::current_exe().expect("the test binary");
    let output = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {limit_kib} && exec \"$0\" --exact {} --include-ignored --nocapture --test-threads=1",
            qualified(test)
        ))
        .arg(&exe)
        .env(CHILD, "1")
        .output()
        .expect("sh runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    eprintln!("--- child {test} (ulimit -v {limit_kib}) ---\n{stdout}{stderr}");
    assert!(
        output.status.success() && stdout.contains("1 passed"),
        "the child test {test} failed under ulimit -v {limit_kib}: {}",
        output.status
    );
    format!("{stdout}{stderr}")
}

fn in_child() -> bool {
    std::env::var_os(CHILD).is_some()
}

/// `VmSize` and the address-space limit of this process, in bytes (Linux).
fn address_space() -> (u64, Option<u64>) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let size = status
        .lines()
        .find_map(|l| l.strip_prefix("VmSize:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .map_or(0, |kib| kib * 1024);
    let limits = std::fs::read_to_string("/proc/self/limits").unwrap_or_default();
    let limit = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))
        .and_then(|l| l.split_whitespace().nth(3))
        .and_then(|v| v.parse::<u64>().ok());
    (size, limit)
}

/// A controller with a linear memory (where the reservation matters): it keeps its last input
/// in memory and returns minus it.
const WITH_MEMORY: &str = r#"(module
    (memory 1)
    (func (export "armbench_abi_version") (result i32) (i32.const 1))
    (func (export "step") (param f64) (result f64)
        (f64.store (i32.const 8) (local.get 0))
        (f64.neg (f64.load (i32.const 8)))))"#;

/// 1 GiB: far below wasmtime's default reservation of one memory (4 GiB and guards), far above
/// what the judge needs with its own.
const ONE_GIB_KIB: u64 = 1 << 20;

#[test]
fn the_judge_runs_modules_under_an_address_space_limit() {
    let output = run_in_child("child_runs_modules_under_the_limit", ONE_GIB_KIB);
    assert!(
        output.contains("wasmtime's default reservation fails"),
        "{output}"
    );
}

#[test]
#[ignore = "run by the_judge_runs_modules_under_an_address_space_limit, in a child under ulimit -v"]
fn child_runs_modules_under_the_limit() {
    if !in_child() {
        return;
    }
    let (size, limit) = address_space();
    eprintln!(
        "child: VmSize {} MiB, limit {:?} MiB",
        size >> 20,
        limit.map(|l| l >> 20)
    );
    assert_eq!(limit, Some(ONE_GIB_KIB * 1024), "the limit is in effect");

    // What used to happen: wasmtime's default configuration cannot make one instance.
    let engine = wasmtime::Engine::default();
    let module = wasmtime::Module::new(&engine, WITH_MEMORY).expect("compiles");
    let mut store = wasmtime::Store::new(&engine, ());
    let error = wasmtime::Instance::new(&mut store, &module, &[]).expect_err("4 GiB reservation");
    eprintln!("child: wasmtime's default reservation fails: {error:#}");

    // The judge's engine: sixteen live instances of a module with memory, and the PID.
    let engine = WasmEngine::new().expect("engine");
    let module = WasmModule::from_bytes(&engine, WITH_MEMORY.as_bytes()).expect("loads");
    let mut controllers: Vec<_> = (0..16)
        .map(|_| {
            module
                .instantiate_controller()
                .expect("instantiates under the limit")
        })
        .collect();
    for controller in &mut controllers {
        for k in 0..1000 {
            let y = f64::from(k) * 1e-3;
            assert_eq!(controller.try_step(y), Ok(-y));
        }
    }
    let pid = include_str!("../../../../sample-controllers/pid-wat/pid.wat");
    let pid = WasmModule::from_bytes(&engine, pid.as_bytes()).expect("the PID loads");
    let mut c = pid.instantiate().expect("the PID instantiates");
    assert!(c.try_step(0.01).is_ok());
    assert!(module.host_failures().first().is_none());
    let (size, _) = address_space();
    eprintln!("child: VmSize with 16 instances {} MiB", size >> 20);
}

#[test]
fn a_reservation_the_machine_refuses_is_a_host_error_not_a_fault() {
    run_in_child("child_reservation_refused", 3 * ONE_GIB_KIB);
}

#[test]
#[ignore = "run by a_reservation_the_machine_refuses_is_a_host_error_not_a_fault, in a child under ulimit -v"]
fn child_reservation_refused() {
    if !in_child() {
        return;
    }
    let (size, limit) = address_space();
    let limit = limit.expect("a limit is in effect");
    // A memory cap (and so a reservation) such that one instance fits in what is left of the
    // address space and two do not.
    let left = limit.saturating_sub(size);
    let reservation = (left * 6 / 10) & !0xffff;
    eprintln!(
        "child: VmSize {} MiB, limit {} MiB, reservation {} MiB",
        size >> 20,
        limit >> 20,
        reservation >> 20
    );
    let engine = WasmEngine::with_limits(SandboxLimits {
        max_memory_bytes: reservation as usize,
        ..SandboxLimits::ABI_V1
    })
    .expect("engine");
    // The trial instance fits (and is dropped).
    let module = WasmModule::from_bytes(&engine, WITH_MEMORY.as_bytes()).expect("loads");
    let host_failures = module.host_failures();
    let mut first = module.instantiate_controller().expect("one instance fits");
    assert_eq!(first.try_step(0.5), Ok(-0.5));

    // A second one does not: the judge's failure, not the module's.
    match module.instantiate_controller() {
        Err(InstanceError::Host(host)) => {
            eprintln!("child: second instance: {host}");
            assert_eq!(host.phase, PHASE_INSTANTIATION);
            assert!(host.message.contains("mmap"), "{}", host.message);
        }
        other => panic!("expected a host error, got {other:?}"),
    }
    assert!(host_failures.first().is_some(), "recorded for the caller");

    // Through the core's factory, which can only say `ControllerFault`: a placeholder that says
    // whose fault it is, and the record above.
    match module.instantiate() {
        Err(ControllerFault::Instantiation(message)) => {
            assert!(
                message.starts_with("internal error of the judge"),
                "{message}"
            );
        }
        Err(other) => panic!("expected the placeholder, got {other:?}"),
        Ok(_) => panic!("a second instance should not fit"),
    }

    // Loading a module while the address space is taken: its trial instance fails, which is a
    // host failure, not a reason to refuse the module.
    let err = WasmModule::from_bytes(&engine, WITH_MEMORY.as_bytes()).expect_err("no room");
    assert!(err.is_host_failure(), "{err:?}");
    let ModuleError::Host(host) = &err else {
        panic!("expected ModuleError::Host, got {err:?}")
    };
    assert_eq!(host.phase, PHASE_INSTANTIATION);
    assert!(
        err.to_string().starts_with("internal error of the judge"),
        "{err}"
    );

    // Room again: everything works as before.
    drop(first);
    let mut again = module.instantiate_controller().expect("fits again");
    assert_eq!(again.try_step(0.25), Ok(-0.25));
}

#[test]
fn a_memory_grows_to_the_cap_inside_the_reservation() {
    // The reservation is exactly the cap, with nothing reserved for growth past it: a memory
    // still grows to the cap and is usable to its last byte.
    let engine = WasmEngine::new().expect("engine");
    let wat = r#"(module
        (memory 1)
        (func (export "armbench_abi_version") (result i32) (i32.const 1))
        (func (export "step") (param f64) (result f64)
            (drop (memory.grow (i32.const 31)))
            (f64.store (i32.const 2097144) (local.get 0))
            (f64.load (i32.const 2097144))))"#;
    let module = WasmModule::from_bytes(&engine, wat.as_bytes()).expect("loads");
    let mut c = module.instantiate_controller().expect("instantiates");
    assert_eq!(c.try_step(2.5), Ok(2.5));
}
