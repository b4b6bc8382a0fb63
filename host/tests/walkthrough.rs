//! A new contestant's path with nothing but the repository (issue 14's acceptance): read the
//! benchmark's definition, export the plant model, design a controller elsewhere (here: a PID
//! designed in continuous time and discretised with a zero-order hold, as the python-control
//! recipe of controller-abi/README.md §11 does, kept as the fixed file
//! `docs/examples/designed-pid.json`), hand it in as JSON, and get a report that explains the
//! score.

use std::path::{Path, PathBuf};
mod common;
use common::armbench;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}


#[test]
fn from_the_definition_to_an_explained_report_without_writing_code() {
    let dir = std::env::temp_dir().join(format!("armbench-walkthrough-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    // 1. The definition is in the repository: windows, weights and requirements included.
    let definition = std::fs::read_to_string(root().join("docs/benchmark.md")).unwrap();
    for needle in ["T_NOISE", "K_total", "0.702", "model set"] {
        assert!(definition.contains(needle), "docs/benchmark.md lacks {needle}");
    }

    // 2. The plant to design against: M_nom's model, discretised with the delay as judged.
    let plant = dir.join("plant.json");
    let (code, _, err) = armbench(&["model", "--json", "--out", plant.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let model: serde_json::Value = serde_json::from_slice(&std::fs::read(&plant).unwrap()).unwrap();
    let text = model.to_string();
    assert!(text.contains("M_nom") && text.contains("phi") && text.contains("gamma"), "the model lacks M_nom's discrete matrices");

    // 3. The design, handed in as JSON: the module is built by the judge's own CLI.
    let design = root().join("docs/examples/designed-pid.json");
    let module = dir.join("designed.wasm");
    let (code, out, err) =
        armbench(&["build-controller", design.to_str().unwrap(), "-o", module.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("2 states"), "{out}");

    // 4. The report explains the score: the cost per criterion and its share, the difference
    //    from the example PID, every requirement, the loop margins, the verdict.
    let (code, report, err) = armbench(&["judge", module.to_str().unwrap()]);
    assert_eq!(code, armbench::exit_code::VALID, "{err}\n{report}");
    for needle in [
        "Cost per criterion",
        "share",
        "Versus the example PID judged alike",
        "Requirements",
        "Loop margins",
        "linear, order 2",
        "Verdict: valid",
    ] {
        assert!(report.contains(needle), "the report lacks {needle:?}:\n{report}");
    }
    let (_, json, _) = armbench(&["judge", module.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    // The design beats the example PID (168.8 against 182.6) and the document says by how much.
    let delta = v["versus_example_pid"]["delta_k_total"].as_f64().unwrap();
    assert!(delta < -10.0, "{delta}");
    assert!((v["k_total"].as_f64().unwrap() - v["versus_example_pid"]["example_k_total"].as_f64().unwrap() - delta).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).unwrap();
}
