//! `armbench model`: the judge's plant, linearised at every gear-spring slope, for contestants to
//! design against (issue 14). The document is `armbench_results::ModelDoc` (schema
//! `armbench-model/v1`); `docs/plant-model.md` explains it and loads it into python-control,
//! MATLAB and Julia. Without `--json` a readable summary: slopes, modes, the delay.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use armbench::exit_code;
use armbench::model::{ModelId, ModelSet};
use armbench::output::ModelDoc;
use armbench::output::model_doc::{DelayDoc, ModelPlantDoc};

#[derive(Args)]
pub struct ModelArgs {
    /// Print the JSON document (schema armbench-model/v1) instead of the summary.
    #[arg(long)]
    json: bool,
    /// Which model: a label (`M_nom`, `M1 #3`, `M_nom, delay x4`), a key (`nom`, `m1.3`,
    /// `nom.gain_x2.5`), a set (`M1`, `M2`), or `all` (M_nom, its two margin variants, M1, M2).
    #[arg(long, value_name = "NAME", default_value = "all")]
    model: String,
    /// Write the output (JSON or summary) to FILE instead of standard output.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// The models `name` stands for (see [`ModelArgs::model`]).
pub fn models_named(name: &str) -> Option<Vec<ModelId>> {
    match name {
        "all" => Some(ModelId::all().collect()),
        "M1" | "m1" => Some(ModelId::all_of(ModelSet::M1)),
        "M2" | "m2" => Some(ModelId::all_of(ModelSet::M2)),
        _ => ModelId::from_label(name).or_else(|| ModelId::from_key(name)).map(|m| vec![m]),
    }
}

pub fn run(args: ModelArgs) -> Result<i32> {
    let Some(models) = models_named(&args.model) else {
        bail!(
            "unknown model `{}` (known: M_nom, \"M_nom, loop gain x2.5\", \"M_nom, delay x4\", \
             \"M1 #1\" … \"M2 #10\", their keys nom, nom.gain_x2.5, nom.delay_x4, m1.1 … m2.10, \
             the sets M1 and M2, or all)",
            args.model
        );
    };
    let doc = ModelDoc::new(&models);
    let text = if args.json {
        serde_json::to_string(&doc).context("encoding the model")? + "\n"
    } else {
        summary(&doc)
    };
    match &args.out {
        None => print!("{text}"),
        Some(path) => {
            if let Err(e) = std::fs::write(path, &text) {
                eprintln!("armbench: the model could not be written to {}: {e}", path.display());
                return Ok(exit_code::OUTPUT_NOT_WRITTEN);
            }
        }
    }
    Ok(exit_code::VALID)
}

/// `Td 0.5 ms = 1 sample: y_k = qm(t_k-1)`.
fn delay_text(d: &DelayDoc) -> String {
    let i = d.whole_samples;
    let term = |age: u32| if age == 0 { "qm(t_k)".to_string() } else { format!("qm(t_k-{age})") };
    let reading = if d.fraction == 0.0 {
        term(i)
    } else {
        format!("{} {} + {} {}", fmt_g(1.0 - d.fraction), term(i), fmt_g(d.fraction), term(i + 1))
    };
    let unit = if d.samples == 1.0 { "sample" } else { "samples" };
    format!("Td {} ms = {} {unit}: y_k = {reading}", fmt_g(d.td_s * 1e3), fmt_g(d.samples))
}

/// A number with 4 significant digits, without trailing zeros.
fn fmt_g(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

fn model_summary(out: &mut String, m: &ModelPlantDoc) {
    let _ = writeln!(
        out,
        "{} ({}): loop gain {}, {} ({} delay state{})",
        m.label,
        m.model,
        fmt_g(m.loop_gain),
        delay_text(&m.measurement_delay),
        m.measurement_delay.states,
        if m.measurement_delay.states == 1 { "" } else { "s" },
    );
    for s in &m.slopes {
        let range = match s.deflection_to_rad {
            Some(to) => format!("{}..{}", fmt_g(s.deflection_from_rad), fmt_g(to)),
            None => format!(">= {}", fmt_g(s.deflection_from_rad)),
        };
        let real: Vec<String> = s.poles.iter().filter(|p| p.im == 0.0).map(|p| fmt_g(p.re)).collect();
        let modes: Vec<String> = s
            .poles
            .iter()
            .filter(|p| p.im > 0.0)
            .map(|p| format!("{} Hz (damping {})", fmt_g(p.natural_frequency_hz), fmt_g(p.damping.unwrap_or(0.0))))
            .collect();
        let _ = writeln!(
            out,
            "  slope {:>7} Nm/rad, segment {} (|qm-qa1| {range} rad): real poles {} 1/s; modes {}",
            fmt_g(s.spring_slope_nm_per_rad),
            s.segment,
            real.join(", "),
            modes.join(", "),
        );
    }
}

/// The readable summary of a model document.
pub fn summary(doc: &ModelDoc) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "The plant frozen at each gear-spring slope (armbench model --json for the matrices: A, B, \
         C, E, the 0.5 ms zero-order-hold model, the delay states, frequency responses).\n\
         B and every response per torque are per Nm of controller torque, i.e. include the loop gain.\n"
    );
    for m in &doc.models {
        model_summary(&mut out, m);
    }
    out
}
