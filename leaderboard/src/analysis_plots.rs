//! The linear analysis drawn: the plant's amplitude spectra (the benchmark paper's Figures 4–6,
//! one shared page), and per entry each identified controller's Bode plot, its loop's Nyquist
//! plot on M_nom with the margins marked, and the table of margins per model.
//!
//! This module only draws. The curves are the core's responses on the core's log-frequency
//! grid ([`armbench_core::frequency_response`]), of the core's models and the result
//! document's identified state spaces; the margins are the document's figures, never
//! recomputed, so the page shows what the judge found. What is chosen here is what a plot
//! shows: its frequency range, how densely it is sampled, which slopes.

use std::fmt::Write as _;

use armbench_core::evaluation::{ControllerRole, Roles};
use armbench_core::frequency_response::{
    controller_response, log_frequency_grid_hz, loop_response, plant_motor_acceleration_response,
};
use armbench_core::identification::{DiscreteStateSpace, MAX_ORDER};
use armbench_core::linearisation::LinearPlant;
use armbench_core::margins::NYQUIST_HZ;
use armbench_core::model::{ModelId, ModelSet};
use armbench_results::{ControllerDoc, MarginDoc, ResultDoc, StateSpaceDoc};

use crate::freq_plot::{
    Curve, LegendItem, LogPlot, Nyquist, NyquistCurve, Panel, render_log, render_nyquist,
};
use crate::html::{esc, num};
use crate::plot::PALETTE;

/// The shared page of the plant's spectra, beside `index.html`.
pub const PLANT_PAGE: &str = "plant.html";

/// The spectra's frequency range, Hz (the paper's figures: 1–500 Hz).
const SPECTRUM_HZ: (f64, f64) = (1.0, 500.0);
/// The controllers' Bode plots, Hz: up to the Nyquist frequency.
const BODE_HZ: (f64, f64) = (0.1, NYQUIST_HZ);
/// Dense grids, thinned when drawn.
const SPECTRUM_POINTS: usize = 1200;
const BODE_POINTS: usize = 800;
const NYQUIST_POINTS: usize = 4000;
/// The Nyquist curve starts here (far outside the view for any loop with an integrator).
const NYQUIST_FROM_HZ: f64 = 0.01;

/// `v` with `digits` significant digits (frequencies: 2.21, 38.5, 412).
fn sig(v: f64, digits: usize) -> String {
    if !v.is_finite() || v == 0.0 {
        return num(Some(v), 0);
    }
    let decimals = (digits as i32 - 1 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// A gear-spring slope as the page writes it: `16.7`, `100.0`.
fn slope_text(k: f64) -> String {
    format!("{k:.1}")
}

// ---- the plant (shared page) ----

/// The model frozen at its least and its most stiff gear-spring slope.
fn extreme_plants(model: ModelId) -> (LinearPlant, LinearPlant) {
    let mut plants = LinearPlant::at_every_slope(&model.parameters());
    let stiffest = plants.pop().expect("a spring has slopes");
    let least = plants
        .into_iter()
        .next()
        .unwrap_or_else(|| stiffest.clone());
    (least, stiffest)
}

/// `|motor acceleration / torque|` in dB re 1 (rad/s²)/Nm.
fn spectrum(plant: &LinearPlant) -> Vec<(f64, f64)> {
    let grid = log_frequency_grid_hz(SPECTRUM_HZ.0, SPECTRUM_HZ.1, SPECTRUM_POINTS);
    plant_motor_acceleration_response(plant, &grid).magnitude_db()
}

const SPECTRUM_Y: &str = "|s² Qm / U| (dB)";

fn slope_range(plants: &[&LinearPlant]) -> String {
    let (lo, hi) = plants
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (
                lo.min(p.spring_slope_nm_per_rad),
                hi.max(p.spring_slope_nm_per_rad),
            )
        });
    if (hi - lo).abs() < 0.05 {
        format!("{} Nm/rad", slope_text(lo))
    } else {
        format!("{}–{} Nm/rad", slope_text(lo), slope_text(hi))
    }
}

