//! The rendered site in a real browser: headless Chromium loads the pages from disk, and the
//! test checks that they log nothing to the console (no script error, no blocked request, no
//! CSP violation), that the ranking is sorted by K_total in the DOM after the page's script
//! ran, that the column sort works, that the style sheet applies, and that an entry page lays
//! out its plots. It also takes two screenshots to look at.
//!
//! Needs /usr/bin/chromium (`scripts/install-chromium.sh`; `ARMBENCH_CHROMIUM` names another
//! binary). Without it the test is skipped with a note on stderr, so `cargo test --workspace`
//! passes on a developer's machine, unless it is required: `CI` or `ARMBENCH_REQUIRE_BROWSER`
//! set (scripts/test.sh sets the latter), and then it fails. `ARMBENCH_SKIP_BROWSER=1` skips
//! it in any case.

use crate::common;

use std::fs::File;
use std::io::Write as _;
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use armbench_leaderboard::{file_url, render_site};
use common::{TempBatch, attr, documents, read, rows_in};

const CHROMIUM: &str = "/usr/bin/chromium";
const TIMEOUT: Duration = Duration::from_secs(60);

/// The browser binary: `ARMBENCH_CHROMIUM` when set, else [`CHROMIUM`].
fn chromium_path() -> PathBuf {
    match std::env::var_os("ARMBENCH_CHROMIUM") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => PathBuf::from(CHROMIUM),
    }
}

struct Run {
    stdout: String,
    stderr: String,
}

impl Run {
    /// What the pages said on the console: every message is a failure, since the site's
    /// pages log nothing when all is well.
    fn console(&self) -> Vec<&str> {
        self.stderr
            .lines()
            .filter(|l| l.contains(":CONSOLE") || l.contains("Uncaught"))
            .collect()
    }
}

