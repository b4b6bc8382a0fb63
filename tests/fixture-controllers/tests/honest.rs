//! The honest fixture controllers (`armbench_fixture_controllers::honest`), judged natively
//! with the real judge: each must be valid. And the LQG's design: its baked matrices must
//! still follow from its design weights on the nominal plant, and its loop must keep the
//! margins it was tuned under on every model and gear slope.
//!
//! The design program is here too, behind `#[ignore]`:
//! - `print_lqg_matrices` prints `LQG_MATRICES` as Rust for `src/honest.rs`, from `LQG_DESIGN`;
//! - `tune_lqg` is the coordinate search that found `LQG_DESIGN` (see its comment).

use std::sync::{Arc, Mutex};

use armbench_core::evaluation::RequirementKind;
use armbench_core::linearisation::{LinearPlant, PlantColumn};
use armbench_core::margins::analyse;
use armbench_core::model::{ModelId, ModelSet, PlantParameters};
use armbench_core::{Evaluation, judge_native};
use armbench_fixture_controllers::honest::{
    Adaptive, LQG_DESIGN, LQG_DISTURBANCE_STATE, LQG_MATRICES, LQG_MEASURED_STATE, LQG_STATES, Lqg,
    LqgDesign, LqgMatrices, StartupRamp, TORQUE_LIMIT,
};
use armbench_sdk::{Controller, ExamplePid};

const N: usize = LQG_STATES;
/// Dense matrices of the design (small: 10 × 10 at most).
type Mat = Vec<Vec<f64>>;

// Plain dense linear algebra for the design (this crate does not depend on nalgebra).