/// The figure of one model set: M_nom's two slopes in one panel; M1's and M2's ten models in
/// two panels, least stiff and stiffest.
fn set_figure(set: ModelSet, figure: u32) -> String {
    let models = ModelId::all_of(set);
    let plants: Vec<(ModelId, LinearPlant, LinearPlant)> = models
        .iter()
        .map(|&m| {
            let (a, b) = extreme_plants(m);
            (m, a, b)
        })
        .collect();
    let key = format!(
        "spectrum-{}",
        set.label().to_ascii_lowercase().replace('_', "-")
    );
    let plot = if set == ModelSet::Nominal {
        let (_, least, stiffest) = &plants[0];
        let curve = |p: &LinearPlant, color, dashed, what: &str| Curve {
            label: format!("{what}: {} Nm/rad", slope_text(p.spring_slope_nm_per_rad)),
            color,
            dashed,
            points: spectrum(p),
        };
        let curves = vec![
            curve(least, PALETTE[0], false, "least stiff"),
            curve(stiffest, PALETTE[2], true, "stiffest"),
        ];
        let legend = curves
            .iter()
            .map(|c| LegendItem {
                label: c.label.clone(),
                color: c.color,
                dashed: c.dashed,
            })
            .collect();
        LogPlot {
            key: &key,
            title: format!("Fig. {figure}: M_nom, motor acceleration per torque"),
            f_min_hz: SPECTRUM_HZ.0,
            f_max_hz: SPECTRUM_HZ.1,
            panels: vec![Panel {
                subtitle: "the gear spring frozen at its least and its most stiff slope; \
                           dB re 1 (rad/s²)/Nm"
                    .into(),
                y_label: SPECTRUM_Y.into(),
                curves,
                references: vec![],
                marks: vec![],
                step_multiple: None,
            }],
            legend,
        }
    } else {
        let panel = |stiff: bool| {
            let chosen: Vec<&LinearPlant> = plants
                .iter()
                .map(|(_, a, b)| if stiff { b } else { a })
                .collect();
            Panel {
                subtitle: format!(
                    "{} slope of each model ({}); dB re 1 (rad/s²)/Nm",
                    if stiff { "stiffest" } else { "least stiff" },
                    slope_range(&chosen)
                ),
                y_label: SPECTRUM_Y.into(),
                curves: plants
                    .iter()
                    .zip(&chosen)
                    .enumerate()
                    .map(|(i, ((m, _, _), p))| Curve {
                        label: format!("{m}, {} Nm/rad", slope_text(p.spring_slope_nm_per_rad)),
                        color: PALETTE[i % PALETTE.len()],
                        dashed: stiff,
                        points: spectrum(p),
                    })
                    .collect(),
                references: vec![],
                marks: vec![],
                step_multiple: None,
            }
        };
        LogPlot {
            key: &key,
            title: format!(
                "Fig. {figure}: {}, motor acceleration per torque",
                set.label()
            ),
            f_min_hz: SPECTRUM_HZ.0,
            f_max_hz: SPECTRUM_HZ.1,
            panels: vec![panel(false), panel(true)],
            legend: models
                .iter()
                .enumerate()
                .map(|(i, _)| LegendItem {
                    label: format!("#{}", i + 1),
                    color: PALETTE[i % PALETTE.len()],
                    dashed: false,
                })
                .collect(),
        }
    };
    match render_log(&plot) {
        Some(svg) => format!("<figure class=\"plot-box\">{svg}</figure>"),
        None => String::new(),
    }
}

/// The three figures of the plant page, HTML. They depend on the plant only: computed once
/// per site.
pub fn plant_figures() -> String {
    let mut s = String::new();
    s.push_str("<div class=\"plots spectra\">");
    s.push_str(&set_figure(ModelSet::Nominal, 4));
    s.push_str(&set_figure(ModelSet::M1, 5));
    s.push_str(&set_figure(ModelSet::M2, 6));
    s.push_str("</div>");
    s
}

// ---- a controller (entry pages) ----

/// The document's state space as the core's model, if it is well formed (square, matching,
/// finite, not above the identification's largest order): a result file is read from disk.
fn state_space(doc: &StateSpaceDoc) -> Option<DiscreteStateSpace> {
    let n = doc.b.len();
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let ok = n <= MAX_ORDER
        && doc.c.len() == n
        && doc.a.len() == n
        && doc.a.iter().all(|row| row.len() == n && finite(row))
        && finite(&doc.b)
        && finite(&doc.c)
        && doc.d.is_finite();
    ok.then(|| doc.to_model())
}

