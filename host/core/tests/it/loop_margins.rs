//! Loop margins with SPEC §9's conventions: the published figures for the example PID, the
//! same figures from probing the PID as a black box, loops whose margins are known in closed
//! form, and the closed-loop stability verdict against a time simulation.

use std::f64::consts::PI;
use std::time::Instant;

use armbench_core::controller::Controller;
use armbench_core::identification::{DiscreteStateSpace, Identification, identify};
use armbench_core::linearisation::{LinearPlant, PlantColumn, PlantMatrix, PlantRow};
use armbench_core::margins::{LoopMargins, LoopResponse, PreparedController, analyse, loop_frequency_response, loop_margins};
use armbench_core::model::{ModelId, PlantParameters};
use armbench_core::scenario::SAMPLE_TIME_S;
use armbench_sdk::ExamplePid;
use nalgebra::Complex;

const TS: f64 = SAMPLE_TIME_S;

fn nominal_extremes() -> [LinearPlant; 2] {
    let slopes = LinearPlant::at_every_slope(&PlantParameters::nominal());
    [slopes[0].clone(), slopes[4].clone()]
}

fn stable(m: &LoopMargins) -> (f64, f64, f64) {
    assert!(m.closed_loop_stable, "{m:?}");
    (m.gain_margin.unwrap(), m.phase_margin_deg.unwrap(), m.delay_margin_s.unwrap())
}

/// `published` to its printed digits: within half a unit of the last digit, plus a slack of
/// `slack` units (see the SPEC §9 test).
fn agrees(ours: f64, published: f64, unit: f64, slack: f64) -> bool {
    (ours - published).abs() <= (0.5 + slack) * unit
}

#[test]
fn the_example_pid_on_m_nom_has_the_margins_spec_section_9_prints() {
    // SPEC §9: gain margin 6.19 / 6.11, phase margin 53.6° / 60.1°, delay margin 4.99 / 5.06 ms
    // (least stiff / stiffest). Four of the six round to the printed digits; the other two are
    // 6.11534 (printed 6.11) and 53.6525° (printed 53.6), each within 5e-5 relative of a rounding
    // boundary, as a printout of a slightly less exact independent computation would be. Our
    // values agree with a dense re-evaluation (LU per frequency, plain bisection) to 1e-12, and
    // are pinned below to 1e-6 so that any change in the conventions shows.
    let pid = DiscreteStateSpace::example_pid();
    let [soft, stiff] = nominal_extremes();
    let (gm, pm, dm) = stable(&loop_margins(&soft, &pid));
    assert!(agrees(gm, 6.19, 0.01, 0.0) && agrees(pm, 53.6, 0.1, 0.03) && agrees(dm * 1e3, 4.99, 0.01, 0.0), "{gm} {pm} {dm}");
    let (gm2, pm2, dm2) = stable(&loop_margins(&stiff, &pid));
    assert!(agrees(gm2, 6.11, 0.01, 0.04) && agrees(pm2, 60.1, 0.1, 0.0) && agrees(dm2 * 1e3, 5.06, 0.01, 0.0), "{gm2} {pm2} {dm2}");
    for (ours, pinned) in [(gm, 6.189_968), (pm, 53.652_482), (dm * 1e3, 4.993_760), (gm2, 6.115_338), (pm2, 60.094_643), (dm2 * 1e3, 5.059_078)] {
        assert!((ours - pinned).abs() < 1e-6 * pinned, "{ours} vs {pinned}");
    }
}

#[test]
fn margins_from_probing_the_pid_agree_with_its_exact_state_space() {
    let identified = match identify(&ExamplePid::new) {
        Identification::Linear(c) => c.model,
        other => panic!("{other:?}"),
    };
    let exact = DiscreteStateSpace::example_pid();
    for plant in nominal_extremes() {
        let (a, b) = (loop_margins(&plant, &identified), loop_margins(&plant, &exact));
        let ((gm, pm, dm), (gm0, pm0, dm0)) = (stable(&a), stable(&b));
        // The brief's tolerances: 1 % gain, 1 degree, 2 % delay ...
        assert!((gm / gm0 - 1.0).abs() < 0.01 && (pm - pm0).abs() < 1.0 && (dm / dm0 - 1.0).abs() < 0.02);
        // ... and in fact to rounding: the identified model is the PID to ~1e-10.
        for (x, y) in [(gm, gm0), (pm, pm0), (dm, dm0), (a.sensitivity_peak.unwrap(), b.sensitivity_peak.unwrap())] {
            assert!((x / y - 1.0).abs() < 1e-8, "{a:?}\nvs\n{b:?}");
        }
    }
}

