//! The plant models and the criteria table, as `armbench model --json` and the result
//! documents describe them.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::Serialize;

use armbench_core::criteria::{CRITERIA, Limit, Measure};
use armbench_core::model::{ModelId, ModelSet};
use armbench_results::model_doc::{ModelPlantDoc, frequency_grid_hz};
use armbench_results::sanitise;

/// The model with this key, or `ValueError` listing the keys.
pub(crate) fn model_of(key: &str) -> PyResult<ModelId> {
    ModelId::from_key(key).ok_or_else(|| {
        let known: Vec<String> = ModelId::all().map(ModelId::key).collect();
        PyValueError::new_err(format!(
            "unknown model `{}` (known: {})",
            sanitise::one_line(key, sanitise::MAX_FRAGMENT_CHARS),
            known.join(", ")
        ))
    })
}

/// Every model's key, in the judge's order: `nom`, then M1's and M2's ten each (the two
/// stability-margin variants with `margin_runs=True`).
#[pyfunction]
#[pyo3(signature = (margin_runs = false))]
pub fn models(margin_runs: bool) -> Vec<String> {
    ModelId::all()
        .filter(|m| margin_runs || !matches!(m, ModelId::GainMargin | ModelId::DelayMargin))
        .map(ModelId::key)
        .collect()
}

#[derive(Serialize)]
struct ModelWithGrid {
    frequency_hz: Vec<f64>,
    model: ModelPlantDoc,
}

/// One model of `armbench model --json` (its `models[]` entry) and the frequency grid of its
/// responses, as Python objects.
#[pyfunction]
pub fn model_document<'py>(py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    let model = model_of(key)?;
    let frequency_hz = frequency_grid_hz();
    let doc = ModelWithGrid { model: ModelPlantDoc::new(model, &frequency_hz), frequency_hz };
    Ok(pythonize::pythonize(py, &doc)?)
}

#[derive(Serialize)]
struct CriterionRow {
    key: &'static str,
    heading: &'static str,
    description: &'static str,
    unit: &'static str,
    weight: f64,
    /// `tool_peak_to_peak`, `settling_time`, `torque_peak_to_peak`, `torque_peak`, `torque_rms`.
    measure: &'static str,
    /// The windows `[a, b)` it is measured over, s (a settling time: from the event until it
    /// stops looking).
    windows_s: Vec<[f64; 2]>,
    /// The requirement's limit per set (`nom`, `m1`, `m2`), when it carries one.
    limit: Option<[f64; 3]>,
}

/// The criteria table (SPEC §5–§6), in report order.
#[pyfunction]
pub fn criteria_table(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    let run_s = armbench_core::scenario::sample_time_s(armbench_core::scenario::SAMPLES - 1);
    let rows: Vec<CriterionRow> = CRITERIA
        .iter()
        .map(|s| {
            let (measure, windows_s) = match s.measure {
                Measure::ToolPeakToPeak { from_s, to_s } => ("tool_peak_to_peak", vec![[from_s, to_s]]),
                Measure::SettlingTime { from_s, until_s, .. } => ("settling_time", vec![[from_s, until_s]]),
                Measure::TorquePeakToPeak { windows_s } => ("torque_peak_to_peak", windows_s.iter().map(|&(a, b)| [a, b]).collect()),
                Measure::TorquePeak => ("torque_peak", vec![[0.0, run_s]]),
                Measure::TorqueRms => ("torque_rms", vec![[0.0, run_s]]),
            };
            let limit = s.requirement.map(|l: Limit| ModelSet::ALL.map(|set| l.for_set(set)));
            CriterionRow {
                key: s.key,
                heading: s.heading,
                description: s.description,
                unit: s.unit.symbol(),
                weight: s.weight,
                measure,
                windows_s,
                limit,
            }
        })
        .collect();
    Ok(pythonize::pythonize(py, &rows)?)
}
