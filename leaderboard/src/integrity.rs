//! Integrity on the site: the scenario every result was judged on, the audit's flags, the noise
//! spread and the ties it finds between neighbours, and the rule they enforce.
//!
//! The rule is the benchmark's: "No knowledge of deterministic nature about the noise and
//! disturbances can be used in the controller." The judge enforces it with a secret scenario,
//! an audit and a noise spread (`docs/integrity.md`); this module says so on the ranking (the
//! "About judging" section, [`rules_section`]), marks flagged entries and tied neighbours there,
//! and gives each entry page an "Integrity" section with the audit's tests and the spread.
//!
//! A flag is for the organisers to review, never a verdict: the words say so wherever a flag is
//! shown. Every string of the documents (the scenario's kind and commitment, a test's name and
//! detail, an entry id) is escaped, although the judge wrote most of them.

use std::fmt::Write as _;

use armbench_core::audit::{
    AUDIT_SCHEDULES, AUDIT_SEEDS, NOISE_LIMIT_FLOOR, NOISE_LIMIT_SIGMAS, SCHEDULE_LIMIT,
};
use armbench_core::noise::BENCHMARK_SEED;
use armbench_core::scenario::SAMPLE_TIME_S;
use armbench_core::secret::PAUSE_SAMPLES;
use armbench_results::{
    AuditDoc, AuditTestDoc, LeaderboardDoc, LeaderboardRow, NoiseSpreadDoc, ResultDoc, ScenarioDoc,
    SpreadDoc, TieDoc,
};

use armbench_core::evaluation::Verdict;

use crate::html::{data_num, esc, esc_multiline_attr, num};
use crate::load::LoadedEntry;

/// The benchmark's rule, word for word.
pub const RULE: &str = "No knowledge of deterministic nature about the noise and disturbances \
                        can be used in the controller.";

/// The index page's anchor of the "About judging" section.
pub const RULES_ANCHOR: &str = "integrity-rules";

/// Where the rule's enforcement is documented (the site is offline: a path in the repository,
/// not a link, as for the benchmark's definitions).
pub const DOC: &str = "<code>docs/integrity.md</code> in the armbench repository";

/// What a flag means, for tooltips and legends.
pub const FLAG_MEANING: &str = "The audit flagged this entry for the organisers to review: one \
    of its tests for knowledge of the published disturbance schedule or noise failed (the \
    figures are on the entry's page). A flag is not a verdict: it changes neither the rank nor \
    any K; the organisers review the figures and decide.";

/// Decimals of the costs on the site.
const K_DECIMALS: usize = 2;

/// `text` with a leading ASCII minus as a real minus sign.
fn minus(text: String) -> String {
    match text.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => text,
    }
}

/// A cost with the site's decimals and a real minus sign; an em dash when not finite.
fn k(v: f64) -> String {
    minus(num(Some(v), K_DECIMALS))
}

/// A signed difference: `+0.30`, `−0.30`.
fn signed(v: f64) -> String {
    if v.is_finite() && v >= 0.0 {
        format!("+{}", k(v))
    } else {
        k(v)
    }
}

/// A fraction as a percentage with at least two significant digits: `1.00 %`, `0.34 %`,
/// `0.0012 %`, `−0.21 %`.
pub fn percent(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    let p = v * 100.0;
    let a = p.abs();
    let decimals = if a == 0.0 || a >= 1.0 {
        2
    } else {
        ((1.0 - a.log10().floor()) as usize).min(12)
    };
    minus(format!("{p:.decimals$} %"))
}

/// The scenario in words, as HTML: the standard one, or a secret one with its commitment.
pub fn scenario_html(s: &ScenarioDoc) -> String {
    match (s.kind.as_str(), s.commitment_sha256.as_deref()) {
        ("standard", _) => "standard scenario (published schedule and noise)".into(),
        ("secret", Some(c)) => format!(
            "secret scenario, commitment <code class=\"commitment\">{}</code>",
            esc(c)
        ),
        ("secret", None) => "secret scenario (no commitment recorded)".into(),
        (other, _) => format!("scenario <code>{}</code>", esc(other)),
    }
}

