//! Judging, simulating and the loop's frequency response, as `armbench judge` does them.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use rayon::prelude::*;

use armbench_core::evaluation::{ControllerRole, Entry, Evaluation, Judge, JudgeOptions, PlannedRun, Roles};
use armbench_core::full_trace;
use armbench_core::identification::identify;
use armbench_core::linearisation::LinearPlant;
use armbench_core::frequency_response::{self, log_frequency_grid_hz};
use armbench_core::margins::loop_margins;
use armbench_core::noise::BENCHMARK_SEED;
use armbench_core::secret::{Scenario, Secret};
use armbench_results::report::{self, ReportOptions};
use armbench_results::{EntryDoc, MarginDoc, ResultDoc};

use crate::controller::NativeController;
use crate::model::model_of;

/// The most extra noise seeds a judgement takes (as `armbench judge --seeds`).
const MAX_SEEDS: u32 = 1000;

/// What to judge on, checked as the CLI checks its flags (`--seed`, `--secret`, `--audit` and
/// `--seeds` need the noise; a secret scenario draws its own noise).
fn request(
    noise: bool,
    seed: Option<u64>,
    audit: bool,
    seeds: u32,
    secret: Option<Vec<u8>>,
    margins: bool,
    keep_traces: bool,
) -> PyResult<(JudgeOptions, Scenario)> {
    let refuse = |what: &str| Err(PyValueError::new_err(what.to_string()));
    if !noise {
        if seed.is_some() {
            return refuse("seed: the noise is off (noise=False), so no noise seed applies");
        }
        if audit {
            return refuse("audit: the audit compares noise realisations and needs noise=True");
        }
        if seeds > 0 {
            return refuse("seeds: the spread over noise seeds needs noise=True");
        }
        if secret.is_some() {
            return refuse("secret: a secret scenario has its own noise and needs noise=True");
        }
    }
    if secret.is_some() && seed.is_some() {
        return refuse("secret: a secret scenario draws its own noise seed; give no seed");
    }
    if seeds == 1 || seeds > MAX_SEEDS {
        return Err(PyValueError::new_err(format!("seeds: {seeds}: give 2 to {MAX_SEEDS} more noise seeds, or 0 for none")));
    }
    let scenario = match secret {
        Some(bytes) => Scenario::secret(&Secret::new(bytes).map_err(|e| PyValueError::new_err(format!("secret: {e}")))?),
        None => Scenario::standard(seed.unwrap_or(BENCHMARK_SEED)),
    };
    let options = JudgeOptions {
        noise,
        noise_seed: seed.unwrap_or(BENCHMARK_SEED),
        audit,
        seeds: seeds as usize,
        margins,
        // The cost-only mode (`margins=False`, the CLI's `--fast`) drops the fingerprint too.
        fingerprint: margins,
        keep_traces,
        ..JudgeOptions::default()
    };
    Ok((options, scenario))
}

/// The example PID's evaluation for a judge's scenario and options, judged once per process:
/// a notebook judges many entries on one scenario, and the example's figures are the same bits
/// every time (a few distinct scenarios are kept).
fn example_for(judge: &Judge) -> Arc<Evaluation> {
    static CACHE: OnceLock<Mutex<HashMap<String, Arc<Evaluation>>>> = OnceLock::new();
    let key = format!("{:?}|{:?}", Judge::example_options(judge.options()), judge.scenario().kind);
    let cache = CACHE.get_or_init(Default::default);
    if let Some(hit) = cache.lock().expect("the cache is never poisoned: nothing panics under it").get(&key) {
        return hit.clone();
    }
    let example = Arc::new(judge.evaluate_example());
    let mut cache = cache.lock().expect("the cache is never poisoned: nothing panics under it");
    if cache.len() >= 8 {
        cache.clear();
    }
    cache.insert(key, example.clone());
    example
}

/// One entry: R1 and R2 (the same controller when R2 is R1 or the same module).
#[derive(Clone)]
struct Pair {
    r1: NativeController,
    r2: Option<NativeController>,
}

impl Pair {
    fn new(r1: NativeController, r2: Option<NativeController>) -> Self {
        let r2 = r2.filter(|r2| !r1.same_as(r2));
        Pair { r1, r2 }
    }

    fn entry(&self) -> Entry<'_> {
        match &self.r2 {
            None => Entry::single(self.r1.factory()),
            Some(r2) => Entry::pair(self.r1.factory(), r2.factory()),
        }
    }

    /// The entry as `armbench judge` records it (its name is the report's description).
    fn entry_doc(&self) -> EntryDoc {
        let r1 = self.r1.module_doc();
        let r2 = self.r2.as_ref().map_or_else(|| r1.clone(), NativeController::module_doc);
        EntryDoc::judged(r1, r2, self.r2.is_none())
    }

    fn is_example(&self) -> bool {
        self.r1.is_example() && self.r2.as_ref().is_none_or(NativeController::is_example)
    }

    fn host_failure(&self) -> Option<String> {
        self.r1.host_failure().or_else(|| self.r2.as_ref().and_then(NativeController::host_failure)).map(|h| h.to_string())
    }
}

