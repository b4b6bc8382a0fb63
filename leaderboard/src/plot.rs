//! Time plots as inline SVG: the min/max envelope of a signal per 50 ms bucket, reduced to one
//! column per pixel (so peaks survive) and drawn as a filled band, on 0–55 s axes with ticks,
//! grid, units and the benchmark's scoring windows e1..e8 marked; a revealed secret scenario's
//! runs on their own, longer clock, with its pauses shaded and the windows moved with their events.

use std::fmt::Write as _;

use armbench_core::criteria::Criterion;
use armbench_core::schedule::Schedule;

use crate::html::esc;

/// The clock a run is drawn on: the benchmark's 0–55 s, or a revealed secret scenario's, longer
/// by its pauses, with every scoring window moved with the event it follows (as the judge moved
/// it, [`Schedule::window`]) and the pauses shaded.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    /// The run's length, s.
    pub t_end_s: f64,
    /// The scoring windows of the peak-to-peak criteria (SPEC §5) on the run's clock.
    pub windows: Vec<(Criterion, f64, f64)>,
    /// Not scored: the widest gap between two consecutive windows (25–27 s on the benchmark's).
    pub gap: (f64, f64),
    /// The pauses, `(start_s, end_s)` on the run's clock; none on the benchmark's schedule.
    pub pauses: Vec<(f64, f64)>,
}

impl Timeline {
    /// The benchmark's own clock.
    pub fn standard() -> Timeline {
        Timeline::of(&Schedule::standard())
    }

    /// The clock of a schedule (a revealed secret scenario's).
    pub fn of(schedule: &Schedule) -> Timeline {
        let windows: Vec<(Criterion, f64, f64)> = armbench_core::criteria::tool_peak_to_peak_windows_s()
            .map(|(c, a, b)| {
                let shift = schedule.shift_s(a);
                (c, a + shift, b + shift)
            })
            .collect();
        let gap = windows
            .windows(2)
            .map(|w| (w[0].2, w[1].1))
            .max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)))
            .unwrap_or((0.0, 0.0));
        Timeline { t_end_s: schedule.duration_s(), windows, gap, pauses: schedule.pause_spans_s() }
    }

    /// Whether this is the benchmark's clock.
    pub fn is_standard(&self) -> bool {
        self.pauses.is_empty()
    }
}

const WIDTH: f64 = 660.0;
const HEIGHT: f64 = 250.0;
const LEFT: f64 = 58.0;
const RIGHT: f64 = 14.0;
const TOP: f64 = 34.0;
const BOTTOM: f64 = 40.0;

/// Ten distinguishable colours (Tableau 10), one per model of a set.
pub const PALETTE: [&str; 10] = [
    "#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
    "#9c755f", "#79706e",
];

/// One signal's envelope: per bucket its minimum and maximum (`None` where it has no value).
pub struct Band<'a> {
    pub label: String,
    pub color: &'static str,
    pub min: &'a [Option<f64>],
    pub max: &'a [Option<f64>],
}

pub struct Plot<'a> {
    /// The `data-plot` key (`nom-z`, `m1-u`, …).
    pub key: &'a str,
    pub title: String,
    /// The y axis label with its unit, e.g. `tool position z (mm)`.
    pub y_label: &'a str,
    /// Seconds per bucket.
    pub bucket_s: f64,
    pub bands: Vec<Band<'a>>,
    /// Pixels per drawn column: 1 keeps every detail; overlays of ten runs use more to keep
    /// the page small.
    pub column_px: f64,
    /// The clock the run is drawn on.
    pub timeline: &'a Timeline,
}

/// A coordinate rounded to 0.1 px, written without a trailing `.0`.
pub(crate) fn px(out: &mut String, v: f64) {
    let r = (v * 10.0).round() / 10.0;
    if r == r.trunc() {
        let _ = write!(out, "{}", r as i64);
    } else {
        let _ = write!(out, "{r:.1}");
    }
}

pub(crate) fn pt(out: &mut String, x: f64, y: f64) {
    px(out, x);
    out.push(',');
    px(out, y);
}

/// Ticks at 1, 2 or 5 times a power of ten covering `[lo, hi]`: `(start, step, count)`.
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> (f64, f64, usize) {
    let raw = (hi - lo) / target as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).floor() * step;
    let end = (hi / step).ceil() * step;
    let count = ((end - start) / step).round() as usize + 1;
    (start, step, count)
}