/// A spread's tooltip: mean, standard deviation, range and the interval for one more seed.
fn spread_title(s: &SpreadDoc) -> String {
    format!(
        "over {} noise seeds: mean {}, standard deviation {}, min–max {} – {}; 95 % interval for \
         one more seed: {} to {}",
        s.n,
        k(s.mean),
        k(s.std),
        k(s.min),
        k(s.max),
        k(s.interval[0]),
        k(s.interval[1])
    )
}

/// `mean ± std`.
fn mean_std(s: &SpreadDoc) -> String {
    format!("{} ± {}", k(s.mean), k(s.std))
}

// ---- the ranking ----

/// The ranking shows the noise spread's column and lines: the batch has seeds, or a row a
/// spread or a tie.
pub fn board_has_spread(board: &LeaderboardDoc, entries: &[&LoadedEntry]) -> bool {
    board.seeds > 0
        || entries
            .iter()
            .any(|e| e.row.noise_spread.is_some() || e.row.tie_with_next.is_some())
}

/// The ranking's line under its lede: the scenario, the noise spread's seeds and how many
/// entries the audit flagged.
pub fn index_header(board: &LeaderboardDoc, entries: &[&LoadedEntry]) -> String {
    let mut s = format!(
        "<p class=\"scenario\" id=\"scenario\" data-scenario=\"{}\">Judged on the {}",
        esc(&board.scenario.kind),
        scenario_html(&board.scenario)
    );
    if board.seeds > 0 {
        let _ = write!(s, "; noise spread over {} seeds", board.seeds);
    }
    s.push('.');
    let audited = entries
        .iter()
        .filter(|e| e.row.audit_flagged.is_some())
        .count();
    if audited > 0 {
        let flagged = entries.iter().filter(|e| shows_flag(&e.row)).count();
        let _ = write!(
            s,
            " Audited: {audited} entr{}, {flagged} flagged for review.",
            if audited == 1 { "y" } else { "ies" }
        );
    }
    let _ = write!(
        s,
        " <a href=\"#{RULES_ANCHOR}\">How armbench enforces the rule on knowledge of the noise \
         and disturbances</a>.</p>"
    );
    s
}

/// Whether the ranking shows the audit's flag on a row: only a valid entry's. An entry that is
/// not valid is not ranked, and a loop that fails requirements (a limit cycle, a runaway) moves
/// with the audit's pauses for reasons of its own; its page still reports the audit's figures.
pub fn shows_flag(row: &LeaderboardRow) -> bool {
    row.valid && row.audit_flagged == Some(true)
}

/// The flag's badge for an entry's name cell; empty unless the audit flagged a valid entry.
pub fn flag_badge(row: &LeaderboardRow) -> String {
    if !shows_flag(row) {
        return String::new();
    }
    format!(
        " <span class=\"badge flag\" data-audit=\"flagged\" title=\"{}\">⚑ flagged for review</span>",
        esc_multiline_attr(FLAG_MEANING)
    )
}

/// K_total's spread under its value in the ranking; empty without one.
pub fn spread_line(spread: Option<&SpreadDoc>) -> String {
    match spread {
        Some(s) => format!(
            "<br><small class=\"spread\" data-mean=\"{}\" data-std=\"{}\" title=\"{}\">{}</small>",
            data_num(Some(s.mean)),
            data_num(Some(s.std)),
            esc_multiline_attr(&format!("K_total {}", spread_title(s))),
            esc(&mean_std(s))
        ),
        None => String::new(),
    }
}

/// Why two entries with the same results are not "tied", for tooltips and the entry page.
pub const SAME_RESULTS: &str = "The two entries gave the same torque in every run, bit for \
    bit: their K are equal on every noise seed, so no seed can reverse their order. The entry \
    earlier in submission order (submitted_at, then id) ranks first.";

