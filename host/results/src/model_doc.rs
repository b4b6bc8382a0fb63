//! The plant model as a document (`armbench model --json`, schema `armbench-model/v1`), so that
//! a contestant designs against the judge's own plant instead of rebuilding it by hand
//! (`docs/plant-model.md` explains every field and loads it into python-control, MATLAB and
//! Julia).
//!
//! For each model (M_nom, the two margin variants of M_nom, every model of M1 and M2) and each
//! of its gear spring's five segment slopes (least stiff first), the plant frozen at that slope
//! (`armbench_core::linearisation`, SPEC §9):
//!
//! - continuous `A`, `B`, `B_w`, `B_v`, `C`, `E`;
//! - the zero-order-hold discretisation at 0.5 ms (`Φ`, `Γ`, `Γ_w`, `Γ_v`);
//! - the same with the measurement delay's states appended, so that `y_k = C_aug x_aug,k` is
//!   exactly the judge's delayed (noise-free) measurement;
//! - poles, and frequency responses on a log grid (the benchmark paper's Figures 4–6).
//!
//! **The torque input is the controller's torque, before the loop gain.** `B` and `Γ` (and every
//! frequency response "per torque") include the model's loop gain, because the judge multiplies
//! the (clamped) controller output by it before it reaches the motor (SPEC §3). `B_w` is the
//! motor disturbance's column, which the loop gain does not scale: `B = loop_gain · B_w`.
//!
//! Matrices are arrays of rows (row-major): `a[i][j]` is row `i`, column `j`; a column input is
//! 8 rows of one number, an output row is one row of 8.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use armbench_core::gear_spring::GearSpring;
use armbench_core::linearisation::{HessenbergForm, LinearPlant, PlantColumn, PlantMatrix, PlantRow};
use armbench_core::model::{ModelId, PlantParameters};
use armbench_core::scenario::SAMPLE_TIME_S;

use crate::keyed::{self, ModelKey, ModelLabel};

/// `schema` of a plant-model document.
pub const MODEL_SCHEMA: &str = "armbench-model/v1";

/// The frequency grid of the responses: this many points, logarithmically spaced from
/// [`FREQUENCY_MIN_HZ`] to [`FREQUENCY_MAX_HZ`] (the Nyquist frequency of 0.5 ms), both included.
pub const FREQUENCY_POINTS: usize = 200;
pub const FREQUENCY_MIN_HZ: f64 = 0.1;
pub const FREQUENCY_MAX_HZ: f64 = 1000.0;

/// The linearised plant of one or more models (`armbench model --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ModelDoc {
    /// Always `armbench-model/v1` ([`MODEL_SCHEMA`]).
    #[schemars(extend("const" = MODEL_SCHEMA))]
    pub schema: String,
    /// The judge's version that wrote the document.
    pub judge_version: String,
    /// Ts, s: the controller's sample time and the discretisation's (0.0005).
    pub sample_time_s: f64,
    /// The eight plant states in order (the rows of `A`, `Φ`), with units.
    pub states: Vec<SignalDoc>,
    /// The three inputs: `u` (column `b`/`gamma`), `w` (`b_w`/`gamma_w`), `v` (`b_v`/`gamma_v`).
    pub inputs: Vec<SignalDoc>,
    /// The two outputs: `y` (row `c`) and `z` (row `e`).
    pub outputs: Vec<SignalDoc>,
    /// The frequencies of every frequency response, Hz (200 points, log-spaced, 0.1 to 1000).
    pub frequency_hz: Vec<f64>,
    /// One entry per model, in the order asked for.
    pub models: Vec<ModelPlantDoc>,
}

/// A state, input or output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct SignalDoc {
    /// Its symbol: `qm`, `dqa1`, `u`, `z`, …
    pub name: String,
    /// Its unit: `rad`, `rad/s`, `Nm`, `mm`.
    pub unit: String,
    /// What it is.
    pub description: String,
}

