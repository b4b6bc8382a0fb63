//! `armbench merge OUT_0 … OUT_{N-1} --out OUT`.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use armbench::batch::{MergeOptions, run_merge};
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
    /// Leave duplicates out of the ranking, as `armbench batch --drop-duplicates` (give the
    /// merge what the one-machine batch would get: its leaderboard is then byte for byte that
    /// batch's).
    #[arg(long)]
    drop_duplicates: bool,
}

pub fn run(args: MergeArgs) -> Result<i32> {
    let options = MergeOptions {
        shard_dirs: args.shard_dirs,
        out_dir: args.out,
        drop_duplicates: args.drop_duplicates,
    };
    let summary = run_merge(&options, &|p| eprintln!("{p}"))?;
    println!("{summary}");
    Ok(exit_code::VALID)
}