/// One judged entry: its result document, and the evaluations the report is drawn from.
#[pyclass(frozen, name = "_Result", module = "armbench._armbench")]
pub struct NativeResult {
    document: ResultDoc,
    evaluation: Evaluation,
    example: Arc<Evaluation>,
}

#[pymethods]
impl NativeResult {
    /// The result document as `armbench judge --json` prints it.
    fn json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.document).map_err(|e| PyRuntimeError::new_err(format!("encoding the result: {e}")))
    }

    /// The text report `armbench judge` prints.
    #[pyo3(signature = (per_model = false))]
    fn report(&self, per_model: bool) -> String {
        report::render(&self.document.entry.name, &self.evaluation, ReportOptions { per_model, example: Some(&self.example) })
    }
}

fn evaluate(judge: &Judge, pair: &Pair) -> PyResult<NativeResult> {
    let is_example = pair.is_example();
    let (evaluation, example) = rayon::join(
        || judge.evaluate(pair.entry()),
        || (!is_example).then(|| example_for(judge)),
    );
    if let Some(host) = pair.host_failure() {
        // Not the module's fault: no verdict, no document (as the CLI).
        return Err(PyRuntimeError::new_err(host));
    }
    let example = example.unwrap_or_else(|| Arc::new(Judge::example_from_own(&evaluation)));
    let document = ResultDoc::new(pair.entry_doc(), &evaluation).versus(&evaluation, &example);
    Ok(NativeResult { document, evaluation, example })
}

fn secret_bytes(secret: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<u8>>> {
    match secret {
        None => Ok(None),
        Some(s) if s.is_none() => Ok(None),
        Some(s) => {
            if let Ok(text) = s.extract::<String>() {
                Ok(Some(text.into_bytes()))
            } else if let Ok(bytes) = s.cast::<PyBytes>() {
                Ok(Some(bytes.as_bytes().to_vec()))
            } else {
                Err(PyValueError::new_err("secret: expected str or bytes"))
            }
        }
    }
}

/// Judges one entry (see `armbench.judge`).
#[pyfunction]
#[pyo3(signature = (r1, r2 = None, *, noise = true, seed = None, audit = false, seeds = 0, secret = None, margins = true))]
#[allow(clippy::too_many_arguments)]
pub fn judge(
    py: Python<'_>,
    r1: NativeController,
    r2: Option<NativeController>,
    noise: bool,
    seed: Option<u64>,
    audit: bool,
    seeds: u32,
    secret: Option<&Bound<'_, PyAny>>,
    margins: bool,
) -> PyResult<NativeResult> {
    let (options, scenario) = request(noise, seed, audit, seeds, secret_bytes(secret)?, margins, false)?;
    let pair = Pair::new(r1, r2);
    crate::without_gil(py, move || evaluate(&Judge::on(options, scenario), &pair))
}

/// Judges many entries on one scenario, in parallel (see `armbench.judge_many`).
#[pyfunction]
#[pyo3(signature = (entries, *, noise = true, seed = None, audit = false, seeds = 0, secret = None, margins = false))]
#[allow(clippy::too_many_arguments)]
pub fn judge_many(
    py: Python<'_>,
    entries: Vec<(NativeController, Option<NativeController>)>,
    noise: bool,
    seed: Option<u64>,
    audit: bool,
    seeds: u32,
    secret: Option<&Bound<'_, PyAny>>,
    margins: bool,
) -> PyResult<Vec<NativeResult>> {
    let (options, scenario) = request(noise, seed, audit, seeds, secret_bytes(secret)?, margins, false)?;
    let pairs: Vec<Pair> = entries.into_iter().map(|(r1, r2)| Pair::new(r1, r2)).collect();
    crate::without_gil(py, move || {
        let judge = Judge::on(options, scenario);
        // The example first, so that the entries do not each start it.
        if !pairs.is_empty() {
            example_for(&judge);
        }
        pairs.par_iter().map(|pair| evaluate(&judge, pair)).collect()
    })
}

/// One run at every sample, as `armbench judge --trace-csv` writes it: `t_s, y_rad, u_nm, z_mm,
/// w_nm, v_nm, gear_deflection_rad` as little-endian f64 bytes, and how the run ended (`None`
/// when it completed, else the reason).
#[pyfunction]
#[pyo3(signature = (controller, run = "nom", *, noise = true, seed = None))]
#[allow(clippy::type_complexity)]
pub fn simulate<'py>(
    py: Python<'py>,
    controller: NativeController,
    run: &str,
    noise: bool,
    seed: Option<u64>,
) -> PyResult<(Vec<Bound<'py, PyBytes>>, Option<String>)> {
    let model = model_of(run)?;
    let (options, scenario) = request(noise, seed, false, 0, None, false, true)?;
    let (columns, end) = crate::without_gil(py, move || {
        let judge = Judge::on(options, scenario);
        let planned = PlannedRun { model, roles: Roles::Only(ControllerRole::R1) };
        let result = judge.run(controller.factory(), planned);
        if let Some(host) = controller.host_failure() {
            return Err(PyRuntimeError::new_err(host.to_string()));
        }
        let trace = result.trace.as_ref().expect("a judge that keeps traces keeps every run's");
        let rows = full_trace::rows(trace, &model.parameters(), judge.noise_rad(), &judge.scenario().schedule);
        let column = |f: fn(&full_trace::TraceRow) -> f64| -> Vec<u8> { rows.iter().flat_map(|r| f(r).to_le_bytes()).collect() };
        let columns = vec![
            column(|r| r.t_s),
            column(|r| r.y_rad),
            column(|r| r.u_nm),
            column(|r| r.z_mm),
            column(|r| r.w_nm),
            column(|r| r.v_nm),
            column(|r| r.gear_deflection_rad),
        ];
        use armbench_core::closed_loop::{Divergence, RunEnd};
        let at = |k: usize| format!("at sample {k} (t = {:.4} s)", armbench_core::scenario::sample_time_s(k));
        let end = match &result.end {
            RunEnd::Completed => None,
            RunEnd::Diverged { sample, reason: Divergence::NonFinite } => Some(format!("the plant's state became non-finite {}", at(*sample))),
            RunEnd::Diverged { sample, reason: Divergence::Unbounded } => Some(format!("the tool ran away {}", at(*sample))),
            RunEnd::ControllerFailed { sample, fault } => Some(armbench_results::sanitise::one_line(
                &match sample {
                    Some(k) => format!("the controller failed {}: {fault}", at(*k)),
                    None => format!("the controller could not be made: {fault}"),
                },
                armbench_results::sanitise::MAX_REASON_CHARS,
            )),
        };
        Ok((columns, end))
    })?;
    Ok((columns.iter().map(|c| PyBytes::new(py, c)).collect(), end))
}

