//! The two kinds of page: the ranking (index.html) and one page per entry.

use std::fmt::Write as _;

use armbench_core::criteria::Criterion;
use armbench_core::evaluation::{RequirementKind, Roles, Scope, Verdict};
use armbench_core::model::{ModelId, ModelSet};
use armbench_results::{
    CriteriaDoc, FuelDoc, LeaderboardDoc, LeaderboardRow, ModuleDoc, RequirementDoc, ResultDoc, RunDoc, RunEnded,
    RunTraceDoc, SetDoc,
};

use crate::DATA_DIR;
use crate::analysis_plots::{self, PLANT_PAGE};
use crate::explain;
use crate::html::{data_num, esc, esc_multiline_attr, grouped, head, num, safe_http_url};
use crate::integrity::{self, Neighbours};
use crate::load::{LoadedEntry, Traces};
use crate::plot::{self, Band, PALETTE, Plot};
use crate::reference::Comparison;

/// The index page's script: sorting the ranking by a column.
pub const SORT_JS: &str = include_str!("sort.js");

pub(crate) fn top_bar(home_href: &str, here: &str) -> String {
    format!(
        "<header class=\"top\"><div class=\"wrap\"><a class=\"brand\" href=\"{}\">armbench</a>\
         <span class=\"sub\">ABB flexible-arm benchmark · {}</span></div></header>\n",
        esc(home_href),
        esc(here)
    )
}

/// A requirement's name on the page: its criterion's heading (`Ts1`, `T_NOISE`), or `stable`.
fn requirement_label(kind: RequirementKind) -> &'static str {
    match kind {
        RequirementKind::Criterion(c) => c.heading(),
        RequirementKind::Stable => kind.key(),
    }
}

/// A margin run's short name, from the core's factors: `gain ×2.5`, `delay ×4`.
fn margin_label(model: ModelId) -> Option<String> {
    match model {
        ModelId::GainMargin => Some(format!("gain ×{}", ModelId::GAIN_MARGIN_FACTOR)),
        ModelId::DelayMargin => Some(format!("delay ×{}", ModelId::DELAY_MARGIN_FACTOR)),
        ModelId::Nominal | ModelId::M1(_) | ModelId::M2(_) => None,
    }
}

/// A scope's short badge text: the set (`M_nom`, `M1`, `M2`) or the margin run.
fn scope_badge(scope: Scope) -> String {
    match scope {
        Scope::Set(set) => set.label().into(),
        Scope::Run(model) => margin_label(model).unwrap_or_else(|| model.to_string()),
    }
}

/// A model of a set within its set's plot: `#3`.
fn member_label(model: ModelId) -> String {
    match model {
        ModelId::M1(i) | ModelId::M2(i) => format!("#{}", u32::from(i) + 1),
        other => other.to_string(),
    }
}

fn run_ended(ended: RunEnded) -> &'static str {
    match ended {
        RunEnded::Completed => "completed",
        RunEnded::Diverged => "diverged",
        RunEnded::ControllerFailed => "controller failed",
    }
}

fn requirement_line(r: &RequirementDoc) -> String {
    let unit = r.name.unit();
    let value = r
        .value
        .map_or_else(|| "no value".to_string(), |v| format!("{v:.4} {unit}"));
    format!(
        "{} {} {} (worst: {}): {} — limit {} {unit}",
        if r.passed { "✓" } else { "✗" },
        r.controller,
        requirement_label(r.name),
        r.model_label,
        value,
        r.limit
    )
}

/// One badge per scope, green when every requirement in it passed; the tooltip lists them.
fn requirement_badges(reqs: &[RequirementDoc]) -> String {
    let mut scopes: Vec<Scope> = Vec::new();
    for r in reqs {
        if !scopes.contains(&r.scope) {
            scopes.push(r.scope);
        }
    }
    let mut out = String::new();
    for scope in scopes {
        let members: Vec<&RequirementDoc> = reqs.iter().filter(|r| r.scope == scope).collect();
        let failed = members.iter().filter(|r| !r.passed).count();
        let mut tip = if failed == 0 {
            format!("{scope}: all {} requirements met", members.len())
        } else {
            format!("{scope}: {failed} of {} requirements missed", members.len())
        };
        for r in &members {
            tip.push('\n');
            tip.push_str(&requirement_line(r));
        }
        let _ = write!(
            out,
            "<span class=\"badge {}\" data-scope=\"{}\" title=\"{}\">{} {}</span>",
            if failed == 0 { "pass" } else { "fail" },
            esc(&scope.label()),
            esc_multiline_attr(&tip),
            if failed == 0 { "✓" } else { "✗" },
            esc(&scope_badge(scope))
        );
    }
    out
}

/// The fuel of one controller: mean / max per call of `step`; `native` for a built-in
/// controller, which runs unmetered; a dash when no call was counted (the entry was not judged,
/// or its module failed before its first step).
fn fuel_cell(fuel: Option<&FuelDoc>, module: &ModuleDoc) -> String {
    if fuel.is_none() && !module.source.starts_with("builtin:") {
        return "<td class=\"num fuel none\" data-v=\"\" title=\"no call of step was counted\">—</td>"
            .into();
    }
    match fuel {
        Some(f) => format!(
            "<td class=\"num fuel\" data-v=\"{}\" title=\"{} calls of step\">{} / {}</td>",
            data_num(Some(f.mean_per_step)),
            grouped(f.steps),
            grouped(f.mean_per_step.round().max(0.0) as u64),
            grouped(f.max_per_step)
        ),
        None => "<td class=\"fuel native\" data-v=\"\" title=\"native code: no fuel metered\">native</td>"
            .into(),
    }
}

