//! The leaderboard web site: a static, offline site rendered from a batch's output folder.
//!
//! ```text
//! OUT/leaderboard.json          LeaderboardDoc
//! OUT/results/<id>.json         ResultDoc of each entry
//! OUT/traces/<id>.json          TracesDoc of each entry (optional)
//! OUT/site/index.html           written: the ranking (the scenario, audit flags, noise spreads
//!                               and ties between neighbours) and "About judging": the rule on
//!                               knowledge of the noise and disturbances and how it is enforced
//! OUT/site/plant.html           written: the plant's amplitude spectra (Figs. 4–6 of the paper)
//! OUT/site/entries/<id>.html    written: one page per entry: why it does not rank (first),
//!                               criteria, the cost breakdown against the example PID, its
//!                               integrity (scenario, audit, noise spread, ties), plots, the
//!                               controllers' Bode and Nyquist plots and loop margins
//! OUT/site/entries/zoom/<id>.html  written: the entry's nominal run (R1 on M_nom), zoomable
//! OUT/site/style.css            written
//! OUT/site/data/results/<id>.json, OUT/site/data/traces/<id>.json
//!                               copied: the documents the entry pages link to, so that the
//!                               site folder alone can be published and its links work
//! ```
//!
//! The pages are plain HTML with inline SVG plots drawn here; they load nothing from the
//! network (a Content-Security-Policy forbids it) and the only scripts are the ranking's column
//! sort and the zoom pages' view, each inline and allowed by its hash. The site judges nothing:
//! every figure is the documents' (the comparison with the organisers' example PID is each
//! result's `versus_example_pid`), and the curves are sampled by the core
//! (`armbench_core::frequency_response`). Entries are untrusted: every string from the
//! documents is escaped, and only `http(s)` source links are linked.
//!
//! `armbench batch` writes such a folder; here one is made by hand from a single evaluation:
//!
//! ```
//! use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
//! use armbench_results::{EntryDoc, LeaderboardDoc, ModuleDoc, ResultDoc, TracesDoc};
//!
//! let out = std::env::temp_dir().join(format!("armbench-site-doc-{}", std::process::id()));
//! std::fs::create_dir_all(out.join("results"))?;
//! std::fs::create_dir_all(out.join("traces"))?;
//!
//! let judge = Judge::new(JudgeOptions { keep_traces: true, ..Default::default() });
//! let evaluation = judge.evaluate(Entry::single(&armbench_sdk::ExamplePid::new));
//! let module = ModuleDoc { source: "builtin:pid".into(), sha256: None };
//! let entry = EntryDoc {
//!     name: "Example PID".into(), team: None, source_url: None,
//!     r1: module.clone(), r2: module, same_controller: true, manifest_sha256: None, submitted_at: None,
//! };
//! let result = ResultDoc::new(entry, &evaluation);
//! // The traces record what their result was judged from.
//! let traces = TracesDoc::new(&evaluation, result.inputs());
//! std::fs::write(out.join("results/pid.json"), serde_json::to_string(&result)?)?;
//! std::fs::write(out.join("traces/pid.json"), serde_json::to_string(&traces)?)?;
//! let board = LeaderboardDoc::rank(&[("pid".into(), result, true)]);
//! std::fs::write(out.join("leaderboard.json"), serde_json::to_string(&board)?)?;
//!
//! let site = armbench_leaderboard::render_site(&out)?;
//! assert_eq!(site.ranked, 1);
//! assert!(site.index.ends_with("site/index.html"));
//! # std::fs::remove_dir_all(&out)?;
//! # Ok::<(), anyhow::Error>(())
//! ```

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

mod analysis_plots;
mod copies;
mod csp_hash;
mod explain;
mod freq_plot;
mod html;
mod integrity;
mod load;
mod lookalike;
mod pages;
mod plot;
mod reference;
mod zoom;

pub use load::LEADERBOARD_FILE;

/// The site's folder inside the batch folder.
pub const SITE_DIR: &str = "site";

/// The folder inside the site that holds copies of the documents its pages link to (by the
/// leaderboard's relative paths: `data/results/<id>.json`, `data/traces/<id>.json`).
pub const DATA_DIR: &str = "data";

/// The style sheet shared by every page.
pub const STYLE_CSS: &str = include_str!("style.css");

