//! The exported plant model (`armbench model --json`, `armbench-model/v1`): it reproduces the
//! judge's plant and delay, it matches its generated schema and reads back as written, and it
//! holds every model and slope under the right names.

use std::path::PathBuf;

use armbench_core::closed_loop::MeasurementDelay;
use armbench_core::gear_spring::GearSpring;
use armbench_core::model::{ModelId, ModelSet};
use armbench_core::plant::{Plant, PlantInputs, PlantState};
use armbench_core::scenario::SAMPLE_TIME_S;
use armbench_results::model_doc::{FREQUENCY_POINTS, ModelPlantDoc, SlopeDoc};
use armbench_results::{MODEL_SCHEMA, ModelDoc};
use nalgebra::{Complex, DMatrix, DVector};
use serde_json::{Value, json};

/// Every model, written to JSON text and read back: the tests below use the numbers a
/// contestant gets, not the ones in memory.
fn document() -> &'static (ModelDoc, String) {
    static DOC: std::sync::OnceLock<(ModelDoc, String)> = std::sync::OnceLock::new();
    DOC.get_or_init(|| {
        let models: Vec<ModelId> = ModelId::all().collect();
        let doc = ModelDoc::new(&models);
        let text = serde_json::to_string(&doc).unwrap();
        let read: ModelDoc = serde_json::from_str(&text).unwrap();
        (read, text)
    })
}

