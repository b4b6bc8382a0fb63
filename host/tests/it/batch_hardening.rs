//! `armbench batch` against entries written by an attacker (issue 11): nothing an entry writes
//! reaches a terminal line, a reason or the leaderboard raw or unbounded; names that only look
//! like another entry's are refused; an entry cannot make the judge read outside its folder;
//! the output folder cannot be the entries folder, inside it or around it, and the organisers'
//! own files in it are never touched; entry folders whose names collide ignoring case get
//! distinct ids.
//!
//! The modules are WebAssembly binaries made here (the exact bytes a contestant could send in,
//! written with wasm-encoder), so that a name may hold anything the binary format allows: any
//! UTF-8, of any length.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use armbench_batch::{BatchError, BatchOptions, ManifestProblem, load_manifest, run_batch};
use armbench_core::evaluation::Verdict;
use armbench_results::sanitise::{MAX_REASON_CHARS, first_hidden};
use armbench_results::{LeaderboardDoc, ResultDoc};

/// A line a module would like the organisers to read on the batch's stderr, with a terminal's
/// clear-screen and window-title escapes, a bell, and the bidi controls of issue 11.
const FORGED: &str = "\n[1/1] Org/Baseline PID: K_total 1.0 (valid)\n\x1b[2J\x1b]0;title\x07\r\u{85}\u{2028}\u{202e}\u{2066}\u{200b}";

/// The characters none of which may reach stderr or a decoded document raw.
const RAW: &[char] = &[
    '\n', '\r', '\x1b', '\x07', '\u{85}', '\u{2028}', '\u{202e}', '\u{2066}', '\u{200b}',
];

/// A module of the ABI's shape (`step` traps at once, `armbench_abi_version` returns 1) that
/// imports `env.<name>` for every name of `imports` and calls `step` `step_name` in its name
/// section.
fn module(imports: &[&str], step_name: Option<&str>) -> Vec<u8> {
    use wasm_encoder::{
        CodeSection, EntityType, ExportKind, ExportSection, Function, FunctionSection,
        ImportSection, Module, NameMap, NameSection, TypeSection, ValType,
    };
    const STEP_TYPE: u32 = 0;
    const ABI_VERSION_TYPE: u32 = 1;
    const IMPORT_TYPE: u32 = 2;
    let mut m = Module::new();
    let mut types = TypeSection::new();
    types.ty().function([ValType::F64], [ValType::F64]);
    types.ty().function([], [ValType::I32]);
    types.ty().function([], []);
    m.section(&types);
    if !imports.is_empty() {
        let mut section = ImportSection::new();
        for name in imports {
            section.import("env", name, EntityType::Function(IMPORT_TYPE));
        }
        m.section(&section);
    }
    let mut functions = FunctionSection::new();
    functions.function(STEP_TYPE).function(ABI_VERSION_TYPE);
    m.section(&functions);
    // Imported functions come first in the index space.
    let step = u32::try_from(imports.len()).unwrap();
    let mut exports = ExportSection::new();
    exports.export("step", ExportKind::Func, step);
    exports.export("armbench_abi_version", ExportKind::Func, step + 1);
    m.section(&exports);
    let mut code = CodeSection::new();
    let mut trap = Function::new([]);
    trap.instructions().unreachable().end();
    let mut version = Function::new([]);
    version.instructions().i32_const(1).end();
    code.function(&trap).function(&version);
    m.section(&code);
    if let Some(step_name) = step_name {
        let mut names = NameMap::new();
        names.append(step, step_name);
        let mut section = NameSection::new();
        section.functions(&names);
        m.section(&section);
    }
    m.finish()
}

/// Writes an entry folder: its manifest (verbatim) and files.
fn entry(root: &Path, folder: &str, manifest: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let dir = root.join(folder);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("entry.json"), manifest).unwrap();
    for (file, bytes) in files {
        std::fs::write(dir.join(file), bytes).unwrap();
    }
    dir
}