/// One model: its parameters, measurement delay and the plant at every gear-spring slope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ModelPlantDoc {
    /// The model's key: `nom`, `nom.gain_x2.5`, `nom.delay_x4`, `m1.1` … `m2.10`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelKey>")]
    pub model: ModelKey,
    /// Its label: `M_nom`, `M_nom, loop gain x2.5`, `M_nom, delay x4`, `M1 #1` … `M2 #10`.
    #[serde(with = "keyed")]
    #[schemars(schema_with = "keyed::schema::<ModelLabel>")]
    pub label: ModelLabel,
    /// The model set it belongs to: `M_nom` (also for the two margin variants), `M1` or `M2`.
    pub set: String,
    /// The physical parameters (SPEC §1, after the model's factors, SPEC §2).
    pub parameters: ParametersDoc,
    /// Multiplies the controller's clamped torque before it reaches the motor; already included
    /// in `b`, `gamma` and every response per torque.
    pub loop_gain: f64,
    /// The measurement delay as the judge applies it.
    pub measurement_delay: DelayDoc,
    /// The plant at each of the gear spring's five segment slopes, least stiff first.
    pub slopes: Vec<SlopeDoc>,
}

/// The physical parameters of one model, in SPEC §1's names and SI units (rad on the motor
/// side of the gear).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ParametersDoc {
    /// Jm, kg m².
    pub jm: f64,
    /// Ja1, Ja2, Ja3, kg m².
    pub ja: [f64; 3],
    /// k1 = k_high, the gear spring's slope past its last breakpoint, Nm/rad.
    pub k_high: f64,
    /// k_low, the gear spring's slope around zero deflection, Nm/rad.
    pub k_low: f64,
    /// k1_pos, the breakpoint scale factor (dimensionless).
    pub k1_pos: f64,
    /// dx = k1_pos · n/60/180 · π / 4, the width of each inner segment of the gear spring, rad.
    pub breakpoint_spacing_rad: f64,
    /// k2, k3, Nm/rad.
    pub k_arm: [f64; 2],
    /// d1, d2, d3, Nm s/rad.
    pub d: [f64; 3],
    /// fm, Nm s/rad.
    pub fm: f64,
    /// fa1, fa2, fa3, Nm s/rad.
    pub fa: [f64; 3],
    /// n, the gear ratio.
    pub n: f64,
    /// l1, l2, l3, mm.
    pub l_mm: [f64; 3],
    /// The loop gain.
    pub gain: f64,
    /// Td, s.
    pub td_s: f64,
}

/// The measurement delay: `Td / Ts = whole_samples + fraction`, and the judge's delayed
/// measurement is `y_k = (1 − r) qm(t_{k−i}) + r qm(t_{k−i−1})` with `i = whole_samples`,
/// `r = fraction` (SPEC §3; `Dly(z) = (1 − r) z^−i + r z^−(i+1)` of SPEC §9), 0 before `t = Td`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct DelayDoc {
    /// Td, s.
    pub td_s: f64,
    /// Td / Ts.
    pub samples: f64,
    /// i: whole samples of delay.
    pub whole_samples: u32,
    /// r: the fraction of a sample beyond i, in [0, 1) (0 when Td/Ts is whole to within 1e-9).
    pub fraction: f64,
    /// How many past motor angles the delayed system keeps: i + 1 if r > 0, else i.
    pub states: u32,
}

/// The plant with the gear spring frozen at one slope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct SlopeDoc {
    /// The gear spring's slope, Nm/rad.
    pub spring_slope_nm_per_rad: f64,
    /// The segment with this slope: 0 around zero deflection … 4 the stiffest (past 4 dx).
    pub segment: u32,
    /// The segment covers gear deflections `deflection_from_rad ≤ |qm − qa1|`…
    pub deflection_from_rad: f64,
    /// … `< deflection_to_rad` (null: without end, the stiffest segment).
    pub deflection_to_rad: Option<f64>,
    /// The continuous-time plant.
    pub continuous: ContinuousDoc,
    /// The plant sampled every 0.5 ms with a zero-order hold, without the measurement delay.
    pub discrete: DiscreteDoc,
    /// The sampled plant with the measurement delay's states appended: `c` gives the judge's
    /// delayed measurement exactly.
    pub delayed: DelayedDoc,
    /// The eigenvalues of `a`, ordered by natural frequency (the rigid-body pair first).
    pub poles: Vec<PoleDoc>,
    /// Frequency responses at `frequency_hz`.
    pub frequency_response: ResponsesDoc,
}