/// The fewest decimals that print every multiple of `step` exactly.
pub(crate) fn decimals_for(step: f64) -> usize {
    (0..6)
        .find(|&d| {
            let scaled = step * 10f64.powi(d as i32);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(6)
}

pub(crate) fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        // -0.0 is 0.0.
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.into(),
        Some(rest) => format!("\u{2212}{rest}"),
        None => s,
    }
}

/// Per drawn column the min and max of the buckets whose middle falls in it.
fn columns(band: &Band, bucket_s: f64, n: usize, t_end_s: f64) -> Vec<Option<(f64, f64)>> {
    let mut cols: Vec<Option<(f64, f64)>> = vec![None; n];
    for (i, (lo, hi)) in band.min.iter().zip(band.max).enumerate() {
        let (Some(lo), Some(hi)) = (lo, hi) else {
            continue;
        };
        if !lo.is_finite() || !hi.is_finite() {
            continue;
        }
        let t = (i as f64 + 0.5) * bucket_s;
        if t > t_end_s + bucket_s {
            break;
        }
        let c = ((t / t_end_s * n as f64) as usize).min(n - 1);
        cols[c] = Some(match cols[c] {
            None => (*lo, *hi),
            Some((a, b)) => (a.min(*lo), b.max(*hi)),
        });
    }
    cols
}