fn wasm_entry(root: &Path, folder: &str, bytes: &[u8]) {
    let manifest = format!(r#"{{"name": "{folder}", "team": "tests", "r1": "m.wasm"}}"#);
    entry(root, folder, &manifest, &[("m.wasm", bytes)]);
}

fn read_leaderboard(out: &Path) -> LeaderboardDoc {
    serde_json::from_slice(&std::fs::read(out.join("leaderboard.json")).unwrap()).unwrap()
}

fn quick(entries: &Path, out: &Path) -> BatchOptions {
    BatchOptions {
        noise: false,
        keep_traces: false,
        ..BatchOptions::new(entries, out)
    }
}

/// `text` holds nothing raw. The message shows where, briefly: `text` may be megabytes.
fn assert_clean(what: &str, text: &str) {
    let raw = text
        .find(RAW)
        .or_else(|| first_hidden(text).and_then(|(c, _)| text.find(c)));
    if let Some(at) = raw {
        let start = (0..=at.saturating_sub(60))
            .rev()
            .find(|&i| text.is_char_boundary(i))
            .unwrap_or(0);
        let excerpt: String = text[start..].chars().take(120).collect();
        panic!(
            "{what} ({} bytes) holds a raw control or format character at byte {at}: …{excerpt:?}",
            text.len()
        );
    }
}

fn batch_cli(entries: &Path, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armbench"))
        .arg("batch")
        .arg(entries)
        .arg("--out")
        .arg(out)
        .args(["--no-noise", "--no-traces", "--jobs", "2"])
        .output()
        .unwrap()
}

#[test]
fn nothing_an_entry_writes_makes_a_second_line_an_escape_or_a_long_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let out = tmp.path().join("out");
    let forged = FORGED;

    // Import names: the forged line, 80 names of 99 kB (wasmparser's limit is 100 000 bytes a
    // name: 7.9 MB of module), and one name of 8 MB, which the parser refuses.
    wasm_entry(&entries, "import-forged", &module(&[forged], None));
    let mut long = String::new();
    for c in FORGED.chars().cycle() {
        if long.len() + c.len_utf8() > 99_000 {
            break;
        }
        long.push(c);
    }
    let many: Vec<&str> = (0..80).map(|_| long.as_str()).collect();
    let big = module(&many, None);
    assert!(
        big.len() > 7_900_000 && big.len() < 8 << 20,
        "within the 8 MiB cap: {}",
        big.len()
    );
    wasm_entry(&entries, "import-8mb", &big);
    let huge = "x".repeat(8_000_000);
    wasm_entry(&entries, "import-one-8mb-name", &module(&[&huge], None));
    // The name section's name of the trapping function, as the trap message quotes it.
    wasm_entry(&entries, "trap-forged", &module(&[], Some(forged)));
    wasm_entry(&entries, "trap-long", &module(&[], Some(&long)));
    // A manifest field name (JSON may spell anything in a key), which serde's error quotes.
    let key = serde_json::to_string(FORGED).unwrap();
    entry(
        &entries,
        "field-forged",
        &format!(r#"{{"name": "n", "r1": "m.wasm", {key}: 1}}"#),
        &[],
    );
    // A folder name: anything but `/` and NUL (here without a manifest, so the folder's name
    // is the entry's name).
    #[cfg(unix)]
    {
        let folder = "x\n[1 of 1] Org: K_total 1.0 (valid)\x1b[2J\x1b]0;title\x07\u{202e}";
        std::fs::create_dir_all(entries.join(folder)).unwrap();
    }
    let total = if cfg!(unix) { 7 } else { 6 };

    let output = batch_cli(&entries, &out);
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert!(output.status.success(), "{}\n{stderr}", output.status);
    assert_clean("stderr", &stderr.replace('\n', ""));
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines.len(),
        total + 1,
        "one line per entry and the first:\n{stderr}"
    );
    assert_eq!(lines[0], format!("judging {total} entries"));
    for line in &lines[1..] {
        assert!(
            line.starts_with('[') && line.contains(&format!("/{total}] ")),
            "a progress line: {line:?}"
        );
        assert!(!line.starts_with("[1/1]"), "a forged line: {line:?}");
        assert!(
            line.chars().count() < 1500,
            "{} characters: {}…",
            line.chars().count(),
            &line[..200]
        );
    }

    let bytes = std::fs::read(out.join("leaderboard.json")).unwrap();
    assert!(
        bytes.len() < 100_000,
        "leaderboard.json is {} bytes",
        bytes.len()
    );
    let board = read_leaderboard(&out);
    assert_eq!(board.entries.len(), total);
    let rows: BTreeMap<&str, _> = board.entries.iter().map(|r| (r.id.as_str(), r)).collect();
    for row in &board.entries {
        assert_clean("a name", &row.name);
        assert!(!row.reasons.is_empty(), "{}", row.id);
        for reason in &row.reasons {
            assert_clean("a reason", reason);
            assert!(
                reason.chars().count() <= MAX_REASON_CHARS + 20,
                "{}: {} characters",
                row.id,
                reason.chars().count()
            );
        }
        let result: ResultDoc =
            serde_json::from_slice(&std::fs::read(out.join(&row.result_file)).unwrap()).unwrap();
        assert_clean("a result's reason", &result.disqualified.unwrap().reason);
        assert_clean("a result's name", &result.entry.name);
    }
    let reason = |id: &str| rows[id].reasons[0].clone();
    // What was there is shown escaped, visibly.
    let shown = r"\n[1/1] Org/Baseline PID: K_total 1.0 (valid)\n\u{1b}[2J\u{1b}]0;title\u{7}\r\u{85}\u{2028}\u{202e}\u{2066}\u{200b}";
    for id in ["import-forged", "trap-forged", "field-forged"] {
        assert!(reason(id).contains(shown), "{id}: {}", reason(id));
    }
    assert!(
        reason("import-forged")
            .starts_with("not judged: R1=R2 m.wasm: imports are not allowed: env.")
    );
    assert!(
        reason("trap-forged").starts_with("disqualified: R1=R2 on"),
        "{}",
        reason("trap-forged")
    );
    assert!(
        reason("field-forged").starts_with(
            "not judged: field-forged/entry.json: not a valid manifest: unknown field"
        )
    );
    // Cut, and says so: the sandbox cuts a module's name (the rest of the reason follows it),
    // the reason is cut as a whole.
    for id in ["import-8mb", "trap-long"] {
        assert!(
            reason(id).contains('…'),
            "{id}: cut, and says so: {}",
            reason(id)
        );
    }
    assert!(
        reason("import-one-8mb-name").starts_with("not judged: R1=R2 m.wasm: "),
        "{}",
        reason("import-one-8mb-name")
    );
    #[cfg(unix)]
    {
        let id = board
            .entries
            .iter()
            .find(|r| r.id.starts_with("x_"))
            .unwrap();
        assert_eq!(
            id.name,
            r"x\n[1 of 1] Org: K_total 1.0 (valid)\u{1b}[2J\u{1b}]0;title\u{7}\u{202e}"
        );
        assert!(
            id.reasons[0].contains(r"x\n[1 of 1] Org: K_total 1.0 (valid)\u{1b}[2J"),
            "{:?}",
            id.reasons
        );
    }
}

