//! The one way an entry's controllers reach the judge, for `armbench judge` and for every entry
//! of a batch: read each module file (capped, never more than the ABI's size limit), hash it,
//! decide whether R1 and R2 are one controller, then compile and check. This is the
//! file-reading edge of the judge; the physics never sees a path.
//!
//! A file may also be a controller document (`armbench-controller/v1`, recognised by its
//! content: a JSON object with that `schema`). It is built with `armbench-codegen` into the
//! module `armbench build-controller` writes for it, byte for byte, and that module is what is
//! hashed, compared and judged: a document and its built module are one controller with one
//! result. A file named `.json` that is not such a document is refused with the codegen's
//! one-line reason, not read as WebAssembly.
//!
//! Reading and compiling are two steps on purpose: a batch decides from the hashes alone
//! whether a stored result can be reused, before paying for a compilation.

use std::path::{Path, PathBuf};

use armbench_core::controller::ControllerFactory;
use armbench_core::evaluation::{ControllerRole, Entry, Roles};
use armbench_results::{ModuleDoc, sanitise};
use armbench_sandbox::{HostError, HostFailures, ModuleError, WasmEngine, WasmModule};
use sha2::{Digest, Sha256};

/// Controllers the judge carries itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Builtin {
    /// The organisers' example PID of SPEC §7.
    Pid,
}

impl Builtin {
    pub const ALL: [Builtin; 1] = [Builtin::Pid];

    pub fn parse(name: &str) -> Option<Builtin> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Builtin::Pid => "pid",
        }
    }

    fn factory(self) -> Box<dyn ControllerFactory + Send> {
        match self {
            Builtin::Pid => Box::new(armbench_sdk::ExamplePid::new as fn() -> armbench_sdk::ExamplePid),
        }
    }
}

/// Where a controller comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControllerSource {
    Builtin(Builtin),
    /// A module file: `given` is how the entry named it (what documents show: never the
    /// judge's own absolute paths for a batch entry), `path` where it is.
    Module { given: String, path: PathBuf },
}

impl ControllerSource {
    /// A module file named by its path, as on the command line.
    pub fn module_file(path: impl Into<PathBuf>) -> Self {
        let path = path.into();
        ControllerSource::Module { given: path.display().to_string(), path }
    }

    /// `builtin:pid`, or the module's path as given.
    pub fn given(&self) -> String {
        match self {
            ControllerSource::Builtin(b) => format!("builtin:{}", b.name()),
            ControllerSource::Module { given, .. } => given.clone(),
        }
    }
}

/// SHA-256 of some bytes, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// Why a module file could not be read: one line, naming no path of the judge's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReadProblem {
    #[error("cannot read: {0}")]
    Unreadable(String),
    #[error("the module is {size} bytes, over the limit of {limit} bytes")]
    TooLarge { size: u64, limit: u64 },
    /// A controller document (or a `.json` file) that the codegen refuses: `field: reason`
    /// (not a source: the line says it whole).
    #[error("controller document: {0}")]
    ControllerDocument(armbench_codegen::SpecError),
}

impl From<armbench_codegen::SpecError> for ReadProblem {
    fn from(e: armbench_codegen::SpecError) -> Self {
        ReadProblem::ControllerDocument(e)
    }
}

/// The bytes hold a controller document: a JSON object whose `schema` is
/// [`armbench_codegen::SCHEMA`]. A WebAssembly module (binary or text) never is one.
fn is_controller_document(bytes: &[u8]) -> bool {
    let starts_as_object = bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{');
    starts_as_object
        && serde_json::from_slice::<serde_json::Value>(bytes)
            .is_ok_and(|v| v.get("schema").and_then(serde_json::Value::as_str) == Some(armbench_codegen::SCHEMA))
}

/// The module to judge for a file's bytes: a controller document's built module (see the
/// module's documentation), a `.json` file's refusal, or the bytes themselves.
fn module_bytes(path: &Path, bytes: Vec<u8>) -> Result<Vec<u8>, ReadProblem> {
    let named_json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if !is_controller_document(&bytes) && !named_json {
        return Ok(bytes);
    }
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        armbench_codegen::SpecError { field: "(document)".into(), reason: format!("not UTF-8 text: {e}") }
    })?;
    Ok(armbench_codegen::build(text)?)
}