/// A time in seconds as a plot's tooltip says it: `25`, `26.0345`.
fn seconds(t: f64) -> String {
    let s = format!("{t:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Ramer–Douglas–Peucker: the points of `line` to keep so that no dropped point is more than
/// `tolerance` px from the kept polyline.
pub(crate) fn simplify(line: &[(f64, f64)], tolerance: f64) -> Vec<(f64, f64)> {
    if line.len() < 3 {
        return line.to_vec();
    }
    let mut keep = vec![false; line.len()];
    keep[0] = true;
    keep[line.len() - 1] = true;
    let mut stack = vec![(0, line.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        let (ax, ay) = line[a];
        let (bx, by) = line[b];
        let (dx, dy) = (bx - ax, by - ay);
        let len = (dx * dx + dy * dy).sqrt().max(1e-12);
        let mut worst = (0.0, a);
        for (i, &(x, y)) in line.iter().enumerate().take(b).skip(a + 1) {
            let d = ((x - ax) * dy - (y - ay) * dx).abs() / len;
            if d > worst.0 {
                worst = (d, i);
            }
        }
        if worst.0 > tolerance {
            keep[worst.1] = true;
            stack.push((a, worst.1));
            stack.push((worst.1, b));
        }
    }
    line.iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(*p))
        .collect()
}

/// Renders the plot; `None` when no band has a single value.
pub fn render(plot: &Plot) -> Option<String> {
    let (iw, ih) = (WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM);
    let n = ((iw / plot.column_px).round() as usize).max(2);
    let cols: Vec<Vec<Option<(f64, f64)>>> = plot
        .bands
        .iter()
        .map(|b| columns(b, plot.bucket_s, n, plot.timeline.t_end_s))
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (a, b) in cols.iter().flatten().flatten() {
        lo = lo.min(*a);
        hi = hi.max(*b);
    }
    if !lo.is_finite() {
        return None;
    }
    if hi - lo < 1e-9 {
        (lo, hi) = (lo - 1.0, hi + 1.0);
    }
    let (y0, step, count) = nice_ticks(lo, hi, 6);
    let y1 = y0 + step * (count - 1) as f64;
    let decimals = decimals_for(step);
    let timeline = plot.timeline;
    let x_of = |t: f64| LEFT + t / timeline.t_end_s * iw;
    let y_of = |v: f64| TOP + (y1 - v) / (y1 - y0) * ih;

    let mut s = String::with_capacity(16 * 1024);
    let _ = write!(
        s,
        "<svg class=\"plot\" data-plot=\"{key}\" xmlns=\"http://www.w3.org/2000/svg\" \
         viewBox=\"0 0 {WIDTH} {HEIGHT}\" role=\"img\" aria-label=\"{title}\">\
         <title>{title}</title>",
        key = esc(plot.key),
        title = esc(&plot.title),
    );
    // Plot area, the unscored gap, the scoring windows.
    let _ = write!(
        s,
        "<rect class=\"area\" x=\"{LEFT}\" y=\"{TOP}\" width=\"{iw}\" height=\"{ih}\"/>"
    );
    let gap = timeline.gap;
    s.push_str("<rect class=\"gap\" x=\"");
    px(&mut s, x_of(gap.0));
    let _ = write!(s, "\" y=\"{TOP}\" width=\"");
    px(&mut s, x_of(gap.1) - x_of(gap.0));
    let _ = write!(
        s,
        "\" height=\"{ih}\"><title>{}–{} s: not scored</title></rect>",
        seconds(gap.0),
        seconds(gap.1)
    );
    // The revealed scenario's pauses: quiet time the benchmark's clock does not have.
    for (a, b) in &timeline.pauses {
        s.push_str("<rect class=\"pause\" x=\"");
        px(&mut s, x_of(*a));
        let _ = write!(s, "\" y=\"{TOP}\" width=\"");
        px(&mut s, (x_of(*b) - x_of(*a)).max(0.5));
        let _ = write!(
            s,
            "\" height=\"{ih}\"><title>pause {}–{} s (secret scenario)</title></rect>",
            seconds(*a),
            seconds(*b)
        );
    }
    s.push_str("<g class=\"windows\">");
    for (i, (criterion, a, b)) in timeline.windows.iter().enumerate() {
        if i > 0 {
            s.push_str("<line x1=\"");
            px(&mut s, x_of(*a));
            let _ = write!(s, "\" y1=\"{}\" x2=\"", TOP - 10.0);
            px(&mut s, x_of(*a));
            let _ = write!(s, "\" y2=\"{}\"/>", TOP + ih);
        }
        s.push_str("<text x=\"");
        px(&mut s, x_of((a + b) / 2.0));
        let _ = write!(s, "\" y=\"{}\">{}</text>", TOP - 3.0, criterion.key());
    }
    s.push_str("</g>");
    // Horizontal grid and y ticks.
    s.push_str("<g class=\"grid\">");
    for k in 0..count {
        let v = y0 + step * k as f64;
        let y = y_of(v);
        let _ = write!(s, "<line x1=\"{LEFT}\" x2=\"{}\" y1=\"", LEFT + iw);
        px(&mut s, y);
        s.push_str("\" y2=\"");
        px(&mut s, y);
        s.push_str("\"/>");
    }
    s.push_str("</g>");
    if y0 < 0.0 && y1 > 0.0 {
        let _ = write!(
            s,
            "<line class=\"zero\" x1=\"{LEFT}\" x2=\"{}\" y1=\"",
            LEFT + iw
        );
        px(&mut s, y_of(0.0));
        s.push_str("\" y2=\"");
        px(&mut s, y_of(0.0));
        s.push_str("\"/>");
    }
    // The bands; lighter when many overlap, so that their edges stay readable.
    let opacity = if plot.bands.len() > 2 { "0.13" } else { "0.3" };
    for (band, cols) in plot.bands.iter().zip(&cols) {
        let mut d = String::new();
        let mut c = 0;
        while c < n {
            if cols[c].is_none() {
                c += 1;
                continue;
            }
            let start = c;
            while c < n && cols[c].is_some() {
                c += 1;
            }
            let x = |i: usize| LEFT + (i as f64 + 0.5) * iw / n as f64;
            let upper: Vec<(f64, f64)> = (start..c)
                .map(|i| (x(i), y_of(cols[i].expect("in a run").1)))
                .collect();
            let lower: Vec<(f64, f64)> = (start..c)
                .rev()
                .map(|i| (x(i), y_of(cols[i].expect("in a run").0)))
                .collect();
            let mut outline = simplify(&upper, 0.2);
            outline.extend(simplify(&lower, 0.2));
            for (k, (x, y)) in outline.iter().enumerate() {
                d.push(if k == 0 { 'M' } else { ' ' });
                pt(&mut d, *x, *y);
            }
            d.push('Z');
        }
        let _ = write!(
            s,
            "<g class=\"band\"><title>{}</title><path d=\"{d}\" fill=\"{c}\" \
             fill-opacity=\"{opacity}\" stroke=\"{c}\"/></g>",
            esc(&band.label),
            c = band.color,
        );
    }
    // Frame, axes, ticks, labels.
    let _ = write!(
        s,
        "<rect class=\"frame\" x=\"{LEFT}\" y=\"{TOP}\" width=\"{iw}\" height=\"{ih}\"/>"
    );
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
    for t in (0..=(timeline.t_end_s + 1e-9) as usize).step_by(5) {
        let x = x_of(t as f64);
        s.push_str("<line x1=\"");
        px(&mut s, x);
        s.push_str("\" x2=\"");
        px(&mut s, x);
        let _ = write!(
            s,
            "\" y1=\"{}\" y2=\"{}\"/><text class=\"x\" x=\"",
            TOP + ih,
            TOP + ih + 4.0
        );
        px(&mut s, x);
        let _ = write!(s, "\" y=\"{}\">{t}</text>", TOP + ih + 15.0);
    }
    s.push_str("</g>");
    let _ = write!(
        s,
        "<text class=\"label\" x=\"{}\" y=\"{}\">time t (s)</text>",
        LEFT + iw / 2.0,
        HEIGHT - 6.0
    );
    let _ = write!(
        s,
        "<text class=\"label\" transform=\"translate(14 {}) rotate(-90)\">{}</text>",
        TOP + ih / 2.0,
        esc(plot.y_label)
    );
    let _ = write!(
        s,
        "<text class=\"title\" x=\"{LEFT}\" y=\"14\">{}</text>",
        esc(&plot.title)
    );
    // Legend, right-aligned on the title line, when there is more than one band.
    if plot.bands.len() > 1 {
        s.push_str("<g class=\"legend\">");
        let widths: Vec<f64> = plot
            .bands
            .iter()
            .map(|b| 16.0 + 5.6 * b.label.chars().count() as f64)
            .collect();
        let mut x = LEFT + iw - widths.iter().sum::<f64>() + 4.0;
        for (band, w) in plot.bands.iter().zip(&widths) {
            s.push_str("<rect x=\"");
            px(&mut s, x);
            let _ = write!(
                s,
                "\" y=\"6\" width=\"10\" height=\"10\" fill=\"{}\"/><text x=\"",
                band.color
            );
            px(&mut s, x + 13.0);
            let _ = write!(s, "\" y=\"15\">{}</text>", esc(&band.label));
            x += w;
        }
        s.push_str("</g>");
    }
    s.push_str("</svg>");
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(nice_ticks(-3.2, 9.7, 6), (-5.0, 2.5, 7));
        let (start, step, count) = nice_ticks(-0.013, 0.021, 4);
        assert!((step - 0.01).abs() < 1e-12);
        assert!(start <= -0.013 && start + step * (count - 1) as f64 >= 0.021);
        assert_eq!(decimals_for(2.5), 1);
        assert_eq!(decimals_for(5.0), 0);
        assert_eq!(decimals_for(0.5), 1);
        assert_eq!(decimals_for(0.25), 2);
        assert_eq!(decimals_for(0.01), 2);
        assert_eq!(tick_label(-0.0, 1), "0.0");
        assert_eq!(tick_label(-2.5, 1), "−2.5");
    }

    #[test]
    fn simplify_keeps_corners_and_drops_collinear_points() {
        let line: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64, if i < 50 { 0.0 } else { (i - 50) as f64 }))
            .collect();
        let kept = simplify(&line, 0.1);
        assert_eq!(kept, vec![(0.0, 0.0), (50.0, 0.0), (99.0, 49.0)]);
    }

    #[test]
    fn plots_a_band_with_gaps_and_rounds_coordinates() {
        let min: Vec<Option<f64>> = (0..1101)
            .map(|i| {
                if (500..520).contains(&i) {
                    None
                } else {
                    Some((i as f64 / 50.0).sin())
                }
            })
            .collect();
        let max: Vec<Option<f64>> = min.iter().map(|v| v.map(|v| v + 0.3)).collect();
        let plot = Plot {
            key: "nom-z",
            title: "Tool <z>".into(),
            y_label: "z (mm)",
            bucket_s: 0.05,
            bands: vec![Band {
                label: "M_nom".into(),
                color: PALETTE[0],
                min: &min,
                max: &max,
            }],
            column_px: 1.0,
            timeline: &Timeline::standard(),
        };
        let svg = render(&plot).expect("a plot");
        assert!(svg.contains("<title>25–27 s: not scored</title>"), "the benchmark's gap");
        assert!(!svg.contains("class=\"pause\""));
        assert!(svg.starts_with("<svg class=\"plot\" data-plot=\"nom-z\""));
        assert!(svg.contains("Tool &lt;z&gt;"));
        assert!(svg.contains("time t (s)") && svg.contains("z (mm)"));
        // Two sub-paths: the gap of buckets 500..520 splits the band.
        let d = svg
            .split("<path d=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert_eq!(d.matches('M').count(), 2);
        for number in d
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .filter(|s| !s.is_empty())
        {
            assert!(
                number.split('.').nth(1).is_none_or(|f| f.len() <= 1),
                "{number}"
            );
        }
        let empty: Vec<Option<f64>> = vec![None; 10];
        let plot = Plot {
            bands: vec![Band {
                label: "x".into(),
                color: PALETTE[0],
                min: &empty,
                max: &empty,
            }],
            ..plot
        };
        assert!(render(&plot).is_none());
    }
}
