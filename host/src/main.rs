//! The `armbench` command line: a thin shell over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use armbench::batch::{BatchOptions, ConsoleProgress, run_batch};
use armbench::evaluation::{DEFAULT_SUBSTEPS, Entry, Judge, JudgeOptions};
use armbench::exit_code;
use armbench::output::{EntryDoc, ResultDoc, TracesDoc};
use armbench::report::{self, ReportOptions};
use armbench::sandbox::{WasmEngine, inspect_file};
use armbench::submission::{Builtin, ControllerSource};

mod bench;

/// The judge of the ABB flexible-arm regulator benchmark.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Judge one entry: a .wasm used as R1 and R2, `--r1 A.wasm --r2 B.wasm`, or `--builtin pid`.
    ///
    /// Exit code 0: every requirement met; 1: judged but a requirement missed; 2: not judged
    /// (unusable or disqualified module, bad arguments).
    Judge(JudgeArgs),
    /// Show a module's exports, imports, ABI version, size and whether the judge accepts it.
    Inspect {
        /// The module (.wasm, or WebAssembly text).
        module: PathBuf,
    },
    /// Print speed figures: one full evaluation natively and as WebAssembly.
    Bench(bench::BenchArgs),
    /// Judge every entry folder of ENTRIES_DIR (each with an entry.json manifest) into OUT_DIR:
    /// results/<id>.json, traces/<id>.json and leaderboard.json.
    ///
    /// Resumable: a result whose inputs are unchanged (judge version, options, manifest, modules)
    /// is reused, so a batch killed half-way and run again judges only what is missing.
    /// Exit code 0: the batch ran to the end, whatever the entries' verdicts; 2: bad arguments,
    /// or the output could not be written.
    Batch(BatchArgs),
}

#[derive(Args)]
struct BatchArgs {
    /// A folder of entry folders, each with entry.json and its modules.
    entries_dir: PathBuf,
    /// Where results, traces and the leaderboard go (created if missing).
    #[arg(long, value_name = "OUT_DIR")]
    out: PathBuf,
    /// Switch the measurement noise off (the deterministic figures of SPEC §8).
    #[arg(long)]
    no_noise: bool,
    /// Do not write traces/<id>.json (the web page's plots).
    #[arg(long)]
    no_traces: bool,
    /// RK4 sub-steps per 0.5 ms sample.
    #[arg(long, default_value_t = DEFAULT_SUBSTEPS as u16, value_parser = clap::value_parser!(u16).range(1..=64))]
    substeps: u16,
    /// Entries judged at once (default: one per CPU thread).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    jobs: Option<u16>,
}

#[derive(Args)]
struct JudgeArgs {
    /// A module to judge as both R1 and R2.
    #[arg(conflicts_with_all = ["r1", "r2", "builtin"])]
    entry: Option<PathBuf>,
    /// The module judged as R1 (M_nom).
    #[arg(long, requires = "r2")]
    r1: Option<PathBuf>,
    /// The module judged as R2 (M_nom, M1, M2).
    #[arg(long, requires = "r1")]
    r2: Option<PathBuf>,
    /// A built-in controller as R1 and R2: `pid` (the organisers' example, SPEC §7).
    #[arg(long, value_name = "NAME")]
    builtin: Option<String>,
    /// Print one JSON document (schema armbench-result/v1) instead of the report.
    #[arg(long)]
    json: bool,
    /// Switch the measurement noise off (the deterministic figures of SPEC §8).
    #[arg(long)]
    no_noise: bool,
    /// RK4 sub-steps per 0.5 ms sample.
    #[arg(long, default_value_t = DEFAULT_SUBSTEPS as u16, value_parser = clap::value_parser!(u16).range(1..=64))]
    substeps: u16,
    /// Also list every model of M1 and M2 in the report.
    #[arg(long)]
    per_model: bool,
    /// Write every run's tool position and torque (min/max per 50 ms) to this JSON file.
    #[arg(long, value_name = "FILE")]
    traces: Option<PathBuf>,
}