/// What [`render_site`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SiteSummary {
    /// `OUT/site`, absolute.
    pub site_dir: PathBuf,
    /// `OUT/site/index.html`.
    pub index: PathBuf,
    /// `OUT/site/plant.html`: the plant's amplitude spectra, shared by every entry page.
    pub plant_page: PathBuf,
    /// `OUT/site/entries/<id>.html`, in the leaderboard's order.
    pub entry_pages: Vec<PathBuf>,
    /// `OUT/site/entries/zoom/<id>.html`: the zoomable nominal run of each entry with traces.
    pub zoom_pages: Vec<PathBuf>,
    /// Entries with a rank.
    pub ranked: usize,
    /// Entries that missed a requirement, were disqualified or were not judged.
    pub not_ranked: usize,
}

impl SiteSummary {
    /// `file://…/site/index.html`, percent-encoded, to open in a browser.
    pub fn index_url(&self) -> String {
        file_url(&self.index)
    }
}

/// A `file://` URL for an absolute path.
pub fn file_url(path: &Path) -> String {
    let mut url = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            url.push(b as char);
        } else {
            url.push_str(&format!("%{b:02X}"));
        }
    }
    url
}

/// Prefix of the temporary files [`write`] renames into place (the batch's own prefix); a
/// killed build's leftovers are removed by the next.
const TEMP_PREFIX: &str = ".armbench-tmp-";

/// Writes a page atomically: to a temporary file in the same folder, flushed to disk, then
/// renamed over `path` and the folder flushed, so that a reader (a web server, the next build
/// after a kill) sees the old page or the new one, never part of one. (The batch's
/// `write_atomic` does the same with the same crate; the site does not depend on the batch.)
fn write(path: &Path, contents: &str) -> Result<()> {
    write_atomic(path, contents.as_bytes())
        .with_context(|| format!("{}: cannot write", path.display()))
}

fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX);
    // The permissions of an ordinary write (0o666 less the umask), so that a web server running
    // as another user can serve the page (tempfile's default is owner-only).
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    // A temporary file that is not persisted is removed when dropped, on every error path.
    let mut tmp = builder.tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    sync_dir(dir)
}

#[cfg(unix)]
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::File::open(dir)?.sync_all()
}

#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> std::io::Result<()> {
    Ok(()) // folders cannot be opened for syncing there; the rename is still atomic
}

/// Removes the temporary files a killed build left in `dir`.
fn remove_stale_temps(dir: &Path) -> Result<()> {
    let listing =
        std::fs::read_dir(dir).with_context(|| format!("{}: cannot list", dir.display()))?;
    for item in listing.flatten() {
        if item
            .file_name()
            .as_encoded_bytes()
            .starts_with(TEMP_PREFIX.as_bytes())
        {
            let path = item.path();
            std::fs::remove_file(&path)
                .with_context(|| format!("{}: cannot remove", path.display()))?;
        }
    }
    Ok(())
}

/// Copies each entry's result and traces into `site/data/` under the leaderboard's relative
/// paths (which [`load::load_batch`] checked stay inside the batch folder), and removes copies
/// of entries no longer there: the pages link to these, never outside the site.
fn copy_data(out_dir: &Path, site: &Path, all: &[&load::LoadedEntry]) -> Result<()> {
    let data = site.join(DATA_DIR);
    let mut kept = std::collections::HashSet::new();
    for e in all {
        for rel in std::iter::once(&e.row.result_file).chain(e.row.traces_file.as_ref()) {
            let (from, to) = (out_dir.join(rel), data.join(rel));
            let folder = to.parent().unwrap_or(&data);
            std::fs::create_dir_all(folder)
                .with_context(|| format!("{}: cannot create", folder.display()))?;
            let bytes =
                std::fs::read(&from).with_context(|| format!("{}: cannot read", from.display()))?;
            write_atomic(&to, &bytes).with_context(|| format!("{}: cannot write", to.display()))?;
            kept.insert(to);
        }
    }
    for folder in ["results", "traces"].map(|f| data.join(f)) {
        if !folder.is_dir() {
            continue;
        }
        remove_stale_temps(&folder)?;
        let listing = std::fs::read_dir(&folder)
            .with_context(|| format!("{}: cannot list", folder.display()))?;
        for item in listing.flatten() {
            let path = item.path();
            if path.extension().is_some_and(|x| x == "json") && !kept.contains(&path) {
                std::fs::remove_file(&path)
                    .with_context(|| format!("{}: cannot remove", path.display()))?;
            }
        }
    }
    Ok(())
}

