//! The crate boundaries the workspace split is for, as `cargo tree` sees them: the physics and
//! scoring (`armbench-core`), the result types, the leaderboard and the SDK build without a
//! WebAssembly runtime; the core without serde; the SDK (no_std) without any of those nor a
//! std-only crate; and a sample controller's tests judge it natively without wasmtime.
//!
//! `cargo tree --offline` reads only Cargo.lock and the sources already downloaded (the build of
//! this test downloaded them), resolves features as a build of that one package would, and
//! takes no lock on the target directory, so it runs inside `cargo test` in well under a second.
//! Only the host platform's dependencies are walked (every platform's would need crates that
//! are never downloaded here); the SDK is also walked for wasm32-unknown-unknown.

use std::path::Path;
use std::process::Command;

/// The WebAssembly runtime and its compiler: only armbench-sandbox may depend on them.
const WASM_RUNTIME: &[&str] = &["wasmtime", "cranelift", "wasmparser"];
const SERDE: &[&str] = &["serde", "serde_json", "serde_derive"];
/// Crates that need std (or a runtime's threads and files), which a no_std SDK cannot carry.
const STD_ONLY: &[&str] = &[
    "rayon",
    "rayon-core",
    "crossbeam",
    "clap",
    "indicatif",
    "tempfile",
];

/// Whether crate `name` is `pattern` or one of its family (`wasmtime-environ`, `cranelift-codegen`,
/// `crossbeam-deque`, ...).
fn matches(name: &str, pattern: &str) -> bool {
    name == pattern
        || name
            .strip_prefix(pattern)
            .is_some_and(|rest| rest.starts_with('-'))
}

/// One line of `cargo tree --prefix depth`: its depth and the crate's name.
struct Node {
    depth: usize,
    name: String,
    /// The line without the depth: `name vX.Y.Z (path) (*)`.
    line: String,
}

/// `cargo tree` of `package` with the edge kinds `edges` (and any extra arguments), one node a
/// line with its depth.
fn tree(package: &str, edges: &str, extra: &[&str]) -> Vec<Node> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let out = Command::new(&cargo)
        .current_dir(root)
        .args([
            "tree",
            "--offline",
            "--locked",
            "--color",
            "never",
            "--charset",
            "ascii",
        ])
        .args(["--prefix", "depth", "-e", edges, "-p", package])
        .args(extra)
        .output()
        .unwrap_or_else(|e| panic!("cannot run cargo tree: {e}"));
    let stdout = String::from_utf8(out.stdout).expect("cargo tree prints UTF-8");
    assert!(
        out.status.success(),
        "cargo tree -p {package} -e {edges} {extra:?} failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let nodes: Vec<Node> = stdout
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let digits = l.len() - l.trim_start_matches(|c: char| c.is_ascii_digit()).len();
            let depth = l[..digits]
                .parse()
                .unwrap_or_else(|_| panic!("no depth in {l:?}"));
            let line = l[digits..].to_string();
            let name = line
                .split_whitespace()
                .next()
                .unwrap_or_default()
                .to_string();
            Node { depth, name, line }
        })
        .collect();
    assert!(
        nodes
            .first()
            .is_some_and(|n| n.depth == 0 && n.name == package),
        "cargo tree -p {package}: unexpected output:\n{stdout}"
    );
    nodes
}

/// The chains that pull in a crate matching one of `forbidden`, as `root -> dep -> ... ->
/// crate`: the first one found to each such crate, not looking further into its own
/// dependencies (what wasmtime brings along is wasmtime's matter).
fn chains_to(nodes: &[Node], forbidden: &[&str]) -> Vec<String> {
    let mut stack: Vec<&str> = Vec::new();
    let mut chains = Vec::new();
    let mut seen: Vec<&str> = Vec::new();
    let mut inside: Option<usize> = None;
    for n in nodes {
        if inside.is_some_and(|depth| n.depth > depth) {
            continue;
        }
        inside = None;
        stack.truncate(n.depth);
        stack.push(&n.line);
        if forbidden.iter().any(|p| matches(&n.name, p)) {
            inside = Some(n.depth);
            if !seen.contains(&n.name.as_str()) {
                seen.push(&n.name);
                let names: Vec<&str> = stack
                    .iter()
                    .map(|l| l.split(" (").next().unwrap_or(l))
                    .collect();
                chains.push(names.join(" -> "));
            }
        }
    }
    chains
}