fn zeros(r: usize, c: usize) -> Mat {
    vec![vec![0.0; c]; r]
}
fn eye(n: usize) -> Mat {
    let mut m = zeros(n, n);
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}
fn mul(a: &Mat, b: &Mat) -> Mat {
    let (n, k, m) = (a.len(), b.len(), b[0].len());
    let mut c = zeros(n, m);
    for i in 0..n {
        for l in 0..k {
            let v = a[i][l];
            if v != 0.0 {
                for j in 0..m {
                    c[i][j] += v * b[l][j];
                }
            }
        }
    }
    c
}
fn tr(a: &Mat) -> Mat {
    let mut t = zeros(a[0].len(), a.len());
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            t[j][i] = *v;
        }
    }
    t
}
fn add(a: &Mat, b: &Mat) -> Mat {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p + q).collect())
        .collect()
}
fn inv(a: &Mat) -> Mat {
    let n = a.len();
    let mut m = a.clone();
    let mut r = eye(n);
    for col in 0..n {
        let p = (col..n)
            .max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
            .unwrap();
        m.swap(col, p);
        r.swap(col, p);
        let d = m[col][col];
        assert!(d != 0.0, "singular");
        for j in 0..n {
            m[col][j] /= d;
            r[col][j] /= d;
        }
        for i in 0..n {
            if i != col {
                let f = m[i][col];
                if f != 0.0 {
                    for j in 0..n {
                        m[i][j] -= f * m[col][j];
                        r[i][j] -= f * r[col][j];
                    }
                }
            }
        }
    }
    r
}
fn outer(u: &[f64], v: &[f64], s: f64) -> Mat {
    u.iter()
        .map(|a| v.iter().map(|b| s * a * b).collect())
        .collect()
}
fn norm(a: &Mat) -> f64 {
    a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

/// The stabilising solution of `P = A'PA − A'PB (r + B'PB)⁻¹ B'PA + Q` (one input), by the
/// structured doubling algorithm.
fn dare(a: &Mat, b: &[f64], q: &Mat, r: f64) -> Mat {
    let n = a.len();
    let (mut ak, mut gk, mut hk) = (a.clone(), outer(b, b, 1.0 / r), q.clone());
    for _ in 0..200 {
        let w = inv(&add(&eye(n), &mul(&gk, &hk)));
        let aw = mul(&ak, &w);
        let a1 = mul(&aw, &ak);
        let g1 = add(&gk, &mul(&mul(&aw, &gk), &tr(&ak)));
        let h1 = add(&hk, &mul(&mul(&tr(&ak), &hk), &mul(&w, &ak)));
        let change = norm(&add(
            &h1,
            &hk.iter().map(|r| r.iter().map(|v| -v).collect()).collect(),
        ));
        let done = change <= 1e-15 * norm(&h1);
        (ak, gk, hk) = (a1, g1, h1);
        if done {
            return hk;
        }
    }
    panic!("the doubling did not converge");
}

/// The LQG's matrices from its design (see [`LqgDesign`] for the model and the costs).
fn design(d: &LqgDesign) -> LqgMatrices {
    let p = PlantParameters::nominal();
    let continuous = LinearPlant::new(&p, d.spring_slope_nm_per_rad);
    let plant = continuous.discretise();
    let column = |c: &PlantColumn| -> Vec<f64> { c.iter().copied().collect() };
    let phi: Mat = (0..8)
        .map(|i| (0..8).map(|j| plant.phi[(i, j)]).collect())
        .collect();
    let gamma = column(&plant.gamma_torque);
    let cz: Vec<f64> = plant.c_tool_position_mm.iter().copied().collect();
    let cm: Vec<f64> = plant.c_motor_angle.iter().copied().collect();
    // The zero-order-hold input column of another input direction `b` (the same exact
    // discretisation, through the plant's tool-disturbance slot).
    let held = |b: PlantColumn| {
        column(
            &LinearPlant {
                b_tool_disturbance: b,
                ..continuous.clone()
            }
            .discretise()
            .gamma_tool_disturbance,
        )
    };
    let pair = |from: usize, inertia_from: f64, to: usize, inertia_to: f64| {
        let mut b = PlantColumn::zeros();
        b[4 + from] = -1.0 / inertia_from;
        b[4 + to] = 1.0 / inertia_to;
        held(b)
    };
    let [ja1, ja2, ja3] = p.arm_inertia_kg_m2;
    let gear = pair(0, p.motor_inertia_kg_m2, 1, ja1);
    let arm2 = pair(1, ja1, 2, ja2);
    let arm3 = pair(2, ja2, 3, ja3);
    let tool = column(&plant.gamma_tool_disturbance);

    // The regulator, on the plant and the output filter, written in f̃ = u + d and c̃ = c + d
    // (d is constant, so the design is free of it): x⁺ = Φx + Γ(a f̃ + (1−a) c̃),
    // f̃⁺ = a f̃ + (1−a) c̃; cost x'Qx + q_torque f̃² + r c̃².
    let mut cz_rate = vec![0.0; 8];
    cz_rate[4..].copy_from_slice(&cz[..4]);
    let mut q = add(&outer(&cz, &cz, d.q_tool), &outer(&cm, &cm, d.q_motor));
    q = add(&q, &outer(&cz_rate, &cz_rate, d.q_tool_rate));
    q[4][4] += d.q_motor_rate;
    let pole = (-2.0 * std::f64::consts::PI * d.filter_hz * plant.sample_time_s).exp();
    let mut a9 = zeros(9, 9);
    let mut b9 = vec![0.0; 9];
    let mut q9 = zeros(9, 9);
    for i in 0..8 {
        a9[i][..8].copy_from_slice(&phi[i]);
        a9[i][8] = pole * gamma[i];
        b9[i] = (1.0 - pole) * gamma[i];
        q9[i][..8].copy_from_slice(&q[i]);
    }
    a9[8][8] = pole;
    b9[8] = 1.0 - pole;
    q9[8][8] = d.q_torque;
    let p9 = dare(&a9, &b9, &q9, d.r);
    let pb: Vec<f64> = (0..9)
        .map(|i| (0..9).map(|j| p9[i][j] * b9[j]).sum())
        .collect();
    let bpb: f64 = (0..9).map(|i| b9[i] * pb[i]).sum();
    let k9: Vec<f64> = (0..9)
        .map(|j| (0..9).map(|i| pb[i] * a9[i][j]).sum::<f64>() / (d.r + bpb))
        .collect();
    // c = c̃ − d = −K x − k_f (u + d) − d.
    let mut k = [0.0; N];
    k[..8].copy_from_slice(&k9[..8]);
    k[LQG_DISTURBANCE_STATE] = k9[8] + 1.0;
    let k_f = k9[8];

    // The Kalman filter's model: plant, delayed motor angle, disturbance at the motor.
    let mut a = [[0.0; N]; N];
    let mut b = [0.0; N];
    for i in 0..8 {
        a[i][..8].copy_from_slice(&phi[i]);
        a[i][LQG_DISTURBANCE_STATE] = gamma[i];
        b[i] = gamma[i];
    }
    a[LQG_MEASURED_STATE][..8].copy_from_slice(&cm);
    a[LQG_DISTURBANCE_STATE][LQG_DISTURBANCE_STATE] = 1.0;
    let padded =
        |g: &[f64]| -> Vec<f64> { (0..N).map(|i| if i < 8 { g[i] } else { 0.0 }).collect() };
    let mut w = zeros(N, N);
    for (g, intensity) in [
        (&gamma, d.w_torque),
        (&tool, d.w_tool),
        (&gear, d.w_gear),
        (&arm2, d.w_arm),
        (&arm3, d.w_arm),
    ] {
        let g = padded(g);
        w = add(&w, &outer(&g, &g, intensity));
    }
    w[LQG_DISTURBANCE_STATE][LQG_DISTURBANCE_STATE] += d.w_disturbance;
    let mut c = vec![0.0; N];
    c[LQG_MEASURED_STATE] = 1.0;
    let a_rows: Mat = a.iter().map(|r| r.to_vec()).collect();
    let s = dare(&tr(&a_rows), &c, &w, d.v);
    let innovation_variance = s[LQG_MEASURED_STATE][LQG_MEASURED_STATE] + d.v;
    let m = std::array::from_fn(|i| s[i][LQG_MEASURED_STATE] / innovation_variance);
    LqgMatrices {
        a,
        b,
        m,
        k,
        k_f,
        filter_pole: pole,
    }
}

/// Prints an evaluation's verdict and costs, and every failed requirement.
fn report(name: &str, e: &Evaluation) {
    eprintln!(
        "{name}: {} — K_total {:.2} (K_nom {:.2}, K1 {:.2}, K2 {:.2}; K_total exactly {:?})",
        e.verdict,
        e.k_total().unwrap_or(f64::NAN),
        e.k_nom().unwrap_or(f64::NAN),
        e.k1().unwrap_or(f64::NAN),
        e.k2().unwrap_or(f64::NAN),
        e.k_total()
    );
    for r in e.failed_requirements() {
        eprintln!(
            "  failed: {} on {} ({}): {:?} (limit {}) {:?}",
            r.kind.key(),
            r.scope,
            r.model,
            r.value,
            r.limit,
            r.detail
        );
    }
    if let Some(d) = &e.disqualification {
        eprintln!("  disqualified: {d}");
    }
}

fn assert_valid(name: &str, e: &Evaluation) {
    report(name, e);
    assert!(e.valid(), "{name} is not valid: {:?}", e.verdict);
    for r in &e.runs {
        assert!(
            r.stability.is_stable(),
            "{name}: {} is not stable: {}",
            r.model,
            r.stability
        );
    }
}

// ---------------------------------------------------------------------------------------------
// LQG

/// Every number of two sets of matrices, named.
fn entries(m: &LqgMatrices) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (i, row) in m.a.iter().enumerate() {
        out.extend(
            row.iter()
                .enumerate()
                .map(|(j, v)| (format!("a[{i}][{j}]"), *v)),
        );
    }
    for (name, v) in [("b", &m.b), ("m", &m.m), ("k", &m.k)] {
        out.extend(
            v.iter()
                .enumerate()
                .map(|(i, v)| (format!("{name}[{i}]"), *v)),
        );
    }
    out.push(("k_f".into(), m.k_f));
    out.push(("filter_pole".into(), m.filter_pole));
    out
}