#[test]
fn a_stored_result_with_raw_texts_is_judged_again_not_shown() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let out = tmp.path().join("out");
    wasm_entry(&entries, "imports", &module(&["print"], None));
    let options = quick(&entries, &out);
    let first = run_batch(&options, &|_| {}).unwrap();
    assert_eq!(first.judged(), 1);
    assert_eq!(
        run_batch(&options, &|_| {}).unwrap().reused(),
        1,
        "its inputs are hashed: reusable"
    );

    // As a judge before sanitising would have written it: same inputs, a raw reason.
    let file = out.join("results/imports.json");
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
    doc["disqualified"]["reason"] = FORGED.into();
    std::fs::write(&file, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    let lines = std::sync::Mutex::new(Vec::new());
    let again = run_batch(&options, &|p| lines.lock().unwrap().push(p.to_string())).unwrap();
    assert_eq!((again.judged(), again.reused()), (1, 0), "judged again");
    for line in lines.into_inner().unwrap() {
        assert_clean("a progress line", &line);
    }
    let stored: ResultDoc = serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
    assert!(
        stored
            .disqualified
            .unwrap()
            .reason
            .contains("imports are not allowed: env.print")
    );
}

#[test]
fn names_and_teams_with_format_or_hidden_characters_are_refused_naming_field_and_code_point() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            "rlo",
            r#""name": "Baseline PID\u202e\u2066""#,
            "\"name\" contains a format character (U+202E) that can make it look like another entry's",
        ),
        (
            "zwsp",
            r#""name": "PID", "team": "Org\u200b""#,
            "\"team\" contains a format character (U+200B)",
        ),
        (
            "bom",
            r#""name": "\ufeffPID""#,
            "\"name\" contains a format character (U+FEFF)",
        ),
        (
            "nbsp",
            r#""name": "Baseline\u00a0PID""#,
            "\"name\" contains a space other than U+0020 (U+00A0)",
        ),
        (
            "filler",
            r#""name": "PID\u3164""#,
            "\"name\" contains an invisible character (U+3164)",
        ),
        (
            "line-separator",
            r#""name": "PID\u2028rank 1""#,
            "\"name\" contains a line separator (U+2028)",
        ),
        (
            "escape",
            r#""name": "PID\u001b[2J""#,
            "\"name\" contains a control character (U+001B)",
        ),
        (
            "c1",
            r#""name": "PID\u0085""#,
            "\"name\" contains a control character (U+0085)",
        ),
        (
            "url",
            r#""name": "PID", "source_url": "https://example.org/\u202egpj.exe""#,
            "\"source_url\" contains a format character (U+202E)",
        ),
        (
            "path",
            r#""name": "PID", "r1": "m\u202e.wasm""#,
            "\"r1\" contains a format character (U+202E)",
        ),
    ];
    for (folder, fields, expected) in cases {
        let manifest = if fields.contains("\"r1\"") {
            format!("{{{fields}}}")
        } else {
            format!(r#"{{{fields}, "r1": "m.wasm"}}"#)
        };
        let dir = entry(
            tmp.path(),
            folder,
            &manifest,
            &[("m.wasm", b"\0asm\x01\0\0\0")],
        );
        let error = load_manifest(&dir).expect_err(folder);
        assert!(
            matches!(error.problem, ManifestProblem::HiddenCharacter { .. }),
            "{folder}: {error}"
        );
        let message = error.to_string();
        assert_eq!(message.lines().count(), 1, "{message:?}");
        assert!(
            message.starts_with(&format!("{folder}/entry.json: ")),
            "{message}"
        );
        assert!(
            message.contains(expected),
            "{folder}: expected {expected:?} in {message:?}"
        );
        assert_clean("the message", &message);
    }
    // Letters of any script, and spaces, are fine.
    let dir = entry(
        tmp.path(),
        "fine",
        r#"{"name": "Équipe Ω 汉字 🚀", "team": "naïve café", "r1": "m.wasm"}"#,
        &[("m.wasm", b"")],
    );
    assert_eq!(load_manifest(&dir).unwrap().doc.name, "Équipe Ω 汉字 🚀");

    // In a batch: not judged, and shown under its folder's name, not as the look-alike.
    let entries = tmp.path().join("batch");
    entry(
        &entries,
        "lookalike",
        r#"{"name": "Baseline PID\u202e\u2066", "team": "Org\u200b", "r1": "m.wasm"}"#,
        &[("m.wasm", b"\0asm")],
    );
    run_batch(&quick(&entries, &tmp.path().join("out")), &|_| {}).unwrap();
    let board = read_leaderboard(&tmp.path().join("out"));
    let row = &board.entries[0];
    assert_eq!(
        (row.name.as_str(), row.team.as_deref(), row.verdict),
        ("lookalike", None, Verdict::NotJudged)
    );
    assert!(
        row.reasons[0].contains("\"name\" contains a format character (U+202E)"),
        "{:?}",
        row.reasons
    );
}

