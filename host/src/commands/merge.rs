//! `armbench merge OUT_0 … OUT_{N-1} --out OUT [--entries ENTRIES] [--shard-key FILE]`.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use armbench::batch::{MergeOptions, ShardKey, run_merge};
use armbench::exit_code;

#[derive(Args)]
pub struct MergeArgs {
    /// The N shard folders of one batch (`armbench batch ENTRIES --out DIR --shard K/N`), in
    /// any order.
    #[arg(required = true, value_name = "SHARD_DIR")]
    shard_dirs: Vec<PathBuf>,
    /// Where the merged results, traces and leaderboard.json go (created if missing).
    #[arg(long, value_name = "OUT_DIR")]
    out: PathBuf,
    /// The entries folder the shards judged: listed and read again, and the merge refused if an
    /// entry was added, removed or changed since the shards read it.
    #[arg(long, value_name = "ENTRIES_DIR")]
    entries: Option<PathBuf>,
    /// Check every shard.json's signature with the key in FILE (the shards' --shard-key).
    #[arg(long, value_name = "FILE")]
    shard_key: Option<PathBuf>,
    /// Leave duplicates out of the ranking, as `armbench batch --drop-duplicates` (give the
    /// merge what the one-machine batch would get: its leaderboard is then byte for byte that
    /// batch's).
    #[arg(long)]
    drop_duplicates: bool,
}

pub fn run(args: MergeArgs) -> Result<i32> {
    let options = MergeOptions {
        entries_dir: args.entries,
        shard_key: args.shard_key.as_deref().map(ShardKey::from_file).transpose()?,
        drop_duplicates: args.drop_duplicates,
        ..MergeOptions::new(args.shard_dirs, args.out)
    };
    let summary = run_merge(&options, &|p| eprintln!("{p}"))?;
    println!("{summary}");
    Ok(exit_code::VALID)
}