/// Reads at most `limit` bytes of a file: a larger (or endless: a pipe, `/dev/zero`) file is
/// refused without reading it. The judge's one capped reader (modules and manifests).
pub fn read_capped(path: &Path, limit: usize) -> Result<Vec<u8>, ReadProblem> {
    armbench_sandbox::read_capped(path, limit).map_err(|e| match e {
        ModuleError::TooLarge { size, limit } => ReadProblem::TooLarge { size, limit },
        ModuleError::Io { message, .. } => ReadProblem::Unreadable(message),
        other => ReadProblem::Unreadable(other.to_string()),
    })
}

/// One controller, read (and hashed) but not yet compiled.
#[derive(Debug, Clone, PartialEq)]
pub enum ReadController {
    Builtin(Builtin),
    Module {
        /// As the entry named it.
        given: String,
        /// The module: the file's bytes, or the module built from a controller document.
        bytes: Vec<u8>,
        /// SHA-256 of `bytes` (of the built module for a controller document).
        sha256: String,
    },
}

impl ReadController {
    pub fn read(source: &ControllerSource, limit: usize) -> Result<ReadController, ReadProblem> {
        match source {
            ControllerSource::Builtin(b) => Ok(ReadController::Builtin(*b)),
            ControllerSource::Module { given, path } => {
                let bytes = module_bytes(path, read_capped(path, limit)?)?;
                Ok(ReadController::Module { given: given.clone(), sha256: sha256_hex(&bytes), bytes })
            }
        }
    }

    /// SHA-256 of the module's bytes; `None` for a built-in controller.
    pub fn sha256(&self) -> Option<&str> {
        match self {
            ReadController::Builtin(_) => None,
            ReadController::Module { sha256, .. } => Some(sha256),
        }
    }

    fn given(&self) -> String {
        match self {
            ReadController::Builtin(b) => ControllerSource::Builtin(*b).given(),
            ReadController::Module { given, .. } => given.clone(),
        }
    }

    pub fn doc(&self) -> ModuleDoc {
        ModuleDoc { source: self.given(), sha256: self.sha256().map(String::from) }
    }

    /// The controller's factory, and for a module the handle on which its runs record a
    /// failure of the judge (see [`HostFailures`]).
    fn compile(
        &self,
        engine: &WasmEngine,
        roles: Roles,
        retried: &mut Vec<Retried>,
    ) -> Result<(Box<dyn ControllerFactory + Send>, Option<HostFailures>), LoadError> {
        match self {
            ReadController::Builtin(b) => Ok((b.factory(), None)),
            ReadController::Module { given, bytes, .. } => {
                let mut failures = Vec::new();
                let module = WasmModule::from_bytes_noting_retries(engine, bytes, &mut failures);
                retried.extend(failures.into_iter().map(|failure| Retried { roles, given: given.clone(), failure }));
                module
                    .map(|m| {
                        let failures = m.host_failures();
                        (Box::new(m) as Box<dyn ControllerFactory + Send>, Some(failures))
                    })
                    .map_err(|e| LoadError { roles, given: given.clone(), problem: e.into() })
            }
        }
    }
}

/// A failure of the judge's machine while compiling a controller (its compile worker killed
/// from outside, stalled or crashed) that a second worker got past: not part of any result,
/// but worth a line, since one that happens often means the machine is short of memory or
/// overloaded. `R1 x.wasm: the compile worker was killed from outside …`, sanitised as a
/// [`LoadError`] is.
#[derive(Debug, Clone, PartialEq)]
pub struct Retried {
    pub roles: Roles,
    pub given: String,
    pub failure: HostError,
}

impl std::fmt::Display for Retried {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}: {}",
            self.roles,
            sanitise::one_line(&self.given, sanitise::MAX_FRAGMENT_CHARS),
            sanitise::one_line(&self.failure.message, sanitise::MAX_REASON_CHARS)
        )
    }
}

/// Why an entry's controllers could not be loaded: `R1 x.wasm: <reason>` (the role is `R1=R2`
/// when one controller serves as both). The path and the module's words in the reason (its
/// import and export names, its function names in a trap) are
/// [sanitised](armbench_results::sanitise::one_line): one line, nothing hidden, bounded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{roles} {}: {}",
    sanitise::one_line(.given, sanitise::MAX_FRAGMENT_CHARS),
    sanitise::one_line(&.problem.to_string(), sanitise::MAX_REASON_CHARS)
)]
pub struct LoadError {
    pub roles: Roles,
    pub given: String,
    #[source]
    pub problem: LoadProblem,
}