fn sources(args: &JudgeArgs) -> Result<(ControllerSource, ControllerSource)> {
    if let Some(name) = &args.builtin {
        let builtin = Builtin::parse(name)
            .with_context(|| format!("unknown built-in controller `{name}` (known: pid)"))?;
        return Ok((ControllerSource::Builtin(builtin), ControllerSource::Builtin(builtin)));
    }
    match (&args.entry, &args.r1, &args.r2) {
        (Some(e), None, None) => Ok((ControllerSource::Module(e.clone()), ControllerSource::Module(e.clone()))),
        (None, Some(a), Some(b)) => Ok((ControllerSource::Module(a.clone()), ControllerSource::Module(b.clone()))),
        _ => bail!("name what to judge: ENTRY.wasm, --r1 A.wasm --r2 B.wasm, or --builtin pid"),
    }
}

fn judge(args: JudgeArgs) -> Result<i32> {
    let (r1_source, r2_source) = sources(&args)?;
    let engine = WasmEngine::new().context("starting the WebAssembly engine")?;
    let load = |role: &str, s: &ControllerSource| {
        s.load(&engine).map_err(|e| {
            let what = match s {
                ControllerSource::Module(p) => p.display().to_string(),
                ControllerSource::Builtin(b) => format!("builtin:{}", b.name()),
            };
            anyhow::anyhow!("{role} {what}: {e}")
        })
    };
    let r1 = load("R1", &r1_source)?;
    // Two paths to the same bytes are one controller: its shared runs are done once.
    let r2 = if r1_source == r2_source {
        None
    } else {
        Some(load("R2", &r2_source)?).filter(|r2| r1.doc.sha256.is_none() || r2.doc.sha256 != r1.doc.sha256)
    };
    let same = r2.is_none();

    let options = JudgeOptions {
        noise: !args.no_noise,
        substeps: args.substeps as usize,
        keep_traces: args.traces.is_some(),
    };
    let judge = Judge::new(options);
    let entry = match &r2 {
        None => Entry::single(r1.factory.as_ref()),
        Some(r2) => Entry::pair(r1.factory.as_ref(), r2.factory.as_ref()),
    };
    let evaluation = judge.evaluate(entry);

    let r2_doc = r2.as_ref().map_or_else(|| r1.doc.clone(), |r| r.doc.clone());
    let description = if same {
        format!("{} as R1 and R2", r1.doc.source)
    } else {
        format!("R1 {}, R2 {}", r1.doc.source, r2_doc.source)
    };
    let entry_doc = EntryDoc {
        name: description.clone(),
        team: None,
        source_url: None,
        r1: r1.doc.clone(),
        r2: r2_doc,
        same_controller: same,
    };
    if let Some(path) = &args.traces {
        let doc = TracesDoc::new(&evaluation);
        let text = serde_json::to_string(&doc).context("encoding the traces")?;
        std::fs::write(path, text).with_context(|| format!("writing traces to {}", path.display()))?;
    }
    if args.json {
        let doc = ResultDoc::new(entry_doc, &evaluation);
        println!("{}", serde_json::to_string_pretty(&doc).context("encoding the result")?);
    } else {
        print!("{}", report::render(&description, &evaluation, ReportOptions { per_model: args.per_model }));
    }
    Ok(if evaluation.disqualification.is_some() {
        exit_code::NOT_JUDGED
    } else if evaluation.valid() {
        exit_code::VALID
    } else {
        exit_code::REQUIREMENT_MISSED
    })
}

fn inspect(module: PathBuf) -> Result<i32> {
    let engine = WasmEngine::new().context("starting the WebAssembly engine")?;
    let inspection = inspect_file(&engine, &module);
    print!("{inspection}");
    Ok(if inspection.is_valid() { exit_code::VALID } else { exit_code::NOT_JUDGED })
}

fn batch(args: BatchArgs) -> Result<i32> {
    use std::io::IsTerminal;
    let options = BatchOptions {
        noise: !args.no_noise,
        substeps: args.substeps as usize,
        keep_traces: !args.no_traces,
        jobs: args.jobs.map(usize::from),
        ..BatchOptions::new(args.entries_dir, args.out)
    };
    let console = ConsoleProgress::new(std::io::stderr().is_terminal());
    let summary = run_batch(&options, &|p| console.report(p));
    console.finish();
    println!("{}", summary?);
    Ok(exit_code::VALID)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Judge(args) => judge(args),
        Command::Inspect { module } => inspect(module),
        Command::Bench(args) => bench::run(args),
        Command::Batch(args) => batch(args),
    };
    match result {
        Ok(code) => ExitCode::from(code as u8),
        Err(e) => {
            eprintln!("armbench: {e:#}");
            ExitCode::from(exit_code::NOT_JUDGED as u8)
        }
    }
}
