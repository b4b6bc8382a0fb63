//! `armbench-leaderboard OUT_DIR`: renders the static leaderboard site of a batch.

use std::path::PathBuf;
use std::process::ExitCode;

use armbench_results::sanitise;
use clap::Parser;

/// The longest error line, in characters: the command line's own bound.
const MAX_ERROR_LINE_CHARS: usize = 4 * sanitise::MAX_REASON_CHARS;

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
            // One escaped line of bounded length, whatever the messages in the chain quote (a
            // document's field can be anything its writer put there).
            let message = sanitise::one_line(&format!("{e:#}"), MAX_ERROR_LINE_CHARS);
            eprintln!("armbench-leaderboard: error: {message}");
            ExitCode::from(2)
        }
    }
}