fn k_cell(v: Option<f64>, class: &str) -> String {
    format!(
        "<td class=\"num {class}\" data-v=\"{}\">{}</td>",
        data_num(v),
        num(v, 2)
    )
}

/// The ranking's layout: whether it has the noise spread's "vs next" column, and every entry
/// (to name a tie's next entry by its rank).
struct IndexLayout<'a> {
    spread: bool,
    entries: &'a [&'a LoadedEntry],
}

impl IndexLayout<'_> {
    fn columns(&self) -> usize {
        10 + usize::from(self.spread)
    }

    fn row_of(&self, id: &str) -> Option<&LeaderboardRow> {
        self.entries.iter().find(|e| e.row.id == id).map(|e| &e.row)
    }

    fn rank_of(&self, id: &str) -> Option<usize> {
        self.entries
            .iter()
            .find(|e| e.row.id == id)
            .and_then(|e| e.row.rank)
    }
}

fn index_row(e: &LoadedEntry, order: usize, layout: &IndexLayout<'_>) -> String {
    let row = &e.row;
    let ranked = row.rank.is_some();
    let mut s = String::new();
    let _ = write!(
        s,
        "<tr id=\"row-{id}\" data-id=\"{id}\" data-order=\"{order}\" data-rank=\"{}\" \
         data-k-total=\"{}\" data-valid=\"{}\">",
        row.rank.map(|r| r.to_string()).unwrap_or_default(),
        data_num(row.k_total),
        row.valid,
        id = esc(&row.id),
    );
    match row.rank {
        Some(r) => {
            let _ = write!(s, "<td class=\"num rank\" data-v=\"{r}\">{r}</td>");
        }
        None => {
            // Only a disqualified entry is "DQ": one that was not judged was not disqualified.
            let label = match row.verdict {
                Verdict::Disqualified => "DQ",
                Verdict::NotJudged | Verdict::Valid | Verdict::RequirementMissed => "—",
            };
            let _ = write!(
                s,
                "<td class=\"num rank\" data-v=\"\" title=\"{}\">{label}</td>",
                esc(e.result.verdict.label())
            );
        }
    }
    // The team also under the name, shown there instead of in its column on a narrow screen.
    let team = esc(row.team.as_deref().unwrap_or(""));
    let _ = write!(
        s,
        "<td class=\"name\" data-v=\"{name}\"><a href=\"entries/{}.html\">{name}</a>{}{}{}{}</td>\
         <td class=\"team\">{team}</td>",
        esc(&row.id),
        if team.is_empty() { String::new() } else { format!("<span class=\"team-inline\">{team}</span>") },
        crate::lookalike::badge(e, layout.entries, "entries/"),
        integrity::flag_badge(row),
        crate::copies::badge(row, layout.entries, "entries/"),
        name = esc(&row.name),
    );
    let _ = write!(
        s,
        "<td class=\"num ktotal\" data-v=\"{}\">{}{}</td>",
        data_num(row.k_total),
        num(row.k_total, 2),
        integrity::spread_line(row.noise_spread.as_ref())
    );
    if layout.spread {
        let next = row.tie_with_next.as_ref().and_then(|t| layout.row_of(&t.next_id));
        s.push_str(&integrity::tie_cell(row, next, |id| layout.rank_of(id)));
    }
    s.push_str(&k_cell(row.k_nom, "k"));
    s.push_str(&k_cell(row.k1, "k"));
    s.push_str(&k_cell(row.k2, "k"));
    s.push_str("<td class=\"reqs\">");
    if let Some(d) = &e.result.disqualified {
        // The result's verdict, the same word as on the entry's page and in its reasons.
        let _ = write!(
            s,
            "<span class=\"badge fail verdict\" data-verdict=\"{}\" title=\"{}\">✗ {}</span>",
            esc(e.result.verdict.key()),
            esc_multiline_attr(&d.reason),
            esc(e.result.verdict.label())
        );
    }
    s.push_str(&requirement_badges(&e.result.requirements));
    let mut reasons = explain::index_reasons(&e.result);
    if !ranked && row.valid {
        // Valid but not ranked: a duplicate the organisers left out, with the leaderboard's reason.
        reasons.extend(row.reasons.iter().map(|text| explain::Reason { kind: "duplicate", text: text.clone() }));
    }
    if !ranked && !reasons.is_empty() {
        s.push_str("<ul class=\"reasons\">");
        for r in &reasons {
            let _ = write!(s, "<li class=\"{}\">{}</li>", r.kind, esc(&r.text));
        }
        s.push_str("</ul>");
    }
    s.push_str("</td>");
    s.push_str(&fuel_cell(row.fuel.r1.as_ref(), &e.result.entry.r1));
    s.push_str(&fuel_cell(row.fuel.r2.as_ref(), &e.result.entry.r2));
    s.push_str("</tr>\n");
    s
}