/// Runs headless Chromium on `url` with a fresh profile, killed (with its process group)
/// after [`TIMEOUT`].
fn chromium(work: &Path, name: &str, extra: &[String], url: &str) -> Run {
    let profile = work.join(format!("profile-{name}"));
    std::fs::create_dir_all(&profile).unwrap();
    let (out_path, err_path) = (
        work.join(format!("{name}.out")),
        work.join(format!("{name}.err")),
    );
    let browser = chromium_path();
    let mut child = Command::new(&browser)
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
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(File::create(&out_path).unwrap())
        .stderr(File::create(&err_path).unwrap())
        .process_group(0)
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", browser.display()));
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > TIMEOUT {
            // The launcher is a shell script: end the whole group it started, only ours.
            let _ = Command::new("kill")
                .args(["-KILL", "--", &format!("-{}", child.id())])
                .status();
            let _ = child.wait();
            panic!("chromium ({name}) did not finish within {TIMEOUT:?} on {url}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let run = Run {
        stdout: read(&out_path),
        stderr: read(&err_path),
    };
    assert!(
        status.success(),
        "chromium ({name}) failed with {status} on {url}:\n{}",
        run.stderr
    );
    run
}

fn dump_dom(work: &Path, name: &str, url: &str, extra: &[&str]) -> Run {
    let mut args: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    args.push("--dump-dom".into());
    let run = chromium(work, name, &args, url);
    assert!(
        run.stdout.trim_end().ends_with("</html>"),
        "{name}: no DOM dumped:\n{}",
        run.stderr
    );
    assert!(
        run.console().is_empty(),
        "{name}: console messages:\n{}",
        run.console().join("\n")
    );
    run
}

fn screenshot(work: &Path, name: &str, url: &str, size: &str, png: &Path) {
    let args = vec![
        format!("--screenshot={}", png.display()),
        format!("--window-size={size}"),
        "--hide-scrollbars".into(),
    ];
    let run = chromium(work, name, &args, url);
    assert!(
        run.console().is_empty(),
        "{name}: console messages:\n{}",
        run.console().join("\n")
    );
    let bytes = std::fs::read(png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000,
        "{}",
        png.display()
    );
}

/// A test-only page that loads the index and an entry page in frames and reports, as JSON in
/// its own DOM, what their scripts and styles did (needs --allow-file-access-from-files).
const CHECK_PAGE: &str = r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>site check</title></head><body>
<iframe id="index" src="site/index.html" width="1360" height="900"></iframe>
<iframe id="entry" src="site/entries/tuned-pid.html" width="1360" height="900"></iframe>
<iframe id="plant" src="site/plant.html" width="1360" height="900"></iframe>
<pre id="result">pending</pre>
<script>
window.addEventListener('load', function () {
  var out = {};
  try {
    var doc = document.getElementById('index').contentDocument;
    var map = function (list, f) { return Array.prototype.map.call(list, f); };
    var ids = function () {
      return map(doc.querySelectorAll('#ranking tbody.rows tr'), function (r) { return r.getAttribute('data-id'); });
    };
    var head = function (text) {
      return Array.prototype.filter.call(doc.querySelectorAll('#ranking thead th'), function (h) {
        return h.textContent.trim().indexOf(text) === 0;
      })[0];
    };
    out.initial = ids();
    out.k_total = map(doc.querySelectorAll('#ranking tbody.ranked tr'), function (r) {
      return parseFloat(r.getAttribute('data-k-total'));
    });
    head('K1').click();
    out.k1_ascending = ids();
    head('K1').click();
    out.k1_descending = ids();
    head('#').click();
    out.by_rank = ids();
    out.border_collapse = doc.defaultView.getComputedStyle(doc.getElementById('ranking')).borderCollapse;
    var entry = document.getElementById('entry').contentDocument;
    out.plots = map(entry.querySelectorAll('svg.plot'), function (svg) {
      var band = svg.querySelector('g.band path').getBBox();
      return { key: svg.getAttribute('data-plot'), width: svg.getBoundingClientRect().width,
               band_width: band.width, band_height: band.height };
    });
    var fplots = function (d) {
      return map(d.querySelectorAll('svg.fplot'), function (svg) {
        var curve = svg.querySelector('g.curve path').getBBox();
        return { key: svg.getAttribute('data-plot'), width: svg.getBoundingClientRect().width,
                 curve_width: curve.width, curve_height: curve.height };
      });
    };
    out.fplots = fplots(entry);
    out.spectra = fplots(document.getElementById('plant').contentDocument);
  } catch (e) {
    out.error = String(e);
  }
  document.getElementById('result').textContent = JSON.stringify(out);
});
</script>
</body></html>
"#;

/// Whether to run the test: false when it is skipped (after a note written straight to stderr,
/// past the test harness's capture, so that the skip shows), a failure when Chromium is
/// missing but required.
fn skip_or_require_chromium() -> bool {
    if std::env::var_os("ARMBENCH_SKIP_BROWSER").is_some_and(|v| v == "1") {
        let _ = writeln!(
            std::io::stderr(),
            "note: ARMBENCH_SKIP_BROWSER=1: skipped the browser test of the leaderboard site"
        );
        return false;
    }
    let browser = chromium_path();
    if browser.is_file() {
        return true;
    }
    let missing = format!(
        "Chromium not found at {}: run scripts/install-chromium.sh",
        browser.display()
    );
    let required = ["CI", "ARMBENCH_REQUIRE_BROWSER"]
        .into_iter()
        .filter(|var| {
            std::env::var_os(var).is_some_and(|v| !v.is_empty() && v != "0" && v != "false")
        })
        .collect::<Vec<_>>();
    assert!(
        required.is_empty(),
        "{missing} (required: {} set)",
        required.join(" and ")
    );
    let _ = writeln!(
        std::io::stderr(),
        "note: skipped the browser test of the leaderboard site: {missing} \
         (set CI or ARMBENCH_REQUIRE_BROWSER to make this a failure)"
    );
    false
}

#[test]
fn site_works_in_headless_chromium() {
    if !skip_or_require_chromium() {
        return;
    }
    let started = Instant::now();
    let batch = TempBatch::new("browser");
    let summary = render_site(&batch.dir).expect("the site renders");
    let work = batch.path("chromium");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(batch.path("check.html"), CHECK_PAGE).unwrap();
    let shots = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("leaderboard-screenshots");
    std::fs::create_dir_all(&shots).unwrap();

    let index_url = summary.index_url();
    let entry_url = file_url(&summary.site_dir.join("entries/tuned-pid.html"));
    let plant_url = file_url(&summary.plant_page);
    let check_url = file_url(&batch.path("check.html"));
    let (index, entry, check) = std::thread::scope(|s| {
        let work = &work;
        // The plant page: no console message either (its DOM is checked by the check page).
        s.spawn(|| dump_dom(work, "plant", &plant_url, &[]));
        let index = s.spawn(|| dump_dom(work, "index", &index_url, &[]));
        let entry = s.spawn(|| dump_dom(work, "entry", &entry_url, &[]));
        let check = s.spawn(|| {
            dump_dom(
                work,
                "check",
                &check_url,
                &["--allow-file-access-from-files"],
            )
        });
        s.spawn(|| {
            screenshot(
                work,
                "shot-index",
                &index_url,
                "1360,900",
                &shots.join("index.png"),
            )
        });
        s.spawn(|| {
            screenshot(
                work,
                "shot-entry",
                &entry_url,
                "1360,2600",
                &shots.join("entry.png"),
            )
        });
        (
            index.join().unwrap(),
            entry.join().unwrap(),
            check.join().unwrap(),
        )
    });

    // The index, as the browser has it after its script ran: sorted by K_total, ranked first.
    let lb = &documents().ranked;
    let ranked = rows_in(&index.stdout, "ranked");
    let unranked = rows_in(&index.stdout, "unranked");
    let k: Vec<f64> = ranked
        .iter()
        .map(|r| attr(r, "data-k-total").unwrap().parse().unwrap())
        .collect();
    assert_eq!(k.len(), 2);
    assert!(
        k.windows(2).all(|w| w[0] <= w[1]),
        "ranked rows not sorted by K_total: {k:?}"
    );
    let ids: Vec<&str> = ranked
        .iter()
        .chain(&unranked)
        .map(|r| attr(r, "data-id").unwrap())
        .collect();
    let expected: Vec<&str> = lb.entries.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids, expected);
    // The inline script ran (the CSP hash matched): it made the headings focusable.
    assert!(
        index.stdout.contains("tabindex=\"0\""),
        "the sort script did not run"
    );
    // The hostile name is text in the DOM, not an element.
    assert!(
        index
            .stdout
            .contains("&lt;script&gt;alert(1)&lt;/script&gt;")
    );
    assert_eq!(index.stdout.matches("<script").count(), 1);

    // The entry page: all its plots in the DOM.
    for key in common::PLOT_KEYS {
        assert!(
            entry
                .stdout
                .contains(&format!("<svg class=\"plot\" data-plot=\"{key}\"")),
            "{key}"
        );
    }

    // What the check page measured.
    let dom = &check.stdout;
    let json = &dom[dom.find("<pre id=\"result\">").expect("a result") + 17..];
    let json = &json[..json.find("</pre>").unwrap()];
    let json = json
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    let out: serde_json::Value =
        serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"));
    assert!(out.get("error").is_none(), "check page: {}", out["error"]);
    let list = |key: &str| -> Vec<String> {
        out[key]
            .as_array()
            .unwrap_or_else(|| panic!("{key}: {out}"))
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(list("initial"), expected);
    // K1 ascending within each section (ranked, then unranked with no K1 last), then descending.
    let k1_of = |id: &str| lb.entries.iter().find(|r| r.id == id).unwrap().k1;
    let sorted = |desc: bool| -> Vec<String> {
        let mut ranked: Vec<&str> = lb
            .entries
            .iter()
            .filter(|r| r.rank.is_some())
            .map(|r| r.id.as_str())
            .collect();
        let mut rest: Vec<&str> = lb
            .entries
            .iter()
            .filter(|r| r.rank.is_none())
            .map(|r| r.id.as_str())
            .collect();
        for part in [&mut ranked, &mut rest] {
            part.sort_by(|a, b| match (k1_of(a), k1_of(b)) {
                (Some(x), Some(y)) => {
                    if desc {
                        y.total_cmp(&x)
                    } else {
                        x.total_cmp(&y)
                    }
                }
                (x, y) => y.is_some().cmp(&x.is_some()),
            });
        }
        ranked.into_iter().chain(rest).map(String::from).collect()
    };
    assert_eq!(list("k1_ascending"), sorted(false));
    assert_eq!(list("k1_descending"), sorted(true));
    assert_eq!(list("by_rank"), expected);
    assert_eq!(
        out["border_collapse"], "collapse",
        "the style sheet did not apply"
    );
    let plots = out["plots"].as_array().unwrap();
    assert_eq!(plots.len(), 8, "{out}");
    for p in plots {
        assert!(p["width"].as_f64().unwrap() > 300.0, "{p}");
        // A band spans the run: nearly the plot area's 588 units.
        assert!(p["band_width"].as_f64().unwrap() > 550.0, "{p}");
        assert!(p["band_height"].as_f64().unwrap() > 10.0, "{p}");
    }
    // The frequency plots: the pair's two Bode and two Nyquist plots, the plant's three spectra.
    let fplots = out["fplots"].as_array().unwrap();
    let keys: Vec<&str> = fplots.iter().map(|p| p["key"].as_str().unwrap()).collect();
    assert_eq!(keys, ["bode-r1", "nyquist-r1", "bode-r2", "nyquist-r2"], "{out}");
    let spectra = out["spectra"].as_array().unwrap();
    assert_eq!(spectra.len(), 3, "{out}");
    for p in fplots.iter().chain(spectra) {
        assert!(p["width"].as_f64().unwrap() > 300.0, "{p}");
        assert!(p["curve_width"].as_f64().unwrap() > 100.0, "{p}");
        assert!(p["curve_height"].as_f64().unwrap() > 10.0, "{p}");
    }
    eprintln!(
        "browser test: {:.1} s; screenshots: {} and {}",
        started.elapsed().as_secs_f64(),
        shots.join("index.png").display(),
        shots.join("entry.png").display()
    );
    drop(batch);
}

// ---- a ranking to publish: copies, narrow screens, every fault of the issue ----

/// Seeds of the fabricated noise spreads of [`copies_batch`]: a `--seeds 20` batch.
const COPY_SEEDS: usize = 20;

/// `k` on each of the seeds, `k + wobble(i)`, as a result's noise spread.
fn spread(k: f64, wobble: impl Fn(usize) -> f64) -> armbench_results::NoiseSpreadDoc {
    let per_seed: Vec<f64> = (0..COPY_SEEDS).map(|i| k + wobble(i)).collect();
    let n = per_seed.len() as f64;
    let mean = per_seed.iter().sum::<f64>() / n;
    let std = (per_seed.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let (min, max) = per_seed
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let s = armbench_results::SpreadDoc {
        n: per_seed.len(),
        mean,
        std,
        min,
        max,
        interval: [mean - 2.1 * std, mean + 2.1 * std],
    };
    armbench_results::NoiseSpreadDoc {
        seeds: (1..=COPY_SEEDS as u64).collect(),
        k_total: Some(s),
        k_nom: None,
        k1: None,
        k2: None,
        k_total_per_seed: per_seed.into_iter().map(Some).collect(),
    }
}

/// The issue's batch: "Original Authors" and "A stolen copy" (id `zz-copy`, the same modules,
/// submitted a day later), a copy with other module bytes but the same runs, another team's
/// PID pair, and an upload that could not be judged; all of a `--seeds 20` batch.
fn copies_batch() -> common::Documents {
    use armbench_results::{ModuleDoc, OptionsDoc, ResultDoc, ScenarioDoc, SubmittedAt};
    let shared = documents();
    let result_of = |id: &str| -> ResultDoc {
        let (_, text, _) = shared.entries.iter().find(|(i, _, _)| i == id).unwrap();
        serde_json::from_str(text).unwrap()
    };
    let traces_of = |id: &str| -> armbench_results::TracesDoc {
        let (_, _, traces) = shared.entries.iter().find(|(i, _, _)| i == id).unwrap();
        serde_json::from_str(traces.as_ref().unwrap()).unwrap()
    };
    let module = |path: &str, digit: &str| ModuleDoc { source: path.into(), sha256: Some(digit.repeat(64)) };
    let at = |t: &str| Some(t.parse::<SubmittedAt>().unwrap());
    let with = |mut r: ResultDoc, name: &str, team: &str, modules: (&str, &str), submitted: &str| {
        r.entry.name = name.into();
        r.entry.team = Some(team.into());
        r.entry.r1 = module("pid.wasm", modules.0);
        r.entry.r2 = module("pid.wasm", modules.1);
        r.entry.submitted_at = at(submitted);
        r.options.seeds = COPY_SEEDS;
        r
    };
    let pid = result_of("example-pid");
    let k = pid.k_total.unwrap();
    let mut original = with(pid.clone(), "Original Authors", "Authors of the Original", ("1", "1"), "2026-03-01T09:00:00Z");
    original.noise_spread = Some(spread(k, |i| (i as f64 * 0.7).sin()));
    let mut copy = original.clone();
    copy.entry.name = "A stolen copy".into();
    copy.entry.team = Some("Copycats".into());
    copy.entry.submitted_at = at("2026-03-02T09:00:00Z");
    let mut renamed = original.clone();
    renamed.entry.name = "Renamed exports".into();
    renamed.entry.team = Some("Copycats Incorporated".into());
    renamed.entry.r1 = module("renamed.wasm", "2");
    renamed.entry.r2 = module("renamed.wasm", "2");
    renamed.entry.submitted_at = at("2026-03-03T09:00:00Z");
    let mut tuned = with(result_of("tuned-pid"), "Tuned pair", "Independent Engineers", ("3", "4"), "2026-02-27T09:00:00Z");
    tuned.noise_spread = Some(spread(tuned.k_total.unwrap(), |i| (i as f64 * 1.3).cos()));
    let mut broken = ResultDoc::not_judged(
        common::entry("Broken upload", Some("Copycats"), None, true),
        OptionsDoc { seeds: COPY_SEEDS, ..OptionsDoc::from(armbench_core::JudgeOptions::default()) },
        ScenarioDoc::standard(),
        "module \"broken.wasm\": not a WebAssembly module".into(),
    );
    broken.entry.r1 = module("broken.wasm", "5");
    broken.entry.r2 = module("broken.wasm", "5");
    let judged = vec![
        ("original".to_string(), original, Some(traces_of("example-pid"))),
        ("zz-copy".to_string(), copy, Some(traces_of("example-pid"))),
        ("renamed".to_string(), renamed, Some(traces_of("example-pid"))),
        ("tuned-pid".to_string(), tuned, Some(traces_of("tuned-pid"))),
        ("broken".to_string(), broken, None),
    ];
    common::Documents::of(&judged)
}

/// Loads the ranking at 1400 and 390 px in frames, sorts the 390 px one by K1, and reports what
/// a reader would see: where K_total is, which words broke across lines, the rank colours.
const COPIES_CHECK_PAGE: &str = r#"<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>ranking check</title></head><body>
<iframe id="wide" src="site/index.html" width="1400" height="900"></iframe>
<iframe id="phone" src="site/index.html" width="390" height="844"></iframe>
<pre id="result">pending</pre>
<script>
window.addEventListener('load', function () {
  var out = {};
  function each(list, f) { Array.prototype.forEach.call(list, f); }
  function look(doc) {
    var view = { width: doc.documentElement.clientWidth, ktotal_right: [], broken_words: [] };
    each(doc.querySelectorAll('#ranking tbody.rows tr'), function (row) {
      view.ktotal_right.push(row.querySelector('td.ktotal').getBoundingClientRect().right);
    });
    each(doc.querySelectorAll('#ranking td.name a, #ranking td.team, #ranking .team-inline, #ranking .badge.copy'), function (el) {
      if (el.getClientRects().length === 0) { return; }
      var walker = doc.createTreeWalker(el, NodeFilter.SHOW_TEXT), node;
      while ((node = walker.nextNode())) {
        var re = /\S+/g, m;
        while ((m = re.exec(node.data))) {
          var range = doc.createRange();
          range.setStart(node, m.index);
          range.setEnd(node, m.index + m[0].length);
          var lines = {};
          each(range.getClientRects(), function (r) { if (r.width > 0) { lines[Math.round(r.top)] = 1; } });
          if (Object.keys(lines).length > 1) { view.broken_words.push(m[0]); }
        }
      }
    });
    return view;
  }
  function gold(doc) {
    var rows = [];
    each(doc.querySelectorAll('#ranking tbody.ranked tr'), function (row) {
      rows.push({ rank: row.getAttribute('data-rank'),
                  color: doc.defaultView.getComputedStyle(row.querySelector('td.rank')).color });
    });
    return rows;
  }
  try {
    var wide = document.getElementById('wide').contentDocument;
    var phone = document.getElementById('phone').contentDocument;
    out.wide = look(wide);
    out.phone = look(phone);
    out.gold_initial = gold(phone);
    var k1 = Array.prototype.filter.call(phone.querySelectorAll('#ranking thead th'), function (h) {
      return h.textContent.trim().indexOf('K1') === 0;
    })[0];
    // Sort by K1 in the direction that takes rank 1 off the top.
    k1.click();
    if (phone.querySelector('#ranking tbody.ranked tr').getAttribute('data-rank') === '1') { k1.click(); }
    out.gold_sorted = gold(phone);
    out.fuel = {};
    each(wide.querySelectorAll('#ranking tbody.rows tr'), function (row) {
      out.fuel[row.getAttribute('data-id')] = Array.prototype.map.call(row.querySelectorAll('td.fuel'), function (c) {
        return c.textContent.trim();
      });
    });
  } catch (e) {
    out.error = String(e);
  }
  document.getElementById('result').textContent = JSON.stringify(out);
});
</script>
</body></html>
"#;

/// Every `href` of a page that is not a link to elsewhere (`http(s):`) or an anchor.
fn local_links(html: &str) -> Vec<String> {
    html.split("href=\"")
        .skip(1)
        .map(|rest| rest[..rest.find('"').unwrap()].to_string())
        .map(|h| h.split('#').next().unwrap().to_string())
        .filter(|h| !h.is_empty() && !h.starts_with("http://") && !h.starts_with("https://"))
        .collect()
}

#[test]
fn a_published_ranking_shows_copies_as_copies_and_reads_right_at_1400_and_390_px() {
    if !skip_or_require_chromium() {
        return;
    }
    let docs = copies_batch();
    let board = &docs.ranked;
    let order: Vec<(&str, Option<usize>)> = board.entries.iter().map(|r| (r.id.as_str(), r.rank)).collect();
    let original_first = order.iter().position(|(id, _)| *id == "original").unwrap();
    assert_eq!(order[original_first + 1].0, "zz-copy", "the copy right after its original: {order:?}");
    let row = |id: &str| board.entries.iter().find(|r| r.id == id).unwrap();
    assert_eq!(row("zz-copy").duplicate_of.as_deref(), Some("original"));
    assert_eq!(row("renamed").identical_results_to.as_deref(), Some("original"));
    assert_eq!(row("renamed").duplicate_of, None);

    let batch = TempBatch::of("copies", &docs);
    let summary = render_site(&batch.dir).expect("the site renders");
    let site = &summary.site_dir;
    let index = read(&summary.index);
    // Copies say what they are, and their order is not called luck.
    assert!(index.contains("≡ duplicate of"), "the duplicate is marked");
    assert!(index.contains("= identical results to"), "the identical result is marked");
    assert_eq!(index.matches("⇅ tied with").count(), 0, "no copy is 'tied'");
    assert_eq!(index.matches("= same results as").count(), 2, "original–copy and copy–renamed");
    let copy_page = read(&site.join("entries/zz-copy.html"));
    assert!(copy_page.contains("id=\"repeats\"") && copy_page.contains("Duplicate of"));
    assert!(!copy_page.contains("could reverse their order"), "no luck between identical modules");
    // A not-judged entry of a --seeds 20 batch says why it has no spread.
    let broken_page = read(&site.join("entries/broken.html"));
    assert!(!broken_page.contains("without <code>--seeds</code>"));
    assert!(broken_page.contains("the entry was not judged (the batch was judged with <code>--seeds 20</code>)"));
    // Every link of every page stays inside the site and leads to a file.
    for page in summary.entry_pages.iter().chain(&summary.zoom_pages).chain([&summary.index]) {
        for href in local_links(&read(page)) {
            let target = page.parent().unwrap().join(&href);
            let target = target.canonicalize().unwrap_or_else(|e| panic!("{}: {href}: {e}", page.display()));
            assert!(target.starts_with(site), "{}: {href} leads outside the site", page.display());
        }
    }

    let work = batch.path("chromium");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(batch.path("check.html"), COPIES_CHECK_PAGE).unwrap();
    let shots = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("leaderboard-screenshots");
    std::fs::create_dir_all(&shots).unwrap();
    let index_url = summary.index_url();
    let copy_url = file_url(&site.join("entries/zz-copy.html"));
    let check_url = file_url(&batch.path("check.html"));
    let check = std::thread::scope(|s| {
        let work = &work;
        for (name, url, size) in [
            ("ranking-1400", &index_url, "1400,900"),
            ("ranking-390", &index_url, "390,844"),
            ("copy-entry-1400", &copy_url, "1400,1400"),
            ("copy-entry-390", &copy_url, "390,1400"),
        ] {
            let png = shots.join(format!("{name}.png"));
            s.spawn(move || screenshot(work, &format!("shot-{name}"), url, size, &png));
        }
        s.spawn(|| dump_dom(work, "copies-check", &check_url, &["--allow-file-access-from-files"]))
            .join()
            .unwrap()
    });
    let dom = &check.stdout;
    let json = &dom[dom.find("<pre id=\"result\">").expect("a result") + 17..];
    let json = json[..json.find("</pre>").unwrap()]
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    let out: serde_json::Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"));
    assert!(out.get("error").is_none(), "check page: {}", out["error"]);
    for view in ["wide", "phone"] {
        let v = &out[view];
        let width = v["width"].as_f64().unwrap();
        let rights: Vec<f64> = v["ktotal_right"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert_eq!(rights.len(), board.entries.len(), "{view}: {v}");
        assert!(rights.iter().all(|&r| r <= width), "{view}: K_total is cut off at {width} px: {rights:?}");
        assert_eq!(v["broken_words"], serde_json::json!([]), "{view}: words broken across lines");
    }
    // Gold is rank 1's, wherever sorting puts it.
    const GOLD: &str = "rgb(162, 116, 0)";
    for key in ["gold_initial", "gold_sorted"] {
        for r in out[key].as_array().unwrap() {
            let gold = r["color"] == GOLD;
            assert_eq!(gold, r["rank"] == "1", "{key}: {r}");
        }
    }
    let sorted_first = &out["gold_sorted"][0];
    assert_ne!(sorted_first["rank"], "1", "sorting by K1 moved rank 1 down: {out}");
    // Fuel: none counted for the upload that was not judged, never "native".
    assert_eq!(out["fuel"]["broken"], serde_json::json!(["—", "—"]), "{out}");
    eprintln!("screenshots: {}", shots.display());
}
