//! The JSON Schemas in `host/jsonschemas/` describe exactly what the judge writes: real
//! documents are checked against them with a small validator for the subset of JSON Schema the
//! files use (type, const, enum, properties, required, additionalProperties, items, oneOf, $ref).

use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
use armbench_results::{EntryDoc, LeaderboardDoc, ModuleDoc, ResultDoc, TracesDoc};
use serde_json::Value;

fn schema(name: &str) -> Value {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("jsonschemas").join(name);
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn type_matches(t: &str, v: &Value) -> bool {
    match t {
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "boolean" => v.is_boolean(),
        "null" => v.is_null(),
        "integer" => v.is_u64() || v.is_i64(),
        "number" => v.is_number(),
        other => panic!("the validator does not know type {other}"),
    }
}

/// Every violation, as `path: what`.
fn validate(root: &Value, schema: &Value, v: &Value, path: &str, errors: &mut Vec<String>) {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r.strip_prefix("#/$defs/").expect("local refs only");
        return validate(root, &root["$defs"][name], v, path, errors);
    }
    if let Some(options) = schema.get("oneOf").and_then(Value::as_array) {
        let passing = options
            .iter()
            .filter(|s| {
                let mut e = Vec::new();
                validate(root, s, v, path, &mut e);
                e.is_empty()
            })
            .count();
        if passing != 1 {
            errors.push(format!("{path}: matches {passing} of oneOf"));
        }
        return;
    }
    if let Some(c) = schema.get("const").filter(|c| *c != v) {
        errors.push(format!("{path}: expected {c}, found {v}"));
    }
    if let Some(e) = schema.get("enum").and_then(Value::as_array).filter(|e| !e.contains(v)) {
        errors.push(format!("{path}: {v} not in {e:?}"));
    }
    if let Some(t) = schema.get("type") {
        let ok = match t {
            Value::String(t) => type_matches(t, v),
            Value::Array(ts) => ts.iter().any(|t| type_matches(t.as_str().unwrap(), v)),
            _ => panic!("bad type in schema at {path}"),
        };
        if !ok {
            errors.push(format!("{path}: expected type {t}, found {v}"));
            return;
        }
    }
    if let Some(obj) = v.as_object() {
        let props = schema.get("properties").and_then(Value::as_object);
        for req in schema.get("required").and_then(Value::as_array).into_iter().flatten() {
            if !obj.contains_key(req.as_str().unwrap()) {
                errors.push(format!("{path}: missing required {req}"));
            }
        }
        for (k, child) in obj {
            match props.and_then(|p| p.get(k)) {
                Some(s) => validate(root, s, child, &format!("{path}.{k}"), errors),
                None if schema.get("additionalProperties") == Some(&Value::Bool(false)) => {
                    errors.push(format!("{path}: property {k} is not in the schema"))
                }
                None => {}
            }
        }
    }
    if let (Some(items), Some(arr)) = (schema.get("items"), v.as_array()) {
        for (i, child) in arr.iter().enumerate() {
            validate(root, items, child, &format!("{path}[{i}]"), errors);
        }
    }
}

fn assert_valid(schema_file: &str, doc: &Value) {
    let s = schema(schema_file);
    let mut errors = Vec::new();
    validate(&s, &s, doc, "$", &mut errors);
    assert!(errors.is_empty(), "{schema_file}:\n{}", errors.join("\n"));
}

fn entry_doc(name: &str) -> EntryDoc {
    let m = ModuleDoc { source: "builtin:pid".into(), sha256: None };
    EntryDoc { name: name.into(), team: Some("t".into()), source_url: None, r1: m.clone(), r2: m, same_controller: true }
}

#[test]
fn result_traces_and_leaderboard_documents_match_their_schemas() {
    let judge = Judge::new(JudgeOptions { keep_traces: true, ..Default::default() });
    let good = judge.evaluate(Entry::single(&armbench_sdk::ExamplePid::new));
    let result = ResultDoc::new(entry_doc("pid"), &good);
    assert_valid("result-v1.json", &serde_json::to_value(&result).unwrap());
    assert_valid("traces-v1.json", &serde_json::to_value(TracesDoc::new(&good)).unwrap());

    let not_judged = ResultDoc::not_judged(entry_doc("broken"), result.options, "not a WebAssembly module".into());
    assert_valid("result-v1.json", &serde_json::to_value(&not_judged).unwrap());

    let board = LeaderboardDoc::rank(&[("pid".into(), result, true), ("broken".into(), not_judged, false)]);
    assert_eq!(board.entries[0].rank, Some(1));
    assert_eq!(board.entries[1].rank, None);
    assert_valid("leaderboard-v1.json", &serde_json::to_value(&board).unwrap());
}

#[test]
fn the_entry_manifest_schema_matches_what_the_batch_reads() {
    use armbench_results::EntryManifest;
    let full = EntryManifest {
        name: "PID".into(),
        team: Some("t".into()),
        r1: "a.wasm".into(),
        r2: Some("b.wasm".into()),
        source_url: Some("https://example.org".into()),
    };
    let minimal = EntryManifest { name: "PID".into(), team: None, r1: "a.wasm".into(), r2: None, source_url: None };
    for m in [full, minimal] {
        let v = serde_json::to_value(&m).unwrap();
        assert_valid("entry-manifest-v1.json", &v);
        assert_eq!(serde_json::from_value::<EntryManifest>(v).unwrap(), m);
    }
}

#[test]
fn the_validator_rejects_a_document_that_breaks_the_schema() {
    let s = schema("leaderboard-v1.json");
    let mut errors = Vec::new();
    validate(&s, &s, &serde_json::json!({"schema": "armbench-leaderboard/v1", "entries": [{"rank": "first"}], "extra": 1}), "$", &mut errors);
    assert!(errors.iter().any(|e| e.contains("judge_version")));
    assert!(errors.iter().any(|e| e.contains("extra")));
    assert!(errors.iter().any(|e| e.contains("rank")));
}