/// A slug for ids: `r1`, `r2`, `r1-r2`.
fn role_slug(roles: Roles) -> String {
    roles.key().to_ascii_lowercase().replace('=', "-")
}

/// Which runs a controller's analysis covers, in words.
fn role_scope(roles: Roles) -> &'static str {
    match roles {
        Roles::Both => "R1 = R2: every model",
        Roles::Only(ControllerRole::R1) => "R1: M_nom and its two margin runs",
        Roles::Only(ControllerRole::R2) => "R2: every model",
    }
}

/// The Bode plot of `K = −C`, the controller from `e = −y` to `u`.
fn bode(key: &str, title: String, model: &DiscreteStateSpace) -> Option<String> {
    let k = controller_response(model, &log_frequency_grid_hz(BODE_HZ.0, BODE_HZ.1, BODE_POINTS));
    let (magnitude, phase) = (k.magnitude_db(), k.phase_unwrapped_deg());
    let curve = |points| Curve {
        label: "K = −C".into(),
        color: PALETTE[0],
        dashed: false,
        points,
    };
    render_log(&LogPlot {
        key,
        title,
        f_min_hz: BODE_HZ.0,
        f_max_hz: BODE_HZ.1,
        panels: vec![
            Panel {
                subtitle: "magnitude |K|".into(),
                y_label: "|K| (dB re 1 Nm/rad)".into(),
                curves: vec![curve(magnitude)],
                references: vec![0.0],
                marks: vec![],
                step_multiple: None,
            },
            Panel {
                subtitle: "phase of K".into(),
                y_label: "arg K (°)".into(),
                curves: vec![curve(phase)],
                references: vec![0.0],
                marks: vec![],
                step_multiple: Some(45.0),
            },
        ],
        legend: vec![],
    })
}

/// The margins' words for one frozen-slope loop, for the Nyquist plot's side panel.
fn margin_notes(m: &MarginDoc) -> Vec<String> {
    if m.closed_loop_stable == Some(false) {
        return vec!["closed loop UNSTABLE".into(), "(no margins)".into()];
    }
    let at = |f: Option<f64>| {
        f.map(|f| format!(" at {} Hz", sig(f, 3)))
            .unwrap_or_default()
    };
    vec![
        format!("GM {}{}", gain_margin_text(m), at(m.phase_crossover_hz)),
        format!(
            "PM {}{}",
            degrees_text(m.phase_margin_deg),
            at(m.gain_crossover_hz)
        ),
        format!("DM {}", delay_text(m.delay_margin_s)),
        format!("Ms {}", num(m.sensitivity_peak, 2)),
    ]
}

fn gain_margin_text(m: &MarginDoc) -> String {
    match (m.gain_margin, m.closed_loop_stable) {
        (Some(g), _) => num(Some(g), 2),
        (None, Some(true)) => "∞".into(),
        (None, _) => "—".into(),
    }
}

fn degrees_text(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{v:.1}°"))
}

fn delay_text(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{:.2} ms", v * 1e3))
}

