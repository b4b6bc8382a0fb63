//! `armbench batch ENTRIES_DIR --out OUT_DIR`.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use armbench::batch::{BatchOptions, ConsoleProgress, run_batch};
use armbench::exit_code;

#[derive(Args)]
pub struct BatchArgs {
    /// A folder of entry folders, each with entry.json and its modules.
    entries_dir: PathBuf,
    /// Where results, traces and the leaderboard go (created if missing).
    #[arg(long, value_name = "OUT_DIR")]
    out: PathBuf,
    /// Switch the measurement noise off (the deterministic figures of SPEC §8).
    #[arg(long)]
    no_noise: bool,
    /// Judge every entry on another realisation of the measurement noise (the benchmark's is
    /// 2004); every entry gets the same one.
    #[arg(long, value_name = "N", default_value_t = armbench::noise::BENCHMARK_SEED, conflicts_with = "no_noise")]
    seed: u64,
    /// Do not write traces/<id>.json (the web page's plots).
    #[arg(long)]
    no_traces: bool,
    #[command(flatten)]
    integration: super::judge::IntegrationArgs,
    #[command(flatten)]
    integrity: super::judge::IntegrityArgs,
    /// Entries judged at once (default: one per CPU thread).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    jobs: Option<u16>,
}

pub fn run(args: BatchArgs) -> Result<i32> {
    let (integrator, substeps) = args.integration.choice()?;
    let options = BatchOptions {
        noise: !args.no_noise,
        integrator,
        substeps,
        keep_traces: !args.no_traces,
        noise_seed: args.seed,
        secret: args.integrity.scenario()?,
        audit: args.integrity.audit(),
        seeds: args.integrity.seeds(),
        jobs: args.jobs.map(usize::from),
        ..BatchOptions::new(args.entries_dir, args.out)
    };
    let console = ConsoleProgress::new(std::io::stderr().is_terminal());
    let summary = run_batch(&options, &|p| console.report(p));
    console.finish();
    println!("{}", summary?);
    Ok(exit_code::VALID)
}
