//! Compilation in a child process under CPU-time and address-space limits: the backstop behind
//! the structural limits.
//!
//! The structural limits ([`super::StructuralLimits`]) are the first line: deterministic, read
//! before compiling, refusing every bomb we know of in milliseconds. But the compiler's cost is
//! not a sum of the counts they bound (8 MiB of plain `call`s compiled for 30–49 s in 1.5 GB),
//! and the text parser has a quadratic case of its own. So a judge process registers a
//! [`CompileWorker`] (the `armbench` command line registers itself): every module is then
//! turned from text into a binary, and compiled, in a fresh child process under
//! [`CompileBounds`], and comes back as wasmtime's serialised form of the compiled module.
//!
//! A child that goes over its CPU time or address space is the module's verdict,
//! [`ModuleError::CompilationBound`] — recorded like any refusal, so a resumed batch does not
//! compile it again. Anything else that goes wrong with the child (it cannot be started, it is
//! killed from outside, as by the OOM killer, it panics, it stalls past the wall-clock backstop)
//! is the machine's: the child is started once more, and a second such failure is the judge's
//! [`HostError`], never a verdict. A retry that succeeded is reported to the caller, so that a
//! batch can say so.
//!
//! The child is made to depend on nothing the judge inherited: it gets the default action for
//! `SIGXCPU` (a judge started with it ignored would otherwise hand its children a CPU bound
//! that does not stop them), and it dies with the thread that started it (a judge killed
//! mid-compilation leaves no worker running on). A judge started with `SIGCHLD` ignored gets
//! it back to its default, or it could never wait for a worker.
//!
//! Why the parent may trust the child's output: the child is this very program, with the same
//! wasmtime, the same engine settings and the same processor (wasmtime's deserialisation checks
//! the version, the settings and the target, and refuses a mismatch); it writes only the bytes
//! wasmtime's own compiler produced. Compiling in the judge's process would trust that
//! compiler to the same degree.

use std::ffi::OsString;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use super::controller::HostError;
use super::engine::WasmEngine;
use super::limits::SandboxLimits;
use super::module::{ModuleError, PHASE_COMPILATION, one_line};

/// The first argument that makes a program that calls [`compile_worker_main`] act as the worker.
pub const WORKER_ARG: &str = "__armbench-compile-worker";

/// The bounds one compilation runs under (per child: text to binary, and binary to machine
/// code, each get their own).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CompileBounds {
    /// CPU time of the child, whole seconds (`RLIMIT_CPU`).
    pub cpu_time_s: u64,
    /// Address space of the child (`RLIMIT_AS`): every allocation past it fails.
    pub address_space_bytes: u64,
}

impl CompileBounds {
    /// The bounds of ABI version 1 (`controller-abi/README.md` §5): far above what any module
    /// within the structural limits has been measured to need (the slowest we could make, four
    /// functions of 256 KiB of `f64` arithmetic, took 5.0–6.9 s and 230 MB).
    pub const ABI_V1: CompileBounds = CompileBounds {
        cpu_time_s: armbench_controller_abi::limits::COMPILE_CPU_TIME_S,
        address_space_bytes: armbench_controller_abi::limits::COMPILE_ADDRESS_SPACE_BYTES,
    };

    /// The wall clock the parent allows before it gives up on a child: a child that uses
    /// less CPU than its bound but takes far longer is stalled or starved, which is the
    /// machine's problem.
    fn wall_clock(&self) -> Duration {
        Duration::from_secs(self.cpu_time_s * 4 + 30)
    }
}

/// How to start a worker: a program that calls [`compile_worker_main`] when its first argument
/// is [`WORKER_ARG`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CompileWorker {
    pub program: PathBuf,
    pub bounds: CompileBounds,
}

impl CompileWorker {
    /// This very program as the worker (its `main` must dispatch [`WORKER_ARG`]).
    pub fn current_exe(bounds: CompileBounds) -> std::io::Result<Self> {
        Ok(CompileWorker {
            program: std::env::current_exe()?,
            bounds,
        })
    }
}

static WORKER: OnceLock<CompileWorker> = OnceLock::new();

/// Makes every [`WasmEngine`] of this process compile in a child process. Call it once, at the
/// start of `main`, before the first engine is made; a second call is refused (the first
/// stays). Without it, engines compile in the process itself (libraries, tests).
pub fn isolate_compilation(worker: CompileWorker) -> Result<(), CompileWorker> {
    WORKER.set(worker)
}

pub(crate) fn registered_worker() -> Option<&'static CompileWorker> {
    WORKER.get()
}