/// The loop `L = Gain · K · Dly · G` of the controller as the judge identifies it, on `run`'s
/// model frozen at each gear-spring slope (least stiff first), at `frequency_hz`: per slope the
/// real and imaginary parts and the margins row of the result document (SPEC §9).
#[pyfunction]
#[pyo3(signature = (controller, run, frequency_hz))]
pub fn loop_response<'py>(
    py: Python<'py>,
    controller: NativeController,
    run: &str,
    frequency_hz: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let model = model_of(run)?;
    if let Some(bad) = frequency_hz.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(PyValueError::new_err(format!("frequency_hz: {bad} is not a positive finite frequency")));
    }
    #[derive(serde::Serialize)]
    struct SlopeResponse {
        spring_slope_nm_per_rad: f64,
        re: Vec<f64>,
        im: Vec<f64>,
        margins: MarginDoc,
    }
    let rows = crate::without_gil(py, move || {
        let identification = identify(controller.factory());
        let Some(k) = identification.model() else {
            let why = match &identification {
                armbench_core::identification::Identification::NotLinear { reason }
                | armbench_core::identification::Identification::NotIdentified { reason } => reason.clone(),
                armbench_core::identification::Identification::Failed(fault) => fault.to_string(),
                armbench_core::identification::Identification::Linear(_) => unreachable!("a linear controller has a model"),
            };
            return Err(PyValueError::new_err(format!(
                "{}: no loop response, the controller is not identified as linear: {}",
                controller.source,
                armbench_results::sanitise::one_line(&why, armbench_results::sanitise::MAX_REASON_CHARS)
            )));
        };
        Ok(LinearPlant::at_every_slope(&model.parameters())
            .into_iter()
            .map(|plant| {
                let values = frequency_response::loop_response(&plant, k, &frequency_hz).response;
                SlopeResponse {
                    spring_slope_nm_per_rad: plant.spring_slope_nm_per_rad,
                    re: values.iter().map(|c| c.re).collect(),
                    im: values.iter().map(|c| c.im).collect(),
                    margins: MarginDoc::of(Roles::Both, model, &loop_margins(&plant, k)),
                }
            })
            .collect::<Vec<_>>())
    })?;
    Ok(pythonize::pythonize(py, &rows)?)
}

/// More points than a plot can show or a notebook should hold (16 MB of frequencies).
const MAX_GRID_POINTS: usize = 2_000_000;

/// The judge's log-frequency grid: `points` frequencies evenly spaced on a log axis from
/// `from_hz` to `to_hz`, both ends exact, the grid the site and the model document sample on.
#[pyfunction]
#[pyo3(signature = (from_hz, to_hz, points))]
pub fn frequency_grid_hz(from_hz: f64, to_hz: f64, points: usize) -> PyResult<Vec<f64>> {
    if !(from_hz.is_finite() && from_hz > 0.0 && to_hz.is_finite() && to_hz > from_hz) {
        return Err(PyValueError::new_err(format!(
            "frequency grid: from {from_hz} Hz to {to_hz} Hz is not an increasing range of positive finite frequencies"
        )));
    }
    if !(2..=MAX_GRID_POINTS).contains(&points) {
        return Err(PyValueError::new_err(format!(
            "frequency grid: {points} points, expected 2 to {MAX_GRID_POINTS}"
        )));
    }
    Ok(log_frequency_grid_hz(from_hz, to_hz, points))
}
