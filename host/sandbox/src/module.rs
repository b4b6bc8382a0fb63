//! Loading and checking a contestant's module: everything that can be decided once per entry,
//! before any run. A failure here is a [`ModuleError`], which the judge reports as "not
//! judged"; a failure during a run is a [`ControllerFault`] of that run.

use std::io::Read;
use std::path::{Path, PathBuf};

use armbench_controller_abi::{ABI_VERSION, ABI_VERSION_EXPORT, INIT_EXPORT, STEP_EXPORT};
use wasmtime::{ExternType, FuncType, InstancePre, Linker, Module, ValType};

use super::controller::{
    HostError, HostFailures, InstanceError, PHASE_ABI_VERSION, StoreState, WasmController,
    classify_error, is_host_failure,
};
use super::engine::WasmEngine;
use super::isolation::{Job, run_in_child};
use super::structure::{ModuleCount, ScanError, StructureError, scan};
use armbench_core::controller::{ControllerFactory, ControllerFault, FallibleController};

/// The phase named in a [`HostError`] of compilation.
pub const PHASE_COMPILATION: &str = "compilation";

/// Why a module cannot be judged. Each case's `Display` is one line that names the reason, for
/// the verdict table and the CLI.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModuleError {
    #[error("cannot read {}: {message}", .path.display())]
    Io { path: PathBuf, message: String },
    #[error("the module is {size} bytes, over the limit of {limit} bytes")]
    TooLarge { size: u64, limit: u64 },
    #[error("not a WebAssembly module: {reason}")]
    NotWasm { reason: String },
    #[error("invalid WebAssembly module: {reason}")]
    Invalid { reason: String },
    /// Over one of the structural limits (`SandboxLimits::structure`), found by reading the
    /// module before compiling it.
    #[error("the module is over a structural limit: {0}")]
    Structure(StructureError),
    /// Each entry reads `module.name (kind)`.
    #[error("imports are not allowed: {}", .imports.join(", "))]
    Imports { imports: Vec<String> },
    #[error("missing required export `{name}`: {expected}")]
    MissingExport {
        name: &'static str,
        expected: &'static str,
    },
    #[error("export `{name}` has the wrong type: expected {expected}, found {found}")]
    MistypedExport {
        name: &'static str,
        expected: &'static str,
        found: String,
    },
    #[error(
        "unsupported ABI version {found} (from `armbench_abi_version`; this judge implements version {supported})"
    )]
    UnsupportedAbiVersion { found: i32, supported: i32 },
    /// The trial instance made to read the ABI version failed: a trap or fuel exhaustion in the
    /// start function, initial memory over the cap, ...
    #[error("instantiating the module failed: {0}")]
    Setup(ControllerFault),
    /// Compiling went over one of the bounds of the compile worker (`CompileBounds`): a verdict,
    /// like a structural limit, though one whose edge depends on the machine's speed.
    #[error("compiling the module went over the judge's bound of {bound}")]
    CompilationBound { bound: String },
    /// Not the module's fault: the judge's machine failed while compiling it or making its trial
    /// instance (see [`HostError`]). Never a verdict, never to be recorded or reused.
    #[error(transparent)]
    Host(HostError),
}

impl ModuleError {
    /// Whether this is the judge's failure ([`ModuleError::Host`]) rather than a reason to refuse
    /// the module.
    pub fn is_host_failure(&self) -> bool {
        matches!(self, ModuleError::Host(_))
    }
}

impl From<InstanceError> for ModuleError {
    fn from(e: InstanceError) -> Self {
        match e {
            InstanceError::Fault(fault) => ModuleError::Setup(fault),
            InstanceError::Host(host) => ModuleError::Host(host),
        }
    }
}

/// The type each ABI export must have, as the verdicts spell it.
const STEP_TYPE: &str = "func (f64) -> f64";
const ABI_VERSION_TYPE: &str = "func () -> i32";
const INIT_TYPE: &str = "func () -> ()";