/// What the parent asks of a child.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Job {
    /// WebAssembly text to its binary.
    TextToBinary,
    /// A binary to wasmtime's serialised compiled module.
    Compile,
}

impl Job {
    fn arg(self) -> &'static str {
        match self {
            Job::TextToBinary => "text",
            Job::Compile => "compile",
        }
    }
}

/// The child's answer, first byte of its output.
const REPLY_OK: u8 = 0;
const REPLY_NOT_WASM: u8 = 1;
const REPLY_INVALID: u8 = 2;
const REPLY_HOST: u8 = 3;
/// The child ran into its address-space bound in a place that reports it as an error rather
/// than aborting (an `mmap` of wasmtime's).
const REPLY_ADDRESS_SPACE: u8 = 4;

/// Runs `job` on `bytes` in a child. `Ok` holds the child's output bytes.
///
/// A failure of the machine ([`ModuleError::Host`]: a stall, a kill from outside, a crash) is
/// tried once more: one OOM kill under a loaded machine says nothing about the module. When the
/// second attempt decides (a result, or a verdict), the first failure is pushed to `retried`;
/// when it fails the same way, the error names both attempts.
pub(crate) fn run_in_child(
    worker: &CompileWorker,
    limits: &SandboxLimits,
    job: Job,
    bytes: &[u8],
    retried: &mut Vec<HostError>,
) -> Result<Vec<u8>, ModuleError> {
    let first = match attempt(worker, limits, job, bytes) {
        Err(ModuleError::Host(first)) => first,
        decided => return decided,
    };
    match attempt(worker, limits, job, bytes) {
        Err(ModuleError::Host(second)) => Err(ModuleError::Host(HostError {
            phase: PHASE_COMPILATION,
            message: format!(
                "{}, and again when retried: {}",
                first.message, second.message
            ),
        })),
        decided => {
            retried.push(first);
            decided
        }
    }
}

/// One child for `job`: its answer, the module's verdict, or the machine's failure.
fn attempt(
    worker: &CompileWorker,
    limits: &SandboxLimits,
    job: Job,
    bytes: &[u8],
) -> Result<Vec<u8>, ModuleError> {
    let host = |message: String| {
        ModuleError::Host(HostError {
            phase: PHASE_COMPILATION,
            message: one_line(&message),
        })
    };
    let bounds = worker.bounds;
    let_children_be_waited_for();
    let mut command = Command::new(&worker.program);
    command
        .arg(WORKER_ARG)
        .arg(job.arg())
        .arg(limits.max_wasm_stack_bytes.to_string())
        .arg(limits.max_memory_bytes.to_string())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .env_clear();
    confine(&mut command, bounds);
    let mut child = command.spawn().map_err(|e| {
        host(format!(
            "cannot start the compile worker {}: {e}",
            worker.program.display()
        ))
    })?;
    // Feed and drain on threads of their own, and watch the clock here: either pipe can fill
    // while the other waits, and a stalled child must not hold the judge.
    let mut stdin = child.stdin.take().expect("piped");
    let mut stdout = child.stdout.take().expect("piped");
    let deadline = Instant::now() + bounds.wall_clock();
    let (ended, output) = std::thread::scope(|scope| {
        scope.spawn(move || {
            // A write error only means the child stopped reading: its status says why.
            let _ = stdin.write_all(bytes);
        });
        let reader = scope.spawn(move || {
            let mut out = Vec::new();
            stdout.read_to_end(&mut out).map(|_| out)
        });
        let ended = loop {
            match try_wait(&mut child) {
                Ok(Some(ended)) => break Ok(ended),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(2))
                }
                Ok(None) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    break Err(format!(
                        "the compile worker stalled past {} s of wall clock",
                        bounds.wall_clock().as_secs()
                    ));
                }
                Err(e) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    break Err(format!("waiting for the compile worker: {e}"));
                }
            }
        };
        (
            ended,
            reader
                .join()
                .unwrap_or_else(|_| Err(std::io::Error::other("reader panicked"))),
        )
    });
    let Ended { status, cpu_time } = ended.map_err(host)?;
    match bound_hit(&status, cpu_time, bounds) {
        Some(Bound::CpuTime) => {
            return Err(ModuleError::CompilationBound {
                bound: format!("{} s of CPU time", bounds.cpu_time_s),
            });
        }
        Some(Bound::AddressSpace) => {
            return Err(address_space_hit(bounds, available_memory_bytes()));
        }
        None => {}
    }
    let output = output.map_err(|e| host(format!("reading the compile worker's answer: {e}")))?;
    if !status.success() {
        return Err(host(failure(&status, cpu_time)));
    }
    let Some((&tag, payload)) = output.split_first() else {
        return Err(host("the compile worker answered nothing".into()));
    };
    let text = || String::from_utf8_lossy(payload).into_owned();
    match tag {
        REPLY_OK => Ok(payload.to_vec()),
        REPLY_NOT_WASM => Err(ModuleError::NotWasm { reason: text() }),
        REPLY_INVALID => Err(ModuleError::Invalid { reason: text() }),
        REPLY_ADDRESS_SPACE => Err(address_space_hit(bounds, available_memory_bytes())),
        REPLY_HOST => Err(host(text())),
        other => Err(host(format!(
            "the compile worker answered with unknown tag {other}"
        ))),
    }
}