#[test]
fn lqg_matrices_follow_from_their_design() {
    let fresh = design(&LQG_DESIGN);
    for ((name, baked), (_, designed)) in entries(&LQG_MATRICES).into_iter().zip(entries(&fresh)) {
        assert!(
            (baked - designed).abs() <= 1e-9 * designed.abs() + 1e-300,
            "{name}: baked {baked:e}, the design gives {designed:e} (rerun `print_lqg_matrices`)"
        );
    }
}

/// The margin floors `tune_lqg` kept: on M_nom, gain margin and delay margin (s) (the "loop
/// gain x2.5" and "delay x4" runs need 2.5 and 1.5 ms); on every model of M1 and M2, gain,
/// phase (degrees) and delay (s) margins. On every slope of every model.
const LQG_FLOORS: [f64; 5] = [3.0, 1.8e-3, 2.0, 20.0, 1.0e-3];

#[test]
fn lqg_keeps_its_margins_on_every_model_and_slope() {
    let models: Vec<ModelId> = ModelId::all().collect();
    let analysis = analyse(&Lqg::new, &models);
    let identified = analysis
        .identification
        .model()
        .expect("the LQG is linear below the clamp");
    // Its minimal order: the 10 observer states and the filter, less one (the delayed motor
    // angle is a combination of the others once the loop runs).
    assert!(
        identified.order() <= LQG_STATES + 1,
        "order {}",
        identified.order()
    );
    eprintln!("LQG: identified with order {}", identified.order());
    assert_eq!(analysis.margins.len(), 5 * models.len());
    let [gm_nom, dm_nom, gm_12, pm_12, dm_12] = LQG_FLOORS;
    for set in ModelSet::ALL {
        let (mut gm, mut pm, mut dm) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for row in analysis.margins.iter().filter(|r| r.model.set() == set) {
            let m = &row.margins;
            let at = format!(
                "{} at slope {:.3} Nm/rad",
                row.model, m.spring_slope_nm_per_rad
            );
            assert!(m.closed_loop_stable, "closed loop unstable on {at}");
            let g = m.gain_margin.unwrap_or(f64::INFINITY);
            let p = m.phase_margin_deg.expect("a gain crossing");
            let d = m.delay_margin_s.expect("a gain crossing");
            match row.model {
                ModelId::Nominal => {
                    assert!(g >= gm_nom, "gain margin {g} on {at}");
                    assert!(d >= dm_nom, "delay margin {d} s on {at}");
                }
                ModelId::M1(_) | ModelId::M2(_) => {
                    assert!(g >= gm_12, "gain margin {g} on {at}");
                    assert!(p >= pm_12, "phase margin {p}° on {at}");
                    assert!(d >= dm_12, "delay margin {d} s on {at}");
                }
                ModelId::GainMargin | ModelId::DelayMargin => {}
            }
            if matches!(
                row.model,
                ModelId::Nominal | ModelId::M1(_) | ModelId::M2(_)
            ) {
                (gm, pm, dm) = (gm.min(g), pm.min(p), dm.min(d));
            }
        }
        eprintln!(
            "LQG on {}: worst gain margin {gm:.3}, phase margin {pm:.1}°, delay margin {:.3} ms",
            set.label(),
            dm * 1e3
        );
    }
}

