//! `armbench reveal OUT_DIR --secret-file SECRET --entries ENTRIES_DIR`: the secret batch's
//! traces and full site, once the organisers have published the secret (docs/organisers.md).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use armbench::batch::{RevealError, RevealOptions, run_reveal};
use armbench::exit_code;

#[derive(Args)]
pub struct RevealArgs {
    /// The secret batch's output folder (`armbench batch ENTRIES --out OUT_DIR --secret-file …`).
    out_dir: PathBuf,
    /// The published secret (the file the batch was given; one trailing newline is not part of it).
    #[arg(long, value_name = "FILE")]
    secret_file: PathBuf,
    /// The entries folder the batch judged: every entry is judged again from it, and refused if
    /// its manifest or modules are not the ones its result records.
    #[arg(long, value_name = "ENTRIES_DIR")]
    entries: PathBuf,
    /// Do not build the site (OUT_DIR/site/); `armbench-leaderboard OUT_DIR` builds it later.
    #[arg(long)]
    no_site: bool,
}

pub fn run(args: RevealArgs) -> Result<i32> {
    // A secret that cannot be read or is refused by the secret's rule is a refusal too: nothing
    // is written.
    let secret = super::judge::read_secret_file(&args.secret_file)
        .map_err(|e| RevealError::Refused(armbench::error_line::error_line(&e)))?;
    let options = RevealOptions {
        out_dir: args.out_dir.clone(),
        entries_dir: args.entries,
        secret,
        secret_file: args.secret_file,
    };
    let summary = run_reveal(&options, &|line| eprintln!("{line}"))?;
    println!("{summary}");
    if !args.no_site {
        let site = armbench_leaderboard::render_site(&args.out_dir).map_err(|source| exit_code::OutputNotWritten {
            what: format!("the site (the traces and reveal.json were; run `armbench-leaderboard {}`)", args.out_dir.display()),
            source,
        })?;
        println!(
            "wrote {} with {} entry pages and {} zoom pages; open {}",
            site.site_dir.display(),
            site.entry_pages.len(),
            site.zoom_pages.len(),
            site.index_url()
        );
    }
    Ok(exit_code::VALID)
}