/// A child that failed to allocate: the module's verdict when the machine had room for the whole
/// bound (so the bound is what refused it), the judge's failure when it did not (a machine short
/// of memory fails allocations below the bound too, and that must never be cached as a verdict).
fn address_space_hit(bounds: CompileBounds, available: Option<u64>) -> ModuleError {
    match available {
        Some(available) if available < bounds.address_space_bytes => ModuleError::Host(HostError {
            phase: PHASE_COMPILATION,
            message: format!(
                "the compile worker ran out of memory with only {} MiB available on the machine, \
                 less than its bound of {} MiB",
                available >> 20,
                bounds.address_space_bytes >> 20
            ),
        }),
        _ => ModuleError::CompilationBound {
            bound: format!("{} MiB of address space", bounds.address_space_bytes >> 20),
        },
    }
}

/// `MemAvailable` of `/proc/meminfo`, if the system says.
fn available_memory_bytes() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// A bound the child ran into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Bound {
    CpuTime,
    AddressSpace,
}

/// How a child ended, and the CPU time it had used by then.
#[derive(Debug, Clone, Copy)]
struct Ended {
    status: std::process::ExitStatus,
    cpu_time: Duration,
}

/// The child's status once it has ended, with its CPU time (user and system) as the kernel
/// counted it for `RLIMIT_CPU`: reaped with `wait4`, which reports both at once.
#[cfg(unix)]
fn try_wait(child: &mut std::process::Child) -> std::io::Result<Option<Ended>> {
    use std::os::unix::process::ExitStatusExt;
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: plain memory for the kernel to fill in.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our own child, not reaped yet (the caller stops asking once it is).
    match unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) } {
        0 => Ok(None),
        -1 => match std::io::Error::last_os_error() {
            e if e.kind() == std::io::ErrorKind::Interrupted => Ok(None),
            e => Err(e),
        },
        _ => {
            let time = |t: libc::timeval| {
                Duration::from_secs(t.tv_sec as u64) + Duration::from_micros(t.tv_usec as u64)
            };
            Ok(Some(Ended {
                status: std::process::ExitStatus::from_raw(status),
                cpu_time: time(usage.ru_utime) + time(usage.ru_stime),
            }))
        }
    }
}

#[cfg(not(unix))]
fn try_wait(child: &mut std::process::Child) -> std::io::Result<Option<Ended>> {
    Ok(child.try_wait()?.map(|status| Ended {
        status,
        cpu_time: Duration::ZERO,
    }))
}

/// Which bound, if any, ended the child. `SIGXCPU` is the CPU-time bound (the soft limit,
/// whose default action the child is given whatever the judge inherited); `SIGKILL` is the
/// CPU-time bound too when the child had used its CPU time, as the kernel's hard limit a second
/// later kills a child that `SIGXCPU` did not stop, and a kill from outside (the OOM killer)
/// otherwise. `SIGABRT` is an allocation that failed (Rust's allocation-failure handler
/// aborts; the worker's own code has no other abort).
#[cfg(unix)]
fn bound_hit(
    status: &std::process::ExitStatus,
    cpu_time: Duration,
    bounds: CompileBounds,
) -> Option<Bound> {
    use std::os::unix::process::ExitStatusExt;
    match status.signal()? {
        libc::SIGXCPU => Some(Bound::CpuTime),
        libc::SIGKILL if cpu_time >= Duration::from_secs(bounds.cpu_time_s) => {
            Some(Bound::CpuTime)
        }
        libc::SIGABRT => Some(Bound::AddressSpace),
        _ => None,
    }
}