/// The linear plant frozen at `slope` with constant disturbances `w` (motor) and `v` (tool)
/// from rest, under the LQG, for `seconds`: the final motor angle and torque.
fn lqg_at_rest_under(slope: f64, w: f64, v: f64, seconds: f64) -> (f64, f64) {
    let plant = LinearPlant::new(&PlantParameters::nominal(), slope).discretise();
    let mut lqg = Lqg::new();
    let mut x = PlantColumn::zeros();
    let (mut y, mut u) = (0.0, 0.0);
    for _ in 0..(seconds / armbench_sdk::TS) as usize {
        u = lqg.step(y);
        y = x[0]; // measured one sample later
        x = plant.step(&x, u, w, v);
    }
    (x[0], u)
}

#[test]
fn lqg_cancels_constant_torques_with_its_disturbance_estimate() {
    // The motor angle returns to zero and the torque balances the disturbances (no friction at
    // rest): integral action, at the least stiff slope and the stiffest.
    for slope in [100.0 / 6.0, 100.0] {
        for (w, v) in [(1.0, 0.0), (0.0, -1.0), (3.5, 0.0), (7.0, -7.0)] {
            let (qm, u) = lqg_at_rest_under(slope, w, v, 10.0);
            assert!(qm.abs() < 1e-9, "slope {slope}, w {w}, v {v}: qm {qm}");
            assert!(
                (u + w + v).abs() < 1e-6,
                "slope {slope}, w {w}, v {v}: u {u}"
            );
        }
    }
}