/// The ranking: ranked entries by rank, then the others in the leaderboard's order; `board` is
/// the leaderboard the entries were loaded from (its version, scenario and seeds).
pub fn index_page(
    entries: &[&LoadedEntry],
    board: &LeaderboardDoc,
    revealed: Option<&crate::load::Revealed>,
    script_hash: &str,
) -> String {
    let judge_version = &board.judge_version;
    let layout = IndexLayout {
        spread: integrity::board_has_spread(board, entries),
        entries,
    };
    let columns = layout.columns();
    let (ranked, unranked): (Vec<&LoadedEntry>, Vec<&LoadedEntry>) =
        entries.iter().partition(|e| e.row.rank.is_some());
    let mut ranked = ranked;
    ranked.sort_by_key(|e| e.row.rank);
    let mut s = head("armbench leaderboard", "style.css", Some(script_hash));
    s.push_str("<body class=\"index\">\n");
    s.push_str(&top_bar("index.html", "leaderboard"));
    s.push_str("<main class=\"wrap\">\n<h1>Leaderboard</h1>\n");
    let _ = writeln!(
        s,
        "<p class=\"lede\">{} entries judged, {} ranked. Ranked by \
         <b>K<sub>total</sub> = 0.6 K<sub>nom</sub> + 1.0 K<sub>1</sub> + 0.3 K<sub>2</sub></b>; \
         lower is better. K<sub>nom</sub>: R1 on M<sub>nom</sub>; K<sub>1</sub>, K<sub>2</sub>: R2, \
         criterion by criterion the worst of the ten models of M1 and M2. \
         Click a column heading to sort.</p>",
        entries.len(),
        ranked.len()
    );
    s.push_str(&integrity::index_header(board, entries));
    s.push('\n');
    if let Some(r) = revealed {
        let _ = writeln!(s, "<p class=\"note reveal-note\">{}</p>", revealed_statement(&r.doc));
    }
    s.push_str(
        "<div class=\"table-scroll\"><table id=\"ranking\" class=\"board\">\n<thead><tr>\
         <th class=\"num\" data-sort=\"num\" aria-sort=\"ascending\">#</th>\
         <th data-sort=\"text\" aria-sort=\"none\">Entry</th>\
         <th class=\"team\" data-sort=\"text\" aria-sort=\"none\">Team</th>\
         <th class=\"num\" data-sort=\"num\" aria-sort=\"none\">K<sub>total</sub></th>",
    );
    if layout.spread {
        let _ = write!(
            s,
            "<th class=\"tie\" title=\"the next ranked entry: tied when another noise seed could \
             reverse their order; Δ = this K_total − the next's over the {}seeds, mean ± std\">\
             vs next<br><small>Δ K<sub>total</sub></small></th>",
            if board.seeds > 0 {
                format!("{} ", board.seeds)
            } else {
                String::new()
            }
        );
    }
    s.push_str(
        "<th class=\"num\" data-sort=\"num\" aria-sort=\"none\">K<sub>nom</sub></th>\
         <th class=\"num\" data-sort=\"num\" aria-sort=\"none\">K<sub>1</sub></th>\
         <th class=\"num\" data-sort=\"num\" aria-sort=\"none\">K<sub>2</sub></th>\
         <th>Requirements</th>\
         <th class=\"num\" data-sort=\"num\" aria-sort=\"none\" title=\"fuel per call of step, \
         mean / max (WebAssembly only)\">Fuel R1<br><small>mean / max</small></th>\
         <th class=\"num\" data-sort=\"num\" aria-sort=\"none\" title=\"fuel per call of step, \
         mean / max (WebAssembly only)\">Fuel R2<br><small>mean / max</small></th>\
         </tr></thead>\n<tbody class=\"rows ranked\">\n",
    );
    for (i, e) in ranked.iter().enumerate() {
        s.push_str(&index_row(e, i, &layout));
    }
    if ranked.is_empty() {
        let _ = writeln!(
            s,
            "<tr class=\"empty\"><td colspan=\"{columns}\">No entry met every requirement.</td></tr>"
        );
    }
    s.push_str("</tbody>\n");
    if !unranked.is_empty() {
        let _ = write!(
            s,
            "<tbody class=\"section\"><tr><th colspan=\"{columns}\">Not ranked: {}missed a requirement, \
             disqualified (a controller failed in a run) or not judged (could not be loaded)</th></tr></tbody>\n<tbody class=\"rows unranked\">\n",
            if board.duplicates_dropped { "a duplicate left out of the ranking, " } else { "" }
        );
        for (i, e) in unranked.iter().enumerate() {
            s.push_str(&index_row(e, ranked.len() + i, &layout));
        }
        s.push_str("</tbody>\n");
    }
    s.push_str("</table></div>\n");
    s.push_str(&integrity::index_legend(entries, layout.spread));
    s.push_str(
        "<p class=\"note\">Requirements, one badge per scope (hover for the figures): settling \
         times Ts1–Ts4 under 3 s (M<sub>nom</sub>, M1; band ±0.1 mm) and 4 s (M2; ±0.3 mm), \
         T_NOISE under 5 Nm, every run stable, and M<sub>nom</sub> stable with loop gain ×2.5 \
         and delay ×4. Fuel: the sandbox's deterministic cost per call of <code>step</code>; \
         <i>native</i> for built-in controllers.</p>\n",
    );
    let _ = writeln!(
        s,
        "<p class=\"note\">The plant: <a class=\"plant-link\" href=\"{PLANT_PAGE}\">amplitude \
         spectra of M<sub>nom</sub>, M1 and M2</a> (the benchmark paper's Figures 4–6). Each \
         entry's page has its controllers' Bode and Nyquist plots and loop margins.</p>"
    );
    s.push_str(&integrity::rules_section());
    let _ = write!(
        s,
        "</main>\n<footer class=\"wrap\">Judged by armbench {}.{}</footer>\n",
        esc(judge_version),
        revealed
            .map(|r| format!(" {}", revealed_statement(&r.doc)))
            .unwrap_or_default()
    );
    let _ = write!(s, "<script>{SORT_JS}</script>\n</body>\n</html>\n");
    s
}

// ---- entry page ----

fn card(label: &str, value: &str, class: &str) -> String {
    format!(
        "<div class=\"card {class}\"><div class=\"k\">{label}</div><div class=\"v\">{value}</div></div>"
    )
}