#[cfg(not(unix))]
fn bound_hit(_: &std::process::ExitStatus, _: Duration, _: CompileBounds) -> Option<Bound> {
    None
}

/// A child that ended badly but not by a bound, in words: whether it was killed or crashed,
/// and how far it had come.
fn failure(status: &std::process::ExitStatus, cpu_time: Duration) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if status.signal() == Some(libc::SIGKILL) {
            return format!(
                "the compile worker was killed from outside (SIGKILL, as the OOM killer sends) \
                 after {:.1} s of CPU time",
                cpu_time.as_secs_f64()
            );
        }
        if status.signal().is_some() {
            return format!(
                "the compile worker died ({status}) after {:.1} s of CPU time",
                cpu_time.as_secs_f64()
            );
        }
    }
    let _ = cpu_time;
    format!("the compile worker failed ({status})")
}

/// Undoes an inherited `SIGCHLD` ignored (dispositions that ignore survive exec): under it the
/// kernel reaps this process's children itself, waiting for a worker fails (`ECHILD`), and
/// every compilation would be the judge's failure. Nothing in the judge relies on children
/// being reaped unasked.
#[cfg(unix)]
fn let_children_be_waited_for() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // SAFETY: reads the disposition into plain memory, and replaces an ignored one with
        // the default (which for SIGCHLD does nothing but keep children waitable).
        unsafe {
            let mut current: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(libc::SIGCHLD, std::ptr::null(), &mut current) == 0
                && current.sa_sigaction == libc::SIG_IGN
            {
                libc::signal(libc::SIGCHLD, libc::SIG_DFL);
            }
        }
    });
}

#[cfg(not(unix))]
fn let_children_be_waited_for() {}

/// The child's bounds and what it must not inherit, set between fork and exec.
#[cfg(unix)]
fn confine(command: &mut Command, bounds: CompileBounds) {
    use std::os::unix::process::CommandExt;
    let cpu = bounds.cpu_time_s;
    let address_space = bounds.address_space_bytes;
    // Taken before the fork: the child compares its parent with it.
    #[cfg(target_os = "linux")]
    let judge = std::process::id() as libc::pid_t;
    // SAFETY: the closure runs in the forked child before exec and calls only setrlimit,
    // signal, prctl, getppid and _exit, which are async-signal-safe; it allocates nothing and
    // touches no lock.
    unsafe {
        command.pre_exec(move || {
            let check = |ok: bool| {
                if ok {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            };
            let set = |resource, soft: u64, hard: u64| {
                let limit = libc::rlimit {
                    rlim_cur: soft as libc::rlim_t,
                    rlim_max: hard as libc::rlim_t,
                };
                check(libc::setrlimit(resource, &limit) == 0)
            };
            // The hard limit a second above the soft one: the kernel's SIGKILL is the backstop
            // should SIGXCPU not end the child.
            set(libc::RLIMIT_CPU, cpu, cpu + 1)?;
            set(libc::RLIMIT_AS, address_space, address_space)?;
            // A crash of the worker must not leave a core file of a contestant's module.
            set(libc::RLIMIT_CORE, 0, 0)?;
            // An ignored signal stays ignored across exec: a judge started under
            // `trap '' XCPU` would give the child a soft CPU limit that does nothing, and
            // every bound that fired would read as the hard limit's SIGKILL. (The mask of
            // blocked signals is emptied by the standard library before this runs; SIGPIPE
            // is set by the worker's own runtime.)
            for signal in [libc::SIGXCPU, libc::SIGXFSZ] {
                check(libc::signal(signal, libc::SIG_DFL) != libc::SIG_ERR)?;
            }
            // The worker dies with the thread that started it, which waits for it to the end
            // (an orphan would go on compiling for up to its whole CPU bound). A judge that
            // died between the fork and this call is not signalled: its child has been handed
            // to another parent already.
            #[cfg(target_os = "linux")]
            {
                check(libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) == 0)?;
                if libc::getppid() != judge {
                    libc::_exit(1);
                }
            }
            Ok(())
        });
    }
}

#[cfg(not(unix))]
fn confine(_: &mut Command, _: CompileBounds) {}