/// `dx/dt = a x + b u + b_w w + b_v v`, `qm = c x`, `z = e x` (no feed-through).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ContinuousDoc {
    /// A, 8×8, rows of `states`.
    pub a: Vec<Vec<f64>>,
    /// B, 8×1: per Nm of controller torque u, *before* the loop gain (B = loop_gain · B_w).
    pub b: Vec<Vec<f64>>,
    /// B_w, 8×1: per Nm of motor disturbance w (enters with the motor torque, not scaled by the
    /// loop gain).
    pub b_w: Vec<Vec<f64>>,
    /// B_v, 8×1: per Nm of tool disturbance v (on the last arm mass).
    pub b_v: Vec<Vec<f64>>,
    /// C, 1×8: the motor angle qm, rad (the measured output before noise and delay).
    pub c: Vec<Vec<f64>>,
    /// E, 1×8: the tool position z = (l1 qa1 + l2 qa2 + l3 qa3) / n, mm.
    pub e: Vec<Vec<f64>>,
}

/// `x_{k+1} = phi x_k + gamma u_k + gamma_w w_k + gamma_v v_k`, `qm_k = c x_k`, `z_k = e x_k`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct DiscreteDoc {
    /// Φ = exp(A Ts), 8×8.
    pub phi: Vec<Vec<f64>>,
    /// Γ = ∫₀^Ts exp(A s) ds B, 8×1: exact for the held controller torque (it is held).
    pub gamma: Vec<Vec<f64>>,
    /// Γ_w, 8×1: the same for w, exact only for a w held over the sample. The judge's w is not
    /// held (its chirps vary within a sample), so this is an approximation for w.
    pub gamma_w: Vec<Vec<f64>>,
    /// Γ_v, 8×1: the same for v, an approximation like `gamma_w`.
    pub gamma_v: Vec<Vec<f64>>,
    /// C, 1×8 (as the continuous `c`).
    pub c: Vec<Vec<f64>>,
    /// E, 1×8 (as the continuous `e`).
    pub e: Vec<Vec<f64>>,
}

/// The sampled plant with the delay line: `x_aug = [x; qm_{k−1}; …; qm_{k−m}]` with
/// `m = measurement_delay.states`, `x_aug,{k+1} = phi x_aug,k + gamma u_k + …`,
/// `y_k = c x_aug,k` (the judge's delayed noise-free measurement), `z_k = e x_aug,k`. From rest
/// (every state 0) this is the judge's measurement from the first sample on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct DelayedDoc {
    /// The names of the 8 + m states: the plant's, then `qm[k-1]` … `qm[k-m]`.
    pub states: Vec<String>,
    /// (8+m)×(8+m).
    pub phi: Vec<Vec<f64>>,
    /// (8+m)×1, per Nm of controller torque (with the loop gain).
    pub gamma: Vec<Vec<f64>>,
    /// (8+m)×1 (a zero-order-hold approximation, as in `discrete`).
    pub gamma_w: Vec<Vec<f64>>,
    /// (8+m)×1 (a zero-order-hold approximation, as in `discrete`).
    pub gamma_v: Vec<Vec<f64>>,
    /// 1×(8+m): the delayed measurement `(1 − r) qm_{k−i} + r qm_{k−i−1}`, rad.
    pub c: Vec<Vec<f64>>,
    /// 1×(8+m): the tool position at t_k (not delayed), mm.
    pub e: Vec<Vec<f64>>,
}

/// One eigenvalue `s` of `a`, and `z = exp(s Ts)`, the matching eigenvalue of `phi`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct PoleDoc {
    /// Re s, 1/s.
    pub re: f64,
    /// Im s, rad/s.
    pub im: f64,
    /// |s| / 2π, Hz.
    pub natural_frequency_hz: f64,
    /// −Re s / |s|; null for the pole at s = 0 (the rigid-body mode).
    pub damping: Option<f64>,
    /// Re z.
    pub z_re: f64,
    /// Im z.
    pub z_im: f64,
}

/// A complex frequency response at `frequency_hz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ResponseDoc {
    /// Real parts.
    pub re: Vec<f64>,
    /// Imaginary parts.
    pub im: Vec<f64>,
}