/// A contestant's module, compiled and checked once, instantiated afresh for every run.
///
/// Compilation and import resolution ([`Linker::instantiate_pre`]) happen once here, so an
/// [`instantiate`](ControllerFactory::instantiate) is only the cheap part: a new store, the
/// copy-on-write memory image, the start function and `armbench_init`.
pub struct WasmModule {
    engine: WasmEngine,
    module: Module,
    pre: InstancePre<StoreState>,
    has_init: bool,
    size: usize,
    host_failures: HostFailures,
}

impl std::fmt::Debug for WasmModule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WasmModule")
            .field("size", &self.size)
            .field("has_init", &self.has_init)
            .finish_non_exhaustive()
    }
}

impl WasmModule {
    /// Reads a module file (binary `.wasm`, or WebAssembly text). The size is checked before
    /// reading, and the read stops one byte past the limit, so a huge or endless file (a pipe,
    /// `/dev/zero`) costs nothing.
    pub fn from_file(engine: &WasmEngine, path: impl AsRef<Path>) -> Result<Self, ModuleError> {
        let bytes = read_capped(path.as_ref(), engine.limits().max_module_bytes)?;
        Self::from_bytes(engine, &bytes)
    }

    /// Checks and compiles a module: size, format, the structural limits (before compiling),
    /// validity, no imports, the ABI exports and their types, and the ABI version (which needs a
    /// trial instance, run under the setup fuel budget). A failure of the machine rather than
    /// the module is [`ModuleError::Host`].
    pub fn from_bytes(engine: &WasmEngine, bytes: &[u8]) -> Result<Self, ModuleError> {
        Self::from_bytes_noting_retries(engine, bytes, &mut Vec::new())
    }

    /// [`from_bytes`](Self::from_bytes), and every failure of the machine that a compile
    /// worker met and that a second worker got past pushed to `retried` (whatever the module's
    /// fate): a batch shows them on the entry's line. A worker that fails twice is the error.
    pub fn from_bytes_noting_retries(
        engine: &WasmEngine,
        bytes: &[u8],
        retried: &mut Vec<HostError>,
    ) -> Result<Self, ModuleError> {
        check_size(bytes.len(), engine.limits().max_module_bytes)?;
        let module = compile(engine, bytes, retried)?;
        if let Some(first) = check_interface(&module).into_iter().next() {
            return Err(first);
        }
        let linker = Linker::<StoreState>::new(module.engine());
        let pre = linker
            .instantiate_pre(&module)
            .map_err(|e| ModuleError::Invalid {
                reason: one_line(&format!("{e:#}")),
            })?;
        let has_init = module.get_export(INIT_EXPORT).is_some();
        let this = WasmModule {
            engine: engine.clone(),
            module,
            pre,
            has_init,
            size: bytes.len(),
            host_failures: HostFailures::default(),
        };
        this.check_abi_version()?;
        Ok(this)
    }

    /// The module's size in bytes, as submitted.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Whether the module exports `armbench_init`.
    pub fn has_init(&self) -> bool {
        self.has_init
    }

    /// The compiled module (for tools that want its exports, say).
    pub fn module(&self) -> &Module {
        &self.module
    }

    /// A fresh [`WasmController`] (the concrete type behind
    /// [`ControllerFactory::instantiate`]), or why not: the module's fault, or the judge's.
    pub fn instantiate_controller(&self) -> Result<WasmController, InstanceError> {
        let controller =
            WasmController::new(&self.engine, &self.pre, self.has_init, &self.host_failures);
        if let Err(InstanceError::Host(host)) = &controller {
            self.host_failures.record(host);
        }
        controller
    }

    /// The first host failure met by this module's instances since it was loaded, shared with
    /// every clone of the handle: keep one before boxing the module as a [`ControllerFactory`]
    /// and check it after judging (see [`HostFailures`]).
    pub fn host_failures(&self) -> HostFailures {
        self.host_failures.clone()
    }

    fn check_abi_version(&self) -> Result<(), ModuleError> {
        let version = read_abi_version(&self.engine, &self.pre)?;
        if version != ABI_VERSION {
            return Err(ModuleError::UnsupportedAbiVersion {
                found: version,
                supported: ABI_VERSION,
            });
        }
        Ok(())
    }
}

