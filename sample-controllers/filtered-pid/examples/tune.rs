//! Tuning and inspecting the filtered PID with the real judge, natively.
//!
//! ```text
//! cargo run --release -p sample-filtered-pid --example tune -- eval [KP KI KD TF NOTCH_HZ ZETA_P DEPTH]
//! cargo run --release -p sample-filtered-pid --example tune -- tune [KP KI KD TF NOTCH_HZ ZETA_P DEPTH]
//! ```
//!
//! `eval` judges one set of constants (the crate's own without arguments) with the noise on and
//! off, prints the worst loop margins per model set and the torque's peak-to-peak over the
//! quiet windows of the noise-free runs. `tune` runs a coordinate descent on K_total (noise on)
//! under the constraints the crate's tests assert: valid with the noise on and off, and on
//! every model of M_nom, M1 and M2 at every gear-spring slope a stable closed loop with gain
//! margin ≥ [`GM_MIN`], delay margin ≥ [`DM_MIN_S`] and phase margin ≥ [`PM_MIN_DEG`].

use armbench_core::evaluation::{Entry, Evaluation, Judge, JudgeOptions};
use armbench_core::margins::{ControllerAnalysis, analyse};
use armbench_core::model::{ModelId, ModelSet};
use sample_filtered_pid::{FilteredPid, Tuning};

const GM_MIN: f64 = 3.5;
/// The smallest improvement of K_total a step must bring to be taken.
const MIN_GAIN: f64 = 0.01;
const DM_MIN_S: f64 = 2.0e-3;
const PM_MIN_DEG: f64 = 30.0;

fn models() -> Vec<ModelId> {
    ModelSet::ALL.iter().flat_map(|&s| ModelId::all_of(s)).collect()
}

fn to_vec(t: &Tuning) -> [f64; 7] {
    [t.kp, t.ki, t.kd, t.tf, t.notch_hz, t.notch_pole_damping, t.notch_depth]
}

fn from_vec(v: &[f64; 7]) -> Tuning {
    Tuning {
        kp: v[0],
        ki: v[1],
        kd: v[2],
        tf: v[3],
        notch_hz: v[4],
        notch_pole_damping: v[5],
        notch_depth: v[6],
    }
}

/// The search directions, as exponents of the step factor per constant (KP KI KD TF NOTCH_HZ
/// ZETA_P DEPTH): each constant alone, then moves along the ridges the margins make (more
/// derivative lead at the same high-frequency gain KD / TF; more PI at the same PI corner; all
/// the PID's gains together).
const DIRECTIONS: [[f64; 7]; 10] = [
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
];
const DIRECTION_NAMES: [&str; 10] = [
    "KP", "KI", "KD", "TF", "NOTCH_HZ", "ZETA_P", "DEPTH", "KD&TF", "KP&KI", "KP&KI&KD",
];

/// Worst margins over a set of rows: (all stable, min GM (inf if none), min PM, min DM, max Ms).
#[derive(Debug, Clone, Copy)]
struct Worst {
    stable: bool,
    gm: f64,
    pm_deg: f64,
    dm_s: f64,
    ms: f64,
}

fn worst<'a>(rows: impl Iterator<Item = &'a armbench_core::margins::MarginRow>) -> Worst {
    let mut w = Worst {
        stable: true,
        gm: f64::INFINITY,
        pm_deg: f64::INFINITY,
        dm_s: f64::INFINITY,
        ms: 0.0,
    };
    let mut any = false;
    for r in rows {
        any = true;
        let m = &r.margins;
        if !m.closed_loop_stable {
            w.stable = false;
            continue;
        }
        w.gm = w.gm.min(m.gain_margin.unwrap_or(f64::INFINITY));
        w.pm_deg = w.pm_deg.min(m.phase_margin_deg.unwrap_or(f64::INFINITY));
        w.dm_s = w.dm_s.min(m.delay_margin_s.unwrap_or(f64::INFINITY));
        w.ms = w.ms.max(m.sensitivity_peak.unwrap_or(f64::INFINITY));
    }
    w.stable &= any;
    w
}

fn margins_of(t: &Tuning) -> ControllerAnalysis {
    let t = *t;
    analyse(&move || FilteredPid::with_tuning(&t), &models())
}