/// The worker's `main`: call it when the first argument is [`WORKER_ARG`] and exit with what
/// it returns. Reads the module from standard input and writes one reply to standard output.
pub fn compile_worker_main(args: &[OsString]) -> i32 {
    let reply = |tag: u8, payload: &[u8]| {
        let mut out = std::io::stdout().lock();
        let ok = out
            .write_all(&[tag])
            .and_then(|_| out.write_all(payload))
            .and_then(|_| out.flush());
        if ok.is_ok() { 0 } else { 1 }
    };
    let arg = |i: usize| args.get(i).and_then(|a| a.to_str());
    let number = |i: usize| arg(i).and_then(|a| a.parse::<usize>().ok());
    let (Some(job), Some(stack), Some(memory)) = (arg(0), number(1), number(2)) else {
        return reply(
            REPLY_HOST,
            b"the compile worker was started with bad arguments",
        );
    };
    let mut input = Vec::new();
    if let Err(e) = std::io::stdin().lock().read_to_end(&mut input) {
        return reply(
            REPLY_HOST,
            format!("the compile worker could not read its input: {e}").as_bytes(),
        );
    }
    match job {
        "text" => match wat::parse_bytes(&input) {
            Ok(binary) => reply(REPLY_OK, &binary),
            Err(e) => match super::module::text_error(&e) {
                ModuleError::NotWasm { reason } => reply(REPLY_NOT_WASM, reason.as_bytes()),
                other => reply(REPLY_INVALID, other.to_string().as_bytes()),
            },
        },
        "compile" => {
            let limits = SandboxLimits {
                max_wasm_stack_bytes: stack,
                max_memory_bytes: memory,
                ..SandboxLimits::ABI_V1
            };
            let engine = match wasmtime::Engine::new(&WasmEngine::config(&limits)) {
                Ok(engine) => engine,
                Err(e) => return reply(REPLY_HOST, one_line(&format!("{e:#}")).as_bytes()),
            };
            match engine.precompile_module(&input) {
                Ok(artifact) => reply(REPLY_OK, &artifact),
                // Under RLIMIT_AS a reservation that fails is the bound, not the machine.
                Err(e) if super::controller::is_host_failure(&e) => reply(REPLY_ADDRESS_SPACE, b""),
                Err(e) => reply(REPLY_INVALID, one_line(&format!("{e:#}")).as_bytes()),
            }
        }
        _ => reply(
            REPLY_HOST,
            b"the compile worker was asked for an unknown job",
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_sigkill_is_the_cpu_time_bound_only_once_the_child_has_used_its_cpu_time() {
        use std::os::unix::process::ExitStatusExt;
        let bounds = CompileBounds {
            cpu_time_s: 2,
            ..CompileBounds::ABI_V1
        };
        // A wait status of a child killed by a signal is the signal's number.
        let killed = |signal| std::process::ExitStatus::from_raw(signal);
        let cpu = Duration::from_secs_f64;
        let hit = |signal, s| bound_hit(&killed(signal), cpu(s), bounds);
        assert_eq!(hit(libc::SIGXCPU, 2.0), Some(Bound::CpuTime));
        // The hard limit's kill of a child that SIGXCPU did not stop.
        assert_eq!(hit(libc::SIGKILL, 3.0), Some(Bound::CpuTime));
        // The OOM killer's, or anyone's: the machine's, to be retried.
        assert_eq!(hit(libc::SIGKILL, 1.9), None);
        assert_eq!(hit(libc::SIGABRT, 0.1), Some(Bound::AddressSpace));
        assert_eq!(hit(libc::SIGSEGV, 0.1), None);
        assert_eq!(
            bound_hit(&std::process::ExitStatus::from_raw(1 << 8), cpu(5.0), bounds),
            None,
            "an exit code is never a bound"
        );
        assert_eq!(
            failure(&killed(libc::SIGKILL), cpu(0.42)),
            "the compile worker was killed from outside (SIGKILL, as the OOM killer sends) after 0.4 s of CPU time"
        );
        assert_eq!(
            failure(&killed(libc::SIGSEGV), cpu(0.42)),
            "the compile worker died (signal: 11 (SIGSEGV)) after 0.4 s of CPU time"
        );
    }

    #[test]
    fn a_failed_allocation_is_the_module_s_only_when_the_machine_had_room_for_the_bound() {
        let bounds = CompileBounds {
            address_space_bytes: 2 << 30,
            ..CompileBounds::ABI_V1
        };
        let verdict = ModuleError::CompilationBound {
            bound: "2048 MiB of address space".into(),
        };
        assert_eq!(address_space_hit(bounds, Some(8 << 30)), verdict);
        assert_eq!(address_space_hit(bounds, None), verdict);
        let short = address_space_hit(bounds, Some(1 << 30));
        assert!(short.is_host_failure(), "{short}");
        assert!(
            short.to_string().contains("only 1024 MiB available"),
            "{short}"
        );
    }
}