fn dm(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// RK4 sub-steps per sample for the reference simulation. The exported model is exact for a
/// held torque (the zero-order-hold discretisation of the segment's affine plant, and the
/// delay's interpolation, which is linear); the reference is classic RK4, whose global error
/// goes as `(h ω)⁴` for the fastest mode (ω ≈ 2π · 60 Hz at most). At 2 sub-steps per sample
/// it shows, ~2e-8 relative (measured below); at 64 (h = 7.8 µs) it is ~1e-13, and what remains
/// (≤ 5e-11 measured) is rounding, mostly from taking the small signal as the difference of
/// two runs of a rigidly accelerating arm. 1e-9 leaves a margin above that and fails on any
/// modelling difference (a wrong loop gain, delay weight or slope is ≥ 1e-3).
const REFERENCE_SUBSTEPS: usize = 64;
/// Samples simulated per (model, slope): 0.1 s, every mode through a few periods.
const SAMPLES: usize = 200;
/// The agreement required, relative to the largest value of each signal.
const TOLERANCE: f64 = 1e-9;

/// A fixed pseudo-random torque sequence in ±`amplitude` Nm (controller torque).
fn torque_sequence(amplitude: f64, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (0..SAMPLES)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            amplitude * (((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0)
        })
        .collect()
}

struct Agreement {
    qm: f64,
    y: f64,
    z: f64,
}

/// The judge's plant (`Plant`, RK4 at `substeps` per sample, the measurement delay by
/// `MeasurementDelay`) against the exported delayed discrete model, for one slope of one model.
///
/// The plant is affine in each spring segment, so the small-signal response is the difference
/// of two nonlinear runs from the same state in that segment: a baseline with a constant torque
/// that accelerates the arm as a rigid body with the gear deflected to the segment's middle
/// (so it stays there), and the same plus a small pseudo-random torque. Both are checked to
/// stay inside the segment at every sub-step. The difference starts at 0, which is also where
/// the exported model's delay states start.
fn agreement(model: ModelId, slope: &SlopeDoc, substeps: usize) -> Agreement {
    let p = model.parameters();
    let plant = Plant::new(&p);
    let spring = GearSpring::new(&p);
    let gain = p.loop_gain;
    let lo = slope.deflection_from_rad;
    let width = spring.last_breakpoint_rad() / 4.0;
    let hi = slope.deflection_to_rad.unwrap_or(lo + width);
    assert!((spring.stiffness_nm_per_rad(0.5 * (lo + hi)) - slope.spring_slope_nm_per_rad).abs() < 1e-12);

    // The rigid-body acceleration that the gear spring at the segment's middle carries.
    let deflection = 0.5 * (lo + hi);
    let [ja1, ja2, ja3] = p.arm_inertia_kg_m2;
    let [k2, k3] = p.arm_stiffness_nm_per_rad;
    let accel = spring.torque_nm(deflection) / (ja1 + ja2 + ja3);
    let q2 = -(ja2 + ja3) * accel / k2; // qa2 - qa1
    let q3 = q2 - ja3 * accel / k3; // qa3 - qa1
    let x0 = PlantState::from([deflection, 0.0, q2, q3, 0.0, 0.0, 0.0, 0.0]);
    let baseline_nm = accel * (p.motor_inertia_kg_m2 + ja1 + ja2 + ja3) / gain;

    let du = torque_sequence(0.02, model.key().len() as u64 * 31 + slope.segment as u64);
    let h = SAMPLE_TIME_S / substeps as f64;
    let delay = MeasurementDelay::new(p.measurement_delay_s);
    let run = |extra: &dyn Fn(usize) -> f64| {
        let mut x = x0;
        let (mut qm, mut y, mut z, mut records) = (vec![], vec![], vec![], vec![]);
        for k in 0..SAMPLES {
            qm.push(x[0]);
            z.push(plant.tool_position_mm(&x));
            records.push(x[0]);
            y.push(delay.read(&records, k));
            let input = PlantInputs { motor_torque_nm: gain * (baseline_nm + extra(k)), ..Default::default() };
            for _ in 0..substeps {
                let d = Plant::gear_deflection_rad(&x).abs();
                assert!(d >= lo && d < hi, "{model} slope {}: deflection {d} left [{lo}, {hi})", slope.spring_slope_nm_per_rad);
                x = plant.rk4_step(&x, h, &input, &input, &input);
            }
        }
        (qm, y, z)
    };
    let base = run(&|_| 0.0);
    let pert = run(&|k| du[k]);

    let d = &slope.delayed;
    let (phi, gamma, c, e) = (dm(&d.phi), dm(&d.gamma), dm(&d.c), dm(&d.e));
    let mut xa = DVector::zeros(phi.nrows());
    let mut worst = [(0.0f64, 0.0f64); 3];
    for (k, &du_k) in du.iter().enumerate() {
        let model_values = [xa[0], (&c * &xa)[0], (&e * &xa)[0]];
        let judge_values = [pert.0[k] - base.0[k], pert.1[k] - base.1[k], pert.2[k] - base.2[k]];
        for i in 0..3 {
            worst[i].0 = worst[i].0.max((model_values[i] - judge_values[i]).abs());
            worst[i].1 = worst[i].1.max(model_values[i].abs()).max(judge_values[i].abs());
        }
        xa = &phi * &xa + &gamma * du_k;
    }
    let rel = |w: (f64, f64)| {
        assert!(w.1 > 0.0);
        w.0 / w.1
    };
    Agreement { qm: rel(worst[0]), y: rel(worst[1]), z: rel(worst[2]) }
}

#[test]
fn the_exported_model_reproduces_the_judges_plant_and_delay() {
    let (doc, _) = document();
    let mut worst = (0.0f64, String::new());
    for (model, m) in ModelId::all().zip(&doc.models) {
        for s in &m.slopes {
            let a = agreement(model, s, REFERENCE_SUBSTEPS);
            for (what, v) in [("qm", a.qm), ("y", a.y), ("z", a.z)] {
                assert!(v < TOLERANCE, "{model}, slope {}: {what} differs by {v:e} relative", s.spring_slope_nm_per_rad);
                if v > worst.0 {
                    worst = (v, format!("{model}, slope {}, {what}", s.spring_slope_nm_per_rad));
                }
            }
        }
    }
    eprintln!("worst relative difference at {REFERENCE_SUBSTEPS} RK4 sub-steps: {:e} ({})", worst.0, worst.1);
    // At the judge's own 2 sub-steps RK4's error shows (what the tolerance above is about).
    let a = agreement(ModelId::Nominal, doc.models[0].slopes.last().unwrap(), 2);
    eprintln!("M_nom, stiffest slope, at 2 RK4 sub-steps: qm {:e}, y {:e}, z {:e}", a.qm, a.y, a.z);
    assert!(a.qm < 1e-6 && a.y < 1e-6 && a.z < 1e-6, "{:e} {:e} {:e}", a.qm, a.y, a.z);
}

#[test]
fn the_frequency_responses_are_those_of_the_matrices() {
    let (doc, _) = document();
    assert_eq!(doc.frequency_hz.len(), FREQUENCY_POINTS);
    assert_eq!((doc.frequency_hz[0], doc.frequency_hz[FREQUENCY_POINTS - 1]), (0.1, 1000.0));
    assert!(doc.frequency_hz.windows(2).all(|w| w[1] > w[0]));
    let solve = |a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, s: Complex<f64>| {
        let n = a.nrows();
        let m = DMatrix::<Complex<f64>>::identity(n, n) * s - a.map(Complex::from);
        let x = m.lu().solve(&b.map(Complex::from)).unwrap();
        (c.map(Complex::from) * x)[0]
    };
    for m in [&doc.models[0], &doc.models[2], &doc.models[3], &doc.models[22]] {
        for s in &m.slopes {
            let (a, b, c, e) = (dm(&s.continuous.a), dm(&s.continuous.b), dm(&s.continuous.c), dm(&s.continuous.e));
            let d = &s.delayed;
            let fr = &s.frequency_response;
            for i in [0, 57, 120, 199] {
                let f = doc.frequency_hz[i];
                let jw = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
                let z = (jw * doc.sample_time_s).exp();
                // Two implementations of the same solve agree to rounding, which grows with the
                // frequency: at 1000 Hz the angle per torque is ~1e-9 rad/Nm from a system whose
                // entries reach 1e5, and the export's solvers (a static LU, the Hessenberg form)
                // and this dense LU differ by up to ~1e-8 relative there (~1e-12 below 100 Hz).
                let close = |got: (&Vec<f64>, &Vec<f64>), want: Complex<f64>| {
                    let got = Complex::new(got.0[i], got.1[i]);
                    assert!((got - want).norm() <= 1e-7 * want.norm(), "{} {f} Hz: {got} vs {want}", m.label);
                };
                close((&fr.motor_angle_per_torque.re, &fr.motor_angle_per_torque.im), solve(&a, &b, &c, jw));
                close((&fr.tool_position_per_torque.re, &fr.tool_position_per_torque.im), solve(&a, &b, &e, jw));
                close(
                    (&fr.motor_acceleration_per_torque.re, &fr.motor_acceleration_per_torque.im),
                    jw * jw * solve(&a, &b, &c, jw),
                );
                close(
                    (&fr.motor_angle_per_torque_discrete.re, &fr.motor_angle_per_torque_discrete.im),
                    solve(&dm(&s.discrete.phi), &dm(&s.discrete.gamma), &dm(&s.discrete.c), z),
                );
                close(
                    (&fr.measurement_per_torque_discrete.re, &fr.measurement_per_torque_discrete.im),
                    solve(&dm(&d.phi), &dm(&d.gamma), &dm(&d.c), z),
                );
            }
            // The poles are the eigenvalues of `a`: sI − A is singular at each, to rounding
            // relative to |A|.
            for pole in &s.poles {
                let sp = Complex::new(pole.re, pole.im);
                let m8 = DMatrix::<Complex<f64>>::identity(8, 8) * sp - a.map(Complex::from);
                let smallest = m8.singular_values().min();
                assert!(smallest < 1e-10 * a.norm(), "{} pole {sp}: smallest singular value {smallest:e}", m.label);
                let z = (sp * doc.sample_time_s).exp();
                assert!((Complex::new(pole.z_re, pole.z_im) - z).norm() < 1e-15);
            }
        }
    }
}

#[test]
fn every_model_and_slope_is_there_with_its_name() {
    let (doc, _) = document();
    assert_eq!(doc.schema, MODEL_SCHEMA);
    assert_eq!(doc.sample_time_s, 0.0005);
    let names: Vec<&str> = doc.states.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["qm", "qa1", "qa2", "qa3", "dqm", "dqa1", "dqa2", "dqa3"]);
    assert_eq!(doc.models.len(), 23);
    let labels: Vec<String> = doc.models.iter().map(|m| m.label.to_string()).collect();
    assert_eq!(&labels[..4], ["M_nom", "M_nom, loop gain x2.5", "M_nom, delay x4", "M1 #1"]);
    assert_eq!(labels[12], "M1 #10");
    assert_eq!(labels[22], "M2 #10");
    for (model, m) in ModelId::all().zip(&doc.models) {
        assert_eq!(m.model.0, model);
        assert_eq!(m.set, model.set().label());
        let p = model.parameters();
        assert_eq!(m.loop_gain, p.loop_gain);
        assert_eq!(m.parameters.k_low, p.gear_stiffness_low_nm_per_rad);
        // Five slopes, least stiff first, from k_low to k_high in four equal steps.
        let k: Vec<f64> = m.slopes.iter().map(|s| s.spring_slope_nm_per_rad).collect();
        assert_eq!(k.len(), 5, "{model}");
        let (lo, hi) = (p.gear_stiffness_low_nm_per_rad, p.gear_stiffness_high_nm_per_rad);
        for (i, k) in k.iter().enumerate() {
            assert!((k - (lo + (hi - lo) * i as f64 / 4.0)).abs() < 1e-12 * hi, "{model}: {k}");
            assert_eq!(m.slopes[i].segment, i as u32);
        }
        assert_eq!(m.slopes[4].deflection_to_rad, None);
        assert!((m.slopes[4].deflection_from_rad - 4.0 * m.parameters.breakpoint_spacing_rad).abs() < 1e-15);
        // B is per Nm before the loop gain: the loop gain times the motor disturbance's column.
        for s in &m.slopes {
            assert_eq!(s.continuous.a.len(), 8);
            assert!(s.continuous.a.iter().all(|r| r.len() == 8));
            assert_eq!(s.continuous.b_w[4][0], 1.0 / p.motor_inertia_kg_m2);
            for (b, b_w) in s.continuous.b.iter().zip(&s.continuous.b_w) {
                assert_eq!(b[0], p.loop_gain * b_w[0]);
            }
            let n = 8 + m.measurement_delay.states as usize;
            assert_eq!(s.delayed.states.len(), n);
            assert_eq!((s.delayed.phi.len(), s.delayed.phi[0].len(), s.delayed.c[0].len()), (n, n, n));
            assert_eq!(s.poles.len(), 8);
            assert_eq!(s.poles[0].damping, None, "the rigid-body pole s = 0");
        }
    }
    let nominal = &doc.models[0];
    let k: Vec<f64> = nominal.slopes.iter().map(|s| (s.spring_slope_nm_per_rad * 1e3).round() / 1e3).collect();
    assert_eq!(k, [16.667, 37.5, 58.333, 79.167, 100.0]);
    let delay = |m: &ModelPlantDoc| (m.measurement_delay.whole_samples, m.measurement_delay.fraction, m.measurement_delay.states);
    assert_eq!(delay(&doc.models[0]), (1, 0.0, 1));
    assert_eq!(delay(&doc.models[2]), (4, 0.0, 4), "delay x4: 2 ms");
    let (i, r, n) = delay(&doc.models[3]);
    assert!(i == 1 && (r - 0.1).abs() < 1e-12 && n == 2, "M1: 0.55 ms");
    assert_eq!(doc.models[1].loop_gain, 2.5);
    assert_eq!(ModelId::all_of(ModelSet::M2).len(), 10);
}

