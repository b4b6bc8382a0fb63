//! The zoomable nominal run: `entries/zoom/<id>.html` for every entry with traces, linked from
//! its entry page; its data is the traces document's R1 run on M_nom; it escapes what the
//! entry provides, links only to files that exist, runs only its own script (by hash), and
//! works in headless Chromium (drawn, zoomed, panned, without a console message).

use crate::common;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use armbench_leaderboard::{SiteSummary, file_url, render_site};
use common::{QUOTED_TEAM, TempBatch, XSS_NAME, XSS_TEAM, read};
use serde_json::Value;
use sha2::{Digest, Sha256};

/// The entries of the shared fixture that kept traces (all but the one never judged).
const TRACED: [&str; 5] = [
    "example-pid",
    "tuned-pid",
    "noisy-pid",
    "diverged",
    "failing-pid",
];

fn zoom_page(summary: &SiteSummary, id: &str) -> PathBuf {
    summary.site_dir.join(format!("entries/zoom/{id}.html"))
}

/// The text between `open` and the next `close` after it.
fn between<'a>(text: &'a str, open: &str, close: &str) -> &'a str {
    let start = text.find(open).unwrap_or_else(|| panic!("no {open:?}")) + open.len();
    &text[start..start + text[start..].find(close).expect("closed")]
}

fn data_of(page: &str) -> Value {
    let json = between(
        page,
        "<script type=\"application/json\" id=\"zoom-data\">",
        "</script>",
    );
    assert!(!json.contains('<'), "no markup in the data block");
    serde_json::from_str(json).expect("the data block is JSON")
}

fn numbers(v: &Value) -> Vec<Option<f64>> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(Value::as_f64)
        .collect()
}

/// Standard base64 of the SHA-256 of `text`: a CSP hash source.
fn csp_hash(text: &str) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(Sha256::digest(text.as_bytes()))
}

