//! The input format's JSON Schema (`controller-v1.schema.json`) is the one generated from the
//! reader's types, is valid draft 2020-12, accepts the examples, refuses what it can see is
//! wrong, and names exactly the fields the reader knows.
//!
//! After changing the document's types, rewrite the committed file with
//! `ARMBENCH_BLESS=1 cargo test --workspace --test schema` and commit it with the change.

use serde_json::{Value, json};

const SCHEMA_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/controller-v1.schema.json");

/// The committed schema (which the first test keeps equal to the generated one): what other
/// tools read.
fn schema() -> Value {
    serde_json::from_str(&std::fs::read_to_string(SCHEMA_FILE).unwrap()).unwrap()
}

fn validator() -> jsonschema::Validator {
    jsonschema::draft202012::new(&schema()).unwrap()
}

fn example(name: &str) -> Value {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn the_committed_schema_is_the_generated_one() {
    let generated = serde_json::to_string_pretty(&armbench_codegen::json_schema()).unwrap() + "\n";
    if std::env::var_os("ARMBENCH_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(SCHEMA_FILE, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(SCHEMA_FILE).unwrap();
    assert!(
        committed == generated,
        "controller-v1.schema.json differs from the schema generated from the reader's types; if \
         the types changed on purpose, run `ARMBENCH_BLESS=1 cargo test --workspace --test schema` \
         and commit the file"
    );
    assert_eq!(schema()["$schema"], "https://json-schema.org/draft/2020-12/schema");
    assert_eq!(schema()["title"], armbench_codegen::SCHEMA);
    assert_eq!(schema()["properties"]["schema"]["const"], armbench_codegen::SCHEMA);
}

#[test]
fn the_examples_are_valid_against_the_schema() {
    let v = validator();
    for name in ["example-pid-state-space.json", "example-pid-transfer-function.json"] {
        let doc = example(name);
        let errors: Vec<String> = v.iter_errors(&doc).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{name}: {errors:?}");
    }
}

#[test]
fn the_schema_refuses_what_it_can_see() {
    let v = validator();
    let base = example("example-pid-state-space.json");
    type Edit = Box<dyn Fn(&mut Value)>;
    let edits: Vec<(&str, Edit)> = vec![
        ("unknown top field", Box::new(|d| d["gain"] = json!(1))),
        ("unknown state_space field", Box::new(|d| d["state_space"]["e"] = json!(1))),
        ("wrong schema", Box::new(|d| d["schema"] = json!("armbench-controller/v2"))),
        ("wrong sample time", Box::new(|d| d["sample_time_s"] = json!(0.001))),
        ("wrong input", Box::new(|d| d["input"] = json!("e"))),
        ("both forms", Box::new(|d| d["transfer_function"] = json!({"num": [1], "den": [1]}))),
        ("neither form", Box::new(|d| { d.as_object_mut().unwrap().remove("state_space"); })),
        ("d an array", Box::new(|d| d["state_space"]["d"] = json!([[1.0]]))),
        ("b nested", Box::new(|d| d["state_space"]["b"] = json!([[1.0], [2.0], [3.0]]))),
        ("one limit", Box::new(|d| d["output_limits_nm"] = json!([1.0]))),
        ("an anti-windup without limits", Box::new(|d| d["anti_windup_gain"] = json!([0.1, 0.2, 0.3]))),
        ("an anti-windup gain not a list", Box::new(|d| {
            d["output_limits_nm"] = json!([-20.0, 20.0]);
            d["anti_windup_gain"] = json!(0.1);
        })),
        ("missing input", Box::new(|d| { d.as_object_mut().unwrap().remove("input"); })),
    ];
    for (what, edit) in edits {
        let mut doc = base.clone();
        edit(&mut doc);
        assert!(!v.is_valid(&doc), "the schema accepts a document with {what}");
        assert!(armbench_codegen::parse(&doc.to_string()).is_err(), "the reader accepts a document with {what}");
    }
}

/// The schema's property names are the reader's, at the top and in each section: the reader's
/// list is the one its unknown-field error gives.
#[test]
fn the_schema_and_the_reader_know_the_same_fields() {
    let s = schema();
    let base = example("example-pid-state-space.json");
    let sorted = |mut v: Vec<String>| {
        v.sort();
        v
    };
    let in_schema = |props: &Value| sorted(props.as_object().unwrap().keys().cloned().collect());
    let in_reader = |doc: Value| {
        let error = armbench_codegen::parse(&doc.to_string()).unwrap_err().to_string();
        // serde's words: "unknown field `zz`, expected one of `a`, `b`" (or "expected `a` or `b`").
        let list = error.split(", expected ").nth(1).unwrap_or_else(|| panic!("{error}"));
        sorted(list.split('`').skip(1).step_by(2).map(String::from).collect())
    };

    let mut doc = base.clone();
    doc["zz"] = json!(1);
    assert_eq!(in_schema(&s["properties"]), in_reader(doc));

    let mut doc = base.clone();
    doc["state_space"]["zz"] = json!(1);
    assert_eq!(in_schema(&s["properties"]["state_space"]["properties"]), in_reader(doc));

    let mut doc = base.clone();
    doc.as_object_mut().unwrap().remove("state_space");
    doc["transfer_function"] = json!({"num": [1.0], "den": [1.0], "zz": 1});
    assert_eq!(in_schema(&s["properties"]["transfer_function"]["properties"]), in_reader(doc));
}
