//! The zoomable view of an entry's nominal run (R1 on M_nom): `entries/zoom/<id>.html` (a
//! folder of its own: `<id>-zoom.html` beside the entry pages could be another entry's page),
//! linked from the entry page's M_nom plots.
//!
//! The page carries its data and its script: the run's tool position and torque envelopes
//! (min and max per bucket, from the traces document) as a JSON data block, which is parsed,
//! never executed, and the drawing script ([`ZOOM_JS`]) inline, allowed by its hash as the
//! index's sort is. So the page works opened from disk (Chromium blocks `fetch` of `file://`),
//! its Content-Security-Policy allows that one script and nothing else (no `'self'`, which on
//! `file://` would admit any local file as a script), and the entry page stays as light as it
//! was. The script redraws both signals for the visible time range: at coarse zoom each pixel
//! column is the min–max of the buckets in it, zoomed in each bucket is a step of its own.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use armbench_core::evaluation::ControllerRole;
use armbench_core::model::ModelId;
use armbench_results::RunTraceDoc;
use serde_json::{Value, json};

use crate::html::{esc, head};
use crate::load::LoadedEntry;
use crate::pages::top_bar;
use crate::plot::PALETTE;

/// The view's script, inline on every zoom page and allowed by its hash.
pub const ZOOM_JS: &str = include_str!("zoom.js");

/// The zoom pages' folder inside `entries/`.
pub const ZOOM_DIR: &str = "zoom";

/// Creates `entries/zoom` and returns it.
pub fn create_dir(entries_dir: &Path) -> Result<PathBuf> {
    let dir = entries_dir.join(ZOOM_DIR);
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    Ok(dir)
}

/// Removes every file of the zoom folder but `keep`: pages of entries that left or lost their
/// traces, and whatever a killed build left there. The folder is the site's own.
pub fn remove_others(dir: &Path, keep: &[PathBuf]) -> Result<()> {
    let listing =
        std::fs::read_dir(dir).with_context(|| format!("{}: cannot list", dir.display()))?;
    for item in listing.flatten() {
        let path = item.path();
        if item.file_type().is_ok_and(|t| t.is_file()) && !keep.contains(&path) {
            std::fs::remove_file(&path)
                .with_context(|| format!("{}: cannot remove", path.display()))?;
        }
    }
    Ok(())
}

/// The run the view shows: R1 on M_nom, when its trace was kept.
fn nominal_run(e: &LoadedEntry) -> Option<&RunTraceDoc> {
    e.traces.as_ref()?.doc.runs.iter().find(|r| {
        r.model.0 == ModelId::Nominal
            && r.controller.includes(ControllerRole::R1)
            && !r.tool_position_mm_min.is_empty()
    })
}

/// Whether the entry has a zoom page (then [`page`] is `Some`).
pub fn has_page(e: &LoadedEntry) -> bool {
    nominal_run(e).is_some()
}

/// The entry page's link to the zoom page, or nothing when there is none.
pub fn entry_link(e: &LoadedEntry) -> String {
    if !has_page(e) {
        return String::new();
    }
    format!(
        "<p class=\"zoom-link\"><a href=\"{}\">Zoom into the M<sub>nom</sub> run of R1 →</a> \
         <span class=\"muted\">(tool position and torque over any time range)</span></p>",
        esc(&format!("{ZOOM_DIR}/{}.html", e.row.id))
    )
}

/// The data block: the envelopes, their time grid and the scoring windows.
fn data(e: &LoadedEntry, run: &RunTraceDoc, bucket_s: f64) -> String {
    let buckets = run.tool_position_mm_min.len().max(run.motor_torque_nm_min.len());
    // The run's length: the benchmark's 55 s, or longer on a revealed secret scenario (then
    // the windows are where its pauses moved them, and the pauses are marked).
    let timeline = &e.traces.as_ref().expect("a traced run").timeline;
    let standard = e.result.scenario.kind == "standard";
    let t_end_s = timeline.t_end_s.max((buckets.saturating_sub(1)) as f64 * bucket_s);
    let windows: Vec<Value> = if standard || !timeline.is_standard() {
        timeline.windows.iter().map(|(c, a, b)| json!([c.key(), a, b])).collect()
    } else {
        Vec::new()
    };
    let unscored = if standard || !timeline.is_standard() {
        json!([timeline.gap.0, timeline.gap.1])
    } else {
        Value::Null
    };
    let pauses: Vec<Value> = timeline.pauses.iter().map(|(a, b)| json!([a, b])).collect();
    let signal = |key: &str,
                  title: &str,
                  label: &str,
                  unit: &str,
                  min: &[Option<f64>],
                  max: &[Option<f64>]| {
        json!({ "key": key, "title": title, "label": label, "unit": unit, "min": min, "max": max })
    };
    let doc = json!({
        "bucket_s": bucket_s,
        "t_end_s": t_end_s,
        "windows": windows,
        "unscored": unscored,
        "color": PALETTE[0],
        "run": format!("M_nom ({})", run.controller.key()),
        "signals": [
            signal("z", "Tool position z", "tool position z (mm)", "mm", &run.tool_position_mm_min, &run.tool_position_mm_max),
            signal("u", "Motor torque u", "motor torque u (Nm)", "Nm", &run.motor_torque_nm_min, &run.motor_torque_nm_max),
        ],
    });
    let mut doc = doc;
    if !pauses.is_empty() {
        doc["pauses"] = Value::Array(pauses);
    }
    // Inside a script element only `<` can end it (`</script>`, `<!--`); JSON may write it as
    // an escape in strings, and there is none outside them.
    doc.to_string().replace('<', "\\u003c")
}