/// The limit a criterion value is held to in `set`, if any (the criteria table's requirement).
fn criterion_limit(c: Criterion, set: ModelSet) -> Option<f64> {
    c.spec().requirement.map(|limit| limit.for_set(set))
}

fn criteria_head(first: &str) -> String {
    let mut s = String::from("<thead><tr class=\"groups\"><th></th>");
    s.push_str(
        "<th colspan=\"8\">peak-to-peak tool position (mm)</th><th colspan=\"4\">settling time (s)</th>\
         <th colspan=\"3\">motor torque (Nm)</th><th></th></tr><tr>",
    );
    let _ = write!(s, "<th>{}</th>", esc(first));
    for c in Criterion::ALL {
        let _ = write!(s, "<th class=\"num\">{}</th>", c.heading());
    }
    s.push_str("<th class=\"num\">K</th></tr><tr class=\"weights\"><th>weight α</th>");
    for c in Criterion::ALL {
        let _ = write!(s, "<td class=\"num\">{}</td>", c.weight());
    }
    s.push_str("<td></td></tr></thead>");
    s
}

/// A row's criteria cells; a row without criteria (a run did not complete) is one cell saying
/// why, `missing`, rather than fifteen empty ones.
fn criteria_cells(
    c: Option<&CriteriaDoc>,
    set: ModelSet,
    worst: Option<&CriteriaDoc>,
    missing: &str,
) -> String {
    let mut s = String::new();
    if c.is_none() {
        let _ = write!(
            s,
            "<td class=\"not-scored\" colspan=\"{}\">{}</td>",
            Criterion::COUNT,
            esc(missing)
        );
        return s;
    }
    for crit in Criterion::ALL.iter() {
        let v = c.map(|c| c[*crit]);
        let mut classes = vec!["num"];
        let mut title = String::new();
        if let (Some(v), Some(limit)) = (v, criterion_limit(*crit, set))
            && v >= limit
        {
            classes.push("over");
            title = format!(" title=\"not below the limit of {limit} {}\"", crit.unit());
        }
        if let (Some(v), Some(w)) = (v, worst)
            && v == w[*crit]
        {
            classes.push("worst");
        }
        let _ = write!(
            s,
            "<td class=\"{}\"{title}>{}</td>",
            classes.join(" "),
            num(v, 2)
        );
    }
    s
}

fn criteria_table(e: &LoadedEntry) -> String {
    let sets = &e.result.sets;
    let two = sets.r2_nom.is_some();
    let mut rows: Vec<(String, &SetDoc, ModelSet, bool)> = vec![(
        if two { "M_nom (R1)" } else { "M_nom" }.into(),
        &sets.nom,
        ModelSet::Nominal,
        false,
    )];
    if let Some(r2) = &sets.r2_nom {
        rows.push(("M_nom (R2)".into(), r2, ModelSet::Nominal, true));
    }
    rows.push(("M1 (max over 10)".into(), &sets.m1, ModelSet::M1, false));
    rows.push(("M2 (max over 10)".into(), &sets.m2, ModelSet::M2, false));
    let mut s =
        String::from("<div class=\"table-scroll\"><table class=\"criteria\" id=\"criteria\">");
    s.push_str(&criteria_head("model set"));
    s.push_str("<tbody>");
    for (label, set, ms, r2_nominal) in rows {
        let _ = write!(s, "<tr><th>{}</th>", esc(&label));
        let why = explain::not_scored_why(&e.result, ms, r2_nominal);
        s.push_str(&criteria_cells(set.criteria.as_ref(), ms, None, &why));
        let _ = write!(s, "<td class=\"num k\">{}</td></tr>", num(set.k, 2));
    }
    s.push_str("</tbody></table></div>");
    s
}

fn per_model_table(e: &LoadedEntry, set: &SetDoc, ms: ModelSet) -> String {
    let Some(models) = &set.models else {
        return String::new();
    };
    let label = ms.label();
    let worst = set.criteria.as_ref();
    let mut s = format!(
        "<details open class=\"per-model\"><summary>{label}: each model (the worst value of each \
         column, in bold, makes the set's row)</summary><div class=\"table-scroll\">\
         <table class=\"criteria\" id=\"criteria-{}\">",
        esc(&label.to_ascii_lowercase())
    );
    s.push_str(&criteria_head("model"));
    s.push_str("<tbody>");
    for m in models {
        let _ = write!(s, "<tr><th>{}</th>", esc(&m.model.0.to_string()));
        let why = e
            .result
            .runs
            .iter()
            .find(|r| r.model.0 == m.model.0)
            .map_or_else(
                || "not scored".to_string(),
                |r| explain::run_why(&e.result, r),
            );
        s.push_str(&criteria_cells(m.criteria.as_ref(), ms, worst, &why));
        let _ = write!(s, "<td class=\"num k\">{}</td></tr>", num(m.k, 2));
    }
    let _ = write!(s, "</tbody><tfoot><tr><th>max</th>");
    let why = explain::not_scored_why(&e.result, ms, false);
    s.push_str(&criteria_cells(set.criteria.as_ref(), ms, None, &why));
    let _ = write!(
        s,
        "<td class=\"num k\">{}</td></tr></tfoot></table></div></details>",
        num(set.k, 2)
    );
    s
}