#[test]
fn lqg_remembers_the_clamped_torque() {
    // A large constant angle drives it to the clamp, and its estimate holds the clamped torque.
    let mut lqg = Lqg::new();
    let mut u = 0.0;
    for _ in 0..4000 {
        u = lqg.step(1.0);
        assert!(u.abs() <= TORQUE_LIMIT && u.is_finite());
    }
    assert_eq!(u, -TORQUE_LIMIT);
    assert!(lqg.estimate().iter().all(|v| v.is_finite()));
}

#[test]
fn lqg_is_valid_and_better_than_the_example_pid() {
    let lqg = judge_native(Lqg::new);
    let pid = judge_native(ExamplePid::new);
    report("example PID", &pid);
    assert_valid("LQG", &lqg);
    assert!(lqg.k_total().unwrap() < pid.k_total().unwrap());
}

// ---------------------------------------------------------------------------------------------
// Startup ramp

/// A deterministic test signal: a few sines and a small pseudo-random part, rad.
fn test_signal(k: usize) -> f64 {
    let t = k as f64 * armbench_sdk::TS;
    let hash = (k as u64)
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .rotate_left(17) as f64
        / u64::MAX as f64;
    1e-3 * (t * 7.0).sin() + 3e-4 * (t * 190.0).sin() + 2e-4 * (hash - 0.5)
}

#[test]
fn startup_ramp_scales_the_example_pid_then_is_it() {
    let (mut ramp, mut pid) = (StartupRamp::new(), ExamplePid::new());
    for k in 0..3000 {
        let y = test_signal(k);
        let (r, p) = (ramp.step(y), pid.step(y));
        if k < StartupRamp::RAMP_SAMPLES as usize {
            let scale = 0.3 + 0.7 * k as f64 / 500.0;
            assert!(
                (r - scale * p).abs() <= 1e-15 * p.abs(),
                "sample {k}: {r} vs {scale} · {p}"
            );
        } else {
            assert_eq!(r.to_bits(), p.to_bits(), "sample {k}");
        }
    }
    assert_eq!(StartupRamp::scale(0), 0.3);
    assert_eq!(StartupRamp::scale(500), 1.0);
}

#[test]
fn startup_ramp_is_valid() {
    assert_valid("startup ramp", &judge_native(StartupRamp::new));
}

// ---------------------------------------------------------------------------------------------
// Adaptive

/// Gaussian white noise of standard deviation `sigma` (a fixed-seed xorshift and Box–Muller:
/// the test's own, not the benchmark's sequence).
fn white_noise(sigma: f64, n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed | 1;
    let mut uniform = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            sigma * (-2.0 * uniform().ln()).sqrt() * (2.0 * std::f64::consts::PI * uniform()).cos()
        })
        .collect()
}