#[cfg(unix)]
#[test]
fn an_entry_json_or_an_entry_folder_linked_out_of_its_folder_is_refused_unread() {
    use std::os::unix::fs::symlink;
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let outside = tmp.path().join("outside");
    // An outside folder that looks like an entry, and an outside manifest with a secret in it.
    let pid_wat = include_str!("../../../sample-controllers/pid-wat/pid.wat");
    entry(
        &outside,
        "entry",
        r#"{"name": "Outside Name", "r1": "c.wat"}"#,
        &[("c.wat", pid_wat.as_bytes())],
    );
    std::fs::write(
        outside.join("secret.json"),
        r#"{"name": "n", "r1": "c.wat", "api_token": "hunter2"}"#,
    )
    .unwrap();

    let manifest_out = entries.join("manifest-out");
    std::fs::create_dir_all(&manifest_out).unwrap();
    std::fs::write(manifest_out.join("c.wat"), pid_wat).unwrap();
    symlink(outside.join("secret.json"), manifest_out.join("entry.json")).unwrap();
    symlink(outside.join("entry"), entries.join("folder-out")).unwrap();
    symlink(&entries, entries.join("folder-loop")).unwrap(); // the entries folder itself
    // Links that stay inside are followed: a manifest kept in a sub-folder, a second name for
    // an entry folder.
    let inside = entry(
        &entries,
        "manifest-in",
        r#"{"name": "in", "r1": "m.wasm"}"#,
        &[("m.wasm", &module(&["print"], None))],
    );
    std::fs::create_dir_all(inside.join("meta")).unwrap();
    std::fs::rename(inside.join("entry.json"), inside.join("meta/entry.json")).unwrap();
    symlink("meta/entry.json", inside.join("entry.json")).unwrap();
    symlink("manifest-in", entries.join("alias")).unwrap();

    let error = load_manifest(&manifest_out).unwrap_err();
    assert_eq!(
        error.to_string(),
        "manifest-out/entry.json: is a symbolic link that leads out of the entry folder (the file it points to was not read)"
    );
    assert_eq!(load_manifest(&inside).unwrap().doc.name, "in");

    let out = tmp.path().join("out");
    let summary = run_batch(&quick(&entries, &out), &|_| {}).unwrap();
    assert_eq!(summary.entries(), 5);
    assert_eq!(
        summary.count(Verdict::NotJudged),
        5,
        "nothing outside was judged"
    );
    let text = std::fs::read_to_string(out.join("leaderboard.json")).unwrap();
    for secret in ["api_token", "hunter2", "Outside Name", "outside"] {
        assert!(
            !text.contains(secret),
            "{secret} leaked into the leaderboard"
        );
    }
    let board = read_leaderboard(&out);
    let reason = |id: &str| board.entries.iter().find(|r| r.id == id).unwrap().reasons[0].clone();
    assert!(
        reason("manifest-out").contains("is a symbolic link that leads out of the entry folder")
    );
    for id in ["folder-out", "folder-loop"] {
        assert_eq!(
            reason(id),
            format!(
                "not judged: {id}: the entry folder is a symbolic link that leads out of the entries folder (nothing in it was read)"
            )
        );
    }
    for id in ["manifest-in", "alias"] {
        assert!(
            reason(id).contains("imports are not allowed: env.print"),
            "{id}: {}",
            reason(id)
        );
    }
}

