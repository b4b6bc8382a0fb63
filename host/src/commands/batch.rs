//! `armbench batch ENTRIES_DIR --out OUT_DIR`.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use armbench::batch::{BatchOptions, ConsoleProgress, Shard, ShardKey, run_batch};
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
    /// Judge only shard K of N (K from 0 to N-1): the entries whose id's SHA-256, its first 8
    /// bytes as a number, is K modulo N. Writes OUT_DIR/shard.json instead of the leaderboard;
    /// `armbench merge` joins the N shard folders. Run again to resume a killed shard.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Sign OUT_DIR/shard.json with the key in FILE (HMAC-SHA256; at least 16 random bytes,
    /// e.g. `openssl rand -hex 32`): `armbench merge --shard-key FILE` then refuses a shard
    /// folder altered by anyone without the key.
    #[arg(long, value_name = "FILE", requires = "shard")]
    shard_key: Option<PathBuf>,
    /// Leave duplicates out of the ranking: entries whose R1 and R2 are byte for byte those of
    /// an entry submitted earlier (`submitted_at`, then id). Without it they rank, marked as
    /// duplicates, after their original when tied with it. A shard ignores it: give it to
    /// `armbench merge`.
    #[arg(long)]
    drop_duplicates: bool,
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
        shard: args.shard,
        shard_key: args.shard_key.as_deref().map(ShardKey::from_file).transpose()?,
        drop_duplicates: args.drop_duplicates,
        ..BatchOptions::new(args.entries_dir, args.out)
    };
    let interactive = std::io::stderr().is_terminal();
    if let Some(shard) = options.shard {
        // The first line of a scheduler's log: which shard, of what, to where.
        eprintln!(
            "armbench batch: shard {shard} of {} into {}",
            options.entries_dir.display(),
            options.out_dir.display()
        );
    }
    let console = ConsoleProgress::new(interactive);
    let summary = run_batch(&options, &|p| console.report(p));
    console.finish();
    let summary = summary?;
    println!("{summary}");
    Ok(exit_code::of_batch(&summary))
}