#[test]
fn adaptive_cutoff_follows_the_noise_power_within_its_bounds() {
    let sigma = (0.5e-10_f64 / 0.5e-3).sqrt();
    let cutoff_after = |scale: f64| {
        let mut c = Adaptive::new();
        assert_eq!(c.cutoff_hz(), Adaptive::CUTOFF_MAX_HZ);
        for y in white_noise(scale * sigma, 8000, 7) {
            c.step(y);
        }
        c.cutoff_hz()
    };
    let at_benchmark_noise = cutoff_after(1.0);
    assert!(
        (at_benchmark_noise - Adaptive::CUTOFF_REF_HZ).abs() < 0.15 * Adaptive::CUTOFF_REF_HZ,
        "{at_benchmark_noise}"
    );
    let (louder, quieter) = (cutoff_after(1.3), cutoff_after(0.8));
    assert!(
        louder < at_benchmark_noise && at_benchmark_noise < quieter,
        "{louder} {at_benchmark_noise} {quieter}"
    );
    assert_eq!(cutoff_after(3.0), Adaptive::CUTOFF_MIN_HZ);
    assert_eq!(cutoff_after(0.3), Adaptive::CUTOFF_MAX_HZ);
}

#[test]
fn adaptive_does_not_count_samples() {
    // From rest, the same signal after any number of zero samples gives the same torques.
    let signal: Vec<f64> = (0..4000).map(test_signal).collect();
    let mut fresh = Adaptive::new();
    let reference: Vec<f64> = signal.iter().map(|&y| fresh.step(y)).collect();
    for delay in [1, 777, 20_000] {
        let mut late = Adaptive::new();
        for _ in 0..delay {
            assert_eq!(late.step(0.0), 0.0);
        }
        for (k, (&y, &u)) in signal.iter().zip(&reference).enumerate() {
            assert_eq!(
                late.step(y).to_bits(),
                u.to_bits(),
                "delay {delay}, sample {k}"
            );
        }
    }
}

/// An [`Adaptive`] that reports the range of its cutoff when dropped.
struct Recorded {
    inner: Adaptive,
    range: (f64, f64),
    sink: Arc<Mutex<(f64, f64)>>,
}

impl Controller for Recorded {
    fn step(&mut self, y: f64) -> f64 {
        let u = self.inner.step(y);
        let f = self.inner.cutoff_hz();
        self.range = (self.range.0.min(f), self.range.1.max(f));
        u
    }
}

impl Drop for Recorded {
    fn drop(&mut self) {
        let mut all = self.sink.lock().unwrap();
        *all = (all.0.min(self.range.0), all.1.max(self.range.1));
    }
}

#[test]
fn adaptive_is_valid_and_adapts_in_the_judged_runs() {
    let sink = Arc::new(Mutex::new((f64::INFINITY, f64::NEG_INFINITY)));
    let factory = {
        let sink = Arc::clone(&sink);
        move || Recorded {
            inner: Adaptive::new(),
            range: (f64::INFINITY, f64::NEG_INFINITY),
            sink: Arc::clone(&sink),
        }
    };
    let e = judge_native(factory);
    assert_valid("adaptive", &e);
    let (lo, hi) = *sink.lock().unwrap();
    eprintln!("adaptive: cutoff between {lo:.1} and {hi:.1} Hz over the judged runs");
    // Near 300 Hz with the noise, at 600 Hz in the noise-free companions.
    assert!(
        lo < 0.9 * Adaptive::CUTOFF_REF_HZ && hi == Adaptive::CUTOFF_MAX_HZ,
        "{lo} {hi}"
    );
}

// ---------------------------------------------------------------------------------------------
// The design program