/// The Nyquist plot of the loop on M_nom at its least and most stiff slope.
fn nyquist(
    key: &str,
    title: String,
    model: &DiscreteStateSpace,
    rows: &[&MarginDoc],
) -> Option<String> {
    let nominal: Vec<&&MarginDoc> = rows
        .iter()
        .filter(|m| m.model.0 == ModelId::Nominal)
        .collect();
    let least = nominal.iter().min_by(|a, b| {
        a.spring_slope_nm_per_rad
            .total_cmp(&b.spring_slope_nm_per_rad)
    })?;
    let stiffest = nominal.iter().max_by(|a, b| {
        a.spring_slope_nm_per_rad
            .total_cmp(&b.spring_slope_nm_per_rad)
    })?;
    let mut picked: Vec<(&MarginDoc, &'static str, bool)> = vec![(least, PALETTE[0], false)];
    if stiffest.spring_slope_nm_per_rad != least.spring_slope_nm_per_rad {
        picked.push((stiffest, PALETTE[2], true));
    }
    let params = ModelId::Nominal.parameters();
    let grid = log_frequency_grid_hz(NYQUIST_FROM_HZ, NYQUIST_HZ, NYQUIST_POINTS);
    let curves = picked
        .into_iter()
        .map(|(m, color, dashed)| {
            let plant = LinearPlant::new(&params, m.spring_slope_nm_per_rad);
            let points = loop_response(&plant, model, &grid).re_im();
            // The marked points, where the loop crosses over and where the margins are taken.
            let mut at = |f: f64| loop_response(&plant, model, &[f]).re_im()[0];
            // 1 and 10 Hz: where the loop crosses over; higher up it is near the origin.
            let dots = [1.0, 10.0]
                .into_iter()
                .map(|f| (at(f), format!("{f} Hz")))
                .collect();
            let stable = m.closed_loop_stable == Some(true);
            NyquistCurve {
                label: format!("k = {} Nm/rad", slope_text(m.spring_slope_nm_per_rad)),
                color,
                dashed,
                points,
                dots,
                gain_margin_at: m.phase_crossover_hz.filter(|_| stable).map(&mut at),
                phase_margin_at: match (m.gain_crossover_hz, m.phase_margin_deg) {
                    (Some(f), Some(pm)) if stable => Some((at(f), pm)),
                    _ => None,
                },
                notes: margin_notes(m),
                unstable: m.closed_loop_stable == Some(false),
            }
        })
        .collect();
    Some(render_nyquist(&Nyquist { key, title, curves }))
}

/// One model's rows (its slopes) reduced to the worst of each figure.
struct Worst<'a> {
    rows: Vec<&'a MarginDoc>,
    unstable: Vec<f64>,
}

impl Worst<'_> {
    fn by<T>(
        &self,
        value: impl Fn(&MarginDoc) -> Option<T>,
        worse: impl Fn(&T, &T) -> bool,
    ) -> Option<(&MarginDoc, T)> {
        let mut best: Option<(&MarginDoc, T)> = None;
        for &r in &self.rows {
            if let Some(v) = value(r)
                && best.as_ref().is_none_or(|(_, b)| worse(&v, b))
            {
                best = Some((r, v));
            }
        }
        best
    }
}

fn cell(text: &str, title: Option<String>) -> String {
    match title {
        Some(t) => format!("<td class=\"num\" title=\"{}\">{}</td>", esc(&t), esc(text)),
        None => format!("<td class=\"num\">{}</td>", esc(text)),
    }
}

fn at_slope(m: &MarginDoc) -> Option<String> {
    Some(format!(
        "at k = {} Nm/rad",
        slope_text(m.spring_slope_nm_per_rad)
    ))
}

/// The figures of one frozen-slope loop as table cells (from the closed-loop column on).
fn figure_cells(m: &MarginDoc) -> String {
    let freq = |f: Option<f64>| f.map_or_else(|| "—".into(), |f| sig(f, 3));
    let mut s = String::new();
    s.push_str(&stable_cell(m.closed_loop_stable, None));
    let no_crossing = (m.closed_loop_stable == Some(true) && m.phase_margin_deg.is_none())
        .then(|| "no gain crossing".to_string());
    s.push_str(&cell(&gain_margin_text(m), None));
    s.push_str(&cell(
        &degrees_text(m.phase_margin_deg),
        no_crossing.clone(),
    ));
    s.push_str(&cell(&delay_text(m.delay_margin_s), no_crossing));
    s.push_str(&cell(&num(m.sensitivity_peak, 2), None));
    s.push_str(&cell(&freq(m.gain_crossover_hz), None));
    s.push_str(&cell(&freq(m.phase_crossover_hz), None));
    s
}

fn stable_cell(stable: Option<bool>, detail: Option<String>) -> String {
    match stable {
        Some(true) => "<td class=\"stable\"><span class=\"badge pass\">✓ stable</span></td>".into(),
        Some(false) => format!(
            "<td class=\"stable\"><span class=\"badge fail\">✗ UNSTABLE</span>{}</td>",
            detail
                .map(|d| format!(" <small>{}</small>", esc(&d)))
                .unwrap_or_default()
        ),
        None => "<td class=\"stable muted\">—</td>".into(),
    }
}

