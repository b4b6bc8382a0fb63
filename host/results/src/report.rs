//! The human-readable report, in the original judge's layout: per model set e1..e8, Ts1..Ts4,
//! torque noise, max and RMS torque and K; then K_total and the requirements.

use std::fmt::Write;

use armbench_core::criteria::{Criteria, Criterion};
use armbench_core::evaluation::{Evaluation, K_TOTAL_WEIGHTS, RequirementKind, SetScore, Verdict};
use armbench_core::model::ModelId;
use armbench_core::secret::ScenarioKind;

use crate::sanitise::{self, MAX_REASON_CHARS, TextBudget};

/// How much the report shows.
#[derive(Debug, Clone, Copy, Default)]
pub struct ReportOptions<'a> {
    /// One row per model of M1 and M2 as well as their maxima.
    pub per_model: bool,
    /// The example PID judged alike, to show the differences from it.
    pub example: Option<&'a Evaluation>,
}

fn header(out: &mut String) {
    let _ = write!(out, "{:<14}", "");
    for c in Criterion::ALL {
        let _ = write!(out, "{:>8}", c.heading());
    }
    let _ = writeln!(out, "{:>8}", "K");
}

fn row(out: &mut String, label: &str, criteria: Option<&Criteria>) {
    let _ = write!(out, "{label:<14}");
    match criteria {
        Some(c) => {
            for k in Criterion::ALL {
                let _ = write!(out, "{:>8.2}", c[k]);
            }
            let _ = writeln!(out, "{:>8.1}", c.cost());
        }
        None => {
            let _ = writeln!(out, "  (not scored: a run did not complete, see below)");
        }
    }
}

fn set_rows(out: &mut String, label: &str, score: &SetScore, options: ReportOptions) {
    row(out, label, score.worst.as_ref());
    if options.per_model && score.models.len() > 1 {
        for (id, c) in ModelId::all_of(score.set).into_iter().zip(&score.models) {
            row(out, &format!("  {id}"), c.as_ref());
        }
    }
}

fn figure(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.1}"))
}