impl ControllerFactory for WasmModule {
    /// A host failure comes out as a placeholder [`ControllerFault::Instantiation`] whose message
    /// says it is the judge's, and is recorded in [`WasmModule::host_failures`], which the caller
    /// must check before using the evaluation.
    fn instantiate(&self) -> Result<Box<dyn FallibleController + '_>, ControllerFault> {
        match self.instantiate_controller() {
            Ok(controller) => Ok(Box::new(controller)),
            Err(InstanceError::Fault(fault)) => Err(fault),
            Err(InstanceError::Host(host)) => Err(ControllerFault::Instantiation(host.to_string())),
        }
    }
}

/// Instantiates once (start function included) and calls `armbench_abi_version`, all under
/// the setup fuel budget. `armbench_init` is *not* called: a module written for another ABI
/// version may mean something else by it.
pub(crate) fn read_abi_version(
    engine: &WasmEngine,
    pre: &InstancePre<StoreState>,
) -> Result<i32, InstanceError> {
    let (mut store, instance) = super::controller::start_instance(engine, pre)?;
    let limits = engine.limits();
    let version = instance
        .get_typed_func::<(), i32>(&mut store, ABI_VERSION_EXPORT)
        .map_err(|e| ControllerFault::Instantiation(one_line(&format!("{e:#}"))))?;
    version
        .call(&mut store, ())
        .map_err(|e| classify_error(&e, PHASE_ABI_VERSION, limits.setup_fuel, limits))
}

fn check_size(size: usize, limit: usize) -> Result<(), ModuleError> {
    if size > limit {
        return Err(ModuleError::TooLarge {
            size: size as u64,
            limit: limit as u64,
        });
    }
    Ok(())
}

pub fn read_capped(path: &Path, limit: usize) -> Result<Vec<u8>, ModuleError> {
    let io = |e: std::io::Error| ModuleError::Io {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let metadata = file.metadata().map_err(io)?;
    if metadata.is_file() && metadata.len() > limit as u64 {
        return Err(ModuleError::TooLarge {
            size: metadata.len(),
            limit: limit as u64,
        });
    }
    let mut bytes = Vec::new();
    file.take(limit as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() > limit {
        // Not a regular file, or it grew while we read: all we know is "more than the limit".
        return Err(ModuleError::TooLarge {
            size: bytes.len() as u64,
            limit: limit as u64,
        });
    }
    Ok(bytes)
}

/// How the bytes present themselves, decided before compiling so that "this is not WebAssembly
/// at all" and "this is broken WebAssembly" get different verdicts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WasmFormat {
    /// Starts with the magic bytes `\0asm`.
    Binary,
    /// UTF-8 text, to be parsed as WebAssembly text (WAT).
    Text,
    /// Neither.
    Unknown,
}

impl std::fmt::Display for WasmFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            WasmFormat::Binary => "binary",
            WasmFormat::Text => "text",
            WasmFormat::Unknown => "unknown",
        })
    }
}

pub(crate) fn detect_format(bytes: &[u8]) -> WasmFormat {
    if bytes.starts_with(b"\0asm") {
        WasmFormat::Binary
    } else if !bytes.is_empty() && std::str::from_utf8(bytes).is_ok() {
        WasmFormat::Text
    } else {
        WasmFormat::Unknown
    }
}