#[test]
fn every_traced_entry_has_a_zoom_page_with_its_nominal_run_of_r1() {
    let batch = TempBatch::new("zoom-data");
    let summary = render_site(&batch.dir).expect("the site renders");
    let mut expected: Vec<PathBuf> = TRACED.iter().map(|id| zoom_page(&summary, id)).collect();
    let mut written = summary.zoom_pages.clone();
    expected.sort();
    written.sort();
    assert_eq!(written, expected);
    for id in TRACED {
        let page = read(&zoom_page(&summary, id));
        let entry = read(&summary.site_dir.join(format!("entries/{id}.html")));
        // Linked once, from the M_nom plots.
        assert_eq!(
            entry
                .matches(&format!("<a href=\"zoom/{id}.html\">"))
                .count(),
            1,
            "{id}"
        );
        let link_at = entry.find("class=\"zoom-link\"").unwrap();
        assert!(link_at > entry.find("<h3>M<sub>nom</sub></h3>").unwrap());
        assert!(link_at < entry.find("data-plot=\"nom-z\"").unwrap());

        let traces: Value = serde_json::from_str(&read(&batch.path(&format!("traces/{id}.json"))))
            .expect("traces JSON");
        let run = traces["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["model"] == "nom" && r["controller"] != "R2")
            .expect("R1's nominal run");
        let data = data_of(&page);
        assert_eq!(data["bucket_s"], traces["bucket_s"], "{id}");
        assert_eq!(data["t_end_s"].as_f64(), Some(55.0), "{id}");
        let signals = data["signals"].as_array().unwrap();
        let keys: Vec<&str> = signals.iter().map(|s| s["key"].as_str().unwrap()).collect();
        assert_eq!(keys, ["z", "u"]);
        for (signal, field) in [
            (&signals[0], "tool_position_mm"),
            (&signals[1], "motor_torque_nm"),
        ] {
            for (end, suffix) in [("min", "_min"), ("max", "_max")] {
                assert_eq!(
                    numbers(&signal[end]),
                    numbers(&run[format!("{field}{suffix}")]),
                    "{id}: {field}{suffix}"
                );
            }
        }
        // The eight scoring windows of the standard scenario, in order.
        let windows = data["windows"].as_array().unwrap();
        assert_eq!(windows.len(), 8);
        assert_eq!(windows[0], serde_json::json!(["e1", 0.0, 5.0]));
        assert_eq!(windows[7][0], "e8");
    }
    // A completed run has a bucket per 50 ms, the sample at 55 s in a bucket of its own; the
    // runaway relay's runs end early, so its envelope is shorter than the run.
    let buckets = |id: &str| {
        data_of(&read(&zoom_page(&summary, id)))["signals"][0]["min"]
            .as_array()
            .unwrap()
            .len()
    };
    assert_eq!(buckets("example-pid"), 1101);
    assert!(buckets("diverged") < 1101);
    // The pair's view is R1's run, not R2's (which differs).
    let traces: Value = serde_json::from_str(&read(&batch.path("traces/tuned-pid.json"))).unwrap();
    let r2 = traces["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["model"] == "nom" && r["controller"] == "R2")
        .unwrap();
    let data = data_of(&read(&zoom_page(&summary, "tuned-pid")));
    assert_ne!(
        numbers(&data["signals"][0]["max"]),
        numbers(&r2["tool_position_mm_max"])
    );
    assert!(read(&zoom_page(&summary, "tuned-pid")).contains("The run of R1 on M<sub>nom</sub>"));
    // The entry that was never judged has neither a page nor a link.
    assert!(!zoom_page(&summary, "hostile").exists());
    assert!(!read(&summary.site_dir.join("entries/hostile.html")).contains("zoom"));
    drop(batch);
}

#[test]
fn zoom_pages_escape_the_entry_link_offline_and_run_only_their_own_script() {
    let batch = TempBatch::new("zoom-escape");
    // The example PID's result under hostile names.
    let result_path = batch.path("results/example-pid.json");
    let mut result: Value = serde_json::from_str(&read(&result_path)).unwrap();
    result["entry"]["name"] = XSS_NAME.into();
    result["entry"]["team"] = XSS_TEAM.into();
    result["judge_version"] = QUOTED_TEAM.into();
    std::fs::write(&result_path, result.to_string()).unwrap();
    let summary = render_site(&batch.dir).expect("the site renders");
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;")
    };
    for page_path in &summary.zoom_pages {
        let page = read(page_path);
        let at = page_path.display();
        for raw in [XSS_NAME, XSS_TEAM, "<ctl>", "<b>evil</b>"] {
            assert!(!page.contains(raw), "{at}: unescaped {raw}");
        }
        // One data block (parsed, never run) and one inline script, allowed by its hash alone.
        assert_eq!(page.matches("<script").count(), 2, "{at}");
        assert!(!page.contains(" src=\""), "{at}");
        let script = between(&page, "<script>", "</script>");
        let csp = between(&page, "Content-Security-Policy\" content=\"", "\"");
        assert!(csp.starts_with("default-src 'none';"), "{at}: {csp}");
        // The script's hash and nothing else: no `'self'`, no `'unsafe-inline'`.
        let script_src = csp
            .split(';')
            .map(str::trim)
            .find(|d| d.starts_with("script-src"))
            .expect("a script-src");
        assert_eq!(
            script_src,
            format!("script-src 'sha256-{}'", csp_hash(script)),
            "{at}"
        );
        assert!(!script.contains("innerHTML") && !script.contains("eval("));
        // Every relative link resolves, the style sheet included.
        let dir = page_path.parent().unwrap();
        let mut targets = 0;
        for part in page.split("href=\"").skip(1) {
            let target = &part[..part.find('"').unwrap()];
            assert!(!target.starts_with("http"), "{at}: {target}");
            assert!(
                dir.join(target).is_file(),
                "{at}: {target} does not resolve"
            );
            targets += 1;
        }
        assert!(
            targets >= 4,
            "{at}: style sheet, entry, leaderboard, traces"
        );
    }
    let example = read(&zoom_page(&summary, "example-pid"));
    assert!(example.contains(&format!(
        "<h1>{}: M<sub>nom</sub> zoomed</h1>",
        esc(XSS_NAME)
    )));
    assert!(example.contains(&format!(
        "<title>{} — M_nom zoomed — armbench</title>",
        esc(XSS_NAME)
    )));
    assert!(example.contains(&esc(QUOTED_TEAM)));
    drop(batch);
}

#[test]
fn rerendering_removes_zoom_pages_of_entries_that_left_or_lost_their_traces() {
    let batch = TempBatch::new("zoom-rerender");
    let summary = render_site(&batch.dir).unwrap();
    let stale = summary.site_dir.join("entries/zoom/gone.html");
    std::fs::write(&stale, "old").unwrap();
    let lb_path = batch.path("leaderboard.json");
    let mut lb: armbench_results::LeaderboardDoc = serde_json::from_str(&read(&lb_path)).unwrap();
    lb.entries
        .iter_mut()
        .find(|r| r.id == "noisy-pid")
        .unwrap()
        .traces_file = None;
    std::fs::write(&lb_path, serde_json::to_string(&lb).unwrap()).unwrap();
    let summary = render_site(&batch.dir).unwrap();
    assert!(!stale.exists());
    assert!(!zoom_page(&summary, "noisy-pid").exists());
    assert_eq!(summary.zoom_pages.len(), TRACED.len() - 1);
    let entry = read(&summary.site_dir.join("entries/noisy-pid.html"));
    assert!(!entry.contains("zoom/noisy-pid.html"));
    // The entry pages are untouched by the zoom folder's cleaning.
    assert_eq!(summary.entry_pages.len(), 6);
    assert!(summary.entry_pages.iter().all(|p| p.is_file()));
    drop(batch);
}

// ---- in a browser ----

const CHROMIUM: &str = "/usr/bin/chromium";
const TIMEOUT: Duration = Duration::from_secs(60);

/// The browser, or `None` to skip (with a note on stderr), as the site's browser test decides:
/// `ARMBENCH_SKIP_BROWSER=1` skips; a missing Chromium fails with `CI` or
/// `ARMBENCH_REQUIRE_BROWSER` set, and is skipped otherwise.
fn chromium() -> Option<PathBuf> {
    let note = |why: &str| {
        let _ = writeln!(
            std::io::stderr(),
            "note: skipped the zoom page's browser test: {why}"
        );
    };
    if std::env::var_os("ARMBENCH_SKIP_BROWSER").is_some_and(|v| v == "1") {
        note("ARMBENCH_SKIP_BROWSER=1");
        return None;
    }
    let browser = match std::env::var_os("ARMBENCH_CHROMIUM") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => PathBuf::from(CHROMIUM),
    };
    if browser.is_file() {
        return Some(browser);
    }
    let required = ["CI", "ARMBENCH_REQUIRE_BROWSER"].into_iter().any(|var| {
        std::env::var_os(var).is_some_and(|v| !v.is_empty() && v != "0" && v != "false")
    });
    assert!(!required, "Chromium not found at {}", browser.display());
    note(&format!("Chromium not found at {}", browser.display()));
    None
}