/// The "vs next" cell of a ranked row: tied or apart from the next ranked entry, with the
/// difference of their K_total over the seeds; empty for the last ranked entry, unranked ones
/// and rows without a tie. `rank_of` finds the next entry's rank by its id.
pub fn tie_cell(
    row: &LeaderboardRow,
    next_row: Option<&LeaderboardRow>,
    rank_of: impl Fn(&str) -> Option<usize>,
) -> String {
    let Some(t) = &row.tie_with_next else {
        return "<td class=\"tie\"></td>".into();
    };
    let next = match rank_of(&t.next_id) {
        Some(r) => format!("#{r}"),
        None => esc(&t.next_id),
    };
    let d = &t.difference;
    if next_row.is_some_and(|n| n.id == t.next_id && crate::copies::same_results(row, n)) {
        // Equal on every seed because the runs are the same: the order is the submission
        // order, which no seed can reverse.
        return format!(
            "<td class=\"tie identical\" data-tied=\"false\" data-identical=\"true\" data-next=\"{}\" \
             title=\"{}\"><span class=\"badge copy\">= same results as {next}</span><br>\
             <small>Δ {} on every seed</small></td>",
            esc(&t.next_id),
            esc_multiline_attr(SAME_RESULTS),
            esc(&signed(d.mean)),
        );
    }
    let title = format!(
        "K_total of this entry minus the next's, seed by seed {}. {}",
        spread_title(d),
        if t.tied {
            "The interval holds 0: another noise seed could reverse their order, so the order \
             of these two is luck."
        } else {
            "The interval does not hold 0: another noise seed would keep their order (95 %)."
        }
    );
    let (class, label) = if t.tied {
        (
            "tied",
            format!("<span class=\"badge tie\">⇅ tied with {next}</span>"),
        )
    } else if d.mean <= 0.0 {
        (
            "apart",
            format!("<span class=\"apart\">ahead of {next}</span>"),
        )
    } else {
        (
            "apart",
            format!("<span class=\"apart\">behind {next} on the seeds</span>"),
        )
    };
    format!(
        "<td class=\"tie {class}\" data-tied=\"{}\" data-next=\"{}\" title=\"{}\">{label}<br>\
         <small>Δ {} ± {}</small></td>",
        t.tied,
        esc(&t.next_id),
        esc_multiline_attr(&title),
        esc(&signed(d.mean)),
        esc(&k(d.std))
    )
}

/// What the ranking's flags, spreads and ties mean, under the table; empty when it has none.
pub fn index_legend(entries: &[&LoadedEntry], has_spread: bool) -> String {
    let flags = entries.iter().any(|e| e.row.audit_flagged.is_some());
    if !flags && !has_spread {
        return String::new();
    }
    let mut s = String::from("<p class=\"note\" id=\"integrity-legend\">");
    if flags {
        let _ = write!(
            s,
            "<span class=\"badge flag\">⚑ flagged for review</span> the audit found a sign that \
             the entry may know the published disturbance schedule or noise; it is for the \
             organisers to review, <b>not a verdict</b>: the rank and K stand until they decide. "
        );
    }
    if has_spread {
        s.push_str(
            "Under K<sub>total</sub>: its mean ± standard deviation over the extra noise seeds \
             (hover for the range and the 95 % interval for one more seed). \
             <span class=\"badge tie\">⇅ tied</span> with the next entry: the 95 % interval of \
             their K<sub>total</sub> difference on one more seed holds 0, so another noise seed \
             could reverse their order; Δ is this entry's K<sub>total</sub> minus the next's, \
             mean ± standard deviation over the seeds. ",
        );
    }
    let _ = write!(s, "See <a href=\"#{RULES_ANCHOR}\">About judging</a>.</p>");
    s
}

