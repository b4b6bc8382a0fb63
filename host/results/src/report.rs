//! The human-readable report, in the original judge's layout: per model set e1..e8, Ts1..Ts4,
//! torque noise, max and RMS torque and K; then K_total and the requirements.

use std::fmt::Write;

use armbench_core::criteria::{Criteria, Criterion};
use armbench_core::evaluation::{Evaluation, K_TOTAL_WEIGHTS, RequirementKind, SetScore, Verdict};
use armbench_core::model::ModelId;

/// How much the report shows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReportOptions {
    /// One row per model of M1 and M2 as well as their maxima.
    pub per_model: bool,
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
            let _ = writeln!(out, "  (not scored: a run did not complete)");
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
pub fn render(entry: &str, evaluation: &Evaluation, options: ReportOptions) -> String {
    let mut out = String::new();
    let o = evaluation.options;
    let _ = writeln!(
        out,
        "armbench {} — flexible-arm benchmark: {entry}\nmeasurement noise {}, {} RK4 sub-step(s) per sample\n",
        crate::JUDGE_VERSION,
        if o.noise { "on" } else { "off" },
        o.substeps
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
    }
    if let Some(d) = &evaluation.disqualification {
        let _ = writeln!(out, "\nDisqualified: {d}");
    }
    for (role, fuel) in [("R1", evaluation.fuel_r1), ("R2", evaluation.fuel_r2)] {
        if let Some(f) = fuel {
            let _ = writeln!(
                out,
                "Fuel per step, {role}: mean {:.1}, max {} (over {} steps)",
                f.mean_fuel(),
                f.max_fuel,
                f.steps
            );
        }
    }
    let verdict = match evaluation.verdict {
        Verdict::Valid => "valid: every requirement met".to_string(),
        Verdict::RequirementMissed => {
            format!("not valid: {} requirement(s) missed", evaluation.failed_requirements().count())
        }
        other => other.label().to_string(),
    };
    let _ = writeln!(out, "\nVerdict: {verdict}");
    out
}