fn requirements_table(doc: &ResultDoc) -> String {
    let reqs = &doc.requirements;
    if reqs.is_empty() {
        return "<p class=\"note\">No requirement was judged.</p>".into();
    }
    let mut s = String::from(
        "<div class=\"table-scroll\"><table class=\"requirements\" id=\"requirements\"><thead><tr>\
         <th>requirement</th><th>figure</th><th>controller</th><th>scope</th><th>worst model</th>\
         <th class=\"num\">value</th><th class=\"num\">limit</th><th>result</th><th>why</th></tr></thead><tbody>",
    );
    for r in reqs {
        let unit = r.name.unit();
        let value = match r.value {
            Some(v) => format!("{} {unit}", num(Some(v), 4)),
            None => "none".into(),
        };
        // A missed row says why: a stability row its run's reason, a row without a value the
        // reason its run did not complete.
        let why = if r.passed {
            String::new()
        } else if let (RequirementKind::Stable, Some(detail)) = (r.name, &r.detail) {
            detail.clone()
        } else if r.value.is_none() {
            explain::requirement_no_value_why(doc, r)
        } else {
            String::new()
        };
        let _ = write!(
            s,
            "<tr class=\"{}\"><td>{}</td><td class=\"muted\">{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td class=\"num\">{}</td><td class=\"num\">&lt; {} {unit}</td><td>{}</td><td class=\"why\">{}</td></tr>",
            if r.passed { "pass" } else { "fail" },
            esc(requirement_label(r.name)),
            esc(r.name.label()),
            esc(r.controller.key()),
            esc(&r.scope.label()),
            esc(&r.model_label.to_string()),
            esc(&value),
            r.limit,
            if r.passed {
                "<span class=\"badge pass\">✓ met</span>"
            } else {
                "<span class=\"badge fail\">✗ missed</span>"
            },
            esc(&why)
        );
    }
    s.push_str("</tbody></table></div>");
    s
}

fn runs_table(e: &LoadedEntry) -> String {
    let runs = &e.result.runs;
    if runs.is_empty() {
        return String::new();
    }
    let mut s = format!(
        "<details class=\"runs\"><summary>All {} runs</summary><div class=\"table-scroll\">\
         <table class=\"runs\" id=\"runs\"><thead><tr><th>run</th><th>controller</th><th>ended</th>\
         <th>stability</th><th class=\"num\">K</th></tr></thead><tbody>",
        runs.len()
    );
    for r in runs {
        let _ = write!(
            s,
            "<tr class=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td></tr>",
            if r.stable { "pass" } else { "fail" },
            esc(&r.model.0.to_string()),
            esc(r.controller.key()),
            esc(run_ended(r.ended)),
            esc(&r.stability),
            num(r.k, 2)
        );
    }
    s.push_str("</tbody></table></div></details>");
    s
}

fn module_rows(role: &str, m: &ModuleDoc) -> String {
    format!(
        "<tr><th>{role}</th><td><code>{}</code></td><td>{}</td></tr>",
        esc(&m.source),
        match &m.sha256 {
            Some(h) => format!("<code class=\"sha\">{}</code>", esc(h)),
            None => "<span class=\"muted\">built in (no module)</span>".into(),
        }
    )
}

fn modules_section(e: &LoadedEntry) -> String {
    let entry = &e.result.entry;
    let mut s = String::from(
        "<table class=\"modules\" id=\"modules\"><thead><tr><th>controller</th><th>module</th>\
         <th>SHA-256</th></tr></thead><tbody>",
    );
    if entry.same_controller {
        s.push_str(&module_rows("R1 = R2", &entry.r1));
    } else {
        s.push_str(&module_rows("R1", &entry.r1));
        s.push_str(&module_rows("R2", &entry.r2));
    }
    s.push_str("</tbody></table>");
    match entry.source_url.as_deref() {
        Some(url) => match safe_http_url(url) {
            Some(url) => {
                let _ = write!(
                    s,
                    "<p>Source: <a class=\"source\" href=\"{u}\" rel=\"nofollow noopener noreferrer\">{u}</a></p>",
                    u = esc(url)
                );
            }
            None => {
                let _ = write!(
                    s,
                    "<p>Source: <span class=\"unsafe-url\">{}</span> <span class=\"muted\">(not \
                     linked: only http and https links are)</span></p>",
                    esc(url)
                );
            }
        },
        None => s.push_str("<p class=\"muted\">No source link given.</p>"),
    }
    s
}

/// The runs whose model satisfies `pick`, in the order given.
fn runs_of(traces: &Traces, pick: impl Fn(ModelId) -> bool) -> Vec<&RunTraceDoc> {
    traces.doc.runs.iter().filter(|r| pick(r.model.0)).collect()
}

/// A run's envelope of one signal: per bucket its minimum and maximum.
type Envelope = fn(&RunTraceDoc) -> (&[Option<f64>], &[Option<f64>]);

/// The plotted signals: key, title, y axis label, envelope.
const SIGNALS: [(&str, &str, &str, Envelope); 2] = [
    ("z", "Tool position z", "tool position z (mm)", |r| {
        (&r.tool_position_mm_min, &r.tool_position_mm_max)
    }),
    ("u", "Motor torque u", "motor torque u (Nm)", |r| {
        (&r.motor_torque_nm_min, &r.motor_torque_nm_max)
    }),
];

struct PlotGroup {
    /// The start of its plots' `data-plot` keys (`nom`, `m1`, …).
    key: &'static str,
    caption: String,
    /// What the plots' titles name.
    title: &'static str,
    runs: Vec<(String, usize)>,
    /// List every run's stability sentence (the margin runs), not only the unstable ones'.
    every_stability: bool,
}

/// The run document of a traced run.
fn run_doc(e: &LoadedEntry, model: ModelId, controller: Roles) -> Option<&RunDoc> {
    e.result
        .runs
        .iter()
        .find(|r| r.model.0 == model && r.controller == controller)
}

