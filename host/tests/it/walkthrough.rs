//! A new contestant's path with nothing but the repository (issue 14's acceptance): read the
//! benchmark's definition, export the plant model, design a controller elsewhere (here: a PID
//! designed in continuous time and discretised with a zero-order hold, as the python-control
//! recipe of controller-abi/README.md §11 does, kept as the fixed file
//! `docs/examples/designed-pid.json`), hand it in as JSON, and get a report that explains the
//! score.

use std::path::{Path, PathBuf};
use crate::common;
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

/// The README's block, as a reader copies it: every line run from a fresh directory outside the
/// repository, with `$REPO` the repository's root (the build line is what made the binary this
/// test runs, and `less` is for reading).
#[test]
fn the_readme_no_code_block_runs_as_written_from_any_directory() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let section = readme
        .split("## From the definition to an explained report, without writing code")
        .nth(1)
        .expect("the README has the no-code section");
    let block = section.split("```sh\n").nth(1).and_then(|b| b.split("```").next()).expect("its sh block");
    let lines: Vec<&str> = block
        .lines()
        .map(|l| l.split(" # ").next().unwrap().trim())
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    assert!(lines[0].starts_with("REPO="), "the block first says where the repository is: {lines:?}");
    assert!(
        lines[1].starts_with("cargo build --release -p armbench "),
        "the block builds the judge before using it: {lines:?}"
    );
    let dir = tempfile::tempdir().unwrap();
    let repo = root();
    let mut judged = 0;
    for line in &lines[2..] {
        let words: Vec<String> = line
            .split_whitespace()
            .map(|w| w.trim_matches('"').replace("$REPO", repo.to_str().unwrap()))
            .collect();
        assert!(
            words.iter().all(|w| !w.contains("docs/") && !w.contains("target/") || Path::new(w).is_absolute()),
            "a path relative to the repository only works from its root: {line}"
        );
        if words[0] == "less" {
            assert!(Path::new(&words[1]).is_file(), "{line}");
            continue;
        }
        assert_eq!(words[0], repo.join("target/release/armbench").to_str().unwrap(), "{line}");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_armbench"))
            .args(&words[1..])
            .current_dir(dir.path())
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{line}: {}\n{stdout}", String::from_utf8_lossy(&out.stderr));
        if words[1] == "judge" {
            assert!(stdout.contains("Verdict: valid") && stdout.contains("K_total"), "{line}:\n{stdout}");
            judged += 1;
        }
    }
    assert!(dir.path().join("plant.json").is_file() && dir.path().join("designed.wasm").is_file());
    assert_eq!(judged, 2, "the block judges the module and the document");
}
