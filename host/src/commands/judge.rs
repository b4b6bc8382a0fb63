//! `armbench judge`: one entry, judged through the same loading path as a batch entry.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use armbench::batch::submission::{Builtin, ControllerSource, ReadEntry};
use armbench::evaluation::{
    ControllerRole, DEFAULT_SUBSTEPS, Integrator, Judge, JudgeOptions, PlannedRun,
};
use armbench::model::ModelId;
use armbench_core::full_trace::{self, TraceRow};
use armbench::secret::{Scenario, Secret};
use armbench::exit_code::{self, OutputNotWritten};
use armbench::output::{EntryDoc, ResultDoc, TracesDoc};
use armbench::report::{self, ReportOptions};
use armbench::sandbox::WasmEngine;

#[derive(Args)]
pub struct JudgeArgs {
    /// A module (.wasm, .wat) or a controller document (armbench-controller/v1 JSON, built into
    /// the module `armbench build-controller` writes) to judge as both R1 and R2.
    #[arg(conflicts_with_all = ["r1", "r2", "builtin"])]
    entry: Option<PathBuf>,
    /// The module or controller document judged as R1 (M_nom).
    #[arg(long, requires = "r2")]
    r1: Option<PathBuf>,
    /// The module or controller document judged as R2 (M_nom, M1, M2).
    #[arg(long, requires = "r1")]
    r2: Option<PathBuf>,
    /// A built-in controller as R1 and R2: `pid` (the organisers' example, SPEC §7).
    #[arg(long, value_name = "NAME")]
    builtin: Option<String>,
    /// Print one JSON document (schema armbench-result) instead of the report.
    #[arg(long)]
    json: bool,
    /// Switch the measurement noise off (the deterministic figures of SPEC §8).
    #[arg(long)]
    no_noise: bool,
    /// Judge on another realisation of the measurement noise (the benchmark's is 2004): how
    /// much of a score is the noise's luck. Not comparable with the leaderboard.
    #[arg(long, value_name = "N", default_value_t = armbench::noise::BENCHMARK_SEED, conflicts_with = "no_noise")]
    seed: u64,
    #[command(flatten)]
    integration: IntegrationArgs,
    #[command(flatten)]
    integrity: IntegrityArgs,
    /// Also list every model of M1 and M2 in the report.
    #[arg(long)]
    per_model: bool,
    /// The cost-only mode, for optimisers: the same runs, costs and verdict, without what
    /// enters neither: the linear analysis (identification and loop margins), the torque
    /// fingerprint that marks copies in a ranking, and the example PID judged alongside for the
    /// comparison (the result's `options.margins` is false, its `versus_example_pid` and
    /// `torque_fingerprint_sha256` null).
    #[arg(long)]
    fast: bool,
    /// Write every run's tool position and torque (min/max per 50 ms) to this JSON file.
    #[arg(long, value_name = "FILE")]
    traces: Option<PathBuf>,
    /// Write one run at every sample to FILE as CSV: t_s, y_rad (the measurement the controller
    /// got), u_nm (the clamped torque), z_mm, w_nm, v_nm, gear_deflection_rad. RUN is a model
    /// key as in the result's runs (`nom`, `m1.3`, `m2.10`, `nom.gain_x2.5`, `nom.delay_x4`),
    /// with `@R1` or `@R2` to choose the controller when they differ (default: R1 where it
    /// runs). May be given more than once. Not with a secret scenario: w and v show its pauses.
    #[arg(long, value_name = "RUN=FILE", conflicts_with_all = ["secret", "secret_file"])]
    trace_csv: Vec<String>,
}

/// One `--trace-csv RUN=FILE`.
#[derive(Debug, Clone)]
struct TraceCsv {
    model: ModelId,
    /// The controller named with `@R1`/`@R2`, if any.
    role: Option<ControllerRole>,
    path: PathBuf,
}

impl TraceCsv {
    /// `RUN=FILE` (see [`JudgeArgs::trace_csv`]); an error names what is wrong with it.
    fn parse(arg: &str) -> Result<TraceCsv> {
        let (run, path) =
            arg.split_once('=').with_context(|| format!("--trace-csv `{arg}`: expected RUN=FILE, e.g. nom=trace.csv"))?;
        if path.is_empty() {
            bail!("--trace-csv `{arg}`: no FILE after `=`");
        }
        let (key, role) = match run.rsplit_once('@') {
            Some((key, "R1" | "r1")) => (key, Some(ControllerRole::R1)),
            Some((key, "R2" | "r2")) => (key, Some(ControllerRole::R2)),
            Some((_, other)) => bail!("--trace-csv: unknown controller `{other}` in `{run}` (known: R1, R2)"),
            None => (run, None),
        };
        let Some(model) = ModelId::from_key(key) else {
            let known: Vec<String> = ModelId::all().map(ModelId::key).collect();
            bail!("--trace-csv: unknown run `{key}` (known: {})", known.join(", "));
        };
        Ok(TraceCsv { model, role, path: PathBuf::from(path) })
    }