/// Renders the report. `entry` is a one-line description of what was judged.
///
/// Every text that may quote the entry (the description, which names its files, and each
/// fault, which names the module's function) is [sanitised](sanitise::one_line), cut to a
/// reason's length and drawn from one budget of
/// [`MAX_JUDGEMENT_TEXT_CHARS`](sanitise::MAX_JUDGEMENT_TEXT_CHARS): however many runs fail,
/// the report holds at most [`MAX_JUDGEMENT_TEXT_BYTES`](sanitise::MAX_JUDGEMENT_TEXT_BYTES)
/// of the entry's text.
pub fn render(entry: &str, evaluation: &Evaluation, options: ReportOptions) -> String {
    let mut out = String::new();
    let mut quoted = TextBudget::new(sanitise::MAX_JUDGEMENT_TEXT_CHARS);
    let entry = quoted.quote(entry, MAX_REASON_CHARS);
    let o = evaluation.options;
    let _ = writeln!(
        out,
        "armbench {} — flexible-arm benchmark: {entry}\nmeasurement noise {}, {}\n",
        crate::JUDGE_VERSION,
        match (&evaluation.scenario, o.noise, o.noise_seed) {
            (ScenarioKind::Secret { commitment_sha256 }, _, _) => {
                format!("on; secret scenario (its own noise and pauses), commitment SHA-256 {commitment_sha256}")
            }
            (_, false, _) => "off".to_string(),
            (_, true, armbench_core::noise::BENCHMARK_SEED) => "on".to_string(),
            (_, true, seed) => format!("on, seed {seed} (not the benchmark's 2004: not comparable with the leaderboard)"),
        },
        match o.integrator {
            armbench_core::evaluation::Integrator::Exact => "plant integrated exactly per gear-spring segment".to_string(),
            armbench_core::evaluation::Integrator::Rk4 => format!("plant integrated with RK4, {} sub-step(s) per sample", o.substeps),
        }
    );
    header(&mut out);
    set_rows(&mut out, "M_nom", &evaluation.nominal, options);
    if let Some(r2) = &evaluation.r2_nominal {
        set_rows(&mut out, "M_nom (R2)", r2, options);
    }
    set_rows(&mut out, "M1 (max)", &evaluation.m1, options);
    set_rows(&mut out, "M2 (max)", &evaluation.m2, options);

    let (a, b, c) = K_TOTAL_WEIGHTS;
    let _ = writeln!(
        out,
        "\nK_nom = {}   K1 = {}   K2 = {}   K_total = {a} K_nom + {b} K1 + {c} K2 = {}",
        figure(evaluation.k_nom()),
        figure(evaluation.k1()),
        figure(evaluation.k2()),
        figure(evaluation.k_total()),
    );

    breakdown(&mut out, evaluation);
    where_section(&mut out, evaluation);
    if let Some(example) = options.example {
        versus(&mut out, evaluation, example);
    }
    incomplete_runs(&mut out, evaluation, &mut quoted);

    let _ = writeln!(out, "\nRequirements");
    for r in &evaluation.requirements {
        let stable = r.kind == RequirementKind::Stable;
        let unit = if stable { "mm p-p" } else { r.kind.unit() };
        let value = r.value.map_or("none".into(), |v| {
            if stable { format!("{v:.2e}") } else { format!("{v:.4}") }
        });
        let _ = writeln!(
            out,
            "  [{}] {:<6} {:<22} {:<8} {:>10} < {:<6} {:<7} worst: {}",
            if r.passed { "pass" } else { "FAIL" },
            r.controller.to_string(),
            r.scope.label(),
            r.kind.key(),
            value,
            r.limit,
            unit,
            r.model
        );
        // A failed stability row says why in words: "torque limit cycle held by the clamp …".
        if let (true, false, Some(detail)) = (stable, r.passed, &r.detail) {
            let _ = writeln!(out, "         {detail}");
        }
    }
    margins_section(&mut out, evaluation, &mut quoted);
    integrity_section(&mut out, evaluation);
    if let Some(d) = &evaluation.disqualification {
        let _ = writeln!(out, "\nDisqualified: {}", quoted.quote(&d.to_string(), MAX_REASON_CHARS));
    }
    for (role, fuel) in [("R1", evaluation.fuel_r1), ("R2", evaluation.fuel_r2)] {
        if let Some(f) = fuel {
            let _ = writeln!(
                out,
                "Fuel per step, {role}: mean {:.1}, max {} (over {} steps)",
                f.benchmark_mean_fuel(),
                f.max_fuel,
                f.benchmark_steps()
            );
        }
    }
    let verdict = match evaluation.verdict {
        Verdict::Valid => "valid: every requirement met".to_string(),
        Verdict::RequirementMissed => {
            // The first failure by cause: an instability before the settling times it spoils.
            let failed = evaluation.failed_requirements_by_cause();
            let first = failed.first().map(|r| match (&r.kind, &r.detail) {
                (RequirementKind::Stable, Some(detail)) => format!("{} unstable on {}: {detail}", r.controller, r.scope),
                _ => format!("{} {} on {} ({})", r.controller, r.kind.key(), r.scope, r.model),
            });
            match first {
                Some(first) => format!(
                    "not valid: {} requirement(s) missed, first by cause: {}",
                    failed.len(),
                    sanitise::one_line(&first, MAX_REASON_CHARS)
                ),
                None => "not valid".to_string(),
            }
        }
        other => other.label().to_string(),
    };
    let _ = writeln!(out, "\nVerdict: {verdict}");
    out
}