/// A plant whose sampled motor angle is a pure integrator `G(z) = Ts β / (z − 1)` (plus seven
/// decoupled, stable, unobserved states), with loop gain 1 and delay `delay_samples` Ts.
fn integrator_plant(beta: f64, delay_s: f64) -> LinearPlant {
    let mut a = PlantMatrix::from_diagonal_element(-1.0);
    a[(0, 0)] = 0.0;
    let mut b = PlantColumn::zeros();
    b[0] = beta;
    let mut c = PlantRow::zeros();
    c[0] = 1.0;
    LinearPlant {
        spring_slope_nm_per_rad: 0.0,
        a,
        b_torque: b,
        b_motor_disturbance: b,
        b_tool_disturbance: PlantColumn::zeros(),
        c_motor_angle: c,
        c_tool_position_mm: PlantRow::zeros(),
        loop_gain: 1.0,
        measurement_delay_s: delay_s,
    }
}

#[test]
fn an_integrator_with_a_whole_number_of_samples_of_delay_has_its_closed_form_margins() {
    // L(z) = κ z^-i / (z − 1) (plant Ts β/(z − 1), controller u = −k y, κ = k β Ts).
    // |L| = κ / (2 sin(θ/2)): gain crossing θc = 2 asin(κ/2); arg L = −iθ − (π/2 + θ/2), so
    // PM = π/2 − θc/2 − iθc, DM = PM Ts / θc; phase crossing at θp = π/(2i + 1), where
    // GM = 2 sin(θp/2) / κ (for i = 0 at the Nyquist frequency: GM = 2/κ).
    let beta = 1.0 / TS;
    for i in [0usize, 1, 3] {
        let kappa = 0.2;
        let plant = integrator_plant(beta, i as f64 * TS);
        let m = loop_margins(&plant, &DiscreteStateSpace::gain(-kappa));
        let theta_c = 2.0 * (kappa / 2.0).asin();
        let pm = PI / 2.0 - theta_c / 2.0 - i as f64 * theta_c;
        let theta_p = PI / (2 * i + 1) as f64;
        let gm = 2.0 * (theta_p / 2.0).sin() / kappa;
        let (got_gm, got_pm, got_dm) = stable(&m);
        assert!((got_gm - gm).abs() < 1e-9 * gm, "i = {i}: GM {got_gm} vs {gm}");
        assert!((got_pm - pm.to_degrees()).abs() < 1e-7, "i = {i}: PM {got_pm} vs {}", pm.to_degrees());
        assert!((got_dm - pm * TS / theta_c).abs() < 1e-9 * pm * TS / theta_c, "i = {i}: DM {got_dm}");
        assert!((m.gain_crossover_hz.unwrap() - theta_c / (2.0 * PI * TS)).abs() < 1e-8);
        assert!((m.phase_crossover_hz.unwrap() - theta_p / (2.0 * PI * TS)).abs() < 1e-6);
        // The closed loop z^i (z − 1) + κ = 0 turns unstable exactly when κ grows by GM.
        for (factor, expected) in [(0.99, true), (1.01, false)] {
            let m = loop_margins(&plant, &DiscreteStateSpace::gain(-kappa * gm * factor));
            assert_eq!(m.closed_loop_stable, expected, "i = {i}, κ × {factor} GM: {m:?}");
        }
    }
}

