//! The `armbench` command line: the report, the JSON document and the exit codes.

use crate::common;
use common::armbench;


/// The report of the example PID, whole: its layout, its figures to the printed digits and its
/// words. A change to any of them shows here as a diff; when it is meant, write the snapshot
/// anew with `ARMBENCH_BLESS=1` and review the diff.
#[test]
fn judge_builtin_pid_prints_the_report_of_its_snapshot() {
    let (code, out, _) = armbench(&["judge", "--builtin", "pid"]);
    assert_eq!(code, armbench::exit_code::VALID);
    // The version is the one thing that moves without the report changing.
    let report = out.replacen(env!("CARGO_PKG_VERSION"), "VERSION", 1);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots/judge-builtin-pid.txt");
    if std::env::var_os("ARMBENCH_BLESS").is_some() {
        std::fs::write(&path, &report).unwrap();
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        report == expected,
        "the report differs from {} (ARMBENCH_BLESS=1 writes it anew):\n{report}",
        path.display()
    );
}

#[test]
fn judge_json_has_the_documented_fields() {
    let (code, out, _) = armbench(&["judge", "--builtin", "pid", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["k_nom", "k1", "k2", "k_total"] {
        assert!(v[key].is_f64(), "{key}");
    }
    assert_eq!(v["valid"], true);
    assert_eq!(v["verdict"], "valid");
    assert_eq!(v["scoring_revision"], armbench::output::SCORING_REVISION);
    assert_eq!(v["schema"], "armbench-result/v6");
    for set in ["nom", "m1", "m2"] {
        assert!(v["sets"][set]["k"].is_f64());
        for c in ["e1", "e2", "e3", "e4", "e5", "e6", "e7", "e8", "ts1", "ts2", "ts3", "ts4", "t_noise", "t_max", "t_rms"] {
            assert!(v["sets"][set]["criteria"][c].is_f64(), "{set}.{c}");
        }
    }
    assert!(v["sets"]["nom"].get("models").is_none());
    for set in ["m1", "m2"] {
        let models = v["sets"][set]["models"].as_array().unwrap();
        assert_eq!(models.len(), 10);
        assert_eq!(models[0]["model"], format!("{set}.1"));
        assert!(models[9]["criteria"]["t_rms"].is_f64());
    }
    let reqs = v["requirements"].as_array().unwrap();
    assert!(!reqs.is_empty());
    for r in reqs {
        for key in ["name", "model", "passed", "value", "limit"] {
            assert!(r.get(key).is_some(), "requirement without {key}: {r}");
        }
    }
    // K_total is the published combination of the three costs.
    let k = |s: &str| v[s].as_f64().unwrap();
    assert!((k("k_total") - (0.6 * k("k_nom") + k("k1") + 0.3 * k("k2"))).abs() < 1e-9);
}

#[test]
fn no_noise_gives_the_deterministic_reference_figures() {
    let (_, out, _) = armbench(&["judge", "--builtin", "pid", "--json", "--no-noise"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["options"]["noise"], false);
    assert!((v["k_nom"].as_f64().unwrap() - 80.0034).abs() < 0.01);
}

#[test]
fn bad_arguments_exit_2_with_one_line_naming_the_problem() {
    let (code, _, err) = armbench(&["judge", "--builtin", "nonesuch"]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(err.contains("nonesuch") && err.trim().lines().count() == 1, "{err}");

    let (code, _, err) = armbench(&["judge", "/no/such/file.wasm"]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(err.contains("/no/such/file.wasm") && err.trim().lines().count() == 1, "{err}");
}

#[test]
fn a_broken_module_is_not_judged() {
    let dir = std::env::temp_dir().join(format!("armbench-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.wasm");
    std::fs::write(&path, b"\0asm\x01\0\0\0garbage").unwrap();
    let (code, _, err) = armbench(&["judge", path.to_str().unwrap()]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(err.contains("broken.wasm") && err.contains("invalid"), "{err}");
    let (code, out, _) = armbench(&["inspect", path.to_str().unwrap()]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(!out.is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_module_that_traps_mid_run_is_disqualified_with_controller_run_and_sample() {
    let dir = std::env::temp_dir().join(format!("armbench-cli-trap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("trap.wat");
    // Traps on its 1000th step.
    std::fs::write(
        &path,
        r#"(module
  (global $n (mut i32) (i32.const 0))
  (func (export "armbench_abi_version") (result i32) i32.const 1)
  (func (export "step") (param f64) (result f64)
    global.get $n i32.const 1 i32.add global.set $n
    global.get $n i32.const 1000 i32.eq if unreachable end
    f64.const 0))"#,
    )
    .unwrap();
    let (code, out, _) = armbench(&["judge", path.to_str().unwrap(), "--json"]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let d = &v["disqualified"];
    assert_eq!(d["controller"], "R1=R2");
    assert_eq!(d["run"], "nom");
    assert_eq!(d["sample"], 999);
    assert!(d["reason"].as_str().unwrap().contains("unreachable"), "{d}");
    assert_eq!(v["valid"], false);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn judged_but_the_traces_could_not_be_written_exits_3_after_the_report() {
    let unwritable = std::env::temp_dir().join(format!("armbench-no-such-dir-{}", std::process::id())).join("t.json");
    let (code, out, err) =
        armbench(&["judge", "--builtin", "pid", "--no-noise", "--traces", unwritable.to_str().unwrap()]);
    assert_eq!(code, armbench::exit_code::OUTPUT_NOT_WRITTEN);
    assert!(out.contains("Verdict: valid"), "the report is printed first: {out}");
    assert!(err.contains("judged, but the traces") && err.contains("t.json"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn two_paths_to_the_same_bytes_are_one_controller() {
    let dir = std::env::temp_dir().join(format!("armbench-cli-same-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wat = include_str!("../../../sample-controllers/pid-wat/pid.wat");
    let (a, b) = (dir.join("a.wat"), dir.join("b.wat"));
    std::fs::write(&a, wat).unwrap();
    std::fs::write(&b, wat).unwrap();
    let (code, out, _) =
        armbench(&["judge", "--r1", a.to_str().unwrap(), "--r2", b.to_str().unwrap(), "--json", "--no-noise"]);
    assert_eq!(code, armbench::exit_code::VALID);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["entry"]["same_controller"], true);
    assert_eq!(v["runs"].as_array().unwrap().len(), 23, "the shared runs are done once");
    assert_eq!(v["entry"]["r2"]["source"], b.to_str().unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn judge_seed_judges_another_noise_realisation_and_says_so() {
    let json = |args: &[&str]| -> serde_json::Value {
        let (code, out, err) = armbench(args);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let standard = json(&["judge", "--builtin", "pid", "--json"]);
    let explicit = json(&["judge", "--builtin", "pid", "--json", "--seed", "2004"]);
    let other = json(&["judge", "--builtin", "pid", "--json", "--seed", "7"]);
    let again = json(&["judge", "--builtin", "pid", "--json", "--seed", "7"]);
    assert_eq!(standard["options"]["noise_seed"], 2004);
    assert_eq!(standard["k_total"], explicit["k_total"], "2004 is the benchmark's own sequence");
    assert_eq!(other["options"]["noise_seed"], 7);
    assert_eq!(other["k_total"], again["k_total"], "a seed gives one realisation, bit for bit");
    let (a, b) = (standard["k_total"].as_f64().unwrap(), other["k_total"].as_f64().unwrap());
    // Another realisation moves the noise-driven criteria (T_NOISE, T_MAX) by a little.
    assert!(a != b && (a - b).abs() < 0.02 * a, "{a} vs {b}");
    let (_, report, _) = armbench(&["judge", "--builtin", "pid", "--seed", "7"]);
    assert!(report.contains("seed 7 (not the benchmark's 2004"), "{report}");
    let (code, _, err) = armbench(&["judge", "--builtin", "pid", "--seed", "7", "--no-noise"]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED, "{err}");
}

#[test]
fn two_judges_given_the_same_secret_give_identical_results_that_carry_only_its_commitment() {
    let dir = std::env::temp_dir().join(format!("armbench-secret-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let secret = "5f0c1d2e3a4b69788796a5b4c3d2e1f0";
    let file = dir.join("secret.txt");
    // A file's one trailing newline is not part of the secret.
    std::fs::write(&file, format!("{secret}\n")).unwrap();
    let file = file.to_str().unwrap();
    let judge = |args: &[&str]| -> (String, serde_json::Value) {
        let (code, out, err) = armbench(args);
        assert_eq!(code, 0, "{err}");
        let v = serde_json::from_str(&out).unwrap();
        (out, v)
    };
    let (first, v) = judge(&["judge", "--builtin", "pid", "--json", "--secret-file", file]);
    let (second, _) = judge(&["judge", "--builtin", "pid", "--json", "--secret-file", file]);
    let (on_the_line, _) = judge(&["judge", "--builtin", "pid", "--json", "--secret", secret]);
    assert_eq!(first, second, "the same secret, the same bytes");
    assert_eq!(first, on_the_line, "--secret and --secret-file name the same secret");

    // printf %s 5f0c1d2e3a4b69788796a5b4c3d2e1f0 | sha256sum
    let commitment = "c6e169b397e4a6b5feb33439b31562dd46de0dbbc0bac55b8f2ff67b8df7b47e";
    assert_eq!(v["scenario"]["kind"], "secret");
    assert_eq!(v["scenario"]["commitment_sha256"], commitment);
    // Neither the secret nor the seed derived from it appears anywhere in the document.
    let scenario = armbench::secret::Scenario::secret(&armbench::secret::Secret::new(secret).unwrap());
    assert!(!first.contains(secret));
    assert!(!first.contains(&scenario.noise_seed.to_string()));
    assert!(v["options"]["noise_seed"].is_null());

    // The standard scenario is another one, and says so.
    let (_, standard) = judge(&["judge", "--builtin", "pid", "--json"]);
    assert_eq!(standard["scenario"]["kind"], "standard");
    assert!(standard["scenario"]["commitment_sha256"].is_null());
    assert_ne!(standard["k_total"], v["k_total"]);

    // A short secret, or a missing file: one line that names it.
    let (code, _, err) = armbench(&["judge", "--builtin", "pid", "--secret", "hunter2"]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(err.contains("--secret") && err.contains("7 bytes"), "{err}");
    // Sixteen bytes of one letter: long enough, but a search for typed secrets finds it.
    let (code, _, err) = armbench(&["judge", "--builtin", "pid", "--secret", &"a".repeat(16)]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(err.contains("--secret") && err.contains("estimated at 0 bits, under 64") && err.lines().count() == 1, "{err}");
    let (code, _, err) = armbench(&["judge", "--builtin", "pid", "--secret-file", "/nonexistent/secret"]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(err.contains("/nonexistent/secret") && err.lines().count() == 1, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_report_and_the_document_show_the_differences_from_the_example_pid() {
    // The hand-written PID is the example PID: every difference is zero.
    let wat = concat!(env!("CARGO_MANIFEST_DIR"), "/../sample-controllers/pid-wat/pid.wat");
    let (code, report, err) = armbench(&["judge", wat]);
    assert_eq!(code, 0, "{err}");
    assert!(report.contains("Versus the example PID judged alike"), "{report}");
    assert!(report.contains("K_total +0.0 against the example PID's 182.6"), "{report}");
    let (_, out, _) = armbench(&["judge", wat, "--json", "--no-noise"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let versus = &v["versus_example_pid"];
    assert_eq!(versus["delta_k_total"], 0.0);
    // Judged alike: noise off for both, so the example's K_total is SPEC §8's.
    assert!((versus["example_k_nom"].as_f64().unwrap() - 80.0034).abs() < 1e-3, "{versus}");
    assert_eq!(versus["delta_contributions"]["m1"]["e4"], 0.0);
}

#[test]
fn fast_judges_the_same_costs_and_verdict_without_margins_the_fingerprint_or_the_example_comparison() {
    use armbench_results::ResultDoc;
    let judge = |extra: &[&str]| -> ResultDoc {
        let mut args = vec!["judge", "--builtin", "pid", "--json"];
        args.extend_from_slice(extra);
        let (code, out, err) = armbench(&args);
        assert_eq!(code, armbench::exit_code::VALID, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let (full, fast) = (judge(&[]), judge(&["--fast"]));
    assert!(full.options.margins && !fast.options.margins, "the options record the mode");
    assert_eq!(fast.inputs().options.margins, false, "a batch tells the two apart");
    assert_eq!((fast.k_nom, fast.k1, fast.k2, fast.k_total), (full.k_nom, full.k1, full.k2, full.k_total));
    assert_eq!((&fast.sets, &fast.requirements, &fast.runs), (&full.sets, &full.requirements, &full.runs));
    assert_eq!((fast.verdict, &fast.fuel), (full.verdict, &full.fuel));
    assert!(!full.margins.is_empty() && !full.controllers.is_empty() && full.versus_example_pid.is_some());
    assert!(fast.margins.is_empty() && fast.controllers.is_empty() && fast.versus_example_pid.is_none());
    // The copy mark's fingerprint is a ranking's, not an optimiser's.
    assert!(full.torque_fingerprint_sha256.is_some() && fast.torque_fingerprint_sha256.is_none());

    let (code, report, _) = armbench(&["judge", "--builtin", "pid", "--fast"]);
    assert_eq!(code, armbench::exit_code::VALID);
    assert!(report.contains("Loop margins not computed (cost-only mode, --fast)"), "{report}");
    assert!(!report.contains("Versus the example PID") && report.contains("K_total"), "{report}");
}

/// Standard error of a failed command, with what the hostile test looks at.
fn hostile_error_line(args: &[&str]) -> String {
    let (code, _, err) = armbench(args);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED, "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err:.2000}");
    assert!(
        armbench::output::sanitise::first_hidden(&err.trim_end_matches('\n')).is_none(),
        "a hidden character reached the terminal: {err:.2000}"
    );
    assert!(
        err.chars().count() <= "armbench: ".len() + armbench::error_line::MAX_ERROR_LINE_CHARS + 1,
        "{} characters",
        err.chars().count()
    );
    err
}

#[test]
fn an_error_quoting_a_huge_bidi_laden_name_prints_one_bounded_escaped_copy_of_its_reason() {
    let dir = std::env::temp_dir().join(format!("armbench-cli-hostile-error-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // An import name of 90 kB that starts with a right-to-left override and a line separator.
    let name = format!("\\u{{202e}}\\u{{2028}}{}", "A".repeat(90_000));
    let path = dir.join("imports.wat");
    std::fs::write(&path, format!("(module (import \"{name}\" \"f\" (func)))")).unwrap();
    let err = hostile_error_line(&["judge", path.to_str().unwrap()]);
    assert_eq!(err.matches("imports are not allowed").count(), 1, "the reason once: {err:.2000}");
    assert!(err.contains("\\u{202e}\\u{2028}AAAA"), "escaped, so a reader sees it: {err:.2000}");
    // `inspect` quotes the same name on lines of its own.
    let (code, out, _) = armbench(&["inspect", path.to_str().unwrap()]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(out.lines().all(|l| armbench::output::sanitise::first_hidden(l).is_none()), "{out:.2000}");
    assert!(out.contains("\\u{202e}\\u{2028}AAAA"), "{out:.2000}");

    // The file name is the entry's too, and an unreadable one is quoted by two causes.
    let missing = dir.join(format!("{}\u{202e}\u{2028}.wasm", "B".repeat(200)));
    let err = hostile_error_line(&["judge", "--r1", path.to_str().unwrap(), "--r2", missing.to_str().unwrap()]);
    assert_eq!(err.matches("No such file").count(), 1, "{err:.2000}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A module whose `step` traps, its function named `name` by its name section (WebAssembly
/// text escapes).
fn trapping_module(name: &str) -> String {
    format!(
        r#"(module
  (func (export "armbench_abi_version") (result i32) i32.const 1)
  (func $step (@name "{name}") (export "step") (param f64) (result f64) unreachable))"#
    )
}

#[test]
fn a_judgement_of_hostile_names_and_traps_prints_at_most_64_kib_of_escaped_entry_text() {
    use armbench::output::sanitise::{MAX_JUDGEMENT_TEXT_BYTES, first_hidden};
    let dir = std::env::temp_dir().join(format!("armbench-cli-hostile-judgement-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A 90 kB name of everything that grows when escaped or takes four bytes: control
    // characters, bidi overrides and isolates, line separators, characters outside the BMP.
    let unit = "\\u{1}\\u{202e}\\u{2066}\\u{2028}\\u{1f600}";
    let hostile_name = unit.repeat(90_000 / unit.len());
    // The file names are the entry's text too.
    let hostile = dir.join(format!("{}\u{202e}\u{2028}{}.wat", "\u{1f600}".repeat(15), "x".repeat(150)));
    let plain = dir.join("p.wat");
    std::fs::write(&hostile, trapping_module(&hostile_name)).unwrap();
    std::fs::write(&plain, trapping_module("f")).unwrap();
    // R1 and R2 are two modules, so every run of both is judged and fails.
    let judge = |module: &std::path::Path, json: bool| {
        let m = module.to_str().unwrap();
        let mut args = vec!["judge", "--no-noise", "--r1", m, "--r2", m];
        let twin = module.with_extension("r2.wat");
        std::fs::copy(module, &twin).unwrap();
        // The twin differs in one byte, so R2 is a controller of its own.
        let mut text = std::fs::read_to_string(&twin).unwrap();
        text.push(' ');
        std::fs::write(&twin, text).unwrap();
        let twin = twin.to_str().unwrap().to_string();
        args[5] = &twin;
        if json {
            args.push("--json");
        }
        let (code, out, err) = armbench(&args);
        assert_eq!(code, armbench::exit_code::NOT_JUDGED, "{err}");
        out
    };
    for json in [false, true] {
        let (hostile_out, plain_out) = (judge(&hostile, json), judge(&plain, json));
        // What the entry's text adds to the judge's own words.
        let entry_text = hostile_out.len().saturating_sub(plain_out.len());
        assert!(entry_text <= MAX_JUDGEMENT_TEXT_BYTES, "json {json}: {entry_text} bytes of the entry's text");
        let text = if json {
            // Every string of the document, as a reader gets it.
            fn strings(v: &serde_json::Value, out: &mut Vec<String>) {
                match v {
                    serde_json::Value::String(s) => out.push(s.clone()),
                    serde_json::Value::Array(a) => a.iter().for_each(|v| strings(v, out)),
                    serde_json::Value::Object(o) => o.values().for_each(|v| strings(v, out)),
                    _ => {}
                }
            }
            let mut all = Vec::new();
            strings(&serde_json::from_str(&hostile_out).unwrap(), &mut all);
            all
        } else {
            hostile_out.lines().map(String::from).collect()
        };
        for line in &text {
            assert!(first_hidden(line).is_none(), "json {json}: a hidden character in {line:.300}");
        }
        assert!(text.iter().any(|l| l.contains("\\u{202e}")), "json {json}: the escapes show what was there");
    }
    std::fs::remove_dir_all(&dir).ok();
}