/// The linear analysis: how each controller was identified, its margins on M_nom at the least
/// and the most stiff gear slope, and the worst over every other model and slope.
fn margins_section(out: &mut String, evaluation: &Evaluation, quoted: &mut TextBudget) {
    use armbench_core::identification::Identification;
    use armbench_core::margins::MarginRow;
    if !evaluation.options.margins {
        let _ = writeln!(out, "\nLoop margins not computed (cost-only mode, --fast)");
        return;
    }
    if evaluation.analysis.is_empty() {
        return;
    }
    let _ = writeln!(out, "\nLoop margins (SPEC §9, the controller identified by probing; reported, not part of the verdict)");
    let show = |v: Option<f64>, scale: f64, digits: usize| v.map_or("inf".to_string(), |v| format!("{:.digits$}", v * scale));
    for (roles, analysis) in &evaluation.analysis {
        match &analysis.identification {
            Identification::Linear(c) => {
                let _ = writeln!(out, "  {roles}: linear, order {} (fit error {:.1e})", c.model.order(), c.fit_error);
            }
            Identification::NotLinear { reason } => {
                let _ = writeln!(out, "  {roles}: not linear near rest, no margins: {reason}");
                continue;
            }
            Identification::NotIdentified { reason } => {
                let _ = writeln!(out, "  {roles}: not identified, no margins: {reason}");
                continue;
            }
            Identification::Failed(fault) => {
                let _ = writeln!(out, "  {roles}: probing failed, no margins: {}", quoted.quote(&fault.to_string(), MAX_REASON_CHARS));
                continue;
            }
        }
        let line = |out: &mut String, label: &str, rows: &[&MarginRow]| {
            let stable = rows.iter().filter(|r| r.margins.closed_loop_stable).count();
            let m = |f: fn(&MarginRow) -> Option<f64>, worst_is_min: bool| {
                let values: Vec<Option<f64>> = rows.iter().filter(|r| r.margins.closed_loop_stable).map(|r| f(r)).collect();
                // None is infinite: the best for a margin.
                let finite = values.iter().flatten().copied();
                if worst_is_min { finite.reduce(f64::min) } else { finite.reduce(f64::max) }
            };
            let _ = writeln!(
                out,
                "    {label:<38} GM {:>6}  PM {:>6}°  DM {:>6} ms  Ms {:>5}  closed loop stable {stable}/{}",
                show(m(|r| r.margins.gain_margin, true), 1.0, 2),
                show(m(|r| r.margins.phase_margin_deg, true), 1.0, 1),
                show(m(|r| r.margins.delay_margin_s, true), 1e3, 2),
                show(m(|r| r.margins.sensitivity_peak, false), 1.0, 2),
                rows.len(),
            );
        };
        let nominal: Vec<&MarginRow> = analysis.margins.iter().filter(|r| r.model == ModelId::Nominal).collect();
        for row in [nominal.first(), nominal.last()].into_iter().flatten() {
            line(out, &format!("M_nom, slope {:.1} Nm/rad", row.margins.spring_slope_nm_per_rad), &[row]);
        }
        for model in [ModelId::GainMargin, ModelId::DelayMargin] {
            let rows: Vec<&MarginRow> = analysis.margins.iter().filter(|r| r.model == model).collect();
            if !rows.is_empty() {
                line(out, &format!("{model} (worst slope)"), &rows);
            }
        }
        for set in [armbench_core::model::ModelSet::M1, armbench_core::model::ModelSet::M2] {
            let rows: Vec<&MarginRow> = analysis.margins.iter().filter(|r| r.model.set() == set && r.model != ModelId::Nominal).collect();
            if !rows.is_empty() {
                line(out, &format!("{} (worst model and slope)", set.label()), &rows);
            }
        }
    }
}

/// What each criterion costs in each set, and its share of the set's K: what to improve.
fn breakdown(out: &mut String, evaluation: &Evaluation) {
    let sets: Vec<(&str, &SetScore)> = [("M_nom", Some(&evaluation.nominal)), ("M1 (max)", Some(&evaluation.m1)), ("M2 (max)", Some(&evaluation.m2))]
        .into_iter()
        .filter_map(|(l, s)| s.map(|s| (l, s)))
        .filter(|(_, s)| s.worst.is_some())
        .collect();
    if sets.is_empty() {
        return;
    }
    let _ = writeln!(out, "\nCost per criterion, 0.702 · weight · value (and its share of the set's K; definitions: docs/benchmark.md §5)");
    header(out);
    let _ = write!(out, "{:<14}", "weight");
    for c in Criterion::ALL {
        let _ = write!(out, "{:>8}", c.weight());
    }
    let _ = writeln!(out);
    for (label, score) in sets {
        let worst = score.worst.expect("filtered");
        let contributions = worst.contributions();
        let shares = worst.shares();
        let _ = write!(out, "{label:<14}");
        for c in Criterion::ALL {
            let _ = write!(out, "{:>8.2}", contributions[c]);
        }
        let _ = writeln!(out, "{:>8.1}", worst.cost());
        let _ = write!(out, "{:<14}", "  share");
        for c in Criterion::ALL {
            let _ = write!(out, "{:>7.1}%", shares[c] * 100.0);
        }
        let _ = writeln!(out);
    }
}