/// The ranking's "About judging" section: the rule and how armbench enforces it.
pub fn rules_section() -> String {
    let pause = |samples: usize| samples as f64 * SAMPLE_TIME_S;
    format!(
        "<section id=\"{RULES_ANCHOR}\" class=\"rules\"><h2>About judging: knowledge of the noise \
         and disturbances</h2>\n\
         <p>The benchmark's rule: <q>{}</q> armbench judges black boxes, and the benchmark's \
         disturbance schedule and its noise sequence (seed {BENCHMARK_SEED}) are public, so the \
         judge makes such knowledge worthless and shows when someone tried:</p>\n<ul>\
         <li><b>Official judging on a secret scenario.</b> Quiet pauses of random length \
         ({}–{} s, whole samples) before the phases of the disturbance sequence, and noise of \
         its own, both drawn from a secret only the organisers know. They publish its SHA-256 \
         (the commitment) before the deadline and the secret itself after it, so anyone can \
         check the commitment and re-judge every entry. A time-invariant controller scores as \
         on the standard scenario, up to noise luck; one keyed to the sample count or to the \
         published noise meets the events at the wrong times.</li>\
         <li><b>The audit.</b> Each entry is judged again on {AUDIT_SCHEDULES} schedules with \
         pauses and the same noise (K<sub>total</sub> may move by at most {}), and on \
         {AUDIT_SEEDS} other noise seeds (its K<sub>total</sub> may lie below their mean by at \
         most the larger of {} standard deviations of one seed and {}). An entry that \
         fails a test is <b>flagged for the organisers to review</b>, with the figures: a flag \
         is not a verdict and changes neither the rank nor any K.</li>\
         <li><b>The noise spread.</b> Every entry is judged on the same extra noise seeds; the \
         site shows K<sub>total</sub>'s mean and standard deviation, the 95 % interval for one \
         more seed, and marks two neighbours <b>tied</b> when the interval of their seed-by-seed \
         difference holds 0: then their order is noise luck.</li></ul>\n\
         <p class=\"note\">Details, with the limits' calibration: {DOC}.</p></section>\n",
        esc(RULE),
        num(Some(pause(*PAUSE_SAMPLES.start())), 1),
        num(Some(pause(*PAUSE_SAMPLES.end())), 1),
        percent(SCHEDULE_LIMIT),
        NOISE_LIMIT_SIGMAS,
        percent(NOISE_LIMIT_FLOOR),
    )
}

// ---- the entry page ----

/// A neighbour of an entry in the ranking, with the two entries' comparison over the seeds.
pub struct Tie<'a> {
    pub doc: &'a TieDoc,
    pub other: &'a LoadedEntry,
}

/// An entry's comparisons with the ranked entries next to it.
#[derive(Default)]
pub struct Neighbours<'a> {
    /// The next ranked entry (this entry's `tie_with_next`).
    pub next: Option<Tie<'a>>,
    /// The entry ranked just above (whose `tie_with_next` names this entry).
    pub previous: Option<Tie<'a>>,
    /// Every entry (to find copies).
    pub all: &'a [&'a LoadedEntry],
}

