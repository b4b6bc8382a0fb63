//! The controller examples of controller-abi/README.md §9 in C, Zig and AssemblyScript: built
//! with the very commands the README shows, then judged. Each is the organisers' example PID
//! operation for operation, so each module must be accepted and score exactly what the native
//! `armbench_sdk::ExamplePid` scores: the same K_total, bit for bit, and the same requirements.
//!
//! The README is the single place of both the sources and the commands: the test asserts that
//! each file under controller-abi/examples/ appears in it verbatim as a code block, and runs
//! the `sh` block that follows each `<!-- language-example: NAME -->` marker with `sh -c`, in
//! a folder holding a copy of the source (target/toolchains/examples/NAME).
//!
//! The compilers are PyPI's `ziglang` (`python3 -m ziglang`, also the C compiler) and npm's
//! `assemblyscript` (`npx asc`), installed by scripts/install-language-toolchains.sh into
//! target/toolchains/; the commands run with target/toolchains/venv/bin and
//! target/toolchains/node_modules/.bin first on the PATH, and npm offline (no command here
//! may fetch anything). Without them a test is skipped with a note on stderr, unless `CI` or
//! `ARMBENCH_REQUIRE_TOOLCHAINS` is set: then it fails. The README's second C command (a
//! system `clang` with `wasm-ld`) is run only where both are on the PATH, never required.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::Instant;

use armbench::evaluation::{Entry, Evaluation, Judge, JudgeOptions};
use armbench::sandbox::{WasmEngine, WasmModule};
use armbench_sdk::ExamplePid;

/// A README example: its marker name, its source under controller-abi/examples/, and the
/// fence language of the README block that shows that source.
struct Example {
    name: &'static str,
    source: &'static str,
    fence: &'static str,
}

const C: Example = Example {
    name: "c",
    source: "c/controller.c",
    fence: "c",
};
const C_CLANG: Example = Example {
    name: "c-clang",
    source: "c/controller.c",
    fence: "c",
};
const ZIG: Example = Example {
    name: "zig",
    source: "zig/controller.zig",
    fence: "zig",
};
const ASSEMBLYSCRIPT: Example = Example {
    name: "assemblyscript",
    source: "assemblyscript/controller.ts",
    fence: "ts",
};
const ALL: [&Example; 4] = [&C, &C_CLANG, &ZIG, &ASSEMBLYSCRIPT];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is in the workspace")
        .into()
}

fn toolchains() -> PathBuf {
    root().join("target/toolchains")
}

fn readme() -> String {
    std::fs::read_to_string(root().join("controller-abi/README.md")).expect("README readable")
}

fn source_text(example: &Example) -> String {
    let path = root().join("controller-abi/examples").join(example.source);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The `sh` block after `<!-- language-example: NAME -->` in the README.
fn readme_command(readme: &str, name: &str) -> String {
    let marker = format!("<!-- language-example: {name} -->");
    let mut found = readme.match_indices(&marker);
    let (at, _) = found
        .next()
        .unwrap_or_else(|| panic!("README: no {marker}"));
    assert!(found.next().is_none(), "README: {marker} twice");
    let rest = readme[at + marker.len()..].trim_start();
    let body = rest
        .strip_prefix("```sh\n")
        .unwrap_or_else(|| panic!("README: {marker} is not followed by a ```sh block"));
    let end = body
        .find("\n```")
        .unwrap_or_else(|| panic!("README: the block of {marker} is not closed"));
    body[..end].to_string()
}

/// Whether a missing toolchain fails the test rather than skips it.
fn required_by() -> Vec<&'static str> {
    ["CI", "ARMBENCH_REQUIRE_TOOLCHAINS"]
        .into_iter()
        .filter(|var| {
            std::env::var_os(var).is_some_and(|v| !v.is_empty() && v != "0" && v != "false")
        })
        .collect()
}

/// Skips (returns false, with a note) or fails when `missing` is Some.
fn toolchain_present(example: &Example, missing: Option<String>, can_require: bool) -> bool {
    let Some(missing) = missing else { return true };
    let required = required_by();
    assert!(
        !can_require || required.is_empty(),
        "{}: {missing}: run scripts/install-language-toolchains.sh (required: {} set)",
        example.name,
        required.join(" and ")
    );
    let hint = if can_require {
        "run scripts/install-language-toolchains.sh; set CI or ARMBENCH_REQUIRE_TOOLCHAINS to \
         make this a failure"
    } else {
        "optional"
    };
    let _ = writeln!(
        std::io::stderr(),
        "note: skipped the {} example: {missing} ({hint})",
        example.name
    );
    false
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|dir| dir.join(program).is_file()))
}

fn search_path() -> std::ffi::OsString {
    let t = toolchains();
    let mut dirs = vec![t.join("venv/bin"), t.join("node_modules/.bin")];
    if let Some(p) = std::env::var_os("PATH") {
        dirs.extend(std::env::split_paths(&p));
    }
    std::env::join_paths(dirs).expect("PATH joins")
}