/// Where each set's figure of each criterion came from: the model (for M1 and M2, the one of
/// the ten that gave the maximum) and when, on the benchmark's clock: what to look for in the
/// traces.
fn where_section(out: &mut String, evaluation: &Evaluation) {
    let sets: Vec<(&str, &SetScore)> = [("M_nom", &evaluation.nominal), ("M1 (max)", &evaluation.m1), ("M2 (max)", &evaluation.m2)]
        .into_iter()
        .filter(|(_, s)| s.worst_at.is_some())
        .collect();
    if sets.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "\nWhen each figure happened, s on the benchmark's clock, and on which model (e: its two extremes; \
         Ts: the event and the settling; T_NOISE: its worst window's extremes; T_MAX: the peak)"
    );
    let mut line = format!("{:<14}", "");
    for (label, _) in &sets {
        line += &format!("{label:<26}");
    }
    let _ = writeln!(out, "{}", line.trim_end());
    for c in Criterion::ALL {
        let mut line = format!("{:<14}", c.heading());
        for (_, score) in &sets {
            let w = score.worst_at.as_ref().expect("filtered")[c as usize];
            let when = if w.span.from_s == w.span.to_s {
                format!("{:.4}", w.span.from_s)
            } else {
                format!("{:.4}–{:.4}", w.span.from_s, w.span.to_s)
            };
            let cell = if score.set == armbench_core::model::ModelSet::Nominal { when } else { format!("{} {when}", w.model) };
            line += &format!("{cell:<26}");
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
}

/// The differences from the example PID: per set its K and this entry's, and per criterion the
/// change of the contribution (negative: better than the example).
fn versus(out: &mut String, evaluation: &Evaluation, example: &Evaluation) {
    let Some(doc) = crate::VersusDoc::of(evaluation, example) else { return };
    let _ = writeln!(
        out,
        "\nVersus the example PID judged alike (contribution of each criterion minus the example's; negative is better)"
    );
    header(out);
    let sets = [
        ("M_nom", &evaluation.nominal, &example.nominal, doc.delta_contributions.nom),
        ("M1 (max)", &evaluation.m1, &example.m1, doc.delta_contributions.m1),
        ("M2 (max)", &evaluation.m2, &example.m2, doc.delta_contributions.m2),
    ];
    for (label, mine, theirs, delta) in sets {
        let Some(delta) = delta else { continue };
        let _ = write!(out, "{label:<14}");
        for c in Criterion::ALL {
            let _ = write!(out, "{:>+8.2}", delta[c]);
        }
        let (a, b) = (mine.k.unwrap_or(f64::NAN), theirs.k.unwrap_or(f64::NAN));
        let _ = writeln!(out, "{:>+8.1}", a - b);
    }
    if let (Some(d), Some(k)) = (doc.delta_k_total, doc.example_k_total) {
        let _ = writeln!(out, "K_total {:+.1} against the example PID's {k:.1}", d);
    }
}

/// Every run that did not run to the end, with why: a set without a score says no more.
fn incomplete_runs(out: &mut String, evaluation: &Evaluation, quoted: &mut TextBudget) {
    use armbench_core::closed_loop::RunEnd;
    let incomplete: Vec<_> = evaluation.runs.iter().filter(|r| r.end != RunEnd::Completed).collect();
    if incomplete.is_empty() {
        return;
    }
    let _ = writeln!(out, "\nRuns that did not complete");
    for r in incomplete {
        let why = match &r.end {
            RunEnd::ControllerFailed { sample, fault } => match sample {
                Some(k) => format!("the controller failed at sample {k}: {}", quoted.quote(&fault.to_string(), MAX_REASON_CHARS)),
                None => format!("the controller failed before the run: {}", quoted.quote(&fault.to_string(), MAX_REASON_CHARS)),
            },
            _ => r.stability.to_string(),
        };
        let _ = writeln!(out, "  {} on {}: {why}", r.roles, r.model);
    }
}

/// The audit and the noise spread, when judged.
fn integrity_section(out: &mut String, evaluation: &Evaluation) {
    if let Some(spread) = &evaluation.noise_spread {
        let _ = writeln!(out, "\nNoise spread over {} more seeds (95 % interval: where one more seed's figure falls)", spread.seeds.len());
        for (name, s) in [("K_total", spread.k_total), ("K_nom", spread.k_nom), ("K1", spread.k1), ("K2", spread.k2)] {
            match s {
                Some(s) => {
                    let _ = writeln!(
                        out,
                        "  {name:<8} mean {:>7.2}  std {:>5.2} ({:.2} %)  min–max {:.2}–{:.2}  interval {:.2}–{:.2}",
                        s.mean,
                        s.std,
                        100.0 * s.std / s.mean,
                        s.min,
                        s.max,
                        s.interval.0,
                        s.interval.1
                    );
                }
                None => {
                    let _ = writeln!(out, "  {name:<8} (a run did not complete on some seed)");
                }
            }
        }
    }
    if evaluation.options.audit {
        let _ = writeln!(out, "\nAudit (knowledge of the published schedule or noise; a flag is for review, not a verdict)");
        match &evaluation.audit {
            None => {
                let _ = writeln!(out, "  not audited: the entry has no K_total");
            }
            Some(audit) => {
                for t in &audit.tests {
                    let value = t.value.map_or("none".into(), |v| format!("{:.3} %", 100.0 * v));
                    let _ = writeln!(
                        out,
                        "  [{}] {:<16} {:>10} <= {:.3} %   {}",
                        if t.passed { "pass" } else { "FLAG" },
                        t.name,
                        value,
                        100.0 * t.limit,
                        t.detail
                    );
                }
                if audit.flagged {
                    let _ = writeln!(out, "  flagged for the organisers to review");
                }
            }
        }
    }
}