/// The DOM headless Chromium has after loading `url`, and what the page logged.
fn dump_dom(
    browser: &Path,
    work: &Path,
    name: &str,
    url: &str,
    extra: &[&str],
) -> (String, Vec<String>) {
    use std::os::unix::process::CommandExt as _;
    let profile = work.join(format!("profile-{name}"));
    std::fs::create_dir_all(&profile).unwrap();
    let (out, err) = (
        work.join(format!("{name}.out")),
        work.join(format!("{name}.err")),
    );
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1360,900",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .process_group(0)
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", browser.display()));
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > TIMEOUT {
            // End the group the launcher started, only ours.
            let _ = Command::new("kill")
                .args(["-KILL", "--", &format!("-{}", child.id())])
                .status();
            let _ = child.wait();
            panic!("chromium ({name}) did not finish within {TIMEOUT:?} on {url}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let (dom, log) = (read(&out), read(&err));
    assert!(
        status.success(),
        "chromium ({name}) failed with {status}:\n{log}"
    );
    assert!(
        dom.trim_end().ends_with("</html>"),
        "{name}: no DOM dumped:\n{log}"
    );
    let console = log
        .lines()
        .filter(|l| l.contains(":CONSOLE") || l.contains("Uncaught"))
        .map(String::from)
        .collect();
    (dom, console)
}

/// The opening tag of the element with this id.
fn tag<'a>(dom: &'a str, id: &str) -> &'a str {
    let at = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no #{id}"));
    let start = dom[..at].rfind('<').unwrap();
    &dom[start..at + dom[at..].find('>').unwrap()]
}

/// Loads the zoom page in a frame and works its controls, reporting the view after each step.
const CHECK_PAGE: &str = r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>zoom check</title></head><body>
<iframe id="zoom" src="site/entries/zoom/example-pid.html" width="1360" height="900"></iframe>
<pre id="result">pending</pre>
<script>
window.addEventListener('load', function () {
  var out = {};
  try {
    var frame = document.getElementById('zoom');
    var doc = frame.contentDocument, win = frame.contentWindow;
    var svg = doc.getElementById('zoom-z');
    var view = function () {
      return [Number(svg.getAttribute('data-t0')), Number(svg.getAttribute('data-t1')),
              Number(svg.getAttribute('data-segments'))];
    };
    var click = function (selector) { doc.querySelector(selector).click(); return view(); };
    out.initial = view();
    out.band = svg.querySelector('g.band path').getBBox().width;
    out.zoomed_in = click('button[data-zoom="in"]');
    out.panned = click('button[data-pan="1"]');
    out.all = click('button[data-zoom="all"]');
    out.window_e2 = click('button[data-window="e2"]');
    out.torque_follows = Number(doc.getElementById('zoom-u').getAttribute('data-t0'));
    // A drag across the middle fifth of the plot area.
    var box = svg.getBoundingClientRect(), scale = box.width / 960;
    var at = function (vx) { return box.left + vx * scale; };
    var mouse = function (target, type, vx) {
      target.dispatchEvent(new win.MouseEvent(type, { bubbles: true, clientX: at(vx), clientY: box.top + 100 * scale, button: 0 }));
    };
    click('button[data-zoom="all"]');
    mouse(svg, 'mousedown', 62 + 884 * 0.4);
    mouse(svg, 'mousemove', 62 + 884 * 0.6);
    mouse(win, 'mouseup', 62 + 884 * 0.6);
    out.dragged = view();
    svg.dispatchEvent(new win.WheelEvent('wheel', { bubbles: true, cancelable: true, deltaY: -100, clientX: at(62 + 442), clientY: box.top + 100 * scale }));
    out.wheeled = view();
    svg.dispatchEvent(new win.KeyboardEvent('keydown', { bubbles: true, key: 'Home' }));
    out.home = view();
    out.readout = doc.getElementById('zoom-readout').textContent;
    out.range = doc.getElementById('zoom-range').textContent;
  } catch (e) {
    out.error = String(e);
  }
  document.getElementById('result').textContent = JSON.stringify(out);
});
</script>
</body></html>
"#;

