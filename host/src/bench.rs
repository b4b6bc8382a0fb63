//! `armbench bench`: speed figures printed, never asserted (timings belong in benchmarks, not
//! tests). Ratios are taken within one run so that the machine's speed cancels out.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;

use armbench::evaluation::{Entry, Judge, JudgeOptions};
use armbench::scenario::SAMPLES;

#[derive(Args)]
pub struct BenchArgs {
    /// The example PID built to WebAssembly, to compare against the native PID.
    #[arg(long, value_name = "FILE")]
    pub wasm: Option<PathBuf>,
    /// Repetitions; the figure printed is the median.
    #[arg(long, default_value_t = 7)]
    pub repeat: usize,
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn time_evaluations(judge: &Judge, entry: Entry<'_>, repeat: usize) -> Duration {
    median(
        (0..repeat.max(1))
            .map(|_| {
                let t = Instant::now();
                let e = judge.evaluate(entry);
                let elapsed = t.elapsed();
                std::hint::black_box(e);
                elapsed
            })
            .collect(),
    )
}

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

    let native = time_evaluations(&judge, Entry::single(&armbench_sdk::ExamplePid::new), args.repeat);
    println!(
        "native PID: full evaluation {:.1} ms (median of {}), {:.1} ns per simulated sample (wall / samples)",
        native.as_secs_f64() * 1e3,
        args.repeat,
        native.as_secs_f64() * 1e9 / samples
    );

    if let Some(path) = &args.wasm {
        let engine = armbench::sandbox::WasmEngine::new().context("starting the WebAssembly engine")?;
        let module = armbench::sandbox::WasmModule::from_file(&engine, path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let wasm = time_evaluations(&judge, Entry::single(&module), args.repeat);
        println!(
            "wasm PID ({}): full evaluation {:.1} ms, {:.1} ns per simulated sample",
            path.display(),
            wasm.as_secs_f64() * 1e3,
            wasm.as_secs_f64() * 1e9 / samples
        );
        println!("wasm / native wall-time ratio: {:.3}", wasm.as_secs_f64() / native.as_secs_f64());
    }
    Ok(armbench::exit_code::VALID)
}