/// A model's worst-case row: the smallest margins and largest sensitivity peak over its
/// slopes (each cell names its slope), or, when a slope's loop is unstable, which.
fn worst_row(model: ModelId, w: &Worst) -> String {
    let mut s = format!(
        "<tr class=\"{}\" data-model=\"{}\" data-slope=\"worst\"><th>{}</th><td class=\"num muted\" \
         title=\"{}\">worst of {}</td>",
        if w.unstable.is_empty() {
            "pass"
        } else {
            "fail"
        },
        esc(&model.to_string()),
        esc(&model.to_string()),
        esc(&w
            .rows
            .iter()
            .map(|r| slope_text(r.spring_slope_nm_per_rad))
            .collect::<Vec<_>>()
            .join(", ")),
        w.rows.len()
    );
    if !w.unstable.is_empty() {
        let slopes: Vec<String> = w.unstable.iter().map(|k| slope_text(*k)).collect();
        s.push_str(&stable_cell(
            Some(false),
            Some(format!("at k = {} Nm/rad", slopes.join(", "))),
        ));
        s.push_str("<td class=\"num\" colspan=\"6\"></td></tr>");
        return s;
    }
    s.push_str(&stable_cell(Some(true), None));
    let inf = |v: Option<f64>| v.unwrap_or(f64::INFINITY);
    let gm = w.by(|r| Some(inf(r.gain_margin)), |a, b| a < b);
    let pm = w.by(|r| r.phase_margin_deg, |a, b| a < b);
    let dm = w.by(|r| r.delay_margin_s, |a, b| a < b);
    let ms = w.by(|r| r.sensitivity_peak, |a, b| a > b);
    s.push_str(&match gm {
        Some((r, _)) => cell(&gain_margin_text(r), at_slope(r)),
        None => cell("—", None),
    });
    s.push_str(&match pm {
        Some((r, v)) => cell(&degrees_text(Some(v)), at_slope(r)),
        None => cell("—", None),
    });
    s.push_str(&match dm {
        Some((r, v)) => cell(&delay_text(Some(v)), at_slope(r)),
        None => cell("—", None),
    });
    s.push_str(&match ms {
        Some((r, v)) => cell(&num(Some(v), 2), at_slope(r)),
        None => cell("—", None),
    });
    let freq = |f: Option<f64>| f.map_or_else(|| "—".into(), |f| sig(f, 3));
    s.push_str(&cell(
        &freq(pm.and_then(|(r, _)| r.gain_crossover_hz)),
        pm.and_then(|(r, _)| at_slope(r)),
    ));
    s.push_str(&cell(
        &freq(gm.and_then(|(r, _)| r.phase_crossover_hz)),
        gm.and_then(|(r, _)| at_slope(r)),
    ));
    s.push_str("</tr>");
    s
}