#[test]
fn a_first_order_lag_has_its_closed_form_margins() {
    // Plant dx/dt = −a x + u: G(z) = (1 − p)/a / (z − p), p = e^{−a Ts}; controller gain k.
    // L = κ/(z − p) with κ = k (1 − p)/a. Phase −180° only at Nyquist: GM = (1 + p)/κ.
    // |e^{jθ} − p| = κ at cos θc = (1 + p² − κ²)/(2p); PM = π − arg(e^{jθc} − p).
    let a_rate = 300.0;
    let mut plant = integrator_plant(1.0, 0.0);
    plant.a[(0, 0)] = -a_rate;
    let p = (-a_rate * TS).exp();
    let k = 2.0 * a_rate; // κ ≈ 0.26: crossing well inside the band
    let kappa = k * (1.0 - p) / a_rate;
    let m = loop_margins(&plant, &DiscreteStateSpace::gain(-k));
    let theta_c = ((1.0 + p * p - kappa * kappa) / (2.0 * p)).acos();
    let pm = PI - (Complex::from_polar(1.0, theta_c) - p).arg();
    let (gm, got_pm, dm) = stable(&m);
    assert!((gm - (1.0 + p) / kappa).abs() < 1e-9 * gm, "{gm}");
    assert!((got_pm - pm.to_degrees()).abs() < 1e-7, "{got_pm} vs {}", pm.to_degrees());
    assert!((dm - pm * TS / theta_c).abs() < 1e-9 * dm);
    // The sensitivity peak is at the Nyquist frequency: 1 / (1 − κ/(1 + p)).
    let s_peak = 1.0 / (1.0 - kappa / (1.0 + p));
    assert!((m.sensitivity_peak.unwrap() - s_peak).abs() < 1e-9 * s_peak, "{m:?} vs {s_peak}");
}

#[test]
fn a_fractional_delay_interpolates_between_two_samples() {
    // Td = 1.3 Ts: Dly = 0.7 z^-1 + 0.3 z^-2 (SPEC §3's interpolation); 2 ms stays 4 samples.
    let beta = 1.0 / TS;
    let controller = DiscreteStateSpace::gain(-0.2);
    for (delay_s, dly) in [
        (1.3 * TS, Box::new(|z: Complex<f64>| 0.7 / z + 0.3 / (z * z)) as Box<dyn Fn(Complex<f64>) -> Complex<f64>>),
        (0.5e-3 * 1.1, Box::new(|z: Complex<f64>| 0.9 / z + 0.1 / (z * z))),
        (0.5e-3 * 4.0, Box::new(|z: Complex<f64>| z.powi(-4))),
    ] {
        let plant = integrator_plant(beta, delay_s);
        for f in [1.0, 100.0, 600.0, 1000.0] {
            let z = Complex::from_polar(1.0, 2.0 * PI * f * TS);
            let expected = 0.2 * dly(z) / (z - 1.0);
            let got = loop_frequency_response(&plant, &controller, f);
            assert!((got - expected).norm() < 1e-12 * expected.norm(), "Td {delay_s}, {f} Hz: {got} vs {expected}");
        }
    }
}

#[test]
fn the_pid_is_stable_with_loop_gain_2_5_and_unstable_with_7() {
    let pid = DiscreteStateSpace::example_pid();
    for slope_index in [0, 4] {
        for (gain, expected) in [(1.0, true), (2.5, true), (7.0, false)] {
            let p = PlantParameters { loop_gain: gain, ..PlantParameters::nominal() };
            let plant = LinearPlant::at_every_slope(&p)[slope_index].clone();
            let m = loop_margins(&plant, &pid);
            assert_eq!(m.closed_loop_stable, expected, "gain ×{gain}, slope {}: {m:?}", plant.spring_slope_nm_per_rad);
            assert_eq!(simulated_stable(&plant), expected, "the time simulation disagrees: gain ×{gain}");
            if !expected {
                // Margins of an unstable loop are not reported.
                assert_eq!(m, LoopMargins { spring_slope_nm_per_rad: m.spring_slope_nm_per_rad, closed_loop_stable: false, gain_margin: None, phase_margin_deg: None, delay_margin_s: None, sensitivity_peak: None, gain_crossover_hz: None, phase_crossover_hz: None });
            }
        }
        // ×2.5 divides the gain margin by 2.5.
        let nominal = loop_margins(&nominal_extremes()[slope_index / 4], &pid).gain_margin.unwrap();
        let p = ModelId::GainMargin.parameters();
        let raised = loop_margins(&LinearPlant::at_every_slope(&p)[slope_index], &pid).gain_margin.unwrap();
        assert!((raised * 2.5 - nominal).abs() < 1e-9 * nominal);
    }
}