/// The stability sentences of runs, unstable ones in red with a badge; with `every` false only
/// the unstable ones (nothing when all are stable).
fn stability_notes(runs: &[(String, &RunDoc)], every: bool) -> String {
    let shown: Vec<&(String, &RunDoc)> = runs.iter().filter(|(_, r)| every || !r.stable).collect();
    if shown.is_empty() {
        return String::new();
    }
    let mut s = String::from("<ul class=\"stability\">");
    for (label, r) in shown {
        let (class, badge) = if r.stable {
            ("stable", "<span class=\"badge pass\">✓ stable</span>")
        } else {
            ("unstable", "<span class=\"badge fail\">✗ UNSTABLE</span>")
        };
        let _ = write!(
            s,
            "<li class=\"{class}\" data-run=\"{}\">{badge} <b>{}</b>: {}</li>",
            esc(&r.model.0.key()),
            esc(label),
            esc(&r.stability)
        );
    }
    s.push_str("</ul>");
    s
}

/// The margin runs' stability sentences, for an entry without traces (so without plots).
fn margin_run_notes(e: &LoadedEntry) -> String {
    let runs: Vec<(String, &RunDoc)> = e
        .result
        .runs
        .iter()
        .filter_map(|r| {
            margin_label(r.model.0).map(|what| (format!("{what} ({})", r.controller), r))
        })
        .collect();
    stability_notes(&runs, true)
}

fn plots_section(e: &LoadedEntry) -> String {
    let Some(traces) = &e.traces else {
        return format!(
            "<p class=\"note\">No traces were kept for this entry, so there are no plots.</p>{}",
            margin_run_notes(e)
        );
    };
    let label_runs =
        |runs: &[&RunTraceDoc], label: &dyn Fn(&RunTraceDoc) -> String| -> Vec<(String, usize)> {
            runs.iter()
                .map(|r| {
                    let i = traces
                        .doc
                        .runs
                        .iter()
                        .position(|x| std::ptr::eq(x, *r))
                        .expect("a run of traces");
                    (label(r), i)
                })
                .collect()
        };
    let nom = runs_of(traces, |m| m == ModelId::Nominal);
    let several_nom = nom.len() > 1;
    let mut m1 = runs_of(traces, |m| matches!(m, ModelId::M1(_)));
    m1.sort_by_key(|r| r.model.0);
    let mut m2 = runs_of(traces, |m| matches!(m, ModelId::M2(_)));
    m2.sort_by_key(|r| r.model.0);
    let margins = runs_of(traces, |m| margin_label(m).is_some());
    let several_margin_controllers = margins
        .iter()
        .map(|r| r.controller)
        .collect::<std::collections::HashSet<_>>()
        .len()
        > 1;
    let groups = [
        PlotGroup {
            key: "nom",
            caption: "M<sub>nom</sub>".into(),
            title: ModelSet::Nominal.label(),
            every_stability: false,
            runs: label_runs(&nom, &|r| {
                if several_nom {
                    r.controller.key().into()
                } else {
                    r.model.0.to_string()
                }
            }),
        },
        PlotGroup {
            key: "m1",
            caption: "M1, all ten models overlaid".into(),
            title: ModelSet::M1.label(),
            every_stability: false,
            runs: label_runs(&m1, &|r| member_label(r.model.0)),
        },
        PlotGroup {
            key: "m2",
            caption: "M2, all ten models overlaid".into(),
            title: ModelSet::M2.label(),
            every_stability: false,
            runs: label_runs(&m2, &|r| member_label(r.model.0)),
        },
        PlotGroup {
            key: "margins",
            caption: "stability margins: M<sub>nom</sub> with loop gain ×2.5 and with delay ×4 \
                      (tool position and motor torque; each run's stability verdict below)"
                .into(),
            title: "stability margins",
            every_stability: true,
            runs: label_runs(&margins, &|r| {
                let what = margin_label(r.model.0).unwrap_or_else(|| r.model.0.to_string());
                if several_margin_controllers {
                    format!("{} {what}", r.controller)
                } else {
                    what
                }
            }),
        },
    ];
    let mut s = if traces.timeline.is_standard() {
        String::from(
            "<p class=\"note\">Each band is the signal's minimum to maximum in every 50 ms, so peaks \
             and noise are kept. Dashed lines: the scoring windows of e1–e8; grey: 25–27 s, not \
             scored. Hover a band for its model.</p>",
        )
    } else {
        format!(
            "<p class=\"note\">Each band is the signal's minimum to maximum in every 50 ms, so peaks \
             and noise are kept. The runs are on the revealed secret scenario's clock ({:.2} s): \
             shaded amber, its {} quiet pauses before the phases; dashed lines: the scoring windows of \
             e1–e8, moved with the events they follow; grey: not scored. Hover a band for its \
             model, a pause for its times.</p>",
            traces.timeline.t_end_s,
            traces.timeline.pauses.len()
        )
    };
    for g in &groups {
        if g.runs.is_empty() {
            continue;
        }
        let _ = write!(s, "<h3>{}</h3>", g.caption);
        if g.key == "nom" {
            s.push_str(&crate::zoom::entry_link(e));
        }
        s.push_str("<div class=\"plots\">");
        for (signal, title, y_label, envelope) in SIGNALS {
            let bands: Vec<Band> = g
                .runs
                .iter()
                .enumerate()
                .map(|(k, (label, i))| {
                    let (min, max) = envelope(&traces.doc.runs[*i]);
                    Band {
                        label: label.clone(),
                        color: PALETTE[k % PALETTE.len()],
                        min,
                        max,
                    }
                })
                .collect();
            let key = format!("{}-{signal}", g.key);
            let plot = Plot {
                key: &key,
                title: format!("{title}, {}", g.title),
                y_label,
                bucket_s: traces.doc.bucket_s,
                column_px: if bands.len() > 2 { 2.0 } else { 1.0 },
                bands,
                timeline: &traces.timeline,
            };
            match plot::render(&plot) {
                Some(svg) => {
                    let _ = write!(s, "<figure class=\"plot-box\">{svg}</figure>");
                }
                None => {
                    let _ = write!(
                        s,
                        "<figure class=\"plot-box empty\"><p>{}: no values to plot.</p></figure>",
                        esc(&plot.title)
                    );
                }
            }
        }
        s.push_str("</div>");
        let notes: Vec<(String, &RunDoc)> = g
            .runs
            .iter()
            .filter_map(|(label, i)| {
                let t = &traces.doc.runs[*i];
                run_doc(e, t.model.0, t.controller).map(|r| (label.clone(), r))
            })
            .collect();
        s.push_str(&stability_notes(&notes, g.every_stability));
    }
    s
}