impl<'a> Neighbours<'a> {
    /// `e`'s neighbours among `all`, found by id.
    pub fn of(e: &'a LoadedEntry, all: &'a [&'a LoadedEntry]) -> Neighbours<'a> {
        let next = e.row.tie_with_next.as_ref().and_then(|doc| {
            all.iter()
                .find(|o| o.row.id == doc.next_id)
                .map(|other| Tie { doc, other })
        });
        let previous = all.iter().find_map(|o| {
            o.row
                .tie_with_next
                .as_ref()
                .filter(|t| t.next_id == e.row.id)
                .map(|doc| Tie { doc, other: o })
        });
        Neighbours { next, previous, all }
    }
}

/// The notice at the top of a flagged entry's page; empty otherwise.
pub fn flag_notice(doc: &ResultDoc) -> String {
    // Not for an entry that is not valid: it has no rank to review (see `shows_flag`); its
    // Integrity section still gives the audit's figures.
    if !doc.valid || !doc.audit.as_ref().is_some_and(|a| a.flagged) {
        return String::new();
    }
    "<div class=\"alert warn\" id=\"flag-notice\"><b>⚑ Flagged for review</b> by the audit for \
     knowledge of the published disturbance schedule or noise: see \
     <a href=\"#integrity-section\">Integrity</a>. A flag is for the organisers to review, not a \
     verdict: the rank and K stand until they decide.</div>\n"
        .into()
}

/// A test's name in words and what it checks.
fn test_words(name: &str) -> (String, String) {
    match name {
        "schedule_paired" => (
            "Schedule with pauses".into(),
            format!(
                "K_total on {AUDIT_SCHEDULES} schedules with quiet pauses before the phases and \
                 the same noise, against the standard schedule: the largest relative change"
            ),
        ),
        "noise_seeds" => (
            "Other noise seeds".into(),
            format!(
                "the standard K_total against its mean over {AUDIT_SEEDS} other noise seeds: how \
                 far below the mean it lies, relative to it"
            ),
        ),
        other => (other.into(), String::new()),
    }
}

fn audit_row(t: &AuditTestDoc) -> String {
    let (name, what) = test_words(&t.name);
    let value = match t.value {
        Some(v) => percent(v),
        None => "none (a run did not complete)".into(),
    };
    format!(
        "<tr class=\"{}\" data-test=\"{}\"><td><b>{}</b><br><small class=\"muted\">{}</small></td>\
         <td>{}</td><td class=\"num\">{}</td><td class=\"num\">≤ {}</td><td class=\"detail\">{}</td></tr>",
        if t.passed { "pass" } else { "fail" },
        esc(&t.name),
        esc(&name),
        esc(&what),
        if t.passed {
            "<span class=\"badge pass\">✓ passed</span>"
        } else {
            "<span class=\"badge fail\">✗ failed</span>"
        },
        esc(&value),
        esc(&percent(t.limit)),
        esc(&t.detail)
    )
}

fn audit_part(doc: &ResultDoc) -> String {
    let Some(a): Option<&AuditDoc> = doc.audit.as_ref() else {
        return if doc.options.audit && doc.verdict == Verdict::NotJudged {
            "<p class=\"note\" id=\"audit-none\">Not audited: the entry was not judged (the \
             batch was judged with <code>--audit</code>).</p>"
                .into()
        } else if doc.options.audit {
            "<p class=\"note\" id=\"audit-none\">Audited, but the entry has no K<sub>total</sub>, \
             so the audit's tests did not run.</p>"
                .into()
        } else {
            "<p class=\"note\" id=\"audit-none\">Not audited: the batch was judged without \
             <code>--audit</code>.</p>"
                .into()
        };
    };
    let mut s = if a.flagged {
        format!(
            "<p class=\"audit-verdict flagged\"><span class=\"badge flag\" title=\"{}\">⚑ flagged \
             for review</span> a test below failed. The flag is for the organisers to review, \
             with these figures; it is not a verdict and changes neither the rank nor any K.</p>",
            esc_multiline_attr(FLAG_MEANING)
        )
    } else {
        "<p class=\"audit-verdict\"><span class=\"badge pass\">✓ not flagged</span> every test \
         passed.</p>"
            .into()
    };
    let key = match a.key.as_str() {
        "secret" => "The audit's schedules and seeds were drawn from the organisers' secret, so \
                     the entry could not know them."
            .to_string(),
        "public" => "The audit's schedules and seeds were drawn from the public key: anyone can \
                     compute them, so an entry could in principle recognise the audit (official \
                     audits use the secret)."
            .to_string(),
        other => format!("The audit's key: {other}."),
    };
    let _ = write!(
        s,
        "<p class=\"note\">{}</p><div class=\"table-scroll\"><table class=\"audit\" id=\"audit\">\
         <thead><tr><th>test</th><th>result</th><th class=\"num\">value</th>\
         <th class=\"num\">limit</th><th>the figures</th></tr></thead><tbody>",
        esc(&key)
    );
    for t in &a.tests {
        s.push_str(&audit_row(t));
    }
    s.push_str("</tbody></table></div>");
    s
}

fn spread_row(label: &str, judged: Option<f64>, spread: Option<&SpreadDoc>) -> String {
    let mut s = format!(
        "<tr><th>{label}</th><td class=\"num\">{}</td>",
        num(judged, K_DECIMALS)
    );
    match spread {
        Some(x) => {
            let _ = write!(
                s,
                "<td class=\"num\" data-v=\"{}\">{}</td><td class=\"num\" data-v=\"{}\">{}</td>\
                 <td class=\"num\">{} – {}</td><td class=\"num interval\">{} – {}</td></tr>",
                data_num(Some(x.mean)),
                k(x.mean),
                data_num(Some(x.std)),
                k(x.std),
                k(x.min),
                k(x.max),
                k(x.interval[0]),
                k(x.interval[1])
            );
        }
        None => s.push_str(
            "<td class=\"not-scored\" colspan=\"4\">no spread: a run did not complete on some \
             seed</td></tr>",
        ),
    }
    s
}

fn spread_part(doc: &ResultDoc) -> String {
    let Some(n): Option<&NoiseSpreadDoc> = doc.noise_spread.as_ref() else {
        return match doc.options.seeds {
            0 => "<p class=\"note\" id=\"spread-none\">No noise spread: the batch was judged \
                  without <code>--seeds</code>.</p>"
                .into(),
            seeds => format!(
                "<p class=\"note\" id=\"spread-none\">No noise spread: the entry was {} (the \
                 batch was judged with <code>--seeds {seeds}</code>).</p>",
                if doc.verdict == Verdict::NotJudged { "not judged" } else { "not judged to the end" }
            ),
        };
    };
    let mut s = format!(
        "<p class=\"note\">The costs on {} more noise seeds (the same seeds for every entry of \
         the batch, on this scenario's schedule). The interval is where one more seed's figure \
         falls with 95 % probability (Student's t).</p>\
         <div class=\"table-scroll\"><table class=\"spread\" id=\"noise-spread\"><thead><tr>\
         <th>cost</th><th class=\"num\">judged</th><th class=\"num\">mean</th>\
         <th class=\"num\">std</th><th class=\"num\">min – max</th>\
         <th class=\"num\">95 % interval, one more seed</th></tr></thead><tbody>",
        n.seeds.len()
    );
    s.push_str(&spread_row(
        "K<sub>total</sub>",
        doc.k_total,
        n.k_total.as_ref(),
    ));
    s.push_str(&spread_row("K<sub>nom</sub>", doc.k_nom, n.k_nom.as_ref()));
    s.push_str(&spread_row("K<sub>1</sub>", doc.k1, n.k1.as_ref()));
    s.push_str(&spread_row("K<sub>2</sub>", doc.k2, n.k2.as_ref()));
    s.push_str("</tbody></table></div>");
    if !n.k_total_per_seed.is_empty() {
        let per_seed: Vec<String> = n
            .k_total_per_seed
            .iter()
            .enumerate()
            .map(|(i, v)| match n.seeds.get(i) {
                Some(seed) => format!("{} (seed {seed})", num(*v, K_DECIMALS)),
                None => num(*v, K_DECIMALS),
            })
            .collect();
        let _ = write!(
            s,
            "<p class=\"note\" id=\"per-seed\">K<sub>total</sub> on each seed: {}.</p>",
            esc(&per_seed.join(", "))
        );
    }
    s
}

/// One sentence on a comparison with a neighbour: `above` when the other entry is ranked
/// above this one (the difference is then the other's K_total minus this one's).
fn tie_line(this: &LeaderboardRow, t: &Tie<'_>, above: bool) -> String {
    let other = &t.other.row;
    if crate::copies::same_results(this, other) {
        let (what, id) = if above {
            ("the entry ranked above", "tie-previous")
        } else {
            ("the next entry", "tie-next")
        };
        return format!(
            "<li class=\"identical\" id=\"{id}\" data-tied=\"false\" data-identical=\"true\">\
             <span class=\"badge copy\">= same results</span> as <b>{what}</b>, {}<a href=\"{}.html\">{}</a>: {}</li>",
            esc(&other.rank.map(|r| format!("#{r} ")).unwrap_or_default()),
            esc(&other.id),
            esc(&other.name),
            esc(SAME_RESULTS)
        );
    }
    let rank = other.rank.map(|r| format!("#{r} ")).unwrap_or_default();
    let d = &t.doc.difference;
    let (what, id) = if above {
        ("the entry ranked above", "tie-previous")
    } else {
        ("the next entry", "tie-next")
    };
    let order = if above {
        "K_total of that entry minus this one's"
    } else {
        "K_total of this entry minus the next's"
    };
    format!(
        "<li class=\"{}\" id=\"{id}\" data-tied=\"{}\">{} <b>{what}</b>, {}<a href=\"{}.html\">{}</a>: \
         {order}, seed by seed over {} seeds: {} ± {} (mean ± std), 95 % interval for one more \
         seed {} to {}. {}</li>",
        if t.doc.tied { "tied" } else { "apart" },
        t.doc.tied,
        if t.doc.tied {
            "<span class=\"badge tie\">⇅ tied</span> with"
        } else {
            "<span class=\"badge pass\">apart</span> from"
        },
        esc(&rank),
        esc(&other.id),
        esc(&other.name),
        d.n,
        esc(&signed(d.mean)),
        esc(&k(d.std)),
        esc(&k(d.interval[0])),
        esc(&k(d.interval[1])),
        if t.doc.tied {
            "The interval holds 0: another noise seed could reverse their order."
        } else {
            "The interval does not hold 0: another noise seed would keep their order."
        }
    )
}

/// The entry page's "Integrity" section: the scenario, the audit's tests, the noise spread and
/// the ties with the neighbouring entries.
pub fn entry_section(e: &LoadedEntry, neighbours: &Neighbours<'_>) -> String {
    let r = &e.result;
    let mut s = String::from("<section id=\"integrity-section\"><h2>Integrity</h2>");
    let seed = match (r.scenario.kind.as_str(), r.options.noise_seed) {
        (_, Some(BENCHMARK_SEED)) => format!(" Noise seed {BENCHMARK_SEED}, the benchmark's own."),
        (_, Some(other)) => format!(
            " Noise seed {other}, not the benchmark's {BENCHMARK_SEED}: not comparable with the \
             published figures."
        ),
        ("secret", None) => {
            " The noise seed and the pauses are the secret's and are not recorded; the \
             organisers publish the secret after the deadline, so anyone can check the \
             commitment and re-judge."
                .into()
        }
        (_, None) => String::new(),
    };
    let _ = write!(
        s,
        "<p id=\"entry-scenario\" data-scenario=\"{}\">Judged on the {}.{}</p>",
        esc(&r.scenario.kind),
        scenario_html(&r.scenario),
        esc(&seed)
    );
    s.push_str("<h3>Audit</h3>");
    s.push_str(&audit_part(r));
    s.push_str("<h3>Noise spread</h3>");
    s.push_str(&spread_part(r));
    let ties: Vec<String> = [
        neighbours.previous.as_ref().map(|t| tie_line(&e.row, t, true)),
        neighbours.next.as_ref().map(|t| tie_line(&e.row, t, false)),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !ties.is_empty() {
        let _ = write!(
            s,
            "<h3>Against the neighbouring entries</h3><ul class=\"ties\">{}</ul>",
            ties.concat()
        );
    }
    s.push_str(&crate::copies::entry_part(e, neighbours.all));
    let _ = writeln!(
        s,
        "<p class=\"note\">What this is for: the rule <q>{}</q> and how armbench enforces it, \
         under <a href=\"../index.html#{RULES_ANCHOR}\">About judging</a> on the ranking; \
         details in {DOC}.</p></section>",
        esc(RULE)
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentages_keep_two_significant_digits() {
        assert_eq!(percent(0.01), "1.00 %");
        assert_eq!(percent(0.0034), "0.34 %");
        assert_eq!(percent(1.2e-5), "0.0012 %");
        assert_eq!(percent(-0.0021), "−0.21 %");
        assert_eq!(percent(0.0), "0.00 %");
        assert_eq!(percent(f64::NAN), "—");
        assert_eq!(percent(1e-30), "0.000000000000 %");
    }

    #[test]
    fn differences_have_a_sign() {
        assert_eq!(signed(0.3), "+0.30");
        assert_eq!(signed(-0.3), "−0.30");
        assert_eq!(signed(f64::INFINITY), "—");
    }

    #[test]
    fn scenarios_in_words_escape_the_document() {
        let standard = ScenarioDoc::standard();
        assert_eq!(
            scenario_html(&standard),
            "standard scenario (published schedule and noise)"
        );
        let secret = ScenarioDoc {
            kind: "secret".into(),
            commitment_sha256: Some("<b>ab</b>".into()),
        };
        assert_eq!(
            scenario_html(&secret),
            "secret scenario, commitment <code class=\"commitment\">&lt;b&gt;ab&lt;/b&gt;</code>"
        );
        let odd = ScenarioDoc {
            kind: "<x>".into(),
            commitment_sha256: None,
        };
        assert!(scenario_html(&odd).contains("&lt;x&gt;"));
    }

    #[test]
    fn the_rules_section_quotes_the_rule_and_the_core_s_limits() {
        let s = rules_section();
        assert!(s.contains(&esc(RULE)));
        assert!(s.contains("0.1–1.0 s") && s.contains("1.00 %"), "{s}");
        assert!(s.contains("<code>docs/integrity.md</code>"));
    }
}