/// Builds `example` with its README command in target/toolchains/examples/NAME and returns the
/// module's path.
fn build(example: &Example) -> PathBuf {
    let command = readme_command(&readme(), example.name);
    let dir = toolchains().join("examples").join(example.name);
    std::fs::create_dir_all(&dir).unwrap();
    let file = Path::new(example.source).file_name().unwrap();
    std::fs::write(dir.join(file), source_text(example)).unwrap();
    let module = dir.join("controller.wasm");
    let _ = std::fs::remove_file(&module);
    let started = Instant::now();
    let out = Command::new("sh")
        .args(["-c", &command])
        .current_dir(&dir)
        .env("PATH", search_path())
        .env("npm_config_offline", "true")
        .env("npm_config_update_notifier", "false")
        .stdin(Stdio::null())
        .output()
        .expect("sh runs");
    assert!(
        out.status.success(),
        "{}: `{command}` failed ({}) in {}:\n{}{}",
        example.name,
        out.status,
        dir.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        module.is_file(),
        "{}: `{command}` wrote no {}",
        example.name,
        module.display()
    );
    eprintln!(
        "{}: built {} ({} bytes) in {:.1} s",
        example.name,
        module.display(),
        std::fs::metadata(&module).unwrap().len(),
        started.elapsed().as_secs_f64()
    );
    module
}

fn judge() -> Judge {
    Judge::new(JudgeOptions::default())
}

/// The native example PID's evaluation, once per test process.
fn native() -> &'static Evaluation {
    static NATIVE: OnceLock<Evaluation> = OnceLock::new();
    NATIVE.get_or_init(|| judge().evaluate(Entry::single(&ExamplePid::new)))
}

fn build_and_judge(example: &Example) {
    let module_path = build(example);
    let started = Instant::now();
    let engine = WasmEngine::new().unwrap();
    // Loading checks the ABI: no import, the exports of the right types, version 1.
    let module = WasmModule::from_file(&engine, &module_path).unwrap_or_else(|e| {
        panic!(
            "{}: the judge refuses {}: {e}",
            example.name,
            module_path.display()
        )
    });
    let wasm = judge().evaluate(Entry::single(&module));
    let native = native();
    assert!(
        wasm.valid(),
        "{}: not valid: {:?}",
        example.name,
        wasm.requirements
    );
    let k = wasm.k_total().expect("a valid entry has a K_total");
    let k_native = native.k_total().expect("the native PID has a K_total");
    // The same PID, operation for operation: the same double, not merely at least as good.
    assert_eq!(
        k.to_bits(),
        k_native.to_bits(),
        "{}: K_total {k} differs from the native ExamplePid's {k_native}",
        example.name
    );
    assert_eq!(wasm.requirements, native.requirements, "{}", example.name);
    eprintln!(
        "{}: judged in {:.1} s: valid, K_total {k} (native ExamplePid: {k_native}, bit-identical)",
        example.name,
        started.elapsed().as_secs_f64()
    );
}

fn zig_missing() -> Option<String> {
    let python = toolchains().join("venv/bin/python3");
    let ok = Command::new(&python)
        .args(["-m", "ziglang", "version"])
        .stdin(Stdio::null())
        .output()
        .is_ok_and(|o| o.status.success());
    (!ok).then(|| format!("no ziglang in {}", python.display()))
}

#[test]
fn the_readme_shows_each_example_file_verbatim() {
    let readme = readme();
    for example in ALL {
        let block = format!("```{}\n{}```\n", example.fence, source_text(example));
        assert!(
            readme.contains(&block),
            "controller-abi/README.md does not show controller-abi/examples/{} as it is",
            example.source
        );
        let command = readme_command(&readme, example.name);
        let file = Path::new(example.source)
            .file_name()
            .unwrap()
            .to_str()
            .unwrap();
        assert!(
            command.contains(file),
            "{}: the command does not build {file}: {command}",
            example.name
        );
    }
}

#[test]
fn the_c_example_built_with_zigs_clang_scores_as_the_native_pid() {
    if toolchain_present(&C, zig_missing(), true) {
        build_and_judge(&C);
    }
}

#[test]
fn the_c_example_built_with_a_system_clang_scores_as_the_native_pid() {
    let missing = ["clang", "wasm-ld"]
        .into_iter()
        .find(|p| !on_path(p))
        .map(|p| format!("no {p} on the PATH"));
    if toolchain_present(&C_CLANG, missing, false) {
        build_and_judge(&C_CLANG);
    }
}

#[test]
fn the_zig_example_scores_as_the_native_pid() {
    if toolchain_present(&ZIG, zig_missing(), true) {
        build_and_judge(&ZIG);
    }
}

#[test]
fn the_assemblyscript_example_scores_as_the_native_pid() {
    let t = toolchains();
    let missing = if !t.join("node_modules/.bin/asc").is_file() {
        Some(format!(
            "no asc in {}",
            t.join("node_modules/.bin").display()
        ))
    } else if !on_path("npx") {
        Some("no npx on the PATH".to_string())
    } else {
        None
    };
    if toolchain_present(&ASSEMBLYSCRIPT, missing, true) {
        build_and_judge(&ASSEMBLYSCRIPT);
    }
}