fn footer(e: &LoadedEntry, judge_version: &str) -> String {
    let (r, row) = (&e.result, &e.row);
    format!(
        "</main>\n<footer class=\"wrap\">Judged by armbench {} (this site: {}) on the {} with noise {}, \
         integrator {} and {} step(s) per sample. Data: <a href=\"../{DATA_DIR}/{}\">result</a>{}.{}</footer>\n</body>\n</html>\n",
        esc(&r.judge_version),
        esc(judge_version),
        integrity::scenario_html(&r.scenario),
        if r.options.noise { "on" } else { "off" },
        esc(r.options.integrator.key()),
        r.options.substeps,
        esc(&row.result_file),
        row.traces_file
            .as_ref()
            .map(|t| format!(", <a href=\"../{DATA_DIR}/{}\">traces</a>", esc(t)))
            .unwrap_or_default(),
        e.revealed
            .as_ref()
            .map(|r| format!(" {}{}", revealed_statement(&r.doc), revealed_fuel(&r.doc, &row.id)))
            .unwrap_or_default()
    )
}

/// What the reveal adds to an entry's fuel: the count over every call of `step`, the pauses'
/// samples included (the results and the table count at the benchmark's samples only, which
/// tell nothing of the pauses); empty when the reveal recorded none.
fn revealed_fuel(doc: &armbench_results::RevealDoc, id: &str) -> String {
    let Some(fuel) = doc.entries.iter().find(|v| v.id == id).and_then(|v| v.fuel_every_call) else {
        return String::new();
    };
    let parts: Vec<String> = [("R1", fuel.r1), ("R2", fuel.r2)]
        .into_iter()
        .filter_map(|(role, f)| {
            f.map(|f| {
                format!(
                    "{role} mean {} / max {} over {} calls",
                    grouped(f.mean_per_step.round().max(0.0) as u64),
                    grouped(f.max_per_step),
                    grouped(f.steps)
                )
            })
        })
        .collect();
    if parts.is_empty() {
        return String::new();
    }
    format!(
        " <span class=\"revealed-fuel\">Fuel per call of step over every call, the pauses' samples \
         included: {}.</span>",
        parts.join("; ")
    )
}

/// The line a revealed batch's pages carry: the secret was published, its SHA-256 is the
/// commitment the batch recorded, and every entry judged again gave its recorded figures.
pub(crate) fn revealed_statement(doc: &armbench_results::RevealDoc) -> String {
    let rejudged = doc.entries.iter().filter(|e| e.rejudged).count();
    format!(
        "<span class=\"revealed\" id=\"revealed\">Secret revealed and verified: its SHA-256 is the \
         commitment <code class=\"commitment\">{}</code> recorded before the deadline, and {} \
         entries judged again on the revealed scenario ({} pauses, noise seed {}) gave their \
         recorded K<sub>total</sub> bit for bit.</span>",
        esc(&doc.commitment_sha256),
        rejudged,
        doc.pauses.len(),
        doc.noise_seed
    )
}