    /// The run it names among the runs of an entry (R1's by default where R1 runs).
    fn pick(&self, runs: &[PlannedRun]) -> Result<PlannedRun> {
        let of = |role| runs.iter().find(|r| r.model == self.model && r.roles.includes(role)).copied();
        let (model, key) = (self.model, self.model.key());
        match self.role {
            Some(role) => {
                of(role).with_context(|| format!("--trace-csv: {role} is not judged on {model}: it has no run {key}@{role}"))
            }
            None => Ok(of(ControllerRole::R1).or_else(|| of(ControllerRole::R2)).expect("R1 or R2 runs every model")),
        }
    }
}

/// Writes a run's rows as CSV, every number in the shortest form that reads back to its bits.
fn write_trace_csv(path: &std::path::Path, rows: &[TraceRow]) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "t_s,y_rad,u_nm,z_mm,w_nm,v_nm,gear_deflection_rad")?;
    for r in rows {
        writeln!(
            out,
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
            r.t_s, r.y_rad, r.u_nm, r.z_mm, r.w_nm, r.v_nm, r.gear_deflection_rad
        )?;
    }
    out.into_inner().map_err(std::io::IntoInnerError::into_error)?.sync_all()
}

/// The secret in FILE (one trailing newline, or CRLF, is not part of it), checked by the
/// secret's rule: `judge --secret-file`, `batch --secret-file`, `reveal --secret-file`.
pub fn read_secret_file(path: &std::path::Path) -> Result<Secret> {
    let mut bytes = std::fs::read(path).with_context(|| format!("secret file {}: cannot read", path.display()))?;
    if bytes.ends_with(b"\n") {
        bytes.pop();
        if bytes.ends_with(b"\r") {
            bytes.pop();
        }
    }
    Secret::new(bytes).with_context(|| format!("secret file {}", path.display()))
}

/// Official judging and its checks (`judge` and `batch`; docs/integrity.md).
#[derive(Args)]
pub struct IntegrityArgs {
    /// Judge on the secret scenario of SECRET (its own noise and pauses before the phases);
    /// the result records only SHA-256(SECRET). Prefer --secret-file: a command line is
    /// visible to other users of the machine.
    #[arg(long, value_name = "SECRET", conflicts_with_all = ["secret_file", "seed", "no_noise"])]
    secret: Option<String>,
    /// Like --secret, with the secret read from FILE (one trailing newline is not part of it).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["seed", "no_noise"])]
    secret_file: Option<PathBuf>,
    /// Audit the entry for knowledge of the published schedule or noise (a flag for review,
    /// never a verdict).
    #[arg(long, conflicts_with = "no_noise")]
    audit: bool,
    /// Also judge the costs on N more noise seeds (2–1000) and report their spread.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(2..=1000), conflicts_with = "no_noise")]
    seeds: Option<u16>,
}

impl IntegrityArgs {
    /// The secret scenario, when one was given.
    pub fn scenario(&self) -> Result<Option<Scenario>> {
        let secret = match (&self.secret, &self.secret_file) {
            (Some(s), _) => Secret::new(s.as_bytes()).context("--secret")?,
            (None, Some(path)) => read_secret_file(path)?,
            (None, None) => return Ok(None),
        };
        Ok(Some(Scenario::secret(&secret)))
    }

    pub fn audit(&self) -> bool {
        self.audit
    }

    pub fn seeds(&self) -> usize {
        self.seeds.map_or(0, usize::from)
    }
}

/// How the plant is integrated (`judge` and `batch`).
#[derive(Args)]
pub struct IntegrationArgs {
    /// `exact` (exact per gear-spring segment, one step per sample: the default) or `rk4` (the
    /// cross-check, with `--substeps`). Results of different integrators are never reused for
    /// each other.
    #[arg(long, value_name = "NAME", default_value = "exact", value_parser = parse_integrator)]
    integrator: Integrator,
    /// RK4 sub-steps per 0.5 ms sample (with `--integrator rk4`; default 2).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=64))]
    substeps: Option<u16>,
}

fn parse_integrator(name: &str) -> Result<Integrator, String> {
    Integrator::from_key(name).ok_or_else(|| {
        let known: Vec<&str> = Integrator::ALL.iter().map(|i| i.key()).collect();
        format!("unknown integrator `{name}` (known: {})", known.join(", "))
    })
}

impl IntegrationArgs {
    /// The integrator and RK4's sub-steps; `--substeps` without `--integrator rk4` is an error.
    pub fn choice(&self) -> Result<(Integrator, usize)> {
        match (self.integrator, self.substeps) {
            (Integrator::Exact, Some(_)) => {
                bail!("--substeps applies to --integrator rk4 only (the exact integrator takes one step per sample)")
            }
            (integrator, substeps) => Ok((integrator, substeps.map_or(DEFAULT_SUBSTEPS, usize::from))),
        }
    }
}

