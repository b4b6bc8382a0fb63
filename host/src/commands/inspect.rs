//! `armbench inspect MODULE`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use armbench::error_line::MAX_ERROR_LINE_CHARS;
use armbench::exit_code;
use armbench::output::sanitise;
use armbench::sandbox::{WasmEngine, inspect_file};

#[derive(Args)]
pub struct InspectArgs {
    /// The module (.wasm, or WebAssembly text).
    module: PathBuf,
}

pub fn run(args: InspectArgs) -> Result<i32> {
    let engine = WasmEngine::new().context("starting the WebAssembly engine")?;
    let inspection = inspect_file(&engine, &args.module);
    // Each line quotes the module's names, which may hold a bidi override or a line
    // separator: a line of the judge's stays one line that shows what is there.
    for line in inspection.to_string().lines() {
        println!("{}", sanitise::one_line(line, MAX_ERROR_LINE_CHARS));
    }
    Ok(if inspection.is_valid() {
        exit_code::VALID
    } else if inspection.problems.iter().any(|p| p.is_host_failure()) {
        // The judge could not look at the module: not a refusal of it.
        exit_code::INTERNAL_ERROR
    } else {
        exit_code::NOT_JUDGED
    })
}
