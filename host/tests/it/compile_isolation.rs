//! Compilation in a child process (controller-abi README §5): the same modules, the same
//! verdicts and fuel as compiling in the judge's process; a bound that fires is the module's
//! verdict, recorded and reused by a batch; a worker that cannot run is the judge's failure.
//!
//! The worker is the `armbench` binary itself (`__armbench-compile-worker`), so these tests
//! drive it through the library with explicit bounds, and through the command line.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use armbench::sandbox::{
    CompileBounds, CompileWorker, ModuleError, SandboxLimits, WasmEngine, WasmModule,
};
use armbench_core::controller::FallibleController;

use crate::common;
use common::compile_bombs::{arithmetic, label_search};

const PID_WAT: &str = include_str!("../../../sample-controllers/pid-wat/pid.wat");

fn worker(bounds: CompileBounds) -> CompileWorker {
    CompileWorker {
        program: env!("CARGO_BIN_EXE_armbench").into(),
        bounds,
    }
}

fn isolated(bounds: CompileBounds) -> WasmEngine {
    WasmEngine::with_worker(SandboxLimits::ABI_V1, Some(worker(bounds))).unwrap()
}

fn steps(module: &WasmModule) -> Vec<(u64, u64)> {
    let mut c = module.instantiate_controller().unwrap();
    let torques = (0..2000)
        .map(|k| c.try_step(f64::from(k) * 1e-4 - 0.05).unwrap().to_bits())
        .collect::<Vec<_>>();
    let cost = c.step_cost().unwrap();
    torques.into_iter().map(|u| (u, cost.total_fuel)).collect()
}

#[test]
fn a_module_compiled_in_a_child_runs_exactly_as_one_compiled_in_the_judge() {
    let in_process = WasmEngine::with_worker(SandboxLimits::ABI_V1, None).unwrap();
    let child = isolated(CompileBounds::ABI_V1);
    let wasm = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample-controllers/pid-wat/pid.wat"),
    )
    .unwrap();
    for bytes in [PID_WAT.as_bytes(), &wasm] {
        let a = WasmModule::from_bytes(&in_process, bytes).unwrap();
        let b = WasmModule::from_bytes(&child, bytes).unwrap();
        assert_eq!(steps(&a), steps(&b), "torques and fuel, bit for bit");
    }
    // Refusals read the same whichever process found them.
    for bad in [
        &b"(module (func"[..],
        b"(module)",
        b"\0asm\x01\0\0\0\x01\x02",
        b"\0asm\x01\0\0\0\x0a\x03\x01\x01\x0b",
    ] {
        let a = WasmModule::from_bytes(&in_process, bad).unwrap_err();
        let b = WasmModule::from_bytes(&child, bad).unwrap_err();
        assert_eq!(a.to_string(), b.to_string());
        assert!(!b.is_host_failure(), "{b}");
    }
}

#[test]
fn a_compilation_over_the_cpu_time_bound_is_the_module_s_verdict() {
    // Four functions of 36 000 multiplications (1 MB of code, within every structural limit)
    // compile in 5–7 s; a bound of 1 s stops them.
    let bounds = CompileBounds {
        cpu_time_s: 1,
        ..CompileBounds::ABI_V1
    };
    let start = Instant::now();
    let e =
        WasmModule::from_bytes(&isolated(bounds), arithmetic(4, 36_000).as_bytes()).unwrap_err();
    eprintln!("refused after {:.1?}: {e}", start.elapsed());
    assert_eq!(
        e,
        ModuleError::CompilationBound {
            bound: "1 s of CPU time".into()
        }
    );
    assert_eq!(
        e.to_string(),
        "compiling the module went over the judge's bound of 1 s of CPU time"
    );
    assert!(!e.is_host_failure());
}

/// The text parser's own quadratic case: `br` to an outer label from deep inside a nest of named
/// blocks. 80 000 of each (1.8 MB of text) took the parser about 6 s before the binary's
/// structure could be checked at all, and 8 MiB of it minutes, so the CPU-time backstop decided.
/// The text's nesting is counted before parsing, against the binary's nesting limit: refused at
/// once, the same on every machine. Within that limit the search is bounded by the size limit:
/// 1 000 blocks and as many branches as 8 MiB holds parse within the tests' 1 s bound.
#[test]
fn text_nested_past_the_nesting_limit_is_refused_before_it_is_parsed() {
    let bounds = CompileBounds {
        cpu_time_s: 1,
        ..CompileBounds::ABI_V1
    };
    let engine = isolated(bounds);
    let start = Instant::now();
    let e = WasmModule::from_bytes(&engine, label_search(80_000, 80_000).as_bytes()).unwrap_err();
    let refused_s = start.elapsed().as_secs_f64();
    eprintln!("refused after {refused_s:.3} s: {e}");
    assert_eq!(
        e.to_string(),
        "the module is over a structural limit: 80000 blocks open at once in the text (block, loop, if, try; folded or not), over the limit of 1000"
    );
    assert!(refused_s < 0.5, "refused in {refused_s:.3} s, before parsing");
    // The worst within the limits: 1 000 nested blocks, and branches to the outermost filling
    // the module size limit.
    let depth = 1_000;
    let per_branch = "br $b0\n".len();
    let branches = (SandboxLimits::ABI_V1.max_module_bytes - 30 * depth - 200) / per_branch;
    let widest = label_search(depth, branches);
    assert!(widest.len() <= SandboxLimits::ABI_V1.max_module_bytes);
    let start = Instant::now();
    let result = WasmModule::from_bytes(&engine, widest.as_bytes());
    eprintln!(
        "{depth} blocks, {branches} branches ({} bytes): {:.2} s: {:?}",
        widest.len(),
        start.elapsed().as_secs_f64(),
        result.as_ref().err()
    );
    assert!(
        !matches!(result, Err(ModuleError::CompilationBound { .. })),
        "the widest text within the limits went over the 1 s bound"
    );
}

