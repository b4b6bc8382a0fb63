//! `armbench inspect X.wasm`: what a module exports and imports, and whether the judge would
//! accept it, with every reason at once (loading stops at the first; a contestant fixing their
//! build wants the whole list).

use std::fmt;
use std::path::Path;

use armbench_controller_abi::ABI_VERSION;
use wasmtime::Linker;

use super::controller::StoreState;
use super::engine::WasmEngine;
use super::module::{
    ModuleError, WasmFormat, check_interface, compile, describe_extern, detect_format, printable,
    read_abi_version,
};

/// One export of the module.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportInfo {
    pub name: String,
    /// e.g. `func (f64) -> f64`, `memory (17 pages of 65536 bytes, max none)`.
    pub ty: String,
}

/// One import of the module (any import disqualifies it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImportInfo {
    pub module: String,
    pub name: String,
    pub ty: String,
}

/// What [`inspect`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Inspection {
    /// Bytes as given (for a file over the size cap: its size on disk).
    pub size: u64,
    pub format: WasmFormat,
    pub imports: Vec<ImportInfo>,
    pub exports: Vec<ExportInfo>,
    /// What `armbench_abi_version` returned, if it could be called (well typed, no imports,
    /// and the trial instance came up).
    pub abi_version: Option<i32>,
    /// Every reason the judge would refuse the module; empty when it would accept it.
    pub problems: Vec<ModuleError>,
}

impl Inspection {
    /// Whether [`super::WasmModule::from_bytes`] would accept the module.
    pub fn is_valid(&self) -> bool {
        self.problems.is_empty()
    }
}

/// Inspects a module given as bytes (binary or text). Never panics; problems are listed.
pub fn inspect(engine: &WasmEngine, bytes: &[u8]) -> Inspection {
    let mut inspection = Inspection {
        size: bytes.len() as u64,
        format: detect_format(bytes),
        imports: Vec::new(),
        exports: Vec::new(),
        abi_version: None,
        problems: Vec::new(),
    };
    let limit = engine.limits().max_module_bytes;
    if bytes.len() > limit {
        inspection.problems.push(ModuleError::TooLarge {
            size: bytes.len() as u64,
            limit: limit as u64,
        });
        // Still describe a module that is a little too big; do not compile an enormous one.
        if bytes.len() > limit.saturating_mul(4) {
            return inspection;
        }
    }
    // A retry that succeeded changes nothing an inspection reports.
    let module = match compile(engine, bytes, &mut Vec::new()) {
        Ok(module) => module,
        Err(error) => {
            inspection.problems.push(error);
            return inspection;
        }
    };
    let module = &module;
    inspection.imports = module
        .imports()
        .map(|i| ImportInfo {
            module: i.module().to_owned(),
            name: i.name().to_owned(),
            ty: describe_extern(&i.ty()),
        })
        .collect();
    inspection.exports = module
        .exports()
        .map(|e| ExportInfo {
            name: e.name().to_owned(),
            ty: describe_extern(&e.ty()),
        })
        .collect();
    let interface = check_interface(module);
    // The version can be read only from an instance, which needs no imports and a well-typed
    // version export; the other exports do not matter for reading it.
    let can_instantiate = !interface.iter().any(|p| {
        matches!(p, ModuleError::Imports { .. })
            || matches!(p, ModuleError::MissingExport { name, .. } | ModuleError::MistypedExport { name, .. }
                if *name == armbench_controller_abi::ABI_VERSION_EXPORT)
    });
    inspection.problems.extend(interface);
    if can_instantiate {
        match Linker::<StoreState>::new(module.engine()).instantiate_pre(module) {
            Err(e) => inspection.problems.push(ModuleError::Invalid {
                reason: e.to_string(),
            }),
            Ok(pre) => match read_abi_version(engine, &pre) {
                Ok(version) => {
                    inspection.abi_version = Some(version);
                    if version != ABI_VERSION {
                        inspection
                            .problems
                            .push(ModuleError::UnsupportedAbiVersion {
                                found: version,
                                supported: ABI_VERSION,
                            });
                    }
                }
                Err(error) => inspection.problems.push(error.into()),
            },
        }
    }
    inspection
}

/// Inspects a module file. A file over the size cap is not read (only its size is reported).
pub fn inspect_file(engine: &WasmEngine, path: impl AsRef<Path>) -> Inspection {
    let path = path.as_ref();
    let limit = engine.limits().max_module_bytes;
    match super::module::read_capped(path, limit) {
        Ok(bytes) => inspect(engine, &bytes),
        Err(error) => Inspection {
            size: match &error {
                ModuleError::TooLarge { size, .. } => *size,
                _ => 0,
            },
            format: WasmFormat::Unknown,
            imports: Vec::new(),
            exports: Vec::new(),
            abi_version: None,
            problems: vec![error],
        },
    }
}

impl fmt::Display for Inspection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "size: {} bytes ({})", self.size, self.format)?;
        if self.imports.is_empty() {
            writeln!(f, "imports: none")?;
        } else {
            writeln!(f, "imports ({}):", self.imports.len())?;
            for import in &self.imports {
                writeln!(
                    f,
                    "  {}.{}: {}",
                    printable(&import.module),
                    printable(&import.name),
                    import.ty
                )?;
            }
        }
        if self.exports.is_empty() {
            writeln!(f, "exports: none")?;
        } else {
            writeln!(f, "exports ({}):", self.exports.len())?;
            for export in &self.exports {
                writeln!(f, "  {}: {}", printable(&export.name), export.ty)?;
            }
        }
        match self.abi_version {
            Some(version) => writeln!(f, "ABI version: {version}")?,
            None => writeln!(f, "ABI version: unknown")?,
        }
        if self.problems.is_empty() {
            writeln!(f, "verdict: accepted (ABI version {ABI_VERSION})")
        } else {
            let n = self.problems.len();
            writeln!(
                f,
                "verdict: not judged ({n} problem{})",
                if n == 1 { "" } else { "s" }
            )?;
            for problem in &self.problems {
                writeln!(f, "  - {problem}")?;
            }
            Ok(())
        }
    }
}