fn validator() -> jsonschema::Validator {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("jsonschemas/model-v1.json");
    let schema: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    jsonschema::draft202012::new(&schema).unwrap()
}

#[test]
fn the_document_matches_its_schema_and_reads_back_as_written() {
    let (doc, text) = document();
    let value: Value = serde_json::from_str(text).unwrap();
    let v = validator();
    let errors: Vec<String> = v.iter_errors(&value).map(|e| format!("{}: {e}", e.instance_path())).collect();
    assert!(errors.is_empty(), "{}", errors.join("\n"));
    // Exact round trip: serde_json writes the shortest text that reads back as the same f64.
    assert_eq!(&serde_json::from_str::<ModelDoc>(text).unwrap(), doc);
    assert_eq!(&serde_json::to_string(doc).unwrap(), text);

    // And what breaks it fails.
    let mut bad = value.clone();
    bad["schema"] = json!("armbench-model/v0");
    assert!(!v.is_valid(&bad));
    let mut bad = value.clone();
    bad["models"][0]["slopes"][0]["continuous"].as_object_mut().unwrap().remove("b_v");
    assert!(!v.is_valid(&bad));
    let mut bad = value.clone();
    bad["models"][0]["label"] = json!("M3 #1");
    assert!(!v.is_valid(&bad));
    let mut bad = value;
    bad["models"][0]["slopes"][0]["discrete"]["phi"][0][0] = json!("one");
    assert!(!v.is_valid(&bad));
}