/// The margins table of one controller: M_nom per slope, then the margin runs and every model
/// of M1 and M2 (those the controller is judged on) at its worst slope.
fn margins_table(slug: &str, rows: &[&MarginDoc]) -> String {
    let of = |model: ModelId| -> Vec<&MarginDoc> {
        let mut r: Vec<&MarginDoc> = rows
            .iter()
            .copied()
            .filter(|m| m.model.0 == model)
            .collect();
        r.sort_by(|a, b| {
            a.spring_slope_nm_per_rad
                .total_cmp(&b.spring_slope_nm_per_rad)
        });
        r
    };
    let worst = |model: ModelId| {
        let rows = of(model);
        let unstable = rows
            .iter()
            .filter(|r| r.closed_loop_stable == Some(false))
            .map(|r| r.spring_slope_nm_per_rad)
            .collect();
        Worst { rows, unstable }
    };
    let mut s = format!(
        "<div class=\"table-scroll\"><table class=\"margins\" id=\"margins-{slug}\"><thead><tr>\
         <th>model</th><th class=\"num\">slope k (Nm/rad)</th><th>closed loop</th>\
         <th class=\"num\" title=\"gain margin\">GM</th><th class=\"num\" title=\"phase margin\">PM</th>\
         <th class=\"num\" title=\"delay margin\">DM</th><th class=\"num\" title=\"sensitivity peak max |1/(1+L)|\">Ms</th>\
         <th class=\"num\" title=\"gain crossover, where the phase margin is taken\">f<sub>gc</sub> (Hz)</th>\
         <th class=\"num\" title=\"phase crossover, where the gain margin is taken\">f<sub>pc</sub> (Hz)</th>\
         </tr></thead>"
    );
    let nominal = of(ModelId::Nominal);
    if !nominal.is_empty() {
        s.push_str(
            "<tbody class=\"group\"><tr><th colspan=\"9\">M_nom, the gear spring frozen at each \
             slope</th></tr></tbody><tbody>",
        );
        for m in nominal {
            let _ = write!(
                s,
                "<tr class=\"{}\" data-model=\"M_nom\" data-slope=\"{}\"><th>M_nom</th><td class=\"num\">{}</td>{}</tr>",
                if m.closed_loop_stable == Some(false) {
                    "fail"
                } else {
                    "pass"
                },
                m.spring_slope_nm_per_rad,
                slope_text(m.spring_slope_nm_per_rad),
                figure_cells(m)
            );
        }
        s.push_str("</tbody>");
    }
    let groups: [(&str, Vec<ModelId>); 3] = [
        (
            "the margin runs, worst slope",
            vec![ModelId::GainMargin, ModelId::DelayMargin],
        ),
        (
            "M1, each model at its worst slope",
            ModelId::all_of(ModelSet::M1),
        ),
        (
            "M2, each model at its worst slope",
            ModelId::all_of(ModelSet::M2),
        ),
    ];
    for (caption, models) in groups {
        let present: Vec<(ModelId, Worst)> = models
            .into_iter()
            .map(|m| (m, worst(m)))
            .filter(|(_, w)| !w.rows.is_empty())
            .collect();
        if present.is_empty() {
            continue;
        }
        let _ = write!(
            s,
            "<tbody class=\"group\"><tr><th colspan=\"9\">{}</th></tr></tbody><tbody>",
            esc(caption)
        );
        for (m, w) in &present {
            s.push_str(&worst_row(*m, w));
        }
        s.push_str("</tbody>");
    }
    s.push_str("</table></div>");
    s
}

/// What the identification found, in words, for a controller that was not identified as linear.
fn identification_words(c: &ControllerDoc) -> &'static str {
    match c.identification.as_str() {
        "not_linear" => "Not linear",
        "not_identified" => "Not identified",
        "failed" => "Identification failed",
        _ => "No linear model",
    }
}

/// One controller's part of the analysis section.
fn controller_part(c: &ControllerDoc, margins: &[&MarginDoc]) -> String {
    let slug = role_slug(c.controller);
    let mut s = format!(
        "<div class=\"controller\" id=\"controller-{slug}\"><h3>Controller {} <small class=\"muted\">({})</small></h3>",
        esc(c.controller.key()),
        esc(role_scope(c.controller))
    );
    let model = match (&c.state_space, c.linear) {
        (Some(ss), true) => state_space(ss),
        _ => None,
    };
    let Some(model) = model else {
        let reason = c.reason.as_deref().unwrap_or(if c.linear {
            "its identified state space in the result document is malformed"
        } else {
            "no reason given"
        });
        let _ = write!(
            s,
            "<div class=\"alert warn not-linear\" id=\"not-linear-{slug}\"><b>{}</b>: {}. \
             A linear analysis (Bode plot, Nyquist plot, margins) needs a linear controller; \
             its stability is judged by the runs alone.</div></div>",
            identification_words(c),
            esc(reason)
        );
        return s;
    };
    let _ = write!(
        s,
        "<p class=\"note\">Identified as linear and time-invariant near rest: a state space of \
         order {} from y to u at 0.5 ms{}. Plotted: K = −C, the controller from e = −y to u \
         (SPEC §9).</p>",
        model.order(),
        c.fit_error
            .map(|e| format!(", impulse-response fit error {e:.1e}"))
            .unwrap_or_default()
    );
    s.push_str("<div class=\"plots analysis\">");
    match bode(
        &format!("bode-{slug}"),
        format!("Bode plot of controller {}", c.controller.key()),
        &model,
    ) {
        Some(svg) => {
            let _ = write!(s, "<figure class=\"plot-box\">{svg}</figure>");
        }
        None => s.push_str(
            "<figure class=\"plot-box empty\"><p>No finite response to plot.</p></figure>",
        ),
    }
    if let Some(svg) = nyquist(
        &format!("nyquist-{slug}"),
        format!(
            "Nyquist plot of L = Gain·K·Dly·G on M_nom, controller {}",
            c.controller.key()
        ),
        &model,
        margins,
    ) {
        let _ = write!(s, "<figure class=\"plot-box\">{svg}</figure>");
    }
    s.push_str("</div>");
    let unstable: Vec<String> = {
        let mut seen: Vec<ModelId> = Vec::new();
        for m in margins
            .iter()
            .filter(|m| m.closed_loop_stable == Some(false))
        {
            if !seen.contains(&m.model.0) {
                seen.push(m.model.0);
            }
        }
        seen.iter().map(ModelId::to_string).collect()
    };
    if !unstable.is_empty() {
        let _ = write!(
            s,
            "<div class=\"alert bad frozen-unstable\" id=\"frozen-unstable-{slug}\"><b>Unstable frozen-slope \
             loops</b> on {}: with the gear spring frozen at some slope the linear closed loop has \
             a pole outside the unit circle (marked below).</div>",
            esc(&unstable.join(", "))
        );
    }
    s.push_str(&margins_table(&slug, margins));
    s.push_str("</div>");
    s
}