/// Compiles a module as submitted (binary or text), telling "not WebAssembly at all" from
/// "broken WebAssembly", after checking the structural limits.
///
/// Text is turned into a binary first, by the `wat` crate wasmtime itself uses for text (the
/// same version), so that the limits are checked on the very binary that is compiled. Then the
/// binary is scanned ([`scan`]): a module over a structural limit is refused before the compiler
/// sees it. Only then is it compiled.
///
/// Failures of the machine that a worker's retry got past go to `retried` (see
/// [`run_in_child`]).
pub(crate) fn compile(
    engine: &WasmEngine,
    bytes: &[u8],
    retried: &mut Vec<HostError>,
) -> Result<Module, ModuleError> {
    let format = detect_format(bytes);
    if format == WasmFormat::Unknown {
        let reason = if bytes.is_empty() {
            "the file is empty".to_owned()
        } else {
            "it does not start with the WebAssembly magic bytes (\\0asm) and is not WebAssembly text"
                .to_owned()
        };
        return Err(ModuleError::NotWasm { reason });
    }
    if format == WasmFormat::Text {
        let limit = engine.limits().structure.max_nesting_depth;
        let depth = crate::structure::text_nesting_depth(bytes);
        if depth > limit {
            return Err(ModuleError::Structure(StructureError::Module {
                what: ModuleCount::TextNesting,
                count: depth,
                limit,
            }));
        }
    }
    let worker = engine.worker();
    let binary = match (format, worker) {
        (WasmFormat::Text, None) => wat::parse_bytes(bytes).map_err(|e| text_error(&e))?,
        (WasmFormat::Text, Some(worker)) => std::borrow::Cow::Owned(run_in_child(
            worker,
            engine.limits(),
            Job::TextToBinary,
            bytes,
            retried,
        )?),
        _ => std::borrow::Cow::Borrowed(bytes),
    };
    check_structure(engine, &binary)?;
    let host = |e: &wasmtime::Error| {
        ModuleError::Host(HostError {
            phase: PHASE_COMPILATION,
            message: one_line(&format!("{e:#}")),
        })
    };
    match worker {
        None => Module::from_binary(engine.engine(), &binary).map_err(|e| {
            if is_host_failure(&e) {
                host(&e)
            } else {
                ModuleError::Invalid {
                    reason: one_line(&format!("{e:#}")),
                }
            }
        }),
        Some(worker) => {
            let artifact = run_in_child(worker, engine.limits(), Job::Compile, &binary, retried)?;
            // SAFETY: the artifact is what wasmtime's own compiler made of this binary in our
            // worker, this program with the same engine settings (see `isolation`); wasmtime
            // checks its version, settings and target and refuses a mismatch.
            unsafe { Module::deserialize(engine.engine(), &artifact) }.map_err(|e| host(&e))
        }
    }
}

/// The structural limits, checked on a binary before it is compiled.
pub(crate) fn check_structure(engine: &WasmEngine, binary: &[u8]) -> Result<(), ModuleError> {
    match scan(binary, &engine.limits().structure) {
        Ok(_) => Ok(()),
        Err(ScanError::Limit(e)) => Err(ModuleError::Structure(e)),
        Err(ScanError::Malformed(reason)) => Err(ModuleError::Invalid {
            reason: one_line(&reason),
        }),
    }
}

/// A WebAssembly text that does not parse: its first line (the message) and where. The `wat`
/// error prints `message\n --> <anon>:LINE:COLUMN` and the quoted line, or, for a column past
/// 500, `message at <anon>:LINE:COLUMN`.
pub(crate) fn text_error(error: &wat::Error) -> ModuleError {
    let full = error.to_string();
    let first = full.lines().next().unwrap_or_default().trim();
    let (what, location) = match full
        .lines()
        .find_map(|line| line.trim_start().strip_prefix("--> "))
    {
        Some(location) => (first, Some(location)),
        None => match first.rsplit_once(" at ") {
            Some((what, location)) if location.contains(':') => (what, Some(location)),
            _ => (first, None),
        },
    };
    let reason = match location {
        Some(location) => {
            let mut parts = location.rsplitn(3, ':');
            let (column, line) = (parts.next().unwrap_or("?"), parts.next().unwrap_or("?"));
            format!("not valid WebAssembly text: {what} (line {line}, column {column})")
        }
        None => format!("not valid WebAssembly text: {what}"),
    };
    ModuleError::NotWasm {
        reason: one_line(&reason),
    }
}