/// The frequency responses, all per Nm of controller torque (with the loop gain).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ResponsesDoc {
    /// `C (sI − A)⁻¹ B` at `s = j 2π f`, rad/Nm.
    pub motor_angle_per_torque: ResponseDoc,
    /// `C (zI − Φ)⁻¹ Γ` at `z = exp(j 2π f Ts)`, rad/Nm: the held torque to the sampled motor
    /// angle (SPEC §9's G).
    pub motor_angle_per_torque_discrete: ResponseDoc,
    /// `Dly(z) C (zI − Φ)⁻¹ Γ`, rad/Nm: the held torque to the delayed measurement (the
    /// delayed system's `c (zI − phi)⁻¹ gamma`), what the controller sees.
    pub measurement_per_torque_discrete: ResponseDoc,
    /// `E (sI − A)⁻¹ B`, mm/Nm.
    pub tool_position_per_torque: ResponseDoc,
    /// `s² C (sI − A)⁻¹ B`, (rad/s²)/Nm: the benchmark paper's Figures 4–6.
    pub motor_acceleration_per_torque: ResponseDoc,
}

/// The states, inputs and outputs, as every model shares them.
fn states() -> Vec<SignalDoc> {
    let s = |name: &str, unit: &str, description: &str| SignalDoc { name: name.into(), unit: unit.into(), description: description.into() };
    vec![
        s("qm", "rad", "motor angle"),
        s("qa1", "rad", "arm angle 1, on the motor side of the gear"),
        s("qa2", "rad", "arm angle 2, on the motor side of the gear"),
        s("qa3", "rad", "arm angle 3 (the tool's mass), on the motor side of the gear"),
        s("dqm", "rad/s", "motor angular velocity"),
        s("dqa1", "rad/s", "arm angular velocity 1"),
        s("dqa2", "rad/s", "arm angular velocity 2"),
        s("dqa3", "rad/s", "arm angular velocity 3"),
    ]
}

fn signals(list: &[(&str, &str, &str)]) -> Vec<SignalDoc> {
    list.iter().map(|(n, u, d)| SignalDoc { name: (*n).into(), unit: (*u).into(), description: (*d).into() }).collect()
}

/// The frequencies of the responses, Hz: the core's one log-frequency grid.
pub fn frequency_grid_hz() -> Vec<f64> {
    armbench_core::frequency_response::log_frequency_grid_hz(FREQUENCY_MIN_HZ, FREQUENCY_MAX_HZ, FREQUENCY_POINTS)
}

/// `Td / Ts = whole + fraction` with the judge's rounding (`closed_loop::MeasurementDelay`: a
/// delay within 1e-9 samples of a whole number is that whole number).
pub fn delay_split(delay_s: f64) -> (u32, f64) {
    let delay = armbench_core::closed_loop::MeasurementDelay::new(delay_s);
    // Saturating, as `as u32` of the sample count always did.
    (delay.whole_samples().min(u32::MAX as usize) as u32, delay.fraction())
}

fn matrix<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R).map(|i| (0..C).map(|j| m[(i, j)]).collect()).collect()
}