/// The loop-analysis section of an entry page: per controller its Bode and Nyquist plots and
/// its margins, or the reason it has none.
pub fn analysis_section(r: &ResultDoc, plant_href: &str) -> String {
    let mut s = format!(
        "<p class=\"note\">The judge probes each controller as a black box and, when it is \
         linear, identifies it as a state space. The loop is broken at the torque, \
         L = Gain·K·Dly·G with the plant frozen at one gear-spring slope (SPEC §9; negative \
         feedback, −1 is the critical point). GM: gain margin, PM: phase margin, DM: delay \
         margin, Ms: sensitivity peak. The margins are reported, not judged: stability is \
         decided by the runs. The plant's own spectra: <a class=\"plant-link\" href=\"{}\">M_nom, \
         M1 and M2 (Figures 4–6)</a>.</p>",
        esc(plant_href)
    );
    if r.controllers.is_empty() {
        s.push_str("<p class=\"note\">This result has no linear analysis.</p>");
        return s;
    }
    for c in &r.controllers {
        let rows: Vec<&MarginDoc> = r
            .margins
            .iter()
            .filter(|m| m.controller == c.controller)
            .collect();
        s.push_str(&controller_part(c, &rows));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(sig(2.2104, 3), "2.21");
        assert_eq!(sig(38.54, 3), "38.5");
        assert_eq!(sig(412.3, 3), "412");
        assert_eq!(slope_text(100.0 / 6.0), "16.7");
    }

    #[test]
    fn malformed_state_spaces_are_refused() {
        let good = StateSpaceDoc::of(&DiscreteStateSpace::example_pid());
        assert!(state_space(&good).is_some());
        let mut bad = good.clone();
        bad.a.pop();
        assert!(state_space(&bad).is_none());
        let mut bad = good.clone();
        bad.c[0] = f64::NAN;
        assert!(state_space(&bad).is_none());
    }

    #[test]
    fn the_example_pid_loop_has_its_spec_margins_marked() {
        let model = DiscreteStateSpace::example_pid();
        let rows: Vec<MarginDoc> = LinearPlant::at_every_slope(&ModelId::Nominal.parameters())
            .iter()
            .map(|p| {
                let m = armbench_core::margins::loop_margins(p, &model);
                MarginDoc::of(Roles::Both, ModelId::Nominal, &m)
            })
            .collect();
        let refs: Vec<&MarginDoc> = rows.iter().collect();
        let svg = nyquist("n", "t".into(), &model, &refs).unwrap();
        // SPEC §9's 6.19 and 53.6° (53.65°, which rounds up).
        assert!(svg.contains("GM 6.19") && svg.contains("PM 53.7°"), "{svg}");
        assert_eq!(svg.matches("class=\"mark pm\"").count(), 2);
        assert_eq!(svg.matches("class=\"mark gm\"").count(), 2);
    }
}