/// Every interface problem of a compiled module, in the order a contestant should fix them.
pub(crate) fn check_interface(module: &Module) -> Vec<ModuleError> {
    let mut problems = Vec::new();
    let imports: Vec<String> = module
        .imports()
        .map(|i| {
            let (module, name) = (printable(i.module()), printable(i.name()));
            format!("{module}.{name} ({})", extern_kind(&i.ty()))
        })
        .collect();
    if !imports.is_empty() {
        problems.push(ModuleError::Imports { imports });
    }
    let required = [
        (STEP_EXPORT, STEP_TYPE, true),
        (ABI_VERSION_EXPORT, ABI_VERSION_TYPE, true),
    ];
    let optional = [(INIT_EXPORT, INIT_TYPE, false)];
    for (name, expected, is_required) in required.into_iter().chain(optional) {
        match module.get_export(name) {
            None if is_required => problems.push(ModuleError::MissingExport { name, expected }),
            None => {}
            Some(ty) if has_type(&ty, name) => {}
            Some(ty) => problems.push(ModuleError::MistypedExport {
                name,
                expected,
                found: describe_extern(&ty),
            }),
        }
    }
    problems
}

fn has_type(ty: &ExternType, export: &str) -> bool {
    let Some(func) = ty.func() else { return false };
    let params: Vec<ValType> = func.params().collect();
    let results: Vec<ValType> = func.results().collect();
    match export {
        STEP_EXPORT => {
            matches!(params[..], [ValType::F64]) && matches!(results[..], [ValType::F64])
        }
        ABI_VERSION_EXPORT => params.is_empty() && matches!(results[..], [ValType::I32]),
        INIT_EXPORT => params.is_empty() && results.is_empty(),
        _ => false,
    }
}

pub(crate) fn extern_kind(ty: &ExternType) -> &'static str {
    match ty {
        ExternType::Func(_) => "func",
        ExternType::Global(_) => "global",
        ExternType::Table(_) => "table",
        ExternType::Memory(_) => "memory",
        ExternType::Tag(_) => "tag",
    }
}

/// A compact one-line type: `func (f64) -> f64`, `memory 17 pages (max 256)`, ...
pub(crate) fn describe_extern(ty: &ExternType) -> String {
    match ty {
        ExternType::Func(f) => describe_func(f),
        ExternType::Global(g) => {
            let mutability = match g.mutability() {
                wasmtime::Mutability::Var => "mut ",
                wasmtime::Mutability::Const => "",
            };
            format!("global {mutability}{}", g.content())
        }
        ExternType::Table(t) => format!(
            "table of {} ({} elements, max {})",
            t.element(),
            t.minimum(),
            t.maximum().map_or("none".to_owned(), |m| m.to_string())
        ),
        ExternType::Memory(m) => format!(
            "memory{} ({} pages of {} bytes, max {})",
            if m.is_64() { "64" } else { "" },
            m.minimum(),
            m.page_size(),
            m.maximum().map_or("none".to_owned(), |max| max.to_string())
        ),
        ExternType::Tag(_) => "tag".to_owned(),
    }
}

fn describe_func(f: &FuncType) -> String {
    let list = |types: Vec<ValType>| types.iter().map(|t| t.to_string()).collect::<Vec<_>>();
    let params = list(f.params().collect()).join(", ");
    let results = list(f.results().collect());
    let results = match results.len() {
        1 => results[0].clone(),
        _ => format!("({})", results.join(", ")),
    };
    format!("func ({params}) -> {results}")
}

/// Verdicts are table cells and log lines: collapse a multi-line error (wasmtime's WAT errors
/// quote the source) into one line.
pub fn one_line(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Longest name from a module that a verdict quotes, in characters: a name section may give
/// a function a name of megabytes, and a report quotes a trap's function once per run.
pub const MAX_PRINTED_NAME_CHARS: usize = 200;

/// A name from the module (any UTF-8, newlines included) as it goes into a one-line verdict:
/// control characters escaped (`\n`, `\u{7f}`), everything else as it is, cut to
/// [`MAX_PRINTED_NAME_CHARS`] characters with `…` when longer.
pub(crate) fn printable(name: &str) -> String {
    let cut = name.chars().nth(MAX_PRINTED_NAME_CHARS).is_some();
    let kept = if cut { MAX_PRINTED_NAME_CHARS - 1 } else { MAX_PRINTED_NAME_CHARS };
    let mut out = String::new();
    for c in name.chars().take(kept) {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    if cut {
        out.push('…');
    }
    out
}
