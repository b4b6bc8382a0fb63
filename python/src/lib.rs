//! The native half of the `armbench` Python package: the judge's own crates called in-process.
//!
//! Everything figured here is the CLI's figure: a linear controller runs as
//! `armbench_codegen::Reference`, the arithmetic of the module `build-controller` writes for the
//! same document, so its judged figures equal its module's bit for bit; a WebAssembly module
//! goes through the sandbox as in `armbench judge`; the documents are `armbench-results`' types,
//! handed to Python as the objects their serde form describes. The Python side
//! (`armbench/__init__.py`) adds the numpy arrays, python-control, pandas and matplotlib.
//!
//! The interpreter lock is released while the judge works, and rayon runs the runs; nothing
//! here panics into the interpreter (a panic becomes `RuntimeError` naming it a judge bug).

use std::panic::AssertUnwindSafe;

use pyo3::prelude::*;

mod controller;
mod judging;
mod model;

pyo3::create_exception!(
    _armbench,
    ArmbenchError,
    pyo3::exceptions::PyException,
    "The base of armbench's own exceptions."
);
pyo3::create_exception!(
    _armbench,
    ModuleError,
    ArmbenchError,
    "A WebAssembly module the judge refuses (unreadable, malformed, over a limit, wrong ABI), with the CLI's one-line reason."
);

/// A judge bug (a Rust panic) as an exception instead of an aborted interpreter.
pub(crate) fn internal_error(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    pyo3::exceptions::PyRuntimeError::new_err(format!(
        "armbench: internal error (a bug of the judge, please report it): {}",
        armbench_results::sanitise::one_line(&what, armbench_results::sanitise::MAX_REASON_CHARS)
    ))
}

/// Runs `work` without the interpreter lock, a panic in it returned as [`internal_error`].
pub(crate) fn without_gil<T: Send>(py: Python<'_>, work: impl FnOnce() -> PyResult<T> + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(AssertUnwindSafe(work))).unwrap_or_else(|p| Err(internal_error(p)))
}

#[pymodule]
fn _armbench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ArmbenchError", py.get_type::<ArmbenchError>())?;
    m.add("ModuleError", py.get_type::<ModuleError>())?;
    m.add("SCORING_REVISION", armbench_core::SCORING_REVISION)?;
    m.add("JUDGE_VERSION", armbench_results::JUDGE_VERSION)?;
    m.add("SAMPLE_TIME_S", armbench_core::scenario::SAMPLE_TIME_S)?;
    m.add("SAMPLES", armbench_core::scenario::SAMPLES)?;
    m.add("BENCHMARK_SEED", armbench_core::noise::BENCHMARK_SEED)?;
    m.add("MAX_ORDER", armbench_codegen::MAX_ORDER)?;
    m.add("CONTROLLER_SCHEMA", armbench_codegen::SCHEMA)?;
    m.add_class::<controller::NativeController>()?;
    m.add_class::<judging::NativeResult>()?;
    m.add_function(wrap_pyfunction!(model::models, m)?)?;
    m.add_function(wrap_pyfunction!(model::model_document, m)?)?;
    m.add_function(wrap_pyfunction!(model::criteria_table, m)?)?;
    m.add_function(wrap_pyfunction!(judging::judge, m)?)?;
    m.add_function(wrap_pyfunction!(judging::judge_many, m)?)?;
    m.add_function(wrap_pyfunction!(judging::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(judging::loop_response, m)?)?;
    m.add_function(wrap_pyfunction!(judging::frequency_grid_hz, m)?)?;
    Ok(())
}