/// Reads `out_dir/leaderboard.json` and the result and traces files it names, and writes the
/// site to `out_dir/site`. Entry pages of entries no longer in the leaderboard are removed.
pub fn render_site(out_dir: &Path) -> Result<SiteSummary> {
    let batch = load::load_batch(out_dir)?;
    let site = out_dir.join(SITE_DIR);
    let entries_dir = site.join("entries");
    std::fs::create_dir_all(&entries_dir)
        .with_context(|| format!("{}: cannot create", entries_dir.display()))?;
    let site = site
        .canonicalize()
        .with_context(|| format!("{}: cannot resolve", site.display()))?;
    let entries_dir = site.join("entries");
    remove_stale_temps(&site)?;
    remove_stale_temps(&entries_dir)?;

    write(&site.join("style.css"), STYLE_CSS)?;
    let all: Vec<&load::LoadedEntry> = batch.entries.iter().collect();
    let judge_version = &batch.leaderboard.judge_version;
    let index = site.join("index.html");
    write(
        &index,
        &pages::index_page(
            &all,
            &batch.leaderboard,
            batch.revealed.as_deref(),
            &csp_hash::csp_sha256(pages::SORT_JS),
        ),
    )?;

    // The plant's spectra depend on the plant only: computed and written once per site.
    let plant_page = site.join(analysis_plots::PLANT_PAGE);
    write(
        &plant_page,
        &pages::plant_page(&analysis_plots::plant_figures(), judge_version),
    )?;

    let ranked = all.iter().filter(|e| e.row.rank.is_some()).count();
    let mut entry_pages = Vec::with_capacity(all.len());
    let zoom_dir = zoom::create_dir(&entries_dir)?;
    let (mut zoom_pages, zoom_hash) = (Vec::new(), csp_hash::csp_sha256(zoom::ZOOM_JS));
    for e in &all {
        let path = entries_dir.join(format!("{}.html", e.row.id));
        let comparison = reference::Comparison::of(&e.result);
        let neighbours = integrity::Neighbours::of(e, &all);
        write(
            &path,
            &pages::entry_page(e, ranked, judge_version, comparison, &neighbours),
        )?;
        entry_pages.push(path);
        if let Some(page) = zoom::page(e, judge_version, &zoom_hash) {
            let path = zoom_dir.join(format!("{}.html", e.row.id));
            write(&path, &page)?;
            zoom_pages.push(path);
        }
    }
    // Remove pages of entries that left the leaderboard.
    let listing = std::fs::read_dir(&entries_dir)
        .with_context(|| format!("{}: cannot list", entries_dir.display()))?;
    for item in listing.flatten() {
        let path = item.path();
        if path.extension().is_some_and(|x| x == "html") && !entry_pages.contains(&path) {
            std::fs::remove_file(&path)
                .with_context(|| format!("{}: cannot remove", path.display()))?;
        }
    }
    zoom::remove_others(&zoom_dir, &zoom_pages)?;
    copy_data(out_dir, &site, &all)?;
    Ok(SiteSummary {
        site_dir: site,
        index,
        plant_page,
        entry_pages,
        zoom_pages,
        ranked,
        not_ranked: all.len() - ranked,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A page is replaced, not rewritten in place: a reader holding the old file (a web server
    /// sending it) never sees a mix, and nothing is left beside it.
    #[cfg(unix)]
    #[test]
    fn pages_are_written_to_a_temporary_file_and_renamed_over_the_old_one() {
        use std::os::unix::fs::MetadataExt;
        let dir = std::env::temp_dir().join(format!("armbench-site-write-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let page = dir.join("index.html");
        write(&page, "old").unwrap();
        // What a reader opened before the new page is written.
        let reader = std::fs::File::open(&page).unwrap();
        let old_inode = std::fs::metadata(&page).unwrap().ino();
        // A killed build's leftover, removed when the next build starts.
        std::fs::write(
            dir.join(format!("{TEMP_PREFIX}1-0-index.html")),
            "half a pa",
        )
        .unwrap();
        remove_stale_temps(&dir).unwrap();
        let new = "new ".repeat(10_000);
        write(&page, &new).unwrap();
        assert_eq!(std::fs::read_to_string(&page).unwrap(), new);
        assert_ne!(
            std::fs::metadata(&page).unwrap().ino(),
            old_inode,
            "renamed into place"
        );
        let mut old = String::new();
        std::io::Read::read_to_string(&mut &reader, &mut old).unwrap();
        assert_eq!(old, "old", "the open page was not overwritten in place");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|i| i.unwrap().file_name())
            .collect();
        assert_eq!(names, ["index.html"], "no temporary file left");
        let ordinary = dir.join("ordinary");
        std::fs::write(&ordinary, "x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().mode() & 0o777;
        assert_eq!(
            mode(&page),
            mode(&ordinary),
            "the permissions of an ordinary write"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn file_urls_are_percent_encoded() {
        assert_eq!(
            file_url(Path::new("/tmp/a b/#x.html")),
            "file:///tmp/a%20b/%23x.html"
        );
    }
}
