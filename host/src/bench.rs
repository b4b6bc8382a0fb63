//! `armbench bench`: speed figures printed, never asserted (timings belong in benchmarks, not
//! tests). Ratios are taken within one run so that the machine's speed cancels out.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;

use armbench::evaluation::{Entry, Judge, JudgeOptions};
use armbench::sandbox::WasmModule;
use armbench::scenario::SAMPLES;

#[derive(Args)]
pub struct BenchArgs {
    /// The example PID built to WebAssembly, to compare against the native PID.
    #[arg(long, value_name = "FILE")]
    pub wasm: Option<PathBuf>,
    /// Repetitions; the figure printed is the median.
    #[arg(long, default_value_t = 7)]
    pub repeat: usize,
    /// Entries in the batch figure: N copies of the example PID (its WAT, or `--wasm`) judged
    /// as `armbench batch` does (noise, traces kept) into a temporary folder; 0 skips it.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub batch: usize,
}

/// The example PID in WebAssembly text, for the batch figure without a built module.
const PID_WAT: &str = include_str!("../../sample-controllers/pid-wat/pid.wat");

/// Entries judged per second by `armbench::batch` on `n` copies of one module.
fn batch_figure(n: usize, wasm: Option<&PathBuf>) -> Result<()> {
    let (file, bytes) = match wasm {
        Some(path) => {
            ("controller.wasm", std::fs::read(path).with_context(|| format!("reading {}", path.display()))?)
        }
        None => ("controller.wat", PID_WAT.as_bytes().to_vec()),
    };
    let tmp = tempfile::tempdir().context("making a temporary folder")?;
    let entries = tmp.path().join("entries");
    for i in 0..n {
        let dir = entries.join(format!("pid-{i:04}"));
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join(file), &bytes)?;
        let manifest = format!(r#"{{"name": "pid {i}", "team": "bench", "r1": "{file}"}}"#);
        std::fs::write(dir.join(armbench::batch::MANIFEST_FILE), manifest)?;
    }
    let options = armbench::batch::BatchOptions::new(&entries, tmp.path().join("out"));
    let summary = armbench::batch::run_batch(&options, &|_| {})?;
    println!(
        "batch of {n} copies of the example PID ({file}, noise, traces kept, {} lanes): {:.2} entries/s, {:.0} ms per entry (wall / entries)",
        rayon::current_num_threads(),
        summary.entries_per_second(),
        summary.elapsed.as_secs_f64() * 1e3 / n.max(1) as f64
    );
    Ok(())
}