fn assert_free_of(package: &str, edges: &str, extra: &[&str], forbidden: &[&str], why: &str) {
    let nodes = tree(package, edges, extra);
    let chains = chains_to(&nodes, forbidden);
    let command = [&["cargo", "tree", "-p", package, "-e", edges][..], extra]
        .concat()
        .join(" ");
    assert!(
        chains.is_empty(),
        "{package} must not depend on {} ({why}); `{command}` has: {}",
        forbidden.join("/"),
        chains.join("; ")
    );
}

#[test]
fn the_core_has_no_wasm_runtime_and_no_serde() {
    assert_free_of(
        "armbench-core",
        "normal",
        &[],
        WASM_RUNTIME,
        "the physics and scoring run natively, e.g. from a controller's own tests",
    );
    assert_free_of(
        "armbench-core",
        "normal",
        &[],
        SERDE,
        "the result types live in armbench-results",
    );
}

#[test]
fn the_results_and_the_leaderboard_have_no_wasm_runtime() {
    for package in ["armbench-results", "armbench-leaderboard"] {
        assert_free_of(
            package,
            "normal",
            &[],
            WASM_RUNTIME,
            "only armbench-sandbox runs WebAssembly",
        );
    }
}

#[test]
fn the_sdk_is_free_of_the_runtime_serde_and_std_only_crates() {
    let all: Vec<&str> = [WASM_RUNTIME, SERDE, STD_ONLY].concat();
    assert_free_of(
        "armbench-sdk",
        "normal",
        &[],
        &all,
        "the SDK is no_std and compiled into contestants' modules",
    );
    assert_free_of(
        "armbench-sdk",
        "normal",
        &["--target", "wasm32-unknown-unknown"],
        &all,
        "the SDK is no_std and compiled into contestants' modules",
    );
}

#[test]
fn a_sample_controller_is_judged_natively_without_wasmtime() {
    // Its tests, as `cargo test -p sample-filtered-pid` builds them: normal and dev edges.
    let nodes = tree("sample-filtered-pid", "normal,dev", &[]);
    assert!(
        nodes
            .iter()
            .any(|n| n.depth == 1 && n.name == "armbench-core"),
        "sample-filtered-pid no longer has the judge (armbench-core) as a dependency: {:?}",
        nodes
            .iter()
            .filter(|n| n.depth == 1)
            .map(|n| &n.line)
            .collect::<Vec<_>>()
    );
    let chains = chains_to(&nodes, WASM_RUNTIME);
    assert!(
        chains.is_empty(),
        "sample-filtered-pid's tests judge it natively through armbench-core, without a \
         WebAssembly runtime, yet `cargo tree -p sample-filtered-pid -e normal,dev` has: {}",
        chains.join("; ")
    );
}

#[test]
fn the_family_match_is_exact() {
    assert!(matches("wasmtime", "wasmtime") && matches("wasmtime-environ", "wasmtime"));
    assert!(matches("cranelift-codegen", "cranelift") && matches("crossbeam-deque", "crossbeam"));
    assert!(!matches("serde_json", "serde") && !matches("wasmtimes", "wasmtime"));
    let nodes = [
        (0, "a v1"),
        (1, "b v1"),
        (2, "wasmtime v48"),
        (3, "cranelift-codegen v0.1"),
        (1, "c v1"),
        (2, "serde v1 (*)"),
        (2, "wasmtime v48 (*)"),
        (2, "d v1"),
        (3, "cranelift-entity v0.1"),
    ]
    .map(|(depth, line)| Node {
        depth,
        name: line.split(' ').next().unwrap().into(),
        line: line.into(),
    });
    assert_eq!(
        chains_to(&nodes, WASM_RUNTIME),
        [
            "a v1 -> b v1 -> wasmtime v48",
            "a v1 -> c v1 -> d v1 -> cranelift-entity v0.1"
        ]
    );
    assert_eq!(chains_to(&nodes, SERDE), ["a v1 -> c v1 -> serde v1"]);
}
