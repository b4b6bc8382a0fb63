//! Loading what an entry hands in: a built-in controller or a WebAssembly module file, with the
//! SHA-256 that identifies it in results and leaderboards. This is the file-reading edge of the
//! judge; the physics never sees a path.

use std::path::PathBuf;

use sha2::{Digest, Sha256};

use armbench_core::controller::ControllerFactory;
use armbench_results::ModuleDoc;
use armbench_sandbox::{ModuleError, WasmEngine, WasmModule};

/// Controllers the judge carries itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Builtin {
    /// The organisers' example PID of SPEC §7.
    Pid,
}

impl Builtin {
    pub fn parse(name: &str) -> Option<Builtin> {
        match name {
            "pid" => Some(Builtin::Pid),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Builtin::Pid => "pid",
        }
    }
}

/// Where a controller comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControllerSource {
    Builtin(Builtin),
    Module(PathBuf),
}

/// A controller ready to be judged.
pub struct LoadedController {
    pub factory: Box<dyn ControllerFactory + Send>,
    pub doc: ModuleDoc,
}

/// SHA-256 of some bytes, lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads a module file, refusing more than `limit` bytes without reading them (a huge or
/// endless file such as a pipe or `/dev/zero` costs nothing).
pub fn read_module_bytes(path: &std::path::Path, limit: usize) -> Result<Vec<u8>, ModuleError> {
    armbench_sandbox::read_capped(path, limit)
}

impl ControllerSource {
    pub fn load(&self, engine: &WasmEngine) -> Result<LoadedController, ModuleError> {
        match self {
            ControllerSource::Builtin(Builtin::Pid) => Ok(LoadedController {
                factory: Box::new(armbench_sdk::ExamplePid::new as fn() -> armbench_sdk::ExamplePid),
                doc: ModuleDoc { source: "builtin:pid".into(), sha256: None },
            }),
            ControllerSource::Module(path) => {
                let bytes = read_module_bytes(path, engine.limits().max_module_bytes)?;
                let module = WasmModule::from_bytes(engine, &bytes)?;
                Ok(LoadedController {
                    factory: Box::new(module),
                    doc: ModuleDoc {
                        source: path.display().to_string(),
                        sha256: Some(sha256_hex(&bytes)),
                    },
                })
            }
        }
    }
}
