//! The JSON Schemas in `host/results/jsonschemas/` are generated from the document types
//! ([`armbench_results::schema::schemas`]) and describe exactly what the judge writes: real
//! documents are checked against them with the `jsonschema` crate (draft 2020-12), and documents
//! that break them must fail.
//!
//! After changing a document type, rewrite the committed schemas with
//! `ARMBENCH_BLESS=1 cargo test --workspace --test results -- json_schemas`.

use std::path::PathBuf;

use armbench_core::criteria::{Criteria, Criterion};
use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
use armbench_results::{
    CriteriaDoc, EntryDoc, EntryManifest, LeaderboardDoc, ModuleDoc, ResultDoc, TracesDoc,
};
use serde_json::{Value, json};

fn schema_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("jsonschemas")
}

#[test]
fn the_committed_schemas_are_the_generated_ones() {
    let bless = std::env::var_os("ARMBENCH_BLESS").is_some_and(|v| v == "1");
    let mut stale = Vec::new();
    for (name, schema) in armbench_results::schema::schemas() {
        let generated = serde_json::to_string_pretty(&schema).unwrap() + "\n";
        let path = schema_dir().join(name);
        if bless {
            std::fs::write(&path, &generated).unwrap();
        } else if std::fs::read_to_string(&path).ok().as_deref() != Some(generated.as_str()) {
            stale.push(name);
        }
    }
    assert!(
        stale.is_empty(),
        "{stale:?} differ from the schemas generated from the types; if the types changed on \
         purpose, run `ARMBENCH_BLESS=1 cargo test --workspace --test results -- json_schemas` and \
         commit the files"
    );
    // Every committed schema is a generated one (no stale file left behind after a rename).
    let mut committed: Vec<String> = std::fs::read_dir(schema_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    committed.sort();
    let mut generated: Vec<String> =
        armbench_results::schema::schemas().into_iter().map(|(n, _)| n.to_string()).collect();
    generated.sort();
    assert_eq!(committed, generated);
}

/// The committed schema `name` (which the test above keeps equal to the generated one).
fn validator(name: &str) -> jsonschema::Validator {
    let path = schema_dir().join(name);
    let schema: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(
        schema["$schema"], "https://json-schema.org/draft/2020-12/schema",
        "{name}: schemars emits draft 2020-12"
    );
    jsonschema::draft202012::new(&schema).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Every violation, as `instance path: message`.
fn errors(schema_file: &str, doc: &Value) -> Vec<String> {
    let v = validator(schema_file);
    v.iter_errors(doc).map(|e| format!("{}: {e}", e.instance_path())).collect()
}

fn assert_valid(schema_file: &str, doc: &Value) {
    let e = errors(schema_file, doc);
    assert!(e.is_empty(), "{schema_file}:\n{}", e.join("\n"));
}

/// Asserts that `doc` breaks `schema_file`, with a violation mentioning `what`.
fn assert_invalid(schema_file: &str, doc: &Value, what: &str) {
    let e = errors(schema_file, doc);
    assert!(
        e.iter().any(|e| e.contains(what)),
        "{schema_file}: expected a violation about {what}, got {e:#?}"
    );
}

fn entry_doc(name: &str) -> EntryDoc {
    let m = ModuleDoc { source: "builtin:pid".into(), sha256: None };
    EntryDoc {
        name: name.into(),
        team: Some("t".into()),
        source_url: None,
        r1: m.clone(),
        r2: m,
        same_controller: true,
        manifest_sha256: None,
        submitted_at: None,
    }
}

/// The example PID judged natively with traces, its documents, a not-judged result and the
/// leaderboard of the two.
struct Documents {
    result: Value,
    traces: Value,
    not_judged: Value,
    board: Value,
}

fn documents() -> &'static Documents {
    static DOCS: std::sync::OnceLock<Documents> = std::sync::OnceLock::new();
    DOCS.get_or_init(|| {
        let judge = Judge::new(JudgeOptions { keep_traces: true, ..Default::default() });
        let good = judge.evaluate(Entry::single(&armbench_sdk::ExamplePid::new));
        let result = ResultDoc::new(entry_doc("pid"), &good);
        let traces = TracesDoc::new(&good, result.inputs());
        assert!(!traces.runs.is_empty());
        let not_judged = ResultDoc::not_judged(
            entry_doc("broken"),
            result.options,
            result.scenario.clone(),
            "not a WebAssembly module".into(),
        );
        let board = LeaderboardDoc::rank(&[
            ("pid".into(), result.clone(), true),
            ("broken".into(), not_judged.clone(), false),
        ]);
        assert_eq!(board.entries[0].rank, Some(1));
        assert_eq!(board.entries[1].rank, None);
        // A document reads back as what was written.
        let result_value = serde_json::to_value(&result).unwrap();
        assert_eq!(serde_json::from_value::<ResultDoc>(result_value.clone()).unwrap(), result);
        Documents {
            result: result_value,
            traces: serde_json::to_value(&traces).unwrap(),
            not_judged: serde_json::to_value(&not_judged).unwrap(),
            board: serde_json::to_value(&board).unwrap(),
        }
    })
}

#[test]
fn result_traces_and_leaderboard_documents_match_their_schemas() {
    let d = documents();
    assert_valid("result-v6.json", &d.result);
    assert_valid("traces-v3.json", &d.traces);
    assert_valid("result-v6.json", &d.not_judged);
    assert_valid("leaderboard-v4.json", &d.board);
}

#[test]
fn the_entry_manifest_schema_matches_what_the_batch_reads() {
    let full = EntryManifest {
        name: "PID".into(),
        team: Some("t".into()),
        r1: "a.wasm".into(),
        r2: Some("b.wasm".into()),
        source_url: Some("https://example.org".into()),
        submitted_at: Some("2026-03-01T12:00:00.25Z".into()),
    };
    let minimal = EntryManifest {
        name: "PID".into(),
        team: None,
        r1: "a.wasm".into(),
        r2: None,
        source_url: None,
        submitted_at: None,
    };
    for m in [full, minimal] {
        let v = serde_json::to_value(&m).unwrap();
        assert_valid("entry-manifest-v1.json", &v);
        assert_eq!(serde_json::from_value::<EntryManifest>(v).unwrap(), m);
    }
}

#[test]
fn documents_that_break_the_schemas_fail_validation() {
    let d = documents();

    // A required field missing.
    let mut r = d.result.clone();
    r.as_object_mut().unwrap().remove("k_total");
    assert_invalid("result-v6.json", &r, "k_total");
    let mut r = d.result.clone();
    r["entry"].as_object_mut().unwrap().remove("r1");
    assert_invalid("result-v6.json", &r, "r1");

    // A word that is not the benchmark's: a verdict, a requirement, a role.
    let mut r = d.result.clone();
    r["verdict"] = json!("winner");
    assert_invalid("result-v6.json", &r, "/verdict");
    let mut r = d.result.clone();
    r["requirements"][0]["name"] = json!("ts5");
    assert_invalid("result-v6.json", &r, "/requirements/0/name");
    let mut r = d.result.clone();
    r["runs"][0]["controller"] = json!("R3");
    assert_invalid("result-v6.json", &r, "/runs/0/controller");

    // A wrong `schema` string, in each document.
    for (file, doc) in [
        ("result-v6.json", &d.result),
        ("traces-v3.json", &d.traces),
        ("leaderboard-v4.json", &d.board),
    ] {
        let mut v = doc.clone();
        v["schema"] = json!("armbench-result/v0");
        assert_invalid(file, &v, "/schema");
    }

    // A criterion missing, an unknown one, or one that is not a number, in a set's criteria
    // (the only violation, reported at the nullable criteria; what it is, is checked below).
    let mut r = d.result.clone();
    r["sets"]["m1"]["criteria"].as_object_mut().unwrap().remove("t_rms");
    assert_invalid("result-v6.json", &r, "/sets/m1/criteria");
    let mut r = d.result.clone();
    r["sets"]["m1"]["models"][3]["criteria"]["e9"] = json!(1.0);
    assert_invalid("result-v6.json", &r, "/sets/m1/models/3/criteria");
    let mut r = d.result.clone();
    r["sets"]["nom"]["criteria"]["e1"] = json!("small");
    assert_invalid("result-v6.json", &r, "/sets/nom/criteria");
    let result: Value = serde_json::from_str(
        &std::fs::read_to_string(schema_dir().join("result-v6.json")).unwrap(),
    )
    .unwrap();
    let criteria = jsonschema::draft202012::new(
        &json!({"$defs": result["$defs"], "$ref": "#/$defs/CriteriaDoc"}),
    )
    .unwrap();
    let nom = &d.result["sets"]["nom"]["criteria"];
    assert!(criteria.is_valid(nom));
    for (change, what) in [
        (json!({"remove": "t_rms"}), "t_rms"),
        (json!({"add": "e9"}), "e9"),
        (json!({"set": "e1"}), "small"),
    ] {
        let mut c = nom.clone();
        let o = c.as_object_mut().unwrap();
        if let Some(k) = change["remove"].as_str() {
            o.remove(k);
        } else if let Some(k) = change["add"].as_str() {
            o.insert(k.into(), json!(1.0));
        } else {
            o.insert(change["set"].as_str().unwrap().into(), json!("small"));
        }
        let e: Vec<String> = criteria.iter_errors(&c).map(|e| e.to_string()).collect();
        assert!(e.iter().any(|e| e.contains(what)), "{what}: {e:?}");
    }

    // A trace that is not a list of numbers.
    let mut t = d.traces.clone();
    t["runs"][0]["tool_position_mm_max"][7] = json!("peak");
    assert_invalid("traces-v3.json", &t, "tool_position_mm_max");

    // What the old hand-written validator was checked against: a leaderboard with a field
    // missing, a row of the wrong type and a property the schema does not know.
    let bad =
        json!({"schema": "armbench-leaderboard/v1", "entries": [{"rank": "first"}], "extra": 1});
    for what in ["judge_version", "extra", "first"] {
        assert_invalid("leaderboard-v4.json", &bad, what);
    }

    // An unknown manifest field, and manifest values the batch refuses.
    let manifest = json!({"name": "PID", "r1": "a.wasm"});
    assert_valid("entry-manifest-v1.json", &manifest);
    let mut m = manifest.clone();
    m["r3"] = json!("c.wasm");
    assert_invalid("entry-manifest-v1.json", &m, "r3");
    assert!(serde_json::from_value::<EntryManifest>(m).is_err(), "serde rejects it too");
    let mut m = manifest.clone();
    m.as_object_mut().unwrap().remove("r1");
    assert_invalid("entry-manifest-v1.json", &m, "r1");
    for (key, value) in
        [("name", json!("")), ("team", json!("x".repeat(101))), ("source_url", json!("ftp://x"))]
    {
        let mut m = manifest.clone();
        m[key] = value;
        assert!(!validator("entry-manifest-v1.json").is_valid(&m), "{key}: {m}");
    }
}

#[test]
fn criteria_are_an_object_keyed_by_the_table() {
    let values = std::array::from_fn(|i| i as f64 + 0.25);
    let doc = CriteriaDoc(Criteria::from_values(values));
    let text = serde_json::to_string(&doc).unwrap();
    let keys: Vec<String> = Criterion::ALL.iter().map(|c| c.key().to_string()).collect();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v.as_object().unwrap().len(), Criterion::ALL.len());
    // In table order.
    let mut at = 0;
    for (i, k) in keys.iter().enumerate() {
        let pos = text[at..].find(&format!("\"{k}\":{}", i as f64 + 0.25)).unwrap() + at;
        at = pos;
        assert_eq!(doc[Criterion::ALL[i]], values[i]);
        assert_eq!(doc.get(Criterion::ALL[i]), values[i]);
    }
    assert_eq!(serde_json::from_str::<CriteriaDoc>(&text).unwrap(), doc);

    let mut missing = v.clone();
    missing.as_object_mut().unwrap().remove("ts2");
    let e = serde_json::from_value::<CriteriaDoc>(missing).unwrap_err().to_string();
    assert!(e.contains("ts2"), "{e}");
    let mut unknown = v.clone();
    unknown["e9"] = json!(1.0);
    let e = serde_json::from_value::<CriteriaDoc>(unknown).unwrap_err().to_string();
    assert!(e.contains("e9"), "{e}");
    let mut wrong = v.clone();
    wrong["e1"] = json!("one");
    assert!(serde_json::from_value::<CriteriaDoc>(wrong).is_err());
    // Integers are numbers, as for any f64 field.
    let mut int = v;
    int["e1"] = json!(3);
    assert_eq!(serde_json::from_value::<CriteriaDoc>(int).unwrap()[Criterion::E1], 3.0);

    // The schema: one required number per criterion, with its heading and unit, nothing else.
    let result: Value = serde_json::from_str(
        &std::fs::read_to_string(schema_dir().join("result-v6.json")).unwrap(),
    )
    .unwrap();
    let s = &result["$defs"]["CriteriaDoc"];
    assert_eq!(s["additionalProperties"], json!(false));
    assert_eq!(s["required"], json!(keys));
    for c in Criterion::ALL {
        let p = &s["properties"][c.key()];
        assert_eq!(p["type"], "number");
        let d = p["description"].as_str().unwrap();
        assert!(d.contains(c.heading()) && d.contains(c.unit()), "{d}");
    }
}