/// One entry's page; `ranked_count` is the number of ranked entries in the batch, `comparison`
/// the example PID judged with the entry's options (or why there is none), `neighbours` the
/// ranked entries next to it with their comparison over the noise seeds.
pub fn entry_page(
    e: &LoadedEntry,
    ranked_count: usize,
    judge_version: &str,
    comparison: Comparison<'_>,
    neighbours: &Neighbours<'_>,
) -> String {
    let r = &e.result;
    let row = &e.row;
    let mut s = head(
        &format!("{} — armbench", r.entry.name),
        "../style.css",
        None,
    );
    s.push_str("<body class=\"entry\">\n");
    s.push_str(&top_bar("../index.html", "entry"));
    let _ = writeln!(
        s,
        "<main class=\"wrap\">\n<p class=\"back\"><a href=\"../index.html\">← Leaderboard</a> · \
         <a class=\"plant-link\" href=\"../{PLANT_PAGE}\">The plant: amplitude spectra of M_nom, M1 \
         and M2 (Figs. 4–6)</a></p>"
    );
    let _ = writeln!(s, "<h1>{}</h1>", esc(&r.entry.name));
    if let Some(team) = &r.entry.team {
        let _ = writeln!(s, "<p class=\"team\">{}</p>", esc(team));
    }
    s.push_str(&crate::lookalike::entry_part(e, neighbours.all));
    s.push_str("<div class=\"cards\">");
    let status = match (row.rank, r.verdict) {
        (Some(rank), _) => card(
            "rank",
            &format!("{rank} <small>of {ranked_count}</small>"),
            "status ok",
        ),
        // Valid, not ranked: a duplicate the organisers left out of the ranking.
        (None, Verdict::Valid) if row.duplicate_of.is_some() => card("not ranked", "duplicate", "status bad"),
        // Not ranked: the verdict's own words (requirement missed, disqualified, not judged).
        (None, v) => card("not ranked", &esc(v.label()), "status bad"),
    };
    s.push_str(&status);
    s.push_str(&card("K<sub>total</sub>", &num(r.k_total, 2), "main"));
    s.push_str(&card(
        "K<sub>nom</sub> <small>×0.6</small>",
        &num(r.k_nom, 2),
        "",
    ));
    s.push_str(&card(
        "K<sub>1</sub> <small>×1.0</small>",
        &num(r.k1, 2),
        "",
    ));
    s.push_str(&card(
        "K<sub>2</sub> <small>×0.3</small>",
        &num(r.k2, 2),
        "",
    ));
    s.push_str("</div>\n");
    // Why first: before any table, never collapsed.
    s.push_str(&explain::why_section(r));
    s.push_str(&integrity::flag_notice(r));
    if r.runs.is_empty() {
        // Never judged (the entry could not be loaded): nothing to tabulate or plot.
        s.push_str("<p class=\"note\">The entry was not judged, so it has no criteria, requirements or plots.</p>\n");
        s.push_str(&integrity::entry_section(e, neighbours));
        s.push_str("<section id=\"modules-section\"><h2>Modules</h2>");
        s.push_str(&modules_section(e));
        s.push_str("</section>\n");
        s.push_str(&footer(e, judge_version));
        return s;
    }
    s.push_str("<section id=\"criteria-section\"><h2>Criteria</h2>");
    s.push_str(&criteria_table(e));
    s.push_str(
        "<p class=\"note\">e1–e8: peak-to-peak tool position in the scoring windows; Ts1–Ts4: \
         settling times; T_NOISE: torque noise; T_MAX: peak torque; T_RMS: RMS torque net of \
         the 3.5 Nm load. K = 0.702 Σ α·criterion. Red: not below its limit.</p></section>\n",
    );
    s.push_str("<section id=\"breakdown-section\"><h2>Cost breakdown</h2>");
    s.push_str(&explain::breakdown_section(r, comparison));
    s.push_str("</section>\n");
    s.push_str(&integrity::entry_section(e, neighbours));
    s.push_str("<section id=\"plots-section\"><h2>Responses</h2>");
    s.push_str(&plots_section(e));
    s.push_str("</section>\n");
    s.push_str("<section id=\"analysis-section\"><h2>Loop analysis</h2>");
    s.push_str(&analysis_plots::analysis_section(r, &format!("../{PLANT_PAGE}")));
    s.push_str("</section>\n");
    s.push_str("<section id=\"requirements-section\"><h2>Requirements</h2>");
    s.push_str(&requirements_table(r));
    s.push_str("</section>\n");
    if r.sets.m1.models.is_some() || r.sets.m2.models.is_some() {
        s.push_str("<section id=\"models-section\"><h2>Criteria per model</h2>");
        s.push_str(&per_model_table(e, &r.sets.m1, ModelSet::M1));
        s.push_str(&per_model_table(e, &r.sets.m2, ModelSet::M2));
        s.push_str("</section>\n");
    }
    if !r.runs.is_empty() {
        s.push_str("<section id=\"runs-section\"><h2>Runs</h2>");
        s.push_str(&runs_table(e));
        s.push_str("</section>\n");
    }
    s.push_str("<section id=\"modules-section\"><h2>Modules</h2>");
    s.push_str(&modules_section(e));
    s.push_str("</section>\n");
    s.push_str(&footer(e, judge_version));
    s
}

/// The shared page of the plant's amplitude spectra (the same for every entry, so one page
/// rather than a copy on each); `figures` is [`analysis_plots::plant_figures`], computed once.
pub fn plant_page(figures: &str, judge_version: &str) -> String {
    let mut s = head("The plant — armbench", "style.css", None);
    s.push_str("<body class=\"plant\">\n");
    s.push_str(&top_bar("index.html", "the plant"));
    s.push_str(
        "<main class=\"wrap\">\n<p class=\"back\"><a href=\"index.html\">← Leaderboard</a></p>\n\
         <h1>The plant: amplitude spectra</h1>\n\
         <p class=\"lede\">The magnitude of motor acceleration per motor torque, \
         |s² Q<sub>m</sub>(s) / U(s)|, with the gear spring frozen at one slope (SPEC §1, §9), as \
         in the benchmark paper's Figures 4–6: M<sub>nom</sub> at its least and its most stiff \
         slope, and each model of M1 (small variations) and M2 (large variations) at its own \
         least and most stiff slope. At high frequency the curves tend to 1/J<sub>m</sub> \
         (46 dB), at low frequency to 1/(J<sub>m</sub> + J<sub>a1</sub> + J<sub>a2</sub> + \
         J<sub>a3</sub>); between them the arm's antiresonances and resonances. They depend on \
         the plant only, not on any entry.</p>\n",
    );
    s.push_str("<section id=\"spectra-section\">");
    s.push_str(figures);
    s.push_str("</section>\n");
    let _ = write!(
        s,
        "</main>\n<footer class=\"wrap\">Computed by armbench {} from the benchmark's model \
         tables.</footer>\n</body>\n</html>\n",
        esc(judge_version)
    );
    s
}