/// The sandbox's own cost: `try_step` on a module whose `step` returns its input, so nearly
/// all the time is the host-to-wasm call, the fuel refill and the bookkeeping.
fn sandbox_overhead_figure() -> Result<()> {
    use armbench::controller::FallibleController;
    let engine = armbench::sandbox::WasmEngine::new().context("starting the WebAssembly engine")?;
    let wat = r#"(module
        (func (export "armbench_abi_version") (result i32) (i32.const 1))
        (func (export "step") (param f64) (result f64) (local.get 0)))"#;
    let module = armbench::sandbox::WasmModule::from_bytes(&engine, wat.as_bytes())
        .map_err(|e| anyhow::anyhow!("the identity module: {e}"))?;
    let mut controller = module.instantiate_controller().map_err(|e| anyhow::anyhow!("{e}"))?;
    let n = 2_000_000;
    let per_step = (0..5)
        .map(|_| {
            let t = Instant::now();
            let mut acc = 0.0;
            for k in 0..n {
                acc += controller.try_step(std::hint::black_box(k as f64)).unwrap_or(0.0);
            }
            std::hint::black_box(acc);
            t.elapsed()
        })
        .min()
        .unwrap_or_default();
    let t = Instant::now();
    let instances = 1000;
    for _ in 0..instances {
        std::hint::black_box(module.instantiate_controller().map_err(|e| anyhow::anyhow!("{e}"))?);
    }
    println!(
        "sandbox: {:.1} ns per step of an identity module (best of 5 x {n}), {:.1} us per fresh instance",
        per_step.as_secs_f64() * 1e9 / n as f64,
        t.elapsed().as_secs_f64() * 1e6 / instances as f64
    );
    Ok(())
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Median wall time of a full evaluation of each entry. The entries take turns, round after
/// round, so a change in the machine's speed during the run (frequency, a neighbour's load)
/// falls on all of them alike and the ratios stay fair.
fn time_evaluations(judge: &Judge, entries: &[Entry<'_>], repeat: usize) -> Vec<Duration> {
    let mut times = vec![Vec::new(); entries.len()];
    for _ in 0..repeat.max(1) {
        for (entry, times) in entries.iter().zip(&mut times) {
            let t = Instant::now();
            let e = judge.evaluate(*entry);
            times.push(t.elapsed());
            std::hint::black_box(e);
        }
    }
    times.into_iter().map(median).collect()
}

/// What WebAssembly may add to a step of the example PID, on one thread, over the same PID
/// run natively: the guard of the sandbox's speed (README, "Speed").
pub const WASM_STEP_GUARD_NS: f64 = 40.0;

pub fn run(args: BenchArgs) -> Result<i32> {
    let t = Instant::now();
    let judge = Judge::new(JudgeOptions::default());
    println!("judge set-up (disturbance table, noise): {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
    let runs = Judge::planned_runs(true).len();
    let samples = (runs * SAMPLES) as f64;
    println!(
        "threads: {}; runs per evaluation (R1 = R2): {runs}; samples per evaluation: {samples}",
        rayon::current_num_threads()
    );

    let native_pid = armbench_sdk::ExamplePid::new;
    let mut entries = vec![Entry::single(&native_pid)];
    let module = match &args.wasm {
        Some(path) => {
            let engine =
                armbench::sandbox::WasmEngine::new().context("starting the WebAssembly engine")?;
            let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
            Some(WasmModule::from_bytes(&engine, &bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?)
        }
        None => None,
    };
    if let Some(module) = &module {
        entries.push(Entry::single(module));
    }
    let times = time_evaluations(&judge, &entries, args.repeat);
    println!(
        "native PID: full evaluation {:.1} ms (median of {}), {:.1} ns per simulated sample (wall / samples)",
        times[0].as_secs_f64() * 1e3,
        args.repeat,
        times[0].as_secs_f64() * 1e9 / samples
    );
    if let (Some(path), Some(wasm)) = (&args.wasm, times.get(1)) {
        println!(
            "wasm PID ({}): full evaluation {:.1} ms, {:.1} ns per simulated sample",
            path.display(),
            wasm.as_secs_f64() * 1e3,
            wasm.as_secs_f64() * 1e9 / samples
        );
        // Per step on one thread: the cost of a call into the module, free of how the runs
        // share the cores (and of how fast the physics is, which a ratio would depend on).
        let one_thread = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .context("making a one-thread pool")?;
        let single = one_thread.install(|| time_evaluations(&judge, &entries, args.repeat.div_ceil(2)));
        let per_sample = |d: Duration| d.as_secs_f64() * 1e9 / samples;
        let added = per_sample(single[1]) - per_sample(single[0]);
        println!(
            "one thread: native {:.1} ns, wasm {:.1} ns per simulated sample; wasm adds {added:.1} ns per step (guard <= {WASM_STEP_GUARD_NS} ns: {})",
            per_sample(single[0]),
            per_sample(single[1]),
            if added <= WASM_STEP_GUARD_NS { "met" } else { "NOT MET" }
        );
    }
    sandbox_overhead_figure()?;
    if args.batch > 0 {
        batch_figure(args.batch, args.wasm.as_ref())?;
    }
    Ok(armbench::exit_code::VALID)
}