/// The frozen-slope linear loop simulated sample by sample with the SDK's PID itself: an
/// impulse of motor torque, then 20 s. Stable iff the motion has died out by 10^-8 of its peak.
fn simulated_stable(plant: &LinearPlant) -> bool {
    let d = plant.discretise();
    let mut pid = ExamplePid::new();
    let mut x = PlantColumn::zeros();
    let mut measured: Vec<f64> = Vec::new();
    let whole = (plant.measurement_delay_s / TS).round() as usize;
    let (mut peak, mut last) = (0.0_f64, 0.0_f64);
    let n = 40_000;
    for k in 0..n {
        let qm = x[0];
        measured.push(qm);
        let y = if k >= whole { measured[k - whole] } else { 0.0 };
        let u = pid.step(y);
        let w = if k == 0 { 1.0 } else { 0.0 };
        x = d.step(&x, plant.loop_gain * u, w, 0.0);
        let size = x.amax();
        if !size.is_finite() || size > 1e6 {
            return false;
        }
        peak = peak.max(size);
        if k >= n - 2000 {
            last = last.max(size);
        }
    }
    last < 1e-8 * peak
}

#[test]
fn a_controller_that_returns_zero_leaves_the_rigid_body_free() {
    // Zero gain is linear, but the loop keeps the plant's pole at z = 1: not asymptotically
    // stable, so no margins.
    let zero = match identify(&|| Zero) {
        Identification::Linear(c) => c.model,
        other => panic!("{other:?}"),
    };
    for plant in nominal_extremes() {
        let m = loop_margins(&plant, &zero);
        assert!(!m.closed_loop_stable && m.gain_margin.is_none() && m.sensitivity_peak.is_none(), "{m:?}");
    }
}

struct Zero;
impl Controller for Zero {
    fn step(&mut self, _: f64) -> f64 {
        0.0
    }
}

#[test]
fn the_search_finds_what_a_dense_scan_finds() {
    // 400 000 log-spaced frequencies from 0.1 mHz to 1 kHz, crossings by sign change: the
    // adaptive search must find the same extremes (to the scan's resolution) and never less.
    let pid = DiscreteStateSpace::example_pid();
    for model in [ModelId::Nominal, ModelId::DelayMargin, ModelId::M2(6)] {
        for plant in LinearPlant::at_every_slope(&model.parameters()).into_iter().step_by(2) {
            let m = loop_margins(&plant, &pid);
            let mut response = LoopResponse::new(&plant, &pid);
            let n = 400_000;
            let fs: Vec<f64> = (0..=n).map(|k| 1e-4 * (1e7f64).powf(k as f64 / n as f64)).collect();
            let ls: Vec<Complex<f64>> = fs.iter().map(|&f| response.at_hz(f)).collect();
            let (mut gm, mut pm, mut s_peak) = (f64::INFINITY, f64::INFINITY, 0.0_f64);
            for k in 0..n {
                let (a, b) = (ls[k], ls[k + 1]);
                s_peak = s_peak.max(1.0 / (1.0 + a).norm());
                if (a.norm() < 1.0) != (b.norm() < 1.0) {
                    let phase = (a.arg() + PI).rem_euclid(2.0 * PI);
                    let phase = if phase > PI { phase - 2.0 * PI } else { phase };
                    if phase.to_degrees().abs() < pm.abs() {
                        pm = phase.to_degrees();
                    }
                }
                if (a.im < 0.0) != (b.im < 0.0) && a.re < 0.0 && a.norm() < 1.0 {
                    gm = gm.min(1.0 / a.norm());
                }
            }
            let label = format!("{model} at {} Nm/rad", plant.spring_slope_nm_per_rad);
            assert!((m.gain_margin.unwrap() / gm - 1.0).abs() < 1e-4, "{label}: GM {m:?} vs scan {gm}");
            assert!((m.phase_margin_deg.unwrap() - pm).abs() < 0.01, "{label}: PM {m:?} vs scan {pm}");
            let peak = m.sensitivity_peak.unwrap();
            assert!(peak >= s_peak * (1.0 - 1e-12) && peak < s_peak * (1.0 + 1e-6), "{label}: {peak} vs scan {s_peak}");
        }
    }
}

