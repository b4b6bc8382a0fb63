//! `armbench-leaderboard OUT_DIR`: renders the static leaderboard site of a batch.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

/// Renders the offline leaderboard site of an armbench batch: reads OUT_DIR/leaderboard.json
/// and the result and traces files it names, writes OUT_DIR/site/.
#[derive(Parser)]
#[command(name = "armbench-leaderboard", version)]
struct Args {
    /// The batch's output folder (holding leaderboard.json, results/ and traces/).
    out_dir: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match armbench_leaderboard::render_site(&args.out_dir) {
        Ok(summary) => {
            println!(
                "wrote {} with {} entry pages ({} ranked, {} not ranked)",
                summary.site_dir.display(),
                summary.entry_pages.len(),
                summary.ranked,
                summary.not_ranked
            );
            println!("open {}", summary.index_url());
            ExitCode::SUCCESS
        }
        Err(e) => {
            // One line, whatever the messages in the chain contain.
            let message = format!("{e:#}").replace(['\n', '\r'], " ");
            eprintln!("armbench-leaderboard: error: {message}");
            ExitCode::from(2)
        }
    }
}
