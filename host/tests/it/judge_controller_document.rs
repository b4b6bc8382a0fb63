//! `armbench judge` and `armbench batch` take a controller document (`armbench-controller/v1`)
//! where they take a module: it is built into exactly the module `armbench build-controller`
//! writes, and that module is judged, so the result is the module's to the bit.

use std::path::{Path, PathBuf};

use armbench_results::ResultDoc;

use crate::common;
use common::armbench;

const DESIGNED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/examples/designed-pid.json");

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `judge ARGS --json`, read as the result document.
fn judged(args: &[&str]) -> ResultDoc {
    let mut all = vec!["judge"];
    all.extend_from_slice(args);
    all.push("--json");
    let (code, out, err) = armbench(&all);
    assert_eq!(code, armbench::exit_code::VALID, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

fn built(dir: &Path, document: &str) -> PathBuf {
    let module = dir.join("x.wasm");
    let (code, _, err) = armbench(&["build-controller", document, "-o", path(&module)]);
    assert_eq!(code, 0, "{err}");
    module
}

#[test]
fn judging_a_controller_document_is_judging_the_module_build_controller_writes() {
    let dir = tempfile::tempdir().unwrap();
    let module = built(dir.path(), DESIGNED);
    let from_document = judged(&[DESIGNED, "--no-noise"]);
    let mut from_module = judged(&[path(&module), "--no-noise"]);
    // The module's SHA-256 is recorded: the built module's, whichever was handed in.
    let module_sha256 = armbench::batch::submission::sha256_hex(&std::fs::read(&module).unwrap());
    assert_eq!(from_document.entry.r1.sha256.as_deref(), Some(module_sha256.as_str()));
    // Everything else is the same, the figures to the bit: only the source path differs.
    assert_eq!(from_document.entry.r1.source, DESIGNED);
    for m in [&mut from_module.entry.r1, &mut from_module.entry.r2] {
        m.source = DESIGNED.to_string();
    }
    from_module.entry.name = from_document.entry.name.clone();
    assert_eq!(
        serde_json::to_string_pretty(&from_document).unwrap(),
        serde_json::to_string_pretty(&from_module).unwrap()
    );
    assert!(from_document.entry.name.contains(DESIGNED));
}

#[test]
fn a_document_as_r1_and_its_built_module_as_r2_are_one_controller() {
    let dir = tempfile::tempdir().unwrap();
    let module = built(dir.path(), DESIGNED);
    let doc = judged(&["--r1", DESIGNED, "--r2", path(&module), "--no-noise", "--fast"]);
    assert!(doc.entry.same_controller, "the same module, so one controller");
    assert_eq!(doc.entry.r2.source, path(&module));
    assert_eq!(doc.entry.r1.sha256, doc.entry.r2.sha256);
    // A document with another design as R2 is another controller.
    let other = dir.path().join("other.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(DESIGNED).unwrap()).unwrap();
    v["state_space"]["d"] = serde_json::json!(v["state_space"]["d"].as_f64().unwrap() * 0.9);
    std::fs::write(&other, v.to_string()).unwrap();
    let (code, out, err) = armbench(&["judge", "--r1", DESIGNED, "--r2", path(&other), "--no-noise", "--fast", "--json"]);
    assert!(code == armbench::exit_code::VALID || code == armbench::exit_code::REQUIREMENT_MISSED, "{err}");
    let pair: ResultDoc = serde_json::from_str(&out).unwrap();
    assert!(!pair.entry.same_controller);
}

#[test]
fn a_json_file_that_is_not_a_controller_document_is_refused_with_the_codegen_s_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("manifest.json", r#"{"name": "x", "r1": "m.wasm"}"#, "controller document: name: unknown field"),
        ("v2.json", r#"{"schema": "armbench-controller/v2"}"#, "schema: unsupported \"armbench-controller/v2\""),
        ("list.json", "[1, 2]", "(document): invalid type: sequence, expected an armbench-controller/v1 document"),
        (
            "short.json",
            r#"{"schema": "armbench-controller/v1", "sample_time_s": 0.0005, "input": "y",
                "state_space": {"a": [[0.5]], "b": [1.0, 2.0], "c": [1.0], "d": 0.0}}"#,
            "state_space.b: 2 entries, but a is 1×1",
        ),
    ];
    for (name, text, reason) in cases {
        let file = dir.path().join(name);
        std::fs::write(&file, text).unwrap();
        let (code, _, err) = armbench(&["judge", path(&file)]);
        assert_eq!(code, armbench::exit_code::NOT_JUDGED, "{name}: {err}");
        assert!(err.contains(name) && err.contains(reason), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!err.contains("wasm") && !err.contains("wat"), "not read as WebAssembly: {err}");
    }
    // Recognised by its content, whatever the file is called.
    let renamed = dir.path().join("controller.txt");
    std::fs::copy(DESIGNED, &renamed).unwrap();
    let doc = judged(&[path(&renamed), "--no-noise", "--fast"]);
    assert_eq!(doc.entry.r1.source, path(&renamed));
}