fn sources(args: &JudgeArgs) -> Result<(ControllerSource, ControllerSource)> {
    if let Some(name) = &args.builtin {
        let known: Vec<&str> = Builtin::ALL.iter().map(|b| b.name()).collect();
        let builtin = Builtin::parse(name)
            .with_context(|| format!("unknown built-in controller `{name}` (known: {})", known.join(", ")))?;
        return Ok((ControllerSource::Builtin(builtin), ControllerSource::Builtin(builtin)));
    }
    match (&args.entry, &args.r1, &args.r2) {
        (Some(e), None, None) => Ok((ControllerSource::module_file(e), ControllerSource::module_file(e))),
        (None, Some(a), Some(b)) => Ok((ControllerSource::module_file(a), ControllerSource::module_file(b))),
        _ => bail!("name what to judge: ENTRY.wasm (or a controller's JSON), --r1 A.wasm --r2 B.wasm, or --builtin pid"),
    }
}

pub fn run(args: JudgeArgs) -> Result<i32> {
    let (r1_source, r2_source) = sources(&args)?;
    let trace_csv = args.trace_csv.iter().map(|arg| TraceCsv::parse(arg)).collect::<Result<Vec<_>>>()?;
    let engine = WasmEngine::new().context("starting the WebAssembly engine")?;
    let read = ReadEntry::read(&r1_source, &r2_source, engine.limits().max_module_bytes)?;
    let mut retried = Vec::new();
    let compiled = read.compile_noting_retries(&engine, &mut retried);
    for retry in &retried {
        eprintln!("armbench: {} {retry}", armbench::batch::RETRY_MARK);
    }
    let loaded = compiled?;
    // A run the entry does not have is an error before judging, not after.
    let planned = Judge::planned_runs(read.same_controller());
    let trace_runs = trace_csv.iter().map(|t| t.pick(&planned).map(|run| (t, run))).collect::<Result<Vec<_>>>()?;

    let (integrator, substeps) = args.integration.choice()?;
    let options = JudgeOptions {
        noise: !args.no_noise,
        integrator,
        substeps,
        keep_traces: args.traces.is_some() || !trace_csv.is_empty(),
        noise_seed: args.seed,
        audit: args.integrity.audit(),
        seeds: args.integrity.seeds(),
        margins: !args.fast,
        fingerprint: !args.fast,
    };
    let scenario = args.integrity.scenario()?.unwrap_or_else(|| Scenario::standard(args.seed));
    let judge = Judge::on(options, scenario);
    // The example PID judged alike, for the differences the report and the document show.
    let is_example = [&r1_source, &r2_source].iter().all(|s| matches!(s, ControllerSource::Builtin(Builtin::Pid)));
    let (evaluation, example) = if args.fast {
        (judge.evaluate(loaded.entry()), None)
    } else {
        let (evaluation, example) = judge.evaluate_with_example(loaded.entry(), is_example);
        (evaluation, Some(example))
    };
    if let Some(host) = loaded.host_failure() {
        // Not the module's fault: no verdict, no document (exit code 6 with the reason).
        return Err(host.into());
    }

    let (r1_doc, r2_doc) = read.docs();
    let entry_doc = EntryDoc::judged(r1_doc, r2_doc, read.same_controller());
    let description = entry_doc.name.clone();
    let doc = ResultDoc::new(entry_doc, &evaluation);
    let doc = match &example {
        Some(example) => doc.versus(&evaluation, example),
        None => doc,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&doc).context("encoding the result")?);
    } else {
        print!("{}", report::render(&description, &evaluation, ReportOptions { per_model: args.per_model, example: example.as_ref() }));
    }
    if let Some(path) = &args.traces {
        let written = serde_json::to_string(&TracesDoc::new(&evaluation, doc.inputs()))
            .map_err(anyhow::Error::from)
            .and_then(|text| std::fs::write(path, text).map_err(anyhow::Error::from));
        if let Err(source) = written {
            return Err(OutputNotWritten { what: format!("the traces to {}", path.display()), source }.into());
        }
    }
    for (csv, planned) in trace_runs {
        let run = evaluation.runs.iter().find(|r| r.model == planned.model && r.roles == planned.roles);
        let trace = run.and_then(|r| r.trace.as_ref()).expect("every planned run is judged and kept its trace");
        let rows = full_trace::rows(trace, &planned.model.parameters(), judge.noise_rad(), &judge.scenario().schedule);
        if let Err(source) = write_trace_csv(&csv.path, &rows) {
            let what = format!("the trace of run {} to {}", planned.model.key(), csv.path.display());
            return Err(OutputNotWritten { what, source: source.into() }.into());
        }
    }
    Ok(exit_code::of_verdict(evaluation.verdict))
}