#[test]
fn a_compilation_over_the_address_space_bound_is_the_module_s_verdict() {
    // Four functions of 36 000 multiplications need about 230 MB to compile; the PID compiles
    // in under 120 MiB of address space (the worker's own program included).
    let bounds = CompileBounds {
        address_space_bytes: 200 << 20,
        ..CompileBounds::ABI_V1
    };
    let engine = isolated(bounds);
    WasmModule::from_bytes(&engine, PID_WAT.as_bytes()).expect("the PID compiles within the bound");
    let e = WasmModule::from_bytes(&engine, arithmetic(4, 36_000).as_bytes()).unwrap_err();
    assert_eq!(
        e,
        ModuleError::CompilationBound {
            bound: "200 MiB of address space".into()
        }
    );
}

#[test]
fn a_worker_that_cannot_be_started_is_the_judge_s_failure_never_a_verdict() {
    let broken = CompileWorker {
        program: "/nonexistent/armbench".into(),
        bounds: CompileBounds::ABI_V1,
    };
    let engine = WasmEngine::with_worker(SandboxLimits::ABI_V1, Some(broken)).unwrap();
    let e = WasmModule::from_bytes(&engine, PID_WAT.as_bytes()).unwrap_err();
    assert!(e.is_host_failure(), "{e}");
    assert!(
        e.to_string().starts_with("internal error of the judge"),
        "{e}"
    );
}

/// The issue's batch: compile bombs among normal entries. Every bomb gets its verdict, the
/// normal ones are ranked, and a rerun judges nothing and writes the same leaderboard.
#[test]
fn a_batch_with_bombs_among_normal_entries_ranks_the_normal_ones_and_reuses_every_verdict() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let entry = |id: &str, file: &str, bytes: &[u8]| {
        let dir = entries.join(id);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(file), bytes).unwrap();
        std::fs::write(
            dir.join("entry.json"),
            format!(r#"{{"name": "{id}", "r1": "{file}"}}"#),
        )
        .unwrap();
    };
    entry("pid-a", "c.wat", PID_WAT.as_bytes());
    entry(
        "pid-b",
        "c.wat",
        PID_WAT
            .replace("(f64.const 12)", "(f64.const 11)")
            .as_bytes(),
    );
    // The issue's bombs: 1000 nested loops over 40 000 locals; a million functions; 1 MB of
    // arithmetic over four functions (within every limit: compiled and judged; its step is
    // `u = y`).
    let mut nested = String::from(
        "(module (func (export \"armbench_abi_version\") (result i32) (i32.const 1)) (func (export \"step\") (param f64) (result f64) (local",
    );
    nested.push_str(&" f64".repeat(40_000));
    nested.push(')');
    nested.push_str(&"(loop ".repeat(1000));
    nested.push_str(&")".repeat(1000));
    nested.push_str(" (local.get 0)))");
    entry("bomb-loops", "c.wat", nested.as_bytes());
    let mut functions = String::from(
        "(module (func (export \"armbench_abi_version\") (result i32) (i32.const 1)) (func (export \"step\") (param f64) (result f64) (local.get 0))",
    );
    functions.push_str(&"(func)".repeat(1_000_000));
    functions.push(')');
    entry("bomb-functions", "c.wat", functions.as_bytes());
    entry("bomb-arithmetic", "c.wat", arithmetic(4, 36_000).as_bytes());
    let out = tmp.path().join("out");
    let batch = || {
        let start = Instant::now();
        let output = Command::new(env!("CARGO_BIN_EXE_armbench"))
            .args([
                "batch",
                entries.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--no-noise",
                "--no-traces",
            ])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
        assert!(output.status.success(), "{stderr}");
        eprintln!("batch in {:.1?}", start.elapsed());
        (
            String::from_utf8_lossy(&output.stdout).into_owned(),
            stderr,
            std::fs::read(out.join("leaderboard.json")).unwrap(),
        )
    };
    let (first, stderr, board) = batch();
    eprintln!("{stderr}{first}");
    let doc: serde_json::Value = serde_json::from_slice(&board).unwrap();
    let rows = doc["entries"].as_array().unwrap();
    let verdict = |id: &str| {
        let row = rows
            .iter()
            .find(|r| r["id"] == id)
            .unwrap_or_else(|| panic!("{id} missing"));
        (row["verdict"].as_str().unwrap().to_owned(), row.to_string())
    };
    for id in ["pid-a", "pid-b"] {
        assert_eq!(verdict(id).0, "valid", "{}", verdict(id).1);
    }
    for (id, words) in [
        ("bomb-loops", "locals"),
        ("bomb-functions", "functions"),
        ("bomb-arithmetic", "unstable"),
    ] {
        let (v, row) = verdict(id);
        assert_ne!(v, "valid", "{row}");
        assert!(row.contains(words), "{id}: {row}");
    }
    let (again, _, board_again) = batch();
    assert!(again.contains("0 judged"), "{again}");
    assert_eq!(board, board_again, "the same leaderboard, byte for byte");
}