#[test]
fn the_zoom_page_draws_zooms_and_pans_in_headless_chromium() {
    let Some(browser) = chromium() else {
        return;
    };
    let batch = TempBatch::new("zoom-browser");
    let summary = render_site(&batch.dir).expect("the site renders");
    let work = batch.path("chromium");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(batch.path("check.html"), CHECK_PAGE).unwrap();
    let page = zoom_page(&summary, "example-pid");
    let (plain, window, check) = std::thread::scope(|s| {
        let (browser, work) = (&browser, &work);
        let plain_url = file_url(&page);
        let window_url = format!("{}#t=5-6", file_url(&page));
        let check_url = file_url(&batch.path("check.html"));
        let plain = s.spawn(move || dump_dom(browser, work, "plain", &plain_url, &[]));
        let window = s.spawn(move || dump_dom(browser, work, "window", &window_url, &[]));
        let check = s.spawn(move || {
            dump_dom(
                browser,
                work,
                "check",
                &check_url,
                &["--allow-file-access-from-files"],
            )
        });
        (
            plain.join().unwrap(),
            window.join().unwrap(),
            check.join().unwrap(),
        )
    });
    for (name, (_, console)) in [("plain", &plain), ("window", &window), ("check", &check)] {
        assert!(
            console.is_empty(),
            "{name}: console messages:\n{}",
            console.join("\n")
        );
    }
    // Drawn on load: both signals over the whole run, a band and axes each.
    let dom = &plain.0;
    for id in ["zoom-z", "zoom-u"] {
        let svg = tag(dom, id);
        assert!(
            svg.contains("data-t0=\"0\"") && svg.contains("data-t1=\"55\""),
            "{svg}"
        );
        let segments: usize = common::attr(svg, "data-segments").unwrap().parse().unwrap();
        assert!(segments > 500, "{svg}");
    }
    assert_eq!(dom.matches("<g class=\"band\">").count(), 2);
    assert!(dom.contains(">time t (s)</text>") && dom.contains(">tool position z (mm)</text>"));
    assert_eq!(dom.matches("data-window=\"e").count(), 8);
    // Opened at a range given in the address: every bucket a step of its own.
    let svg = tag(&window.0, "zoom-z");
    assert!(
        svg.contains("data-t0=\"5\"") && svg.contains("data-t1=\"6\""),
        "{svg}"
    );
    assert_eq!(common::attr(svg, "data-segments"), Some("20"));

    let dom = &check.0;
    let json = between(dom, "<pre id=\"result\">", "</pre>").replace("&quot;", "\"");
    let out: Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"));
    assert!(out.get("error").is_none(), "check page: {out}");
    let view = |key: &str| -> (f64, f64) {
        let v = out[key]
            .as_array()
            .unwrap_or_else(|| panic!("{key}: {out}"));
        (v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
    };
    assert_eq!(view("initial"), (0.0, 55.0));
    assert!(out["band"].as_f64().unwrap() > 850.0, "{out}");
    assert_eq!(view("zoomed_in"), (13.75, 41.25));
    assert_eq!(view("panned"), (20.625, 48.125));
    assert_eq!(view("all"), (0.0, 55.0));
    assert_eq!(view("window_e2"), (5.0, 10.5));
    assert_eq!(
        out["torque_follows"].as_f64(),
        Some(5.0),
        "both plots show one range"
    );
    let (a, b) = view("dragged");
    assert!((a - 22.0).abs() < 0.1 && (b - 33.0).abs() < 0.1, "{out}");
    let (c, d) = view("wheeled");
    assert!(
        c > a && d < b && ((c + d) / 2.0 - 27.5).abs() < 0.1,
        "{out}"
    );
    assert_eq!(view("home"), (0.0, 55.0));
    assert!(
        out["range"].as_str().unwrap().starts_with("0.00–55.00 s"),
        "{out}"
    );
    drop(batch);
}
