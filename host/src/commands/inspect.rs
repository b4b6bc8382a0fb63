//! `armbench inspect MODULE`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use armbench::exit_code;
use armbench::sandbox::{WasmEngine, inspect_file};

#[derive(Args)]
pub struct InspectArgs {
    /// The module (.wasm, or WebAssembly text).
    module: PathBuf,
}

pub fn run(args: InspectArgs) -> Result<i32> {
    let engine = WasmEngine::new().context("starting the WebAssembly engine")?;
    let inspection = inspect_file(&engine, &args.module);
    print!("{inspection}");
    Ok(if inspection.is_valid() {
        exit_code::VALID
    } else if inspection.problems.iter().any(|p| p.is_host_failure()) {
        // The judge could not look at the module: not a refusal of it.
        exit_code::INTERNAL_ERROR
    } else {
        exit_code::NOT_JUDGED
    })
}