fn margins_ok(w: &Worst) -> bool {
    w.stable && w.gm >= GM_MIN && w.dm_s >= DM_MIN_S && w.pm_deg >= PM_MIN_DEG
}

fn judge(judge: &Judge, t: &Tuning) -> Evaluation {
    let t = *t;
    judge.evaluate(Entry::single(&move || FilteredPid::with_tuning(&t)))
}

fn print_margins(a: &ControllerAnalysis) {
    for set in ModelSet::ALL {
        let w = worst(a.margins.iter().filter(|r| r.model.set() == set));
        println!(
            "  {:5}: stable {} GM {:.3} PM {:.1}° DM {:.3} ms Ms {:.3}",
            set.label(),
            w.stable,
            w.gm,
            w.pm_deg,
            w.dm_s * 1e3,
            w.ms
        );
    }
    // The binding rows.
    let pick = |f: &dyn Fn(&armbench_core::margins::LoopMargins) -> f64| {
        a.margins
            .iter()
            .filter(|r| r.margins.closed_loop_stable)
            .min_by(|x, y| f(&x.margins).total_cmp(&f(&y.margins)))
            .map(|r| (r.model, r.margins))
    };
    if let Some((m, r)) = pick(&|m| m.gain_margin.unwrap_or(f64::INFINITY)) {
        println!(
            "  worst GM on {m} at slope {:.3}: {:?} at {:?} Hz",
            r.spring_slope_nm_per_rad, r.gain_margin, r.phase_crossover_hz
        );
    }
    if let Some((m, r)) = pick(&|m| m.delay_margin_s.unwrap_or(f64::INFINITY)) {
        println!(
            "  worst DM on {m} at slope {:.3}: {:?} s (PM {:?}° at {:?} Hz)",
            r.spring_slope_nm_per_rad, r.delay_margin_s, r.phase_margin_deg, r.gain_crossover_hz
        );
    }
    if let Some((m, r)) = pick(&|m| m.phase_margin_deg.unwrap_or(f64::INFINITY)) {
        println!(
            "  worst PM on {m} at slope {:.3}: {:?}° at {:?} Hz",
            r.spring_slope_nm_per_rad, r.phase_margin_deg, r.gain_crossover_hz
        );
    }
}

fn peak_to_peak(x: &[f64]) -> f64 {
    let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
        (lo.min(v), hi.max(v))
    });
    hi - lo
}

fn summary(label: &str, e: &Evaluation) {
    println!(
        "{label}: valid {} K_total {:?} K_nom {:?} K1 {:?} K2 {:?} verdict {:?}",
        e.valid(),
        e.k_total(),
        e.k_nom(),
        e.k1(),
        e.k2(),
        e.verdict
    );
    for set in [&e.nominal, &e.m1, &e.m2] {
        if let Some(w) = &set.worst {
            let row: Vec<String> = armbench_core::criteria::Criterion::ALL
                .iter()
                .map(|&c| format!("{} {:.2}", c.key(), w[c]))
                .collect();
            println!("  {:5} worst: {}", set.set.label(), row.join(", "));
        }
    }
    for r in e.failed_requirements() {
        println!(
            "  failed: {:?} {:?} {:?} value {:?} limit {} {:?}",
            r.kind, r.scope, r.model, r.value, r.limit, r.detail
        );
    }
    for r in e.runs.iter().filter(|r| !r.stability.is_stable()) {
        println!("  unstable: {} {:?}", r.model, r.stability);
    }
}

