//! A controller as Python holds it: a linear controller document (judged natively with the
//! arithmetic of its module), a WebAssembly module (judged in the sandbox), or a built-in one.

use std::sync::{Arc, OnceLock};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use armbench_batch::submission::{read_capped, sha256_hex};
use armbench_codegen::{Form, LinearController};
use armbench_core::controller::{ControllerFactory, ControllerFault, FallibleController};
use armbench_results::ModuleDoc;
use armbench_results::sanitise;
use armbench_sandbox::{HostError, WasmEngine, WasmModule};

use crate::ModuleError;

/// A controller document is a few hundred kilobytes at the largest order (as `build-controller`
/// reads it).
const MAX_DOCUMENT_BYTES: usize = 16 * 1024 * 1024;

/// The process's one WebAssembly engine (as the CLI has one): its configuration is the judge's.
pub(crate) fn engine() -> PyResult<&'static WasmEngine> {
    static ENGINE: OnceLock<Result<WasmEngine, String>> = OnceLock::new();
    ENGINE
        .get_or_init(|| WasmEngine::new().map_err(|e| format!("starting the WebAssembly engine: {e:#}")))
        .as_ref()
        .map_err(|e| PyRuntimeError::new_err(e.clone()))
}

/// A linear controller run with its module's arithmetic, a fresh state for every run.
pub(crate) struct LinearFactory(pub LinearController);

impl ControllerFactory for LinearFactory {
    fn instantiate(&self) -> Result<Box<dyn FallibleController + '_>, ControllerFault> {
        Ok(Box::new(self.0.reference()))
    }
}

pub(crate) enum Kind {
    Linear {
        controller: LinearFactory,
        /// The module `build-controller` writes for the document: what the CLI would judge.
        wasm: Vec<u8>,
        sha256: String,
        document: String,
    },
    Wasm {
        module: WasmModule,
        sha256: String,
    },
    /// The organisers' example PID of SPEC §7.
    ExamplePid,
}

/// A controller the judge can run (`armbench.Controller` holds one).
#[pyclass(frozen, from_py_object, name = "_Controller", module = "armbench._armbench")]
#[derive(Clone)]
pub struct NativeController {
    pub(crate) kind: Arc<Kind>,
    /// How documents name it (`source` of the result's module documents).
    pub(crate) source: String,
}

impl NativeController {
    pub(crate) fn factory(&self) -> &dyn ControllerFactory {
        match self.kind.as_ref() {
            Kind::Linear { controller, .. } => controller,
            Kind::Wasm { module, .. } => module,
            Kind::ExamplePid => &(armbench_sdk::ExamplePid::new as fn() -> armbench_sdk::ExamplePid),
        }
    }

    /// SHA-256 of the module judged (for a document, of the module it becomes); `None` for the
    /// built-in controller.
    pub(crate) fn sha256(&self) -> Option<&str> {
        match self.kind.as_ref() {
            Kind::Linear { sha256, .. } | Kind::Wasm { sha256, .. } => Some(sha256),
            Kind::ExamplePid => None,
        }
    }

    pub(crate) fn module_doc(&self) -> ModuleDoc {
        ModuleDoc { source: self.source.clone(), sha256: self.sha256().map(String::from) }
    }

    pub(crate) fn is_example(&self) -> bool {
        matches!(self.kind.as_ref(), Kind::ExamplePid)
    }

    /// One controller, as `armbench judge` decides R1 = R2: the same object or the same bytes.
    pub(crate) fn same_as(&self, other: &NativeController) -> bool {
        Arc::ptr_eq(&self.kind, &other.kind)
            || (self.is_example() && other.is_example())
            || self.sha256().is_some() && self.sha256() == other.sha256()
    }

    /// A judge failure (not the module's) met while judging with this controller.
    pub(crate) fn host_failure(&self) -> Option<HostError> {
        match self.kind.as_ref() {
            Kind::Wasm { module, .. } => module.host_failures().first().cloned(),
            _ => None,
        }
    }

    fn from_wasm_bytes(bytes: &[u8], source: String) -> PyResult<Self> {
        let engine = engine()?;
        let module = WasmModule::from_bytes(engine, bytes).map_err(|e| {
            let reason = sanitise::one_line(&e.to_string(), sanitise::MAX_REASON_CHARS);
            if e.is_host_failure() {
                PyRuntimeError::new_err(format!("{}: {reason}", sanitise::one_line(&source, sanitise::MAX_FRAGMENT_CHARS)))
            } else {
                ModuleError::new_err(format!("{}: {reason}", sanitise::one_line(&source, sanitise::MAX_FRAGMENT_CHARS)))
            }
        })?;
        Ok(NativeController { kind: Arc::new(Kind::Wasm { module, sha256: sha256_hex(bytes) }), source })
    }
}

