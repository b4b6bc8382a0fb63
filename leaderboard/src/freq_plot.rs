//! Frequency-domain plots as inline SVG: curves over a logarithmic frequency axis in one or more
//! stacked panels (amplitude spectra, Bode plots), and Nyquist plots with the −1 point, the
//! unit circle and the margins marked.
//!
//! The curves are computed densely by the caller and thinned here in pixel space
//! (Ramer–Douglas–Peucker at a quarter pixel), so a smooth stretch costs a few points and a
//! resonance keeps its peak. Every coordinate is rounded to 0.1 px, like the time plots.
//! Colours, dashes and widths are presentation attributes or classes of the site's style
//! sheet, never `style` attributes, which the pages' Content-Security-Policy would refuse.

use std::fmt::Write as _;

use crate::html::esc;
use crate::plot::{decimals_for, nice_ticks, pt, px, simplify, tick_label};

const WIDTH: f64 = 660.0;
const LEFT: f64 = 58.0;
const RIGHT: f64 = 14.0;
/// Above the first panel: the title line.
const TOP: f64 = 30.0;
/// Height of one panel's plot area.
const PANEL_H: f64 = 150.0;
/// The legend's line under the title, when there is a legend.
const LEGEND_H: f64 = 18.0;
/// Above each panel: its subtitle line.
const SUBTITLE_H: f64 = 16.0;
/// Between one panel's bottom and the next one's subtitle.
const PANEL_GAP: f64 = 6.0;
const BOTTOM: f64 = 38.0;

/// Thinning tolerance, px.
const TOLERANCE_PX: f64 = 0.25;

/// One curve: `(x, y)` points (x a frequency in Hz for the log plots); a non-finite value
/// breaks the line.
pub struct Curve {
    pub label: String,
    pub color: &'static str,
    pub dashed: bool,
    pub points: Vec<(f64, f64)>,
}

/// A marked point with a short label beside it.
pub struct Mark {
    pub x: f64,
    pub y: f64,
    pub label: String,
    pub color: &'static str,
    /// Draw the label below the point instead of above it.
    pub below: bool,
}

/// One panel of a log-frequency plot.
pub struct Panel {
    pub subtitle: String,
    /// With its unit: `magnitude (dB re 1 Nm/rad)`.
    pub y_label: String,
    pub curves: Vec<Curve>,
    /// Horizontal reference lines (0 dB, −180°), drawn when inside the panel's range.
    pub references: Vec<f64>,
    pub marks: Vec<Mark>,
    /// Tick spacing a multiple of this (45 for degrees).
    pub step_multiple: Option<f64>,
}

/// A legend entry: a line swatch.
pub struct LegendItem {
    pub label: String,
    pub color: &'static str,
    pub dashed: bool,
}

pub struct LogPlot<'a> {
    /// The `data-plot` key.
    pub key: &'a str,
    pub title: String,
    pub f_min_hz: f64,
    pub f_max_hz: f64,
    pub panels: Vec<Panel>,
    pub legend: Vec<LegendItem>,
}

const DASH: &str = " stroke-dasharray=\"5 3\"";

fn dash(dashed: bool) -> &'static str {
    if dashed { DASH } else { "" }
}

/// The SVG path data of a pixel-space polyline, thinned: `M x,y x,y …`.
fn path_data(d: &mut String, line: &[(f64, f64)]) {
    for (k, (x, y)) in simplify(line, TOLERANCE_PX).iter().enumerate() {
        d.push(if k == 0 { 'M' } else { ' ' });
        pt(d, *x, *y);
    }
}

/// Frequency tick labels: `0.1`, `1`, `10`, `100`, `1k`.
fn hz_label(f: f64) -> String {
    if f >= 1000.0 {
        format!("{}k", f / 1000.0)
    } else if f >= 1.0 {
        format!("{f:.0}")
    } else {
        let d = (-f.log10()).round().max(0.0) as usize;
        format!("{f:.d$}")
    }
}

