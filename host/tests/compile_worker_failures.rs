//! The compile worker's failures that are the machine's, not the module's (its own test binary:
//! these tests kill this process's workers and look at its signal dispositions). A worker
//! killed from outside is retried once; killed twice, it is the judge's internal error, with
//! its own exit code, and a resumed batch judges that entry alone. A judge started with
//! `SIGXCPU` ignored still gets the CPU-time bound as a verdict, one started with `SIGCHLD`
//! ignored can still wait for its workers, and a worker dies with its judge.

use std::path::Path;
use std::process::{Command, Output};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use armbench::exit_code;
use armbench::sandbox::{
    CompileBounds, CompileWorker, ModuleError, SandboxLimits, WORKER_ARG, WasmEngine, WasmModule,
};

#[allow(dead_code)]
mod common {
    pub mod compile_bombs;
}
use common::compile_bombs::arithmetic;

const ARMBENCH: &str = env!("CARGO_BIN_EXE_armbench");
const PID_WAT: &str = include_str!("../../sample-controllers/pid-wat/pid.wat");

/// Linux reports a process's CPU time in `/proc` in ticks of 1/100 s (`USER_HZ`).
const TICKS_PER_S: f64 = 100.0;

/// A process as `/proc/PID/stat` shows it: its parent, state and CPU time.
struct Stat {
    parent: u32,
    state: char,
    cpu_time_s: f64,
    children_cpu_time_s: f64,
}

fn stat(pid: u32) -> Option<Stat> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name is in parentheses and may hold anything: the fields follow the last one.
    let fields: Vec<&str> = text[text.rfind(')')? + 1..].split_whitespace().collect();
    let number = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
    Some(Stat {
        state: fields.first()?.chars().next()?,
        parent: fields.get(1)?.parse().ok()?,
        cpu_time_s: (number(11)? + number(12)?) / TICKS_PER_S,
        children_cpu_time_s: (number(13)? + number(14)?) / TICKS_PER_S,
    })
}

/// Whether `pid` has ended (gone, or a zombie waiting for a parent that does not reap it).
fn ended(pid: u32) -> bool {
    stat(pid).is_none_or(|s| matches!(s.state, 'Z' | 'X'))
}

/// The running compile workers (job `compile`: binary to machine code) whose parent is `parent`.
fn compile_workers(parent: u32) -> Vec<(u32, Stat)> {
    let Ok(dir) = std::fs::read_dir("/proc") else { return Vec::new() };
    dir.filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter_map(|pid| {
            let stat = stat(pid).filter(|s| s.parent == parent && !matches!(s.state, 'Z' | 'X'))?;
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
            let args: Vec<&[u8]> = cmdline.split(|&b| b == 0).collect();
            (args.get(1) == Some(&WORKER_ARG.as_bytes()) && args.get(2) == Some(&&b"compile"[..]))
                .then_some((pid, stat))
        })
        .collect()
}