#[pymethods]
impl NativeController {
    /// A linear controller from its `armbench-controller/v1` document (JSON text); a refused
    /// document raises `ValueError` with the field and the reason, as `build-controller` says it.
    #[staticmethod]
    #[pyo3(signature = (document, source = None))]
    fn from_document(document: &str, source: Option<String>) -> PyResult<Self> {
        if document.len() > MAX_DOCUMENT_BYTES {
            return Err(PyValueError::new_err(format!(
                "controller document: larger than {MAX_DOCUMENT_BYTES} bytes, not a controller document"
            )));
        }
        let controller = armbench_codegen::parse(document)
            .map_err(|e| PyValueError::new_err(format!("controller document: {e}")))?;
        let wasm = controller.to_wasm();
        let source = source.unwrap_or_else(|| match controller.form {
            Form::StateSpace => "python:state_space".into(),
            Form::TransferFunction => "python:transfer_function".into(),
        });
        Ok(NativeController {
            kind: Arc::new(Kind::Linear {
                sha256: sha256_hex(&wasm),
                wasm,
                controller: LinearFactory(controller),
                document: document.to_string(),
            }),
            source,
        })
    }

    /// A WebAssembly module (binary or text) from its bytes, checked as the judge checks it.
    #[staticmethod]
    #[pyo3(signature = (module, source = None))]
    fn from_wasm(module: &[u8], source: Option<String>) -> PyResult<Self> {
        let limit = engine()?.limits().max_module_bytes;
        if module.len() > limit {
            return Err(ModuleError::new_err(format!(
                "module: the module is {} bytes, over the limit of {limit} bytes",
                module.len()
            )));
        }
        Self::from_wasm_bytes(module, source.unwrap_or_else(|| "python:bytes".into()))
    }

    /// A WebAssembly module read from `path` (never more than the ABI's size limit).
    #[staticmethod]
    fn from_wasm_file(path: std::path::PathBuf) -> PyResult<Self> {
        let limit = engine()?.limits().max_module_bytes;
        let source = path.display().to_string();
        let bytes = read_capped(&path, limit).map_err(|e| {
            ModuleError::new_err(format!("{}: {e}", sanitise::one_line(&source, sanitise::MAX_FRAGMENT_CHARS)))
        })?;
        Self::from_wasm_bytes(&bytes, source)
    }

    /// A controller the judge carries: `"pid"`, the organisers' example PID (SPEC §7).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        match name {
            "pid" => Ok(NativeController { kind: Arc::new(Kind::ExamplePid), source: "builtin:pid".into() }),
            other => Err(PyValueError::new_err(format!(
                "unknown built-in controller `{}` (known: pid)",
                sanitise::one_line(other, sanitise::MAX_FRAGMENT_CHARS)
            ))),
        }
    }

    /// `"linear"`, `"wasm"` or `"builtin"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.kind.as_ref() {
            Kind::Linear { .. } => "linear",
            Kind::Wasm { .. } => "wasm",
            Kind::ExamplePid => "builtin",
        }
    }

    #[getter]
    fn source(&self) -> &str {
        &self.source
    }

    /// SHA-256 of the module judged (for a document: of the module it becomes).
    #[getter(sha256)]
    fn sha256_py(&self) -> Option<String> {
        self.sha256().map(String::from)
    }

    /// The number of states of a linear controller; `None` otherwise.
    #[getter]
    fn order(&self) -> Option<usize> {
        match self.kind.as_ref() {
            Kind::Linear { controller, .. } => Some(controller.0.order()),
            _ => None,
        }
    }

    /// The controller document (JSON text) of a linear controller; `None` otherwise.
    #[getter]
    fn document(&self) -> Option<&str> {
        match self.kind.as_ref() {
            Kind::Linear { document, .. } => Some(document),
            _ => None,
        }
    }

    /// The module `armbench build-controller` writes for this document, byte for byte.
    fn wasm_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        match self.kind.as_ref() {
            Kind::Linear { wasm, .. } => Ok(PyBytes::new(py, wasm)),
            _ => Err(PyValueError::new_err(format!(
                "to_wasm: {} is not a linear controller document (only those are built into modules)",
                self.source
            ))),
        }
    }

    /// The torques for the measurements `y`, from a fresh instance (what the judge's loop would
    /// get for the same measurements; a failed step raises with its fault).
    fn respond(&self, py: Python<'_>, y: Vec<f64>) -> PyResult<Vec<f64>> {
        let this = self.clone();
        crate::without_gil(py, move || {
            let mut controller = this.factory().instantiate().map_err(|f| ModuleError::new_err(f.to_string()))?;
            y.iter()
                .enumerate()
                .map(|(k, &y)| {
                    controller
                        .try_step(y)
                        .map_err(|f| ModuleError::new_err(format!("sample {k}: {}", sanitise::one_line(&f.to_string(), sanitise::MAX_REASON_CHARS))))
                })
                .collect()
        })
    }

    fn __repr__(&self) -> String {
        match self.kind.as_ref() {
            Kind::Linear { controller, .. } => {
                format!("<armbench controller: linear, {} states, input {}>", controller.0.order(), controller.0.input.key())
            }
            Kind::Wasm { sha256, .. } => format!("<armbench controller: wasm {} (sha256 {})>", self.source, &sha256[..12]),
            Kind::ExamplePid => "<armbench controller: builtin pid>".into(),
        }
    }
}