/// Prints [`LQG_MATRICES`] as Rust, designed from [`LQG_DESIGN`]:
/// `cargo test -p armbench-fixture-controllers --test honest -- --ignored print_lqg_matrices --nocapture`.
#[test]
#[ignore = "a design tool: prints the constants for src/honest.rs"]
fn print_lqg_matrices() {
    let m = design(&LQG_DESIGN);
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("pub const LQG_MATRICES: LqgMatrices = LqgMatrices {{");
    println!("    a: [");
    for row in &m.a {
        println!("        [{}],", list(row));
    }
    println!("    ],");
    println!("    b: [{}],", list(&m.b));
    println!("    m: [{}],", list(&m.m));
    println!("    k: [{}],", list(&m.k));
    println!("    k_f: {:?},", m.k_f);
    println!("    filter_pole: {:?},", m.filter_pole);
    println!("}};");
}

/// What `tune_lqg` minimises: K_total, plus penalties that keep 10 % from every criterion's
/// limit, every run stable, every frozen loop stable, and the margins above [`LQG_FLOORS`].
fn objective(d: &LqgDesign) -> (f64, String) {
    let mat = design(d);
    let models: Vec<ModelId> = ModelId::all().collect();
    let probed = mat.clone();
    let analysis = analyse(&move || Lqg::with_matrices(probed.clone()), &models);
    let [gm_nom_floor, dm_nom_floor, gm_floor, pm_floor, dm_floor] = LQG_FLOORS;
    let (mut gm_nom, mut dm_nom) = (f64::INFINITY, f64::INFINITY);
    let (mut gm, mut pm, mut dm, mut unstable) = (f64::INFINITY, f64::INFINITY, f64::INFINITY, 0);
    for row in &analysis.margins {
        let m = &row.margins;
        if !m.closed_loop_stable {
            unstable += 1;
        } else if row.model == ModelId::Nominal {
            gm_nom = gm_nom.min(m.gain_margin.unwrap_or(f64::INFINITY));
            dm_nom = dm_nom.min(m.delay_margin_s.unwrap_or(f64::INFINITY));
        } else if matches!(row.model, ModelId::M1(_) | ModelId::M2(_)) {
            gm = gm.min(m.gain_margin.unwrap_or(f64::INFINITY));
            pm = pm.min(m.phase_margin_deg.unwrap_or(f64::INFINITY));
            dm = dm.min(m.delay_margin_s.unwrap_or(f64::INFINITY));
        }
    }
    if analysis.margins.is_empty() {
        unstable = 5 * models.len();
    }
    let mut penalty = 50.0 * unstable as f64;
    penalty += 200.0 * (gm_nom_floor - gm_nom).max(0.0)
        + 200.0 * ((dm_nom_floor - dm_nom) / 1e-3).max(0.0);
    penalty += 200.0 * (gm_floor - gm).max(0.0)
        + 5.0 * (pm_floor - pm).max(0.0)
        + 200.0 * ((dm_floor - dm) / 1e-3).max(0.0);
    let e = judge_native(|| Lqg::with_matrices(mat.clone()));
    for r in &e.requirements {
        penalty += match (r.kind, r.value) {
            (RequirementKind::Criterion(_), Some(v)) => {
                300.0 * (v / (0.9 * r.limit) - 1.0).max(0.0) + if r.passed { 0.0 } else { 50.0 }
            }
            _ if !r.passed => 150.0,
            _ => 0.0,
        };
    }
    let k = e.k_total().unwrap_or(5000.0);
    let failed = e.failed_requirements().count();
    (
        k + penalty,
        format!(
            "K_total {k:.2}, {failed} failed, {unstable} unstable loops; M_nom gm {gm_nom:.2} dm {:.2} ms; M1/M2 gm {gm:.2} pm {pm:.1}° dm {:.2} ms",
            dm_nom * 1e3,
            dm * 1e3
        ),
    )
}

