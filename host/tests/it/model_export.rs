//! `armbench model`: the plant-model export end to end (the document itself is tested in
//! `host/results/tests/it/model_doc.rs`).

use crate::common;
use common::armbench;


#[test]
fn model_json_exports_every_model_at_every_slope() {
    let (code, out, err) = armbench(&["model", "--json"]);
    assert_eq!(code, armbench::exit_code::VALID, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["schema"], "armbench-model/v1");
    let models = v["models"].as_array().unwrap();
    assert_eq!(models.len(), 23);
    assert_eq!(models[0]["label"], "M_nom");
    assert_eq!(models[1]["label"], "M_nom, loop gain x2.5");
    assert_eq!(models[2]["label"], "M_nom, delay x4");
    assert_eq!(models[5]["label"], "M1 #3");
    assert_eq!(models[22]["model"], "m2.10");
    for m in models {
        assert_eq!(m["slopes"].as_array().unwrap().len(), 5, "{}", m["label"]);
        assert_eq!(m["slopes"][0]["continuous"]["a"].as_array().unwrap().len(), 8);
    }
    // The document is the library's, byte for byte.
    let doc = armbench::output::ModelDoc::new(&armbench::model::ModelId::all().collect::<Vec<_>>());
    assert_eq!(out, serde_json::to_string(&doc).unwrap() + "\n");
}

#[test]
fn one_model_by_label_or_key_and_a_readable_summary() {
    for name in ["M1 #3", "m1.3"] {
        let (code, out, _) = armbench(&["model", "--json", "--model", name]);
        assert_eq!(code, 0);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["models"].as_array().unwrap().len(), 1);
        assert_eq!(v["models"][0]["label"], "M1 #3");
    }
    let (code, out, _) = armbench(&["model", "--model", "M2"]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().filter(|l| l.starts_with("M2 #")).count(), 10);

    let (code, out, _) = armbench(&["model", "--model", "M_nom"]);
    assert_eq!(code, 0);
    for needle in ["M_nom (nom)", "Td 0.5 ms = 1 sample: y_k = qm(t_k-1)", "slope   16.67 Nm/rad", "slope     100 Nm/rad", "8.809 Hz"] {
        assert!(out.contains(needle), "missing {needle:?} in\n{out}");
    }
    let (_, out, _) = armbench(&["model", "--model", "M1 #1"]);
    assert!(out.contains("y_k = 0.9 qm(t_k-1) + 0.1 qm(t_k-2)"), "{out}");
}

#[test]
fn out_writes_the_file_and_an_unwritable_one_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plant.json");
    let (code, out, _) = armbench(&["model", "--json", "--model", "nom", "--out", path.to_str().unwrap()]);
    assert_eq!((code, out.as_str()), (0, ""));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["models"][0]["model"], "nom");

    let bad = dir.path().join("no/such/dir/plant.json");
    let (code, _, err) = armbench(&["model", "--json", "--out", bad.to_str().unwrap()]);
    assert_eq!(code, armbench::exit_code::OUTPUT_NOT_WRITTEN);
    assert!(err.contains("plant.json") && err.trim().lines().count() == 1, "{err}");
}

#[test]
fn an_unknown_model_is_one_line_and_exit_2() {
    let (code, out, err) = armbench(&["model", "--json", "--model", "M3 #1"]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(out.is_empty());
    assert!(err.contains("unknown model `M3 #1`") && err.trim().lines().count() == 1, "{err}");
}