/// Kills with SIGKILL, from outside as the OOM killer does, the first `count` compile workers of
/// `parent` once each has used `busy_s` of CPU (so that a quick compilation, a PID's, is left
/// alone); stops when `stop` is set. Returns how many it killed.
fn kill_workers(parent: u32, count: usize, busy_s: f64, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<usize> {
    std::thread::spawn(move || {
        let mut killed = Vec::new();
        while killed.len() < count && !stop.load(Ordering::Relaxed) {
            for (pid, stat) in compile_workers(parent) {
                if killed.len() < count && !killed.contains(&pid) && stat.cpu_time_s >= busy_s {
                    let status = Command::new("kill").args(["-KILL", &pid.to_string()]).status().unwrap();
                    assert!(status.success(), "kill -KILL {pid}");
                    killed.push(pid);
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        killed.len()
    })
}

/// Runs `armbench ARGS` while [`kill_workers`] kills `kills` of its compile workers.
fn armbench_killing(args: &[&str], kills: usize) -> (Output, usize) {
    let child = Command::new(ARMBENCH)
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let killer = kill_workers(child.id(), kills, 0.1, stop.clone());
    let output = child.wait_with_output().unwrap();
    stop.store(true, Ordering::Relaxed);
    let killed = killer.join().unwrap();
    (output, killed)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn worker(bounds: CompileBounds) -> CompileWorker {
    CompileWorker { program: ARMBENCH.into(), bounds }
}

/// One function of 36 000 multiplications: about 1.5 s of CPU to compile, far within the ABI's
/// bound, so that a worker can be caught at work (the PID's worker takes under 10 ms).
fn slow_module() -> String {
    arithmetic(1, 36_000)
}

#[test]
fn a_worker_killed_from_outside_once_is_retried_and_the_module_compiles() {
    let engine = WasmEngine::with_worker(SandboxLimits::ABI_V1, Some(worker(CompileBounds::ABI_V1))).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let killer = kill_workers(std::process::id(), 1, 0.1, stop.clone());
    let mut retried = Vec::new();
    let module = WasmModule::from_bytes_noting_retries(&engine, slow_module().as_bytes(), &mut retried);
    stop.store(true, Ordering::Relaxed);
    assert_eq!(killer.join().unwrap(), 1, "one worker was killed");
    let module = module.expect("the retry compiles it");
    assert_eq!(module.instantiate_controller().map(|_| ()), Ok(()));
    assert_eq!(retried.len(), 1, "{retried:?}");
    assert!(retried[0].message.starts_with("the compile worker was killed from outside (SIGKILL"), "{}", retried[0]);
}

#[test]
fn a_batch_whose_worker_is_killed_twice_exits_with_the_internal_error_code_and_a_resume_judges_that_entry_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    for (id, module) in [("pid", PID_WAT.to_owned()), ("slow", slow_module())] {
        std::fs::create_dir_all(entries.join(id)).unwrap();
        std::fs::write(entries.join(id).join("c.wat"), module).unwrap();
        std::fs::write(entries.join(id).join("entry.json"), format!(r#"{{"name": "{id}", "r1": "c.wat"}}"#)).unwrap();
    }
    let out = tmp.path().join("out");
    let args = ["batch", entries.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-noise", "--no-traces"];
    let line = |stderr: &str, id: &str| {
        stderr.lines().find(|l| l.contains(&format!("] {id}: "))).unwrap_or_else(|| panic!("no line for {id}: {stderr}")).to_owned()
    };

    // Killed, and killed again on its retry: the judge's failure.
    let (first, killed) = armbench_killing(&args, 2);
    let (stdout, stderr) = (text(&first.stdout), text(&first.stderr));
    assert_eq!(killed, 2, "{stderr}");
    assert_eq!(first.status.code(), Some(exit_code::INTERNAL_ERROR), "{stderr}{stdout}");
    assert!(line(&stderr, "pid").contains("K_total"), "{stderr}");
    let slow = line(&stderr, "slow");
    assert!(slow.contains("not judged: internal error: R1=R2 c.wat: internal error of the judge"), "{slow}");
    assert!(slow.contains("killed from outside (SIGKILL"), "{slow}");
    assert!(slow.contains(", and again when retried: the compile worker was killed from outside"), "{slow}");
    assert!(stdout.contains("2 judged, 0 reused"), "{stdout}");
    assert!(stdout.contains("; 1 internal error of the judge, recorded without a verdict and judged again when the batch is run again (slow); leaderboard "), "{stdout}");
    assert!(out.join("leaderboard.json").is_file(), "every other entry is kept");
    let result: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("results/slow.json")).unwrap()).unwrap();
    assert_eq!(result["verdict"], "not_judged", "{result}");
    assert!(result["entry"]["manifest_sha256"].is_null(), "no hashes, so never reused: {result}");

    // The resume judges the failed entry alone; its worker is killed once, and the retry
    // compiles it.
    let (second, killed) = armbench_killing(&args, 1);
    let (stdout, stderr) = (text(&second.stdout), text(&second.stderr));
    assert_eq!(killed, 1, "{stderr}");
    assert_eq!(second.status.code(), Some(exit_code::VALID), "{stderr}{stdout}");
    assert!(stdout.contains("1 judged, 1 reused"), "{stdout}");
    assert!(!stdout.contains("internal error"), "{stdout}");
    assert!(line(&stderr, "pid").ends_with("[reused]"), "{stderr}");
    let slow = line(&stderr, "slow");
    assert!(slow.contains("requirement missed"), "{slow}");
    assert!(
        slow.contains(" [compile worker retried after: R1=R2 c.wat: the compile worker was killed from outside (SIGKILL, as the OOM killer sends) after "),
        "{slow}"
    );

    // The verdict the retry reached is recorded like any other.
    let third = Command::new(ARMBENCH).args(args).output().unwrap();
    assert_eq!(third.status.code(), Some(exit_code::VALID));
    assert!(text(&third.stdout).contains("0 judged, 2 reused"), "{}", text(&third.stdout));
}

#[test]
fn a_judge_whose_worker_is_killed_twice_exits_with_the_internal_error_code() {
    let tmp = tempfile::tempdir().unwrap();
    let module = tmp.path().join("slow.wat");
    std::fs::write(&module, slow_module()).unwrap();
    let (output, killed) = armbench_killing(&["judge", module.to_str().unwrap(), "--no-noise", "--fast"], 2);
    let stderr = text(&output.stderr);
    assert_eq!(killed, 2, "{stderr}");
    assert_eq!(output.status.code(), Some(exit_code::INTERNAL_ERROR), "{stderr}");
    assert!(stderr.contains("internal error of the judge, not a fault of the module (in compilation)"), "{stderr}");
    assert!(stderr.contains(", and again when retried: "), "{stderr}");
    assert!(output.stdout.is_empty(), "no verdict, no report: {}", text(&output.stdout));
}

const XCPU_IGNORED: &str = "ARMBENCH_TEST_SIGXCPU_IGNORED";

/// A judge started as `trap '' XCPU` starts it: the test runs itself again in such a process.
#[test]
fn a_judge_started_with_sigxcpu_ignored_still_gets_the_cpu_time_bound_as_a_verdict() {
    if std::env::var_os(XCPU_IGNORED).is_none() {
        let output = Command::new("sh")
            .args(["-c", "trap '' XCPU; exec \"$0\" \"$@\""])
            .arg(std::env::current_exe().unwrap())
            .args(["--exact", "a_judge_started_with_sigxcpu_ignored_still_gets_the_cpu_time_bound_as_a_verdict", "--nocapture"])
            .env(XCPU_IGNORED, "1")
            .output()
            .unwrap();
        let all = format!("{}{}", text(&output.stdout), text(&output.stderr));
        eprintln!("{all}");
        assert!(output.status.success(), "{all}");
        assert!(all.contains("1 passed"), "the test ran in the process with SIGXCPU ignored: {all}");
        return;
    }
    // The premise: SIGXCPU (24) is ignored in this process, and so in whatever it starts.
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let ignored = status.lines().find_map(|l| l.strip_prefix("SigIgn:")).unwrap().trim();
    assert_ne!(u64::from_str_radix(ignored, 16).unwrap() & (1 << (24 - 1)), 0, "SigIgn: {ignored}");

    // The binary first (the text worker's CPU time would blur the measure below): four
    // functions of 36 000 multiplications compile in 5–7 s, over a bound of 1 s.
    let binary = binary_of(&arithmetic(4, 36_000));
    let bounds = CompileBounds { cpu_time_s: 1, ..CompileBounds::ABI_V1 };
    let engine = WasmEngine::with_worker(SandboxLimits::ABI_V1, Some(worker(bounds))).unwrap();
    let before = stat(std::process::id()).unwrap().children_cpu_time_s;
    let e = WasmModule::from_bytes(&engine, &binary).unwrap_err();
    let worker_cpu_s = stat(std::process::id()).unwrap().children_cpu_time_s - before;
    eprintln!("the worker stopped after {worker_cpu_s:.2} s of CPU time: {e}");
    assert_eq!(e, ModuleError::CompilationBound { bound: "1 s of CPU time".into() });
    // Stopped by the soft limit's SIGXCPU (here after 1.2 s of CPU, with wasmtime's threads),
    // not by the hard limit's SIGKILL, which the kernel sends at 2 s at the earliest.
    assert!(worker_cpu_s < 1.9, "the worker ran for {worker_cpu_s:.2} s of CPU");
}

/// A judge started with `SIGCHLD` ignored (inherited across exec), whose children the kernel
/// would reap unasked, still waits for its workers.
#[test]
fn a_judge_started_with_sigchld_ignored_still_compiles_in_its_workers() {
    let pid = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sample-controllers/pid-wat/pid.wat");
    let output = Command::new("env")
        .args(["--ignore-signal=CHLD", ARMBENCH, "inspect", pid.to_str().unwrap()])
        .output()
        .unwrap();
    let (stdout, stderr) = (text(&output.stdout), text(&output.stderr));
    assert_eq!(output.status.code(), Some(exit_code::VALID), "{stdout}{stderr}");
    assert!(stdout.contains("verdict: accepted (ABI version 1)"), "{stdout}{stderr}");
}

/// `armbench inspect` tells the judge's failure from a refused module by its exit code too.
#[test]
fn an_inspection_the_judge_failed_exits_with_the_internal_error_code() {
    let tmp = tempfile::tempdir().unwrap();
    let module = tmp.path().join("slow.wat");
    std::fs::write(&module, slow_module()).unwrap();
    let (output, killed) = armbench_killing(&["inspect", module.to_str().unwrap()], 2);
    let stdout = text(&output.stdout);
    assert_eq!(killed, 2, "{stdout}");
    assert_eq!(output.status.code(), Some(exit_code::INTERNAL_ERROR), "{stdout}");
    assert!(stdout.contains("internal error of the judge"), "{stdout}");
}

/// WebAssembly text to its binary, by the worker's own job (the tests have no `wat` of their
/// own).
fn binary_of(wat: &str) -> Vec<u8> {
    use std::io::Write;
    let mut child = Command::new(ARMBENCH)
        .args([WORKER_ARG, "text", "0", "0"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(wat.as_bytes()).unwrap();
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success());
    let (&tag, binary) = output.stdout.split_first().unwrap();
    assert_eq!(tag, 0, "the worker's answer: {}", text(binary));
    binary.to_vec()
}

#[test]
fn a_worker_dies_with_its_judge() {
    let tmp = tempfile::tempdir().unwrap();
    let module = tmp.path().join("slow.wat");
    // About 5–7 s of CPU to compile: the worker would go on long after its judge.
    std::fs::write(&module, arithmetic(4, 36_000)).unwrap();
    let mut judge = Command::new(ARMBENCH)
        .args(["judge", module.to_str().unwrap(), "--no-noise"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let worker = loop {
        if let Some((pid, _)) = compile_workers(judge.id()).into_iter().next() {
            break pid;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "no compile worker started");
        std::thread::sleep(Duration::from_millis(5));
    };
    judge.kill().unwrap();
    judge.wait().unwrap();
    let killed = Instant::now();
    while !ended(worker) && killed.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let alive = !ended(worker);
    if alive {
        // Not left behind for the rest of the suite.
        let _ = Command::new("kill").args(["-KILL", &worker.to_string()]).status();
    }
    assert!(!alive, "the worker {worker} still ran {:.1?} after its judge was killed", killed.elapsed());
}