/// The coordinate search that found [`LQG_DESIGN`]: multiplicative steps along each weight
/// (√ of the last step once none helps, from `TUNE_STEP`, default 2, down to about 2 %), a step
/// taken when it lowers [`objective`] by 0.01. `r` and `v` stay fixed (only the ratios
/// matter). Starts from `LQG_DESIGN`, or from `LQG_START` (the 12 tuned numbers, comma-separated,
/// in the order of `NAMES`). About a second per candidate on two cores.
///
/// How `LQG_DESIGN` was found. The first designs (weights on the motor or the tool only, the
/// Kalman filter with noise on the torques only, on any one slope) were unstable on every slope
/// but the one designed on: the controller inverts the motor's antiresonances (a sharp peak of
/// |C| at 3 Hz for the least stiff slope), and they move with the slope and the model, while
/// the state feedback alone (true states) was robust. The fictitious noise across the gear
/// spring (`w_gear`) made every frozen loop stable (K_total about 390, T_NOISE and the
/// settling times failing); this search then reached 202 (valid), the tool-rate weight 180,
/// the output low-pass (it keeps T_NOISE and T_MAX down) 149 with a 5.6° phase margin on an M2
/// model, and with the margin floors of [`LQG_FLOORS`] 144.35 (restarts with steps of 2 and 8
/// found nothing better; one from the least stiff slope ended at 145.0). K_total's largest
/// terms are then T_MAX (about 14–19 of each set's K) and the settling times on M1/M2.
#[test]
#[ignore = "a design tool: the tuning of LQG_DESIGN (several minutes)"]
fn tune_lqg() {
    const NAMES: [&str; 12] = [
        "slope",
        "q_tool",
        "q_tool_rate",
        "q_motor",
        "q_motor_rate",
        "q_torque",
        "filter_hz",
        "w_torque",
        "w_tool",
        "w_gear",
        "w_arm",
        "w_disturbance",
    ];
    let to_design = |x: &[f64; 12]| LqgDesign {
        spring_slope_nm_per_rad: x[0].clamp(100.0 / 6.0, 100.0),
        q_tool: x[1],
        q_tool_rate: x[2],
        q_motor: x[3],
        q_motor_rate: x[4],
        q_torque: x[5],
        filter_hz: x[6],
        w_torque: x[7],
        w_tool: x[8],
        w_gear: x[9],
        w_arm: x[10],
        w_disturbance: x[11],
        ..LQG_DESIGN
    };
    let d = LQG_DESIGN;
    let mut x = [
        d.spring_slope_nm_per_rad,
        d.q_tool,
        d.q_tool_rate,
        d.q_motor,
        d.q_motor_rate,
        d.q_torque,
        d.filter_hz,
        d.w_torque,
        d.w_tool,
        d.w_gear,
        d.w_arm,
        d.w_disturbance,
    ];
    if let Ok(start) = std::env::var("LQG_START") {
        let v: Vec<f64> = start
            .split(',')
            .map(|s| s.trim().parse().unwrap())
            .collect();
        x.copy_from_slice(&v);
    }
    let (mut best, info) = objective(&to_design(&x));
    eprintln!("start {best:.2}: {info}\n  {x:?}");
    let mut step: f64 = std::env::var("TUNE_STEP")
        .map(|s| s.parse().unwrap())
        .unwrap_or(2.0);
    while step > 1.03 {
        let mut improved = true;
        while improved {
            improved = false;
            for i in 0..x.len() {
                for f in [step, 1.0 / step] {
                    let mut y = x;
                    y[i] *= f;
                    if i == 0 {
                        y[0] = y[0].clamp(100.0 / 6.0, 100.0);
                        if y[0] == x[0] {
                            continue;
                        }
                    }
                    let (o, info) = objective(&to_design(&y));
                    if o < best - 0.01 {
                        (best, x, improved) = (o, y, true);
                        eprintln!("{:>13} x{f:.3}: {best:.2}: {info}\n  {x:?}", NAMES[i]);
                        break;
                    }
                }
            }
        }
        step = step.sqrt();
    }
    eprintln!("final {best:.2}\n  {x:?}");
}