fn eval(t: &Tuning) {
    println!("constants: {t:?}");
    let on = judge(&Judge::new(JudgeOptions::default()), t);
    summary("noise on ", &on);
    let off = judge(
        &Judge::new(JudgeOptions {
            noise: false,
            keep_traces: true,
            ..Default::default()
        }),
        t,
    );
    summary("noise off", &off);
    let a = margins_of(t);
    println!("identification linear: {}", a.identification.model().is_some());
    print_margins(&a);

    // Torque (and z) over quiet windows of the noise-free runs: the first and last 0.5 s of the
    // last 2 s of each quiet interval, and the stability evidence's own figures.
    let quiet = [
        (0.5, 5.0),
        (6.0, 10.5),
        (21.5, 25.0),
        (27.5, 32.0),
        (32.5, 37.0),
        (48.0, 55.0),
    ];
    let idx = |t: f64| ((t / 0.5e-3).round() as usize).min(110_000);
    let mut worst_last: (f64, String) = (0.0, String::new());
    let mut worst_ratio: (f64, String) = (0.0, String::new());
    for r in &off.runs {
        let tr = r.trace.as_ref().expect("traces kept");
        let show = matches!(r.model, ModelId::Nominal | ModelId::GainMargin | ModelId::DelayMargin);
        if show {
            println!(
                "{} (noise off), torque p-p first/last window of each quiet interval, Nm; z p-p µm:",
                r.model
            );
        }
        for &(a, b) in &quiet {
            let first = &tr.motor_torque_nm[idx(b - 2.0)..idx(b - 1.5)];
            let last = &tr.motor_torque_nm[idx(b - 0.5)..idx(b)];
            let zl = &tr.tool_position_mm[idx(b - 0.5)..idx(b)];
            let (pf, pl) = (peak_to_peak(first), peak_to_peak(last));
            if pl > 1e-3 && pl / pf > worst_ratio.0 {
                worst_ratio = (
                    pl / pf,
                    format!("{} in [{:.1}, {:.1}]: {pf:.3e} -> {pl:.3e} Nm", r.model, b - 2.0, b),
                );
            }
            if pl > worst_last.0 {
                worst_last = (pl, format!("{} in [{:.1}, {:.1}]", r.model, b - 0.5, b));
            }
            if show {
                println!(
                    "   [{a:4.1},{b:4.1}] {pf:.3e} -> {pl:.3e}  z {:.3e}",
                    peak_to_peak(zl) * 1e3
                );
            }
        }
        if show {
            // The slowest tail: torque p-p over each 0.5 s from 48 s to 55 s.
            let tail: Vec<String> = (0..14)
                .map(|j| {
                    let s = 48.0 + 0.5 * j as f64;
                    format!("{:.1e}", peak_to_peak(&tr.motor_torque_nm[idx(s)..idx(s + 0.5)]))
                })
                .collect();
            println!("   tail 48-55 s by 0.5 s: {}", tail.join(" "));
        }
    }
    println!(
        "largest last-window torque p-p without noise over every run: {:.3e} Nm ({})",
        worst_last.0, worst_last.1
    );
    for r in off.runs.iter().filter(|r| r.model == ModelId::M2(6)) {
        if let Some(ev) = r.stability.evidence() {
            for c in &ev.rest {
                let u = c.signal(armbench_core::stability::Signal::MotorTorque);
                println!(
                    "  M2 #7 rest check {:?}: torque {:.3e} -> {:.3e} Nm at {:?} Hz",
                    c.quiet_interval_s, u.first_peak_to_peak, u.peak_to_peak, u.frequency_hz
                );
            }
        }
    }
    println!(
        "slowest decay (last over first window) of a torque p-p above 1 mNm: {:.4} ({})",
        worst_ratio.0, worst_ratio.1
    );
    // With noise: the judged runs' torque noise, and the margin runs' tail torque p-p.
    let on_tr = judge(
        &Judge::new(JudgeOptions {
            keep_traces: true,
            ..Default::default()
        }),
        t,
    );
    for r in on_tr
        .runs
        .iter()
        .filter(|r| matches!(r.model, ModelId::Nominal | ModelId::GainMargin | ModelId::DelayMargin))
    {
        let tr = r.trace.as_ref().unwrap();
        let w: Vec<String> = quiet
            .iter()
            .map(|&(_, b)| format!("{:.2}", peak_to_peak(&tr.motor_torque_nm[idx(b - 0.5)..idx(b)])))
            .collect();
        let tmax = tr.motor_torque_nm.iter().fold(0.0f64, |m, u| m.max(u.abs()));
        println!(
            "{} (noise on) torque p-p, last 0.5 s of each quiet interval: {} Nm; |u| max {tmax:.2}",
            r.model,
            w.join(" ")
        );
    }
}