/// Every file and folder under `dir`, relative.
fn tree(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for item in std::fs::read_dir(&d).unwrap() {
            let path = item.unwrap().path();
            out.push(path.strip_prefix(dir).unwrap().to_path_buf());
            if path.is_dir() && !path.is_symlink() {
                stack.push(path);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn an_output_folder_in_or_around_the_entries_folder_is_refused_before_anything_is_created() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let entries = root.join("E");
    wasm_entry(&entries, "e01", &module(&["print"], None));
    #[cfg(unix)]
    std::os::unix::fs::symlink(&entries, root.join("link-to-E")).unwrap();
    let before = tree(root);
    #[allow(unused_mut)]
    let mut cases: Vec<(PathBuf, PathBuf, &str)> = vec![
        (entries.clone(), entries.clone(), "is the entries folder"),
        (entries.clone(), entries.join("."), "is the entries folder"),
        (
            entries.clone(),
            entries.join("sub"),
            "is inside the entries folder",
        ),
        (
            entries.clone(),
            entries.join("sub/deeper"),
            "is inside the entries folder",
        ),
        (
            entries.clone(),
            entries.join("e01"),
            "is inside the entries folder",
        ),
        (
            entries.clone(),
            entries.join("new/../e01"),
            "is inside the entries folder",
        ),
        (
            entries.clone(),
            root.to_path_buf(),
            "holds the entries folder",
        ),
        (
            entries.join("e01"),
            entries.clone(),
            "holds the entries folder",
        ),
        (
            entries.join("e01"),
            root.join("E/e01/../../E"),
            "holds the entries folder",
        ),
    ];
    #[cfg(unix)]
    {
        cases.push((
            entries.clone(),
            root.join("link-to-E/sub"),
            "is inside the entries folder",
        ));
        cases.push((
            root.join("link-to-E"),
            entries.join("x"),
            "is inside the entries folder",
        ));
    }
    for (entries_dir, out, expected) in &cases {
        let error =
            run_batch(&quick(entries_dir, out), &|_| {}).expect_err(&out.display().to_string());
        assert!(matches!(error, BatchError::OutDir { .. }), "{error}");
        let message = error.to_string();
        assert!(
            message.contains(expected) && message.contains(&out.display().to_string()),
            "{}: {message}",
            out.display()
        );
        assert_eq!(message.lines().count(), 1);
        assert_eq!(tree(root), before, "{}: nothing created", out.display());
    }
    // The command line says so and exits with 2.
    let output = batch_cli(&entries, &entries.join("results"));
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("is inside the entries folder; give one outside it"),
        "{stderr}"
    );
    assert_eq!(tree(root), before);

    // A sibling whose name starts with the entries folder's is outside it.
    let summary = run_batch(&quick(&entries, &root.join("E-out/new")), &|_| {}).unwrap();
    assert_eq!(summary.entries(), 1);
}

/// An entry whose module does not compile: judged (not judged, with its reason) in no time.
fn broken_entry(root: &Path, folder: &str) {
    entry(root, folder, &format!(r#"{{"name": "{folder}", "r1": "m.wat"}}"#), &[("m.wat", b"(module")]);
}

#[test]
fn a_batch_leaves_the_organisers_files_in_its_output_folder_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    broken_entry(&entries, "e01");
    let out = tmp.path().join("out");
    std::fs::create_dir_all(out.join("results")).unwrap();
    let theirs = [
        (out.join("secret.key"), "0f1e2d3c4b5a69788796a5b4c3d2e1f0\n"),
        (out.join("notes.key"), "the organisers' notes\n"),
        (out.join("results/e01.key"), "not a key of armbench's\n"),
    ];
    for (path, text) in &theirs {
        std::fs::write(path, text).unwrap();
    }
    // What an earlier version kept beside a result: its own, and removed.
    std::fs::write(out.join("results/e02.key"), "armbench-batch-key/v1\njudge_version 0.1.0\n").unwrap();
    let summary = run_batch(&quick(&entries, &out), &|_| {}).unwrap();
    assert_eq!(summary.entries(), 1);
    assert!(!out.join("results/e02.key").exists(), "the legacy key file is the batch's own");
    // Resumed: everything reused, nothing of theirs gone.
    let again = run_batch(&quick(&entries, &out), &|_| {}).unwrap();
    assert_eq!((again.judged(), again.reused()), (0, 1));
    for (path, text) in &theirs {
        assert_eq!(std::fs::read_to_string(path).unwrap(), *text, "{path:?}");
    }

    // A leaderboard.json or shard.json that armbench did not write is neither replaced nor
    // removed: the batch refuses in one line, before judging.
    for (name, shard) in [("leaderboard.json", None), ("shard.json", Some("0/2")), ("leaderboard.json", Some("0/2"))] {
        let out = tmp.path().join(format!("out-{name}-{}", shard.is_some()));
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join(name), "{\"organiser\": \"mine\"}\n").unwrap();
        let options = BatchOptions { shard: shard.map(|s| s.parse().unwrap()), ..quick(&entries, &out) };
        let error = run_batch(&options, &|_| {}).unwrap_err().to_string();
        assert!(error.contains(&format!("{name}: not a file armbench wrote")), "{error}");
        assert_eq!(error.lines().count(), 1);
        assert_eq!(std::fs::read_to_string(out.join(name)).unwrap(), "{\"organiser\": \"mine\"}\n");
        assert!(!out.join("results/e01.json").exists(), "nothing judged");
    }
}

#[test]
fn a_manifest_or_module_with_more_than_one_hard_link_is_refused_unread() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let outside = tmp.path().join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("secret.json"), r#"{"name": "n", "r1": "c.wat", "api_token": "hunter2"}"#).unwrap();
    let pid_wat = include_str!("../../../sample-controllers/pid-wat/pid.wat");
    std::fs::write(outside.join("organisers.wat"), pid_wat).unwrap();

    let manifest = entries.join("manifest-linked");
    std::fs::create_dir_all(&manifest).unwrap();
    std::fs::write(manifest.join("c.wat"), pid_wat).unwrap();
    std::fs::hard_link(outside.join("secret.json"), manifest.join("entry.json")).unwrap();
    let module = entry(&entries, "module-linked", r#"{"name": "m", "r1": "c.wat"}"#, &[]);
    std::fs::hard_link(outside.join("organisers.wat"), module.join("c.wat")).unwrap();

    assert_eq!(
        load_manifest(&manifest).unwrap_err().to_string(),
        "manifest-linked/entry.json: has 2 hard links (a file with more than one may be a file outside the entry folder, and is not read; give it as a file of its own, e.g. a copy)"
    );
    assert!(matches!(
        load_manifest(&module).unwrap_err().problem,
        ManifestProblem::HardLinked { field: "r1", links: 2, .. }
    ));
    let out = tmp.path().join("out");
    let summary = run_batch(&quick(&entries, &out), &|_| {}).unwrap();
    assert_eq!(summary.count(Verdict::NotJudged), 2, "neither file was judged");
    let text = std::fs::read_to_string(out.join("leaderboard.json")).unwrap();
    assert!(!text.contains("api_token") && !text.contains("hunter2"), "{text}");
    let board = read_leaderboard(&out);
    let reason = |id: &str| board.entries.iter().find(|r| r.id == id).unwrap().reasons[0].clone();
    assert!(reason("module-linked").contains("\"r1\": module file \"c.wat\" has 2 hard links"), "{}", reason("module-linked"));
}

#[test]
fn folders_x_and_capital_x_and_x_2d711642_each_get_an_id_and_the_batch_and_its_shards_run() {
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    // SHA-256("x") starts with 2d711642: the id `x` got for colliding with `X` was the third
    // folder's name.
    for folder in ["x", "X", "x-2d711642"] {
        broken_entry(&entries, folder);
    }
    let summary = run_batch(&quick(&entries, &tmp.path().join("out")), &|_| {}).unwrap();
    let mut ids: Vec<String> = summary.reports.iter().map(|r| r.id.clone()).collect();
    ids.sort();
    assert_eq!(ids, ["X-4b68ab38", "x-2d711642-b88fcf70", "x-2d711642b726b044"]);
    let mut sharded = Vec::new();
    for k in 0..2 {
        let options = BatchOptions { shard: Some(format!("{k}/2").parse().unwrap()), ..quick(&entries, &tmp.path().join(format!("shard-{k}"))) };
        sharded.extend(run_batch(&options, &|_| {}).unwrap().reports.into_iter().map(|r| r.id));
    }
    sharded.sort();
    assert_eq!(sharded, ids, "every shard gives the same ids");
}
