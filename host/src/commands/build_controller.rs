//! `armbench build-controller CTRL.json -o CTRL.wasm`: a linear controller (state space or
//! transfer function, `armbench-controller/v1`) made a module, checked by the judge's own
//! loading path and against the reference arithmetic before it is written.

use std::io::Read;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use armbench::batch::write_atomic;
use armbench::controller::FallibleController;
use armbench::exit_code;
use armbench::sandbox::{WasmEngine, WasmModule};
use armbench_codegen::{Form, LinearController};

/// A controller document is a few hundred kilobytes at the largest order; anything far beyond
/// is not one.
const MAX_INPUT_BYTES: u64 = 16 * 1024 * 1024;

#[derive(Args)]
pub struct BuildControllerArgs {
    /// The controller: an armbench-controller/v1 JSON document (see controller-abi/README.md).
    input: PathBuf,
    /// Where to write the module (.wasm).
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
}

pub fn run(args: BuildControllerArgs) -> Result<i32> {
    let shown = args.input.display();
    let mut text = String::new();
    std::fs::File::open(&args.input)
        .and_then(|f| f.take(MAX_INPUT_BYTES + 1).read_to_string(&mut text))
        .with_context(|| format!("reading {shown}"))?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        bail!("{shown}: larger than {MAX_INPUT_BYTES} bytes, not a controller document");
    }
    let controller = armbench_codegen::parse(&text).with_context(|| format!("{shown}"))?;
    let bytes = controller.to_wasm();
    self_check(&controller, &bytes)?;
    write_atomic(&args.output, &bytes).with_context(|| format!("writing {}", args.output.display()))?;
    println!("{}: {} ({} bytes)", args.output.display(), describe(&controller), bytes.len());
    Ok(exit_code::VALID)
}

/// The module passes the judge's checks and gives the reference's torques for a few samples;
/// a failure here is a bug of the generator, not of the document.
fn self_check(controller: &LinearController, bytes: &[u8]) -> Result<()> {
    let bug = "the generated module is wrong (a bug in armbench build-controller; please report it)";
    let engine = WasmEngine::new().context("starting the WebAssembly engine")?;
    let module = WasmModule::from_bytes(&engine, bytes).context(bug)?;
    let mut wasm = module.instantiate_controller().context(bug)?;
    let mut reference = controller.reference();
    for k in 0..64 {
        let y = 1e-3 * ((k * 37 % 11) as f64 - 5.0);
        let (got, want) = (wasm.try_step(y).context(bug)?, reference.step(y));
        if got.to_bits() != want.to_bits() {
            bail!("{bug}: sample {k}: the module gives {got:e}, the reference {want:e}");
        }
    }
    Ok(())
}

fn describe(k: &LinearController) -> String {
    let form = match k.form {
        Form::StateSpace => "state space",
        Form::TransferFunction => "transfer function",
    };
    let limits = match (k.output_limits_nm, &k.anti_windup_gain) {
        (Some((lo, hi)), None) => format!("output clamped to [{lo}, {hi}] Nm"),
        (Some((lo, hi)), Some(_)) => format!("output clamped to [{lo}, {hi}] Nm, the state told the clamped output (anti-windup)"),
        (None, _) => "no output clamp".to_string(),
    };
    format!("{form}, {} states, input {}, {limits}", k.order(), k.input.key())
}
