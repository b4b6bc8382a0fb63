//! End-to-end tests of the judge on the sample controllers as built to WebAssembly. The tests
//! are in `tests/`; this library builds the modules they judge, once per test process.
//!
//! The build is `cargo build --release --target wasm32-unknown-unknown -p sample-pid
//! -p sample-filtered-pid` into a target directory of its own (`target/e2e-wasm`), so it never
//! waits on the lock of the `cargo test` that runs it. Two test binaries that build at once are
//! serialised by cargo's own lock on that directory; within one binary, a [`OnceLock`] builds
//! once for all threads. `scripts/build-sample-controllers.sh` stays the way to get the modules
//! for judging by hand (it copies them to `target/sample-controllers`).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::Instant;

const TARGET: &str = "wasm32-unknown-unknown";
/// The Rust samples (cdylib crates) and the module file each one builds.
const RUST_SAMPLES: [(&str, &str); 2] = [
    ("sample-pid", "sample_pid.wasm"),
    ("sample-filtered-pid", "sample_filtered_pid.wasm"),
];
/// The hand-written WebAssembly text sample, used as it is in the repository.
const WAT_SAMPLE: (&str, &str) = ("pid.wat", "sample-controllers/pid-wat/pid.wat");

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is inside the workspace")
        .to_path_buf()
}

/// The target directory of the wasm build: `e2e-wasm` inside the workspace's target
/// directory (`CARGO_TARGET_DIR` when set, as cargo passes it on to the tests).
pub fn wasm_target_dir() -> PathBuf {
    let target = match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) if !dir.is_empty() => {
            let dir = PathBuf::from(dir);
            if dir.is_absolute() {
                dir
            } else {
                workspace_root().join(dir)
            }
        }
        _ => workspace_root().join("target"),
    };
    target.join("e2e-wasm")
}

/// Builds the Rust samples for wasm32 (once per process) and returns the folder holding the
/// modules, or the one-line reason it could not.
fn built_modules() -> Result<&'static Path, &'static str> {
    static BUILT: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    BUILT
        .get_or_init(|| {
            let packages: Vec<&str> = RUST_SAMPLES.iter().flat_map(|&(p, _)| ["-p", p]).collect();
            let dir = build(&packages, "the sample controllers")?;
            for (package, file) in RUST_SAMPLES {
                if !dir.join(file).is_file() {
                    return Err(format!("{package} built, but {} is missing", dir.join(file).display()));
                }
            }
            Ok(dir)
        })
        .as_ref()
        .map(PathBuf::as_path)
        .map_err(String::as_str)
}

/// `cargo build --release --target wasm32-unknown-unknown ARGS` into [`wasm_target_dir`];
/// the folder of the built modules, or the one-line reason `what` could not be built.
fn build(args: &[&str], what: &str) -> Result<PathBuf, String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target_dir = wasm_target_dir();
    let started = Instant::now();
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(workspace_root())
        .args(["build", "--release", "--target", TARGET, "--target-dir"])
        .arg(&target_dir);
    cmd.args(args);
    // A build-dir set in a config would otherwise be shared with the outer cargo (and its lock).
    cmd.env("CARGO_BUILD_BUILD_DIR", &target_dir)
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("CARGO_BUILD_TARGET");
    let out = cmd.output().map_err(|e| {
        format!(
            "cannot run {} to build {what}: {e}",
            Path::new(&cargo).display()
        )
    })?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        let missing_target = stderr.contains("may not be installed")
            || stderr.contains("can't find crate for `core`")
            || stderr.contains("can't find crate for `std`");
        return Err(if missing_target {
            format!(
                "the {TARGET} target is not installed, so {what} cannot be built to \
                 WebAssembly: run `rustup target add {TARGET}`"
            )
        } else {
            format!(
                "building {what} for {TARGET} failed ({}); if the target is missing, run \
                 `rustup target add {TARGET}`; cargo said:\n{stderr}",
                out.status
            )
        });
    }
    let dir = target_dir.join(TARGET).join("release");
    eprintln!(
        "armbench-e2e: {what} built for {TARGET} in {:.1} s ({})",
        started.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(dir)
}

/// The sample module `file`: `sample_pid.wasm` or `sample_filtered_pid.wasm`, built here (the
/// first call in a process builds them), or `pid.wat`, the hand-written text in the
/// repository. Panics, with one line that says what to do, when they cannot be built.
pub fn sample_module(file: &str) -> PathBuf {
    if file == WAT_SAMPLE.0 {
        return workspace_root().join(WAT_SAMPLE.1);
    }
    assert!(
        RUST_SAMPLES.iter().any(|&(_, f)| f == file),
        "no sample module {file:?}: the samples are {}, {}",
        RUST_SAMPLES.map(|(_, f)| f).join(", "),
        WAT_SAMPLE.0
    );
    match built_modules() {
        Ok(dir) => dir.join(file),
        Err(why) => panic!("{why}"),
    }
}

/// The fixture controllers' modules (`tests/fixture-controllers`: rule-breakers and honest
/// controllers of other kinds, one example each), built here once per process.
pub const FIXTURE_MODULES: [&str; 7] =
    ["schedule_feedforward", "resync_clock", "noise_canceller", "quiet_in_t_noise", "lqg", "startup_ramp", "adaptive"];

/// The fixture module `name` (one of [`FIXTURE_MODULES`]), built on first use.
pub fn fixture_module(name: &str) -> PathBuf {
    static BUILT: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    assert!(FIXTURE_MODULES.contains(&name), "no fixture module {name:?}: they are {FIXTURE_MODULES:?}");
    let dir = BUILT
        .get_or_init(|| {
            build(&["-p", "armbench-fixture-controllers", "--examples"], "the fixture controllers")
                .map(|dir| dir.join("examples"))
        })
        .as_ref()
        .unwrap_or_else(|why| panic!("{why}"));
    let path = dir.join(format!("{name}.wasm"));
    assert!(path.is_file(), "the fixture controllers built, but {} is missing", path.display());
    path
}
