//! The result document's loop margins (docs/benchmark.md §9): one row per controller, model
//! and gear slope; a controller that is not linear gets rows that say so, without numbers.

use armbench_core::controller::Controller;
use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
use armbench_core::model::ModelId;
use armbench_results::{EntryDoc, ModuleDoc, ResultDoc};

fn entry_doc() -> EntryDoc {
    let module = || ModuleDoc { source: "native".into(), sha256: None };
    EntryDoc {
        name: "test".into(),
        team: None,
        source_url: None,
        r1: module(),
        r2: module(),
        same_controller: true,
        manifest_sha256: None,
        submitted_at: None,
    }
}

fn document(factory: &dyn armbench_core::controller::ControllerFactory) -> serde_json::Value {
    let e = Judge::new(JudgeOptions { noise: false, ..Default::default() }).evaluate(Entry::single(factory));
    serde_json::to_value(ResultDoc::new(entry_doc(), &e)).unwrap()
}

#[test]
fn the_example_pid_has_a_row_per_model_and_slope_with_section_9s_figures() {
    let d = document(&armbench_sdk::ExamplePid::new);
    let rows = d["margins"].as_array().unwrap();
    assert_eq!(rows.len(), ModelId::all().count() * 5);
    // One vocabulary across the result: the model's key, with its label beside it.
    let nominal: Vec<_> = rows.iter().filter(|r| r["model"] == "nom").collect();
    assert_eq!(nominal.len(), 5);
    assert!(nominal.iter().all(|r| r["model_label"] == "M_nom"));
    let (soft, stiff) = (nominal[0], nominal[4]);
    assert!((soft["spring_slope_nm_per_rad"].as_f64().unwrap() - 100.0 / 6.0).abs() < 1e-9);
    assert_eq!(stiff["spring_slope_nm_per_rad"], 100.0);
    for (row, gm, pm, dm) in [(soft, 6.19, 53.65, 4.99e-3), (stiff, 6.115, 60.09, 5.06e-3)] {
        assert_eq!(row["controller"], "R1=R2");
        assert_eq!(row["linear"], true);
        assert_eq!(row["closed_loop_stable"], true);
        assert!((row["gain_margin"].as_f64().unwrap() - gm).abs() < 0.005, "{row}");
        assert!((row["phase_margin_deg"].as_f64().unwrap() - pm).abs() < 0.01, "{row}");
        assert!((row["delay_margin_s"].as_f64().unwrap() - dm).abs() < 0.005e-3, "{row}");
        assert!(row["sensitivity_peak"].as_f64().unwrap() > 1.0);
    }
    let c = &d["controllers"][0];
    assert_eq!(c["linear"], true);
    assert_eq!(c["state_space"]["b"].as_array().unwrap().len(), 2, "the PID is of order 2");
}

/// The example PID with a relay on the measured angle: not linear near rest.
struct RelayPid(armbench_sdk::ExamplePid);
impl Controller for RelayPid {
    fn step(&mut self, y: f64) -> f64 {
        let relay = if y > 1e-4 { -0.03 } else if y < -1e-4 { 0.03 } else { 0.0 };
        self.0.step(y) + relay
    }
}

#[test]
fn a_controller_that_is_not_linear_gets_rows_saying_so_and_no_numbers() {
    let d = document(&|| RelayPid(armbench_sdk::ExamplePid::new()));
    let c = &d["controllers"][0];
    assert_eq!(c["linear"], false);
    assert_eq!(c["identification"], "not_linear");
    assert!(c["reason"].as_str().unwrap().len() > 10, "{c}");
    assert!(c["state_space"].is_null());
    let rows = d["margins"].as_array().unwrap();
    assert_eq!(rows.len(), ModelId::all().count() * 5);
    for row in rows {
        assert_eq!(row["linear"], false);
        for field in ["gain_margin", "phase_margin_deg", "delay_margin_s", "sensitivity_peak", "closed_loop_stable"] {
            assert!(row[field].is_null(), "{field} in {row}");
        }
    }
}