/// The zoom page of an entry, when it has a traced nominal run.
pub fn page(e: &LoadedEntry, judge_version: &str, script_hash: &str) -> Option<String> {
    let run = nominal_run(e)?;
    let traces = e.traces.as_ref()?;
    let r = &e.result;
    let mut s = head(
        &format!("{} — M_nom zoomed — armbench", r.entry.name),
        "../../style.css",
        Some(script_hash),
    );
    s.push_str("<body class=\"zoom\">\n");
    s.push_str(&top_bar("../../index.html", "zoom"));
    let _ = writeln!(
        s,
        "<main class=\"wrap\">\n<p class=\"back\"><a href=\"../{}.html\">← {}</a> · \
         <a href=\"../../index.html\">Leaderboard</a></p>",
        esc(&e.row.id),
        esc(&r.entry.name)
    );
    let _ = writeln!(s, "<h1>{}: M<sub>nom</sub> zoomed</h1>", esc(&r.entry.name));
    let _ = writeln!(
        s,
        "<p class=\"lede\">The run of {} on M<sub>nom</sub>: its tool position and motor torque, \
         each band the signal's minimum to maximum in every {:.0} ms (so peaks and noise are \
         kept). Drag across a plot to zoom into that time range; the wheel zooms about the \
         pointer; the buttons and the arrow keys zoom and pan, and the window buttons go to a \
         scoring window. Every sample (the measurement y, the torque u, z, the disturbances w \
         and v, the gear deflection) as CSV: <code>armbench judge ENTRY --trace-csv \
         nom=nom.csv</code>.</p>",
        esc(run.controller.key()),
        traces.doc.bucket_s * 1e3
    );
    s.push_str(
        "<div class=\"zoom-controls\" id=\"zoom-controls\">\
         <button type=\"button\" data-zoom=\"in\" title=\"zoom in (+)\">+</button>\
         <button type=\"button\" data-zoom=\"out\" title=\"zoom out (−)\">−</button>\
         <button type=\"button\" data-pan=\"-1\" title=\"earlier (←)\">◀</button>\
         <button type=\"button\" data-pan=\"1\" title=\"later (→)\">▶</button>\
         <button type=\"button\" data-zoom=\"all\" title=\"the whole run (0)\">all</button>\
         <span class=\"zoom-windows\" id=\"zoom-windows\"></span>\
         <output id=\"zoom-range\">This view needs JavaScript.</output></div>\n",
    );
    for (key, title) in [("z", "Tool position z"), ("u", "Motor torque u")] {
        let _ = writeln!(
            s,
            "<figure class=\"plot-box zoom-box\"><svg class=\"plot zoom-plot\" id=\"zoom-{key}\" \
             data-signal=\"{key}\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 960 260\" \
             role=\"img\" aria-label=\"{title}, M_nom\" tabindex=\"0\"></svg></figure>"
        );
    }
    s.push_str("<p class=\"note\" id=\"zoom-readout\"></p>\n");
    let _ = writeln!(
        s,
        "<script type=\"application/json\" id=\"zoom-data\">{}</script>",
        data(e, run, traces.doc.bucket_s)
    );
    let _ = write!(
        s,
        "</main>\n<footer class=\"wrap\">Judged by armbench {} (this site: {}). Data: <a \
         href=\"../../{}/{}\">traces</a>.</footer>\n<script>{ZOOM_JS}</script>\n</body>\n</html>\n",
        esc(&r.judge_version),
        esc(judge_version),
        crate::DATA_DIR,
        esc(e.row.traces_file.as_deref().unwrap_or_default())
    );
    Some(s)
}