impl LoadError {
    /// The judge failed (an allocation or reservation of its own), not the module: never a
    /// verdict, never reused.
    pub fn is_host_failure(&self) -> bool {
        matches!(&self.problem, LoadProblem::Module(e) if e.is_host_failure())
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadProblem {
    #[error(transparent)]
    Read(#[from] ReadProblem),
    #[error(transparent)]
    Module(#[from] ModuleError),
}

/// The two controllers of an entry as read, and whether they are one. Two names for the same
/// bytes (two paths, or the same file twice) are one controller, whose shared runs are done
/// once.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadEntry {
    pub r1: ReadController,
    /// `None` when R2 is R1.
    pub r2: Option<ReadController>,
    /// Where R2 came from, also when it is R1 (documents name R2's source as the entry gave it).
    r2_source: ControllerSource,
}

impl ReadEntry {
    /// Reads both controllers. `r2` equal to `r1` (the same source) is read once.
    pub fn read(r1: &ControllerSource, r2: &ControllerSource, limit: usize) -> Result<ReadEntry, LoadError> {
        fn fail(roles: Roles, source: &ControllerSource) -> impl FnOnce(ReadProblem) -> LoadError {
            let given = source.given();
            move |problem| LoadError { roles, given, problem: problem.into() }
        }
        let same_source = r1 == r2;
        let r1_roles = if same_source { Roles::Both } else { Roles::Only(ControllerRole::R1) };
        let r1_read = ReadController::read(r1, limit).map_err(fail(r1_roles, r1))?;
        let r2_read = if same_source {
            None
        } else {
            let r2_read = ReadController::read(r2, limit).map_err(fail(Roles::Only(ControllerRole::R2), r2))?;
            let same_bytes = r1_read.sha256().is_some() && r1_read.sha256() == r2_read.sha256();
            (!same_bytes).then_some(r2_read)
        };
        Ok(ReadEntry { r1: r1_read, r2: r2_read, r2_source: r2.clone() })
    }

    pub fn same_controller(&self) -> bool {
        self.r2.is_none()
    }

    /// R1's and R2's module documents (R2's names its own source even when it is R1's bytes).
    pub fn docs(&self) -> (ModuleDoc, ModuleDoc) {
        let r1 = self.r1.doc();
        let r2 = match &self.r2 {
            Some(r2) => r2.doc(),
            None => ModuleDoc { source: self.r2_source.given(), sha256: r1.sha256.clone() },
        };
        (r1, r2)
    }

    /// Compiles and checks both controllers.
    pub fn compile(&self, engine: &WasmEngine) -> Result<LoadedEntry, LoadError> {
        self.compile_noting_retries(engine, &mut Vec::new())
    }

    /// [`compile`](Self::compile), and every compile worker's failure that a retry got past
    /// pushed to `retried`, whatever the outcome (a worker that fails twice is the error).
    pub fn compile_noting_retries(&self, engine: &WasmEngine, retried: &mut Vec<Retried>) -> Result<LoadedEntry, LoadError> {
        let r1_roles = if self.same_controller() { Roles::Both } else { Roles::Only(ControllerRole::R1) };
        let (r1, r1_failures) = self.r1.compile(engine, r1_roles, retried)?;
        let (r2, r2_failures) = match &self.r2 {
            Some(r2) => {
                let (factory, failures) = r2.compile(engine, Roles::Only(ControllerRole::R2), retried)?;
                (Some(factory), failures)
            }
            None => (None, None),
        };
        let host_failures = r1_failures.into_iter().chain(r2_failures).collect();
        Ok(LoadedEntry { r1, r2, host_failures })
    }
}

/// An entry's controllers, ready to be judged.
pub struct LoadedEntry {
    r1: Box<dyn ControllerFactory + Send>,
    r2: Option<Box<dyn ControllerFactory + Send>>,
    host_failures: Vec<HostFailures>,
}

impl LoadedEntry {
    /// A failure of the judge met while judging (an instance it could not reserve memory for):
    /// the evaluation is not the entry's and must be discarded, never recorded.
    pub fn host_failure(&self) -> Option<HostError> {
        self.host_failures.iter().find_map(|f| f.first().cloned())
    }

    /// The entry as the judge evaluates it.
    pub fn entry(&self) -> Entry<'_> {
        match &self.r2 {
            None => Entry::single(self.r1.as_ref()),
            Some(r2) => Entry::pair(self.r1.as_ref(), r2.as_ref()),
        }
    }
}