fn dmatrix(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

fn response(values: impl Iterator<Item = Complex<f64>>) -> ResponseDoc {
    let (re, im) = values.map(|c| (c.re, c.im)).unzip();
    ResponseDoc { re, im }
}

impl ModelDoc {
    /// The document for `models`, in that order.
    pub fn new(models: &[ModelId]) -> Self {
        let frequency_hz = frequency_grid_hz();
        ModelDoc {
            schema: MODEL_SCHEMA.into(),
            judge_version: crate::JUDGE_VERSION.into(),
            sample_time_s: SAMPLE_TIME_S,
            states: states(),
            inputs: signals(&[
                ("u", "Nm", "the controller's torque after the judge's ±20 Nm clamp, held over the sample, before the loop gain"),
                ("w", "Nm", "motor disturbance torque"),
                ("v", "Nm", "tool disturbance torque (on the last arm mass)"),
            ]),
            outputs: signals(&[
                ("y", "rad", "the motor angle qm (row c); the controller receives it delayed by Td and with noise"),
                ("z", "mm", "the tool position (row e), the scored output"),
            ]),
            models: models.iter().map(|&m| ModelPlantDoc::new(m, &frequency_hz)).collect(),
            frequency_hz,
        }
    }
}

impl ModelPlantDoc {
    pub fn new(model: ModelId, frequency_hz: &[f64]) -> Self {
        let p = model.parameters();
        let spring = GearSpring::new(&p);
        let spacing = spring.last_breakpoint_rad() / 4.0;
        let (whole, fraction) = delay_split(p.measurement_delay_s);
        let delay = DelayDoc {
            td_s: p.measurement_delay_s,
            samples: p.measurement_delay_s / SAMPLE_TIME_S,
            whole_samples: whole,
            fraction,
            states: whole + u32::from(fraction > 0.0),
        };
        // Segment by segment, then least stiff first (a stable sort, as `at_every_slope`).
        let mut segments: Vec<(usize, f64)> = spring.slopes_nm_per_rad().into_iter().enumerate().collect();
        segments.sort_by(|a, b| a.1.total_cmp(&b.1));
        let slopes = segments
            .into_iter()
            .map(|(segment, k)| SlopeDoc::new(&p, &delay, segment, spacing, k, frequency_hz))
            .collect();
        ModelPlantDoc {
            model: ModelKey(model),
            label: ModelLabel(model),
            set: model.set().label().into(),
            parameters: ParametersDoc::new(&p, spacing),
            loop_gain: p.loop_gain,
            measurement_delay: delay,
            slopes,
        }
    }
}

impl ParametersDoc {
    fn new(p: &PlantParameters, spacing: f64) -> Self {
        ParametersDoc {
            jm: p.motor_inertia_kg_m2,
            ja: p.arm_inertia_kg_m2,
            k_high: p.gear_stiffness_high_nm_per_rad,
            k_low: p.gear_stiffness_low_nm_per_rad,
            k1_pos: p.gear_breakpoint_scale,
            breakpoint_spacing_rad: spacing,
            k_arm: p.arm_stiffness_nm_per_rad,
            d: p.damping_nm_s_per_rad,
            fm: p.motor_friction_nm_s_per_rad,
            fa: p.arm_friction_nm_s_per_rad,
            n: p.gear_ratio,
            l_mm: p.arm_lengths_mm,
            gain: p.loop_gain,
            td_s: p.measurement_delay_s,
        }
    }
}

impl SlopeDoc {
    fn new(p: &PlantParameters, delay: &DelayDoc, segment: usize, spacing: f64, slope: f64, frequency_hz: &[f64]) -> Self {
        let plant = LinearPlant::new(p, slope);
        let discrete = plant.discretise();
        let gain = plant.loop_gain;
        let b: PlantColumn = plant.b_torque * gain;
        let gamma: PlantColumn = discrete.gamma_torque * gain;

        let continuous = ContinuousDoc {
            a: matrix(&plant.a),
            b: matrix(&b),
            b_w: matrix(&plant.b_motor_disturbance),
            b_v: matrix(&plant.b_tool_disturbance),
            c: matrix(&plant.c_motor_angle),
            e: matrix(&plant.c_tool_position_mm),
        };
        let discrete_doc = DiscreteDoc {
            phi: matrix(&discrete.phi),
            gamma: matrix(&gamma),
            gamma_w: matrix(&discrete.gamma_motor_disturbance),
            gamma_v: matrix(&discrete.gamma_tool_disturbance),
            c: matrix(&discrete.c_motor_angle),
            e: matrix(&discrete.c_tool_position_mm),
        };
        let delayed = DelayedDoc::new(
            &discrete.phi,
            [&gamma, &discrete.gamma_motor_disturbance, &discrete.gamma_tool_disturbance],
            &discrete.c_motor_angle,
            &discrete.c_tool_position_mm,
            delay,
        );

        let g = HessenbergForm::new(
            &DMatrix::from_column_slice(8, 8, discrete.phi.as_slice()),
            &nalgebra::DVector::from_column_slice(gamma.as_slice()),
            &nalgebra::RowDVector::from_row_slice(discrete.c_motor_angle.as_slice()),
            0.0,
        );
        let dly = |f: f64| {
            let z = Complex::from_polar(1.0, 2.0 * PI * f * SAMPLE_TIME_S);
            let zi = z.powi(-(delay.whole_samples as i32));
            zi * (1.0 - delay.fraction) + zi / z * delay.fraction
        };
        let frequency_response = ResponsesDoc {
            motor_angle_per_torque: response(frequency_hz.iter().map(|&f| plant.motor_angle_per_torque(f) * gain)),
            motor_angle_per_torque_discrete: response(frequency_hz.iter().map(|&f| g.at_hz(f))),
            measurement_per_torque_discrete: response(frequency_hz.iter().map(|&f| dly(f) * g.at_hz(f))),
            tool_position_per_torque: response(frequency_hz.iter().map(|&f| plant.tool_position_per_torque(f) * gain)),
            motor_acceleration_per_torque: response(frequency_hz.iter().map(|&f| plant.motor_acceleration_per_torque(f) * gain)),
        };

        SlopeDoc {
            spring_slope_nm_per_rad: slope,
            segment: segment as u32,
            deflection_from_rad: segment as f64 * spacing,
            deflection_to_rad: (segment < 4).then(|| (segment + 1) as f64 * spacing),
            continuous,
            discrete: discrete_doc,
            delayed,
            poles: poles(&plant.a),
            frequency_response,
        }
    }
}

impl DelayedDoc {
    fn new(phi: &PlantMatrix, gammas: [&PlantColumn; 3], c: &PlantRow, e: &PlantRow, delay: &DelayDoc) -> Self {
        let m = delay.states as usize;
        let n = 8 + m;
        let mut phi_aug = DMatrix::zeros(n, n);
        phi_aug.view_mut((0, 0), (8, 8)).copy_from(phi);
        if m > 0 {
            // qm[k-1] at k+1 is qm at k; each older one shifts down.
            phi_aug.view_mut((8, 0), (1, 8)).copy_from(c);
            for j in 1..m {
                phi_aug[(8 + j, 8 + j - 1)] = 1.0;
            }
        }
        let column = |g: &PlantColumn| {
            let mut v = DMatrix::zeros(n, 1);
            v.view_mut((0, 0), (8, 1)).copy_from(g);
            dmatrix(&v)
        };
        // The delayed measurement: weight (1 − r) on qm[k−i] and r on qm[k−i−1], where
        // qm[k−0] is the plant's own qm (row c) and qm[k−j] is delay state j.
        let mut c_aug = DMatrix::zeros(1, n);
        let mut add = |age: usize, weight: f64| {
            if age == 0 {
                for j in 0..8 {
                    c_aug[(0, j)] += weight * c[j];
                }
            } else {
                c_aug[(0, 8 + age - 1)] += weight;
            }
        };
        let i = delay.whole_samples as usize;
        add(i, 1.0 - delay.fraction);
        if delay.fraction > 0.0 {
            add(i + 1, delay.fraction);
        }
        let mut e_aug = DMatrix::zeros(1, n);
        e_aug.view_mut((0, 0), (1, 8)).copy_from(e);
        let mut names: Vec<String> = states().into_iter().map(|s| s.name).collect();
        names.extend((1..=m).map(|j| format!("qm[k-{j}]")));
        DelayedDoc {
            states: names,
            phi: dmatrix(&phi_aug),
            gamma: column(gammas[0]),
            gamma_w: column(gammas[1]),
            gamma_v: column(gammas[2]),
            c: dmatrix(&c_aug),
            e: dmatrix(&e_aug),
        }
    }
}

/// The eigenvalues of `a` by natural frequency, then imaginary part. The plant has no spring to
/// ground, so its columns of position states sum to zero and `s = 0` is an exact eigenvalue;
/// the one computed nearest zero is set to exactly 0 when it is within rounding of it.
fn poles(a: &PlantMatrix) -> Vec<PoleDoc> {
    let mut s: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    let scale = a.norm();
    let nearest = s.iter_mut().min_by(|x, y| x.norm().total_cmp(&y.norm()));
    if let Some(nearest) = nearest.filter(|n| n.norm() < 1e-12 * scale) {
        *nearest = Complex::new(0.0, 0.0);
    }
    s.sort_by(|x, y| x.norm().total_cmp(&y.norm()).then(x.im.total_cmp(&y.im)));
    s.into_iter()
        .map(|s| {
            let w = s.norm();
            let z = (s * SAMPLE_TIME_S).exp();
            PoleDoc {
                re: s.re,
                im: s.im,
                natural_frequency_hz: w / (2.0 * PI),
                damping: (w > 0.0).then(|| -s.re / w),
                z_re: z.re,
                z_im: z.im,
            }
        })
        .collect()
}