fn tune(start: Tuning) {
    let judge_on = Judge::new(JudgeOptions::default());
    let judge_off = Judge::new(JudgeOptions {
        noise: false,
        ..Default::default()
    });
    let evaluations = std::cell::Cell::new(0usize);
    // The cost of a candidate: K_total with the noise on, or None when a constraint fails.
    let cost = |v: &[f64; 7]| -> Option<f64> {
        let t = from_vec(v);
        // Bounds: a notch of at least 5 % damping (no needle notch whose lightly damped poles
        // ring for seconds), no deeper than 0.2, inside 5–300 Hz.
        if !(t.notch_depth >= 0.2
            && t.notch_depth <= 1.0
            && (5.0..=300.0).contains(&t.notch_hz)
            && (0.05..=1.0).contains(&t.notch_pole_damping)
            && t.tf >= 0.0)
        {
            return None;
        }
        let a = margins_of(&t);
        let w = worst(a.margins.iter());
        if a.margins.is_empty() || !margins_ok(&w) {
            return None;
        }
        evaluations.set(evaluations.get() + 1);
        let on = judge(&judge_on, &t);
        if !on.valid() {
            return None;
        }
        let off = judge(&judge_off, &t);
        if !off.valid() {
            return None;
        }
        on.k_total()
    };
    let mut x = to_vec(&start);
    let mut best = match cost(&x) {
        Some(k) => k,
        None => {
            println!("start infeasible");
            return;
        }
    };
    println!("start K_total {best:.3}");
    let mut step = 0.2f64;
    while step >= 0.01 {
        let mut improved = true;
        while improved {
            improved = false;
            for (i, d) in DIRECTIONS.iter().enumerate() {
                for dir in [1.0, -1.0] {
                    let mut y = x;
                    for j in 0..7 {
                        y[j] *= (1.0 + dir * step).powf(d[j]);
                    }
                    if let Some(k) = cost(&y)
                        && k < best - MIN_GAIN
                    {
                        best = k;
                        x = y;
                        improved = true;
                        println!(
                            "step {step:.3} {} {:+}: K_total {best:.3}  {x:?}",
                            DIRECTION_NAMES[i], dir
                        );
                        // Keep going in the direction that helped.
                        loop {
                            let mut z = x;
                            for j in 0..7 {
                                z[j] *= (1.0 + dir * step).powf(d[j]);
                            }
                            match cost(&z) {
                                Some(k) if k < best - MIN_GAIN => {
                                    best = k;
                                    x = z;
                                    println!(
                                        "step {step:.3} {} {:+}: K_total {best:.3}  {x:?}",
                                        DIRECTION_NAMES[i], dir
                                    );
                                }
                                _ => break,
                            }
                        }
                        break;
                    }
                }
            }
        }
        step /= 2.0;
        println!("-- step {step:.3}, {} judged so far", evaluations.get());
    }
    println!("final K_total {best:.4} after {} judged candidates", evaluations.get());
    println!("{:?}", from_vec(&x));
}

/// |L| and its phase on a grid, for M_nom and the models with the worst margins, at every slope.
fn bode(t: &Tuning) {
    use armbench_core::linearisation::LinearPlant;
    use armbench_core::margins::loop_frequency_response;
    let a = margins_of(t);
    let c = a.identification.model().expect("linear").clone();
    let freqs = [
        0.3, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 12.0, 16.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0, 70.0,
        80.0, 100.0, 120.0, 150.0, 200.0, 300.0, 500.0,
    ];
    let models = [ModelId::Nominal, ModelId::M1(5), ModelId::M2(5), ModelId::M2(6)];
    for m in models {
        for lp in LinearPlant::at_every_slope(&m.parameters()) {
            let row: Vec<String> = freqs
                .iter()
                .map(|&f| {
                    let l = loop_frequency_response(&lp, &c, f);
                    format!("{f}:{:.2}/{:.0}", l.norm(), l.arg().to_degrees())
                })
                .collect();
            println!("{m} k={:.2}: {}", lp.spring_slope_nm_per_rad, row.join(" "));
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.first().map(String::as_str).unwrap_or("eval");
    let t = if args.len() >= 8 {
        let v: Vec<f64> = args[1..8].iter().map(|a| a.parse().expect("a number")).collect();
        from_vec(&v.try_into().unwrap())
    } else {
        Tuning::TUNED
    };
    match mode {
        "eval" => eval(&t),
        "tune" => tune(t),
        "margins" => {
            let a = margins_of(&t);
            print_margins(&a);
        }
        "bode" => bode(&t),
        other => panic!("unknown mode {other}"),
    }
}