/// The y range of a panel: nice ticks covering its finite values in the frequency range.
fn panel_ticks(panel: &Panel, f_min: f64, f_max: f64) -> Option<(f64, f64, usize)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let inside = |x: f64| x >= f_min * (1.0 - 1e-9) && x <= f_max * (1.0 + 1e-9);
    for c in &panel.curves {
        for &(x, y) in &c.points {
            if inside(x) && y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    for m in &panel.marks {
        if inside(m.x) && m.y.is_finite() {
            lo = lo.min(m.y);
            hi = hi.max(m.y);
        }
    }
    if !lo.is_finite() {
        return None;
    }
    if hi - lo < 1e-9 {
        (lo, hi) = (lo - 1.0, hi + 1.0);
    }
    let (start, step, count) = nice_ticks(lo, hi, 5);
    match panel.step_multiple {
        Some(m) if step < m || (step / m).fract() != 0.0 => {
            let step = ((step / m).ceil() * m).max(m);
            let start = (lo / step).floor() * step;
            let count = ((hi - start) / step).ceil() as usize + 1;
            Some((start, step, count.max(2)))
        }
        _ => Some((start, step, count)),
    }
}

/// The legend on its own line below the title, from `left`.
fn legend(s: &mut String, items: &[LegendItem], left: f64, y: f64) {
    if items.is_empty() {
        return;
    }
    s.push_str("<g class=\"legend\">");
    let widths: Vec<f64> = items
        .iter()
        .map(|i| 30.0 + 5.6 * i.label.chars().count() as f64)
        .collect();
    let mut x = left;
    for (item, w) in items.iter().zip(&widths) {
        s.push_str("<line x1=\"");
        px(s, x);
        let _ = write!(s, "\" y1=\"{}\" x2=\"", y - 4.0);
        px(s, x + 16.0);
        let _ = write!(
            s,
            "\" y2=\"{}\" stroke=\"{}\"{}/><text x=\"",
            y - 4.0,
            item.color,
            dash(item.dashed)
        );
        px(s, x + 20.0);
        let _ = write!(s, "\" y=\"{y}\">{}</text>", esc(&item.label));
        x += w;
    }
    s.push_str("</g>");
}

/// Renders a log-frequency plot; `None` when no panel has a value to plot.
pub fn render_log(plot: &LogPlot) -> Option<String> {
    let iw = WIDTH - LEFT - RIGHT;
    let (f0, f1) = (plot.f_min_hz, plot.f_max_hz);
    let (l0, l1) = (f0.log10(), f1.log10());
    let x_of = |f: f64| LEFT + (f.log10() - l0) / (l1 - l0) * iw;
    let ticks: Vec<Option<(f64, f64, usize)>> =
        plot.panels.iter().map(|p| panel_ticks(p, f0, f1)).collect();
    if ticks.iter().all(Option::is_none) {
        return None;
    }
    let n = plot.panels.len() as f64;
    let top0 = if plot.legend.is_empty() {
        TOP
    } else {
        TOP + LEGEND_H
    };
    let height = top0 + n * (SUBTITLE_H + PANEL_H) + (n - 1.0) * PANEL_GAP + BOTTOM;
    let mut s = String::with_capacity(16 * 1024);
    let _ = write!(
        s,
        "<svg class=\"fplot\" data-plot=\"{key}\" xmlns=\"http://www.w3.org/2000/svg\" \
         viewBox=\"0 0 {WIDTH} {height}\" role=\"img\" aria-label=\"{title}\">\
         <title>{title}</title>",
        key = esc(plot.key),
        title = esc(&plot.title),
    );
    let _ = write!(
        s,
        "<text class=\"title\" x=\"{LEFT}\" y=\"14\">{}</text>",
        esc(&plot.title)
    );
    legend(&mut s, &plot.legend, LEFT, 31.0);
    // Decades and their minor ticks in range.
    let mut decade_ticks: Vec<(f64, bool)> = Vec::new();
    let mut d = 10f64.powf(l0.floor());
    while d <= f1 * (1.0 + 1e-9) {
        for m in 1..10 {
            let f = d * m as f64;
            if f >= f0 * (1.0 - 1e-9) && f <= f1 * (1.0 + 1e-9) {
                decade_ticks.push((f, m == 1));
            }
        }
        d *= 10.0;
    }
    for (i, (panel, ticks)) in plot.panels.iter().zip(&ticks).enumerate() {
        let top = top0 + i as f64 * (SUBTITLE_H + PANEL_H + PANEL_GAP) + SUBTITLE_H;
        let _ = write!(
            s,
            "<text class=\"subtitle\" x=\"{LEFT}\" y=\"{}\">{}</text>",
            top - 4.0,
            esc(&panel.subtitle)
        );
        let _ = write!(
            s,
            "<rect class=\"area\" x=\"{LEFT}\" y=\"{top}\" width=\"{iw}\" height=\"{PANEL_H}\"/>"
        );
        let Some((y0, step, count)) = *ticks else {
            let _ = write!(
                s,
                "<text class=\"label\" x=\"{}\" y=\"{}\">no values to plot</text>",
                LEFT + iw / 2.0,
                top + PANEL_H / 2.0
            );
            continue;
        };
        let y1 = y0 + step * (count - 1) as f64;
        let y_of = |v: f64| top + (y1 - v) / (y1 - y0) * PANEL_H;
        // Grid: decades darker than the minor lines, and the y ticks.
        s.push_str("<g class=\"grid\">");
        for &(f, major) in &decade_ticks {
            let x = x_of(f);
            s.push_str(if major {
                "<line class=\"major\" x1=\""
            } else {
                "<line x1=\""
            });
            px(&mut s, x);
            s.push_str("\" x2=\"");
            px(&mut s, x);
            let _ = write!(s, "\" y1=\"{top}\" y2=\"{}\"/>", top + PANEL_H);
        }
        for k in 0..count {
            let y = y_of(y0 + step * k as f64);
            let _ = write!(s, "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"", LEFT + iw);
            px(&mut s, y);
            s.push_str("\" y2=\"");
            px(&mut s, y);
            s.push_str("\"/>");
        }
        s.push_str("</g>");
        for &r in &panel.references {
            if r > y0 && r < y1 {
                let _ = write!(
                    s,
                    "<line class=\"ref\" x1=\"{LEFT}\" x2=\"{}\" y1=\"",
                    LEFT + iw
                );
                px(&mut s, y_of(r));
                s.push_str("\" y2=\"");
                px(&mut s, y_of(r));
                s.push_str("\"/>");
            }
        }
        for c in &panel.curves {
            let mut d = String::new();
            let mut line: Vec<(f64, f64)> = Vec::new();
            for &(f, v) in &c.points {
                if f >= f0 * (1.0 - 1e-9) && f <= f1 * (1.0 + 1e-9) && v.is_finite() {
                    line.push((x_of(f), y_of(v)));
                } else if !line.is_empty() {
                    path_data(&mut d, &line);
                    line.clear();
                }
            }
            path_data(&mut d, &line);
            if d.is_empty() {
                continue;
            }
            let _ = write!(
                s,
                "<g class=\"curve\"><title>{}</title><path d=\"{d}\" stroke=\"{}\"{}/></g>",
                esc(&c.label),
                c.color,
                dash(c.dashed)
            );
        }
        for m in &panel.marks {
            if !(m.y.is_finite() && m.x >= f0 && m.x <= f1) {
                continue;
            }
            let (x, y) = (x_of(m.x), y_of(m.y));
            s.push_str("<g class=\"mark\"><circle cx=\"");
            px(&mut s, x);
            s.push_str("\" cy=\"");
            px(&mut s, y);
            let _ = write!(s, "\" r=\"3\" fill=\"{}\"/><text x=\"", m.color);
            px(&mut s, x + 5.0);
            s.push_str("\" y=\"");
            px(&mut s, if m.below { y + 13.0 } else { y - 5.0 });
            let _ = write!(s, "\" fill=\"{}\">{}</text></g>", m.color, esc(&m.label));
        }
        let _ = write!(
            s,
            "<rect class=\"frame\" x=\"{LEFT}\" y=\"{top}\" width=\"{iw}\" height=\"{PANEL_H}\"/>"
        );
        // Ticks and labels.
        let decimals = decimals_for(step);
        s.push_str("<g class=\"ticks\">");
        for k in 0..count {
            let v = y0 + step * k as f64;
            let y = y_of(v);
            let _ = write!(s, "<line x1=\"{}\" x2=\"{LEFT}\" y1=\"", LEFT - 4.0);
            px(&mut s, y);
            s.push_str("\" y2=\"");
            px(&mut s, y);
            let _ = write!(s, "\"/><text class=\"y\" x=\"{}\" y=\"", LEFT - 7.0);
            px(&mut s, y + 3.5);
            let _ = write!(s, "\">{}</text>", tick_label(v, decimals));
        }
        let last = i + 1 == plot.panels.len();
        for &(f, major) in &decade_ticks {
            if !major {
                continue;
            }
            let x = x_of(f);
            s.push_str("<line x1=\"");
            px(&mut s, x);
            s.push_str("\" x2=\"");
            px(&mut s, x);
            let _ = write!(
                s,
                "\" y1=\"{}\" y2=\"{}\"/>",
                top + PANEL_H,
                top + PANEL_H + 4.0
            );
            if last {
                s.push_str("<text class=\"x\" x=\"");
                px(&mut s, x);
                let _ = write!(
                    s,
                    "\" y=\"{}\">{}</text>",
                    top + PANEL_H + 15.0,
                    hz_label(f)
                );
            }
        }
        s.push_str("</g>");
        let _ = write!(
            s,
            "<text class=\"label\" transform=\"translate(14 {}) rotate(-90)\">{}</text>",
            top + PANEL_H / 2.0,
            esc(&panel.y_label)
        );
    }
    let _ = write!(
        s,
        "<text class=\"label\" x=\"{}\" y=\"{}\">frequency f (Hz)</text></svg>",
        LEFT + iw / 2.0,
        height - 6.0
    );
    Some(s)
}

// ---- Nyquist ----

const NY_WIDTH: f64 = 600.0;
const NY_LEFT: f64 = 46.0;
const NY_TOP: f64 = 30.0;
const NY_SIZE: f64 = 380.0;
const NY_BOTTOM: f64 = 36.0;
/// The view of the complex plane: `re` and `im` ranges (equal spans, so circles are round).
const RE: (f64, f64) = (-2.2, 1.4);
const IM: (f64, f64) = (-1.8, 1.8);

/// One loop's Nyquist curve, `L(e^{jωTs})` for increasing frequency, with frequency dots.
pub struct NyquistCurve {
    pub label: String,
    pub color: &'static str,
    pub dashed: bool,
    /// `(re, im)` for increasing frequency.
    pub points: Vec<(f64, f64)>,
    /// Points labelled with their frequency (`10 Hz`).
    pub dots: Vec<((f64, f64), String)>,
    /// The phase crossover `L(f_pc)`, near `−1 / GM` on the negative real axis.
    pub gain_margin_at: Option<(f64, f64)>,
    /// The gain crossover `L(f_gc)` on the unit circle, and the phase margin in degrees.
    pub phase_margin_at: Option<((f64, f64), f64)>,
    /// What the side panel says of this loop (its margins, or that it is unstable).
    pub notes: Vec<String>,
    /// The closed loop is unstable: its notes are drawn as a warning.
    pub unstable: bool,
}

pub struct Nyquist<'a> {
    pub key: &'a str,
    pub title: String,
    pub curves: Vec<NyquistCurve>,
}

/// Liang–Barsky: the part of segment `a`–`b` inside the rectangle, if any.
fn clip(
    a: (f64, f64),
    b: (f64, f64),
    lo: (f64, f64),
    hi: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - lo.0),
        (dx, hi.0 - a.0),
        (-dy, a.1 - lo.1),
        (dy, hi.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// The parts of a polyline inside the rectangle, each a polyline.
fn clip_polyline(points: &[(f64, f64)], lo: (f64, f64), hi: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !(a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()) {
            if current.len() > 1 {
                runs.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        match clip(a, b, lo, hi) {
            Some((c, d)) => {
                let joined = current
                    .last()
                    .is_some_and(|l| (l.0 - c.0).abs() < 1e-12 && (l.1 - c.1).abs() < 1e-12);
                if !joined {
                    if current.len() > 1 {
                        runs.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(c);
                }
                current.push(d);
                // Left the rectangle: the run ends here.
                if d != b {
                    runs.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() > 1 {
                    runs.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        runs.push(current);
    }
    runs
}

/// Renders a Nyquist plot of the loops, with the −1 point and the unit circle; beside it each
/// loop's notes.
pub fn render_nyquist(plot: &Nyquist) -> String {
    let scale = NY_SIZE / (RE.1 - RE.0);
    let x_of = |re: f64| NY_LEFT + (re - RE.0) * scale;
    let y_of = |im: f64| NY_TOP + (IM.1 - im) * scale;
    let xy = |p: (f64, f64)| (x_of(p.0), y_of(p.1));
    let height = NY_TOP + NY_SIZE + NY_BOTTOM;
    let mut s = String::with_capacity(16 * 1024);
    let _ = write!(
        s,
        "<svg class=\"fplot nyquist\" data-plot=\"{key}\" xmlns=\"http://www.w3.org/2000/svg\" \
         viewBox=\"0 0 {NY_WIDTH} {height}\" role=\"img\" aria-label=\"{title}\">\
         <title>{title}</title>",
        key = esc(plot.key),
        title = esc(&plot.title),
    );
    let _ = write!(
        s,
        "<text class=\"title\" x=\"{NY_LEFT}\" y=\"14\">{}</text>",
        esc(&plot.title)
    );
    let _ = write!(
        s,
        "<rect class=\"area\" x=\"{NY_LEFT}\" y=\"{NY_TOP}\" width=\"{NY_SIZE}\" height=\"{NY_SIZE}\"/>"
    );
    // Grid every 0.5, the axes, the unit circle.
    s.push_str("<g class=\"grid\">");
    let half_steps = |lo: f64, hi: f64| {
        ((lo * 2.0).ceil() as i32..=(hi * 2.0).floor() as i32).map(|k| k as f64 / 2.0)
    };
    for re in half_steps(RE.0, RE.1) {
        s.push_str("<line x1=\"");
        px(&mut s, x_of(re));
        s.push_str("\" x2=\"");
        px(&mut s, x_of(re));
        let _ = write!(s, "\" y1=\"{NY_TOP}\" y2=\"{}\"/>", NY_TOP + NY_SIZE);
    }
    for im in half_steps(IM.0, IM.1) {
        let _ = write!(
            s,
            "<line x1=\"{NY_LEFT}\" x2=\"{}\" y1=\"",
            NY_LEFT + NY_SIZE
        );
        px(&mut s, y_of(im));
        s.push_str("\" y2=\"");
        px(&mut s, y_of(im));
        s.push_str("\"/>");
    }
    s.push_str("</g>");
    let _ = write!(
        s,
        "<line class=\"axis\" x1=\"{NY_LEFT}\" x2=\"{}\" y1=\"",
        NY_LEFT + NY_SIZE
    );
    px(&mut s, y_of(0.0));
    s.push_str("\" y2=\"");
    px(&mut s, y_of(0.0));
    s.push_str("\"/><line class=\"axis\" x1=\"");
    px(&mut s, x_of(0.0));
    s.push_str("\" x2=\"");
    px(&mut s, x_of(0.0));
    let _ = write!(s, "\" y1=\"{NY_TOP}\" y2=\"{}\"/>", NY_TOP + NY_SIZE);
    s.push_str("<circle class=\"unit\" cx=\"");
    px(&mut s, x_of(0.0));
    s.push_str("\" cy=\"");
    px(&mut s, y_of(0.0));
    s.push_str("\" r=\"");
    px(&mut s, scale);
    s.push_str("\"><title>unit circle |L| = 1</title></circle>");
    let lo = (NY_LEFT, NY_TOP);
    let hi = (NY_LEFT + NY_SIZE, NY_TOP + NY_SIZE);
    let inside = |(x, y): (f64, f64)| x >= lo.0 && x <= hi.0 && y >= lo.1 && y <= hi.1;
    for (k, c) in plot.curves.iter().enumerate() {
        let pixels: Vec<(f64, f64)> = c.points.iter().map(|&p| xy(p)).collect();
        let mut d = String::new();
        for run in clip_polyline(&pixels, lo, hi) {
            path_data(&mut d, &run);
        }
        let _ = write!(
            s,
            "<g class=\"curve\"><title>{}</title><path d=\"{d}\" stroke=\"{}\"{}/></g>",
            esc(&c.label),
            c.color,
            dash(c.dashed)
        );
        for (p, label) in &c.dots {
            let (x, y) = xy(*p);
            if !inside((x, y)) {
                continue;
            }
            s.push_str("<g class=\"fdot\"><circle cx=\"");
            px(&mut s, x);
            s.push_str("\" cy=\"");
            px(&mut s, y);
            let _ = write!(s, "\" r=\"2\" fill=\"{}\"/><text x=\"", c.color);
            px(&mut s, x + 4.0);
            s.push_str("\" y=\"");
            px(&mut s, y + if k == 0 { -4.0 } else { 11.0 });
            let _ = write!(s, "\">{}</text></g>", esc(label));
        }
        // The phase margin: the arc of the unit circle from −1 to the gain crossover.
        if let Some((at, pm_deg)) = c.phase_margin_at {
            let steps = 24;
            let mut arc: Vec<(f64, f64)> = Vec::with_capacity(steps + 1);
            for i in 0..=steps {
                let a = std::f64::consts::PI + pm_deg.to_radians() * i as f64 / steps as f64;
                arc.push(xy((a.cos(), a.sin())));
            }
            let mut d = String::new();
            path_data(&mut d, &arc);
            let (x, y) = xy(at);
            let _ = write!(
                s,
                "<g class=\"mark pm\"><title>phase margin {pm_deg:.1}° ({})</title>\
                 <path d=\"{d}\" stroke=\"{col}\"/><circle cx=\"",
                esc(&c.label),
                col = c.color
            );
            px(&mut s, x);
            s.push_str("\" cy=\"");
            px(&mut s, y);
            let _ = write!(s, "\" r=\"3.5\" fill=\"{}\"/><text x=\"", c.color);
            px(&mut s, x + 5.0);
            s.push_str("\" y=\"");
            px(&mut s, if k == 0 { y - 6.0 } else { y + 14.0 });
            let _ = write!(s, "\" fill=\"{}\">PM</text></g>", c.color);
        }
        // The gain margin: the phase crossover on the negative real axis.
        if let Some(at) = c.gain_margin_at {
            let (x, y) = xy(at);
            if inside((x, y)) {
                let _ = write!(
                    s,
                    "<g class=\"mark gm\"><title>phase crossover: gain margin 1/|L| ({})</title><circle cx=\"",
                    esc(&c.label)
                );
                px(&mut s, x);
                s.push_str("\" cy=\"");
                px(&mut s, y);
                let _ = write!(
                    s,
                    "\" r=\"3.5\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\"/><text x=\"",
                    c.color
                );
                px(&mut s, x - 8.0);
                s.push_str("\" y=\"");
                px(&mut s, if k == 0 { y - 7.0 } else { y + 15.0 });
                let _ = write!(s, "\" fill=\"{}\">GM</text></g>", c.color);
            }
        }
    }
    // The critical point.
    let (cx, cy) = xy((-1.0, 0.0));
    s.push_str("<g class=\"critical\"><title>the critical point −1</title><path d=\"M");
    pt(&mut s, cx - 5.0, cy - 5.0);
    s.push_str(" L");
    pt(&mut s, cx + 5.0, cy + 5.0);
    s.push_str(" M");
    pt(&mut s, cx - 5.0, cy + 5.0);
    s.push_str(" L");
    pt(&mut s, cx + 5.0, cy - 5.0);
    s.push_str("\"/><text x=\"");
    px(&mut s, cx - 6.0);
    s.push_str("\" y=\"");
    px(&mut s, cy + 16.0);
    s.push_str("\">−1</text></g>");
    let _ = write!(
        s,
        "<rect class=\"frame\" x=\"{NY_LEFT}\" y=\"{NY_TOP}\" width=\"{NY_SIZE}\" height=\"{NY_SIZE}\"/>"
    );
    // Tick labels on the integers.
    s.push_str("<g class=\"ticks\">");
    for re in (RE.0.ceil() as i32)..=(RE.1.floor() as i32) {
        let x = x_of(re as f64);
        s.push_str("<text class=\"x\" x=\"");
        px(&mut s, x);
        let _ = write!(
            s,
            "\" y=\"{}\">{}</text>",
            NY_TOP + NY_SIZE + 14.0,
            tick_label(re as f64, 0)
        );
    }
    for im in (IM.0.ceil() as i32)..=(IM.1.floor() as i32) {
        let _ = write!(s, "<text class=\"y\" x=\"{}\" y=\"", NY_LEFT - 6.0);
        px(&mut s, y_of(im as f64) + 3.5);
        let _ = write!(s, "\">{}</text>", tick_label(im as f64, 0));
    }
    s.push_str("</g>");
    let _ = write!(
        s,
        "<text class=\"label\" x=\"{}\" y=\"{}\">Re L</text>\
         <text class=\"label\" transform=\"translate(14 {}) rotate(-90)\">Im L</text>",
        NY_LEFT + NY_SIZE / 2.0,
        height - 6.0,
        NY_TOP + NY_SIZE / 2.0
    );
    // Beside the plane: per loop a swatch, its label and its notes.
    let x0 = NY_LEFT + NY_SIZE + 14.0;
    let mut y = NY_TOP + 10.0;
    s.push_str("<g class=\"side\">");
    for c in &plot.curves {
        let _ = write!(
            s,
            "<line x1=\"{x0}\" x2=\"{}\" y1=\"{}\" y2=\"{}\" stroke=\"{}\"{}/>\
             <text class=\"head\" x=\"{}\" y=\"{y}\">{}</text>",
            x0 + 16.0,
            y - 4.0,
            y - 4.0,
            c.color,
            dash(c.dashed),
            x0 + 20.0,
            esc(&c.label)
        );
        y += 15.0;
        for note in &c.notes {
            let _ = write!(
                s,
                "<text{} x=\"{x0}\" y=\"{y}\">{}</text>",
                if c.unstable { " class=\"bad\"" } else { "" },
                esc(note)
            );
            y += 14.0;
        }
        y += 12.0;
    }
    s.push_str("</g></svg>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside_and_splits_at_exits() {
        let lo = (0.0, 0.0);
        let hi = (10.0, 10.0);
        assert_eq!(
            clip((-5.0, 5.0), (5.0, 5.0), lo, hi),
            Some(((0.0, 5.0), (5.0, 5.0)))
        );
        assert_eq!(clip((-5.0, -5.0), (-1.0, 20.0), lo, hi), None);
        // In, out, in again: two runs.
        let line = [(1.0, 1.0), (5.0, 5.0), (20.0, 5.0), (5.0, 6.0), (2.0, 2.0)];
        let runs = clip_polyline(&line, lo, hi);
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0], vec![(1.0, 1.0), (5.0, 5.0), (10.0, 5.0)]);
        assert_eq!(runs[1][0].0, 10.0);
        assert_eq!(*runs[1].last().unwrap(), (2.0, 2.0));
        // A non-finite point breaks the line.
        let line = [
            (1.0, 1.0),
            (2.0, 2.0),
            (f64::NAN, 1.0),
            (3.0, 3.0),
            (4.0, 4.0),
        ];
        assert_eq!(clip_polyline(&line, lo, hi).len(), 2);
    }

    #[test]
    fn log_plots_have_decades_references_and_escaped_labels() {
        let points: Vec<(f64, f64)> = (0..=300)
            .map(|i| {
                let f = 10f64.powf(i as f64 / 100.0);
                (f, -20.0 * f.log10())
            })
            .collect();
        let plot = LogPlot {
            key: "t",
            title: "A <b>plot</b>".into(),
            f_min_hz: 1.0,
            f_max_hz: 1000.0,
            panels: vec![Panel {
                subtitle: "one".into(),
                y_label: "magnitude (dB)".into(),
                curves: vec![Curve {
                    label: "x".into(),
                    color: "#000",
                    dashed: true,
                    points,
                }],
                references: vec![-30.0],
                marks: vec![],
                step_multiple: None,
            }],
            legend: vec![],
        };
        let svg = render_log(&plot).unwrap();
        assert!(svg.contains("A &lt;b&gt;plot&lt;/b&gt;") && !svg.contains("<b>"));
        for label in [">1<", ">10<", ">100<", ">1k<"] {
            assert!(svg.contains(label), "{label}");
        }
        assert!(svg.contains("class=\"ref\"") && svg.contains("stroke-dasharray"));
        // A straight line on log axes thins to its two ends.
        let d = svg.split(" d=\"").nth(1).unwrap();
        let d = &d[..d.find('"').unwrap()];
        assert_eq!(d.split(' ').count(), 2, "{d}");
        assert_eq!(hz_label(0.1), "0.1");
        assert_eq!(hz_label(0.01), "0.01");
    }
}