#[test]
fn analyse_gives_a_row_per_model_and_slope() {
    let models: Vec<ModelId> = ModelId::all().collect();
    let analysis = analyse(&ExamplePid::new, &models);
    assert!(matches!(analysis.identification, Identification::Linear(_)));
    assert_eq!(analysis.margins.len(), 5 * models.len());
    for (i, row) in analysis.margins.iter().enumerate() {
        assert_eq!(row.model, models[i / 5]);
        let slopes = LinearPlant::at_every_slope(&row.model.parameters());
        assert_eq!(row.margins.spring_slope_nm_per_rad, slopes[i % 5].spring_slope_nm_per_rad);
        // The example PID keeps every model of the benchmark stable at every slope, GM ≥ 2.2.
        assert!(row.margins.closed_loop_stable && row.margins.gain_margin.unwrap() > 2.2, "{} {:?}", row.model, row.margins);
    }
    // One prepared controller gives the same figures as preparing it per plant.
    let model = analysis.identification.model().unwrap();
    let prepared = PreparedController::new(model);
    let plant = LinearPlant::at_every_slope(&ModelId::M1(4).parameters())[2].clone();
    assert_eq!(prepared.margins(&plant), loop_margins(&plant, model));

    // A controller that is not linear gets no rows.
    struct Relay;
    impl Controller for Relay {
        fn step(&mut self, y: f64) -> f64 {
            -y.signum()
        }
    }
    let analysis = analyse(&|| Relay, &models);
    assert!(matches!(analysis.identification, Identification::NotLinear { .. }) && analysis.margins.is_empty());
}

#[test]
fn how_long_an_analysis_takes() {
    // Printed, not asserted: `cargo test --release -- --nocapture how_long`.
    let models: Vec<ModelId> = ModelId::all().collect();
    let mut best = (f64::INFINITY, f64::INFINITY);
    for _ in 0..5 {
        let t = Instant::now();
        let identification = identify(&ExamplePid::new);
        let identified = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let analysis = analyse(&ExamplePid::new, &models);
        best = (best.0.min(identified), best.1.min(t.elapsed().as_secs_f64()));
        assert!(identification.model().is_some() && analysis.margins.len() == 115);
    }
    println!(
        "identify(ExamplePid): {:.3} ms; analyse(ExamplePid, {} models × 5 slopes): {:.2} ms (best of 5, one thread)",
        best.0 * 1e3,
        models.len(),
        best.1 * 1e3
    );
}

#[test]
fn an_absurd_gain_is_an_unstable_loop_found_at_once() {
    // u = −1.7e308 y: every norm the eigenvalue balancing takes overflows. It used to spin
    // there for ever (a hostile entry would hang the judge's linear analysis).
    for gain in [-1.7e308, 1.7e308, -1e200, -1e160] {
        let absurd = match identify(&|| Gain(gain)) {
            Identification::Linear(c) => c.model,
            other => panic!("{gain}: {other:?}"),
        };
        for plant in nominal_extremes() {
            let started = Instant::now();
            let m = loop_margins(&plant, &absurd);
            assert!(!m.closed_loop_stable && m.gain_margin.is_none(), "{gain}: {m:?}");
            assert!(started.elapsed().as_secs_f64() < 5.0, "{gain}: {:?}", started.elapsed());
        }
    }
}

struct Gain(f64);
impl Controller for Gain {
    fn step(&mut self, y: f64) -> f64 {
        self.0 * y
    }
}
