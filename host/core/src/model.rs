//! The plant's parameters (SPEC §1) and the model sets M1, M2 and the margin runs (SPEC §2).
//!
//! Every physical number is in SI units on the motor (high-speed) side of the gear, except the
//! arm lengths, which are in mm so that the tool position comes out in mm as the benchmark
//! scores it.

use std::f64::consts::PI;
use std::fmt;

/// One model of the robot axis: motor, nonlinear gear spring, three arm masses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantParameters {
    /// Jm.
    pub motor_inertia_kg_m2: f64,
    /// Ja1, Ja2, Ja3.
    pub arm_inertia_kg_m2: [f64; 3],
    /// k1 (k_high): the gear spring's stiffness past its last breakpoint.
    pub gear_stiffness_high_nm_per_rad: f64,
    /// k_low: the gear spring's stiffness around zero deflection.
    pub gear_stiffness_low_nm_per_rad: f64,
    /// k1_pos: scales the gear spring's breakpoint spacing (dimensionless).
    pub gear_breakpoint_scale: f64,
    /// k2, k3: the arm's two linear springs.
    pub arm_stiffness_nm_per_rad: [f64; 2],
    /// d1 (gear), d2, d3 (arm).
    pub damping_nm_s_per_rad: [f64; 3],
    /// fm: viscous friction of the motor.
    pub motor_friction_nm_s_per_rad: f64,
    /// fa1, fa2, fa3: viscous friction of the arm masses.
    pub arm_friction_nm_s_per_rad: [f64; 3],
    /// n: the gear ratio.
    pub gear_ratio: f64,
    /// l1, l2, l3: lever arms from the arm angles to the tool position.
    pub arm_lengths_mm: [f64; 3],
    /// Multiplies the (clamped) controller torque before it reaches the motor.
    pub loop_gain: f64,
    /// Td: the measurement delay.
    pub measurement_delay_s: f64,
}

impl PlantParameters {
    /// Every parameter's bits: two models with the same bits give the same simulation to the
    /// bit, which `==` does not promise (it equates 0.0 with -0.0 and refuses NaN).
    pub fn bits(&self) -> [u64; 22] {
        let PlantParameters {
            motor_inertia_kg_m2: jm,
            arm_inertia_kg_m2: [ja1, ja2, ja3],
            gear_stiffness_high_nm_per_rad: k_high,
            gear_stiffness_low_nm_per_rad: k_low,
            gear_breakpoint_scale: k_pos,
            arm_stiffness_nm_per_rad: [k2, k3],
            damping_nm_s_per_rad: [d1, d2, d3],
            motor_friction_nm_s_per_rad: fm,
            arm_friction_nm_s_per_rad: [fa1, fa2, fa3],
            gear_ratio: n,
            arm_lengths_mm: [l1, l2, l3],
            loop_gain,
            measurement_delay_s: td,
        } = *self;
        [jm, ja1, ja2, ja3, k_high, k_low, k_pos, k2, k3, d1, d2, d3, fm, fa1, fa2, fa3, n, l1, l2, l3, loop_gain, td]
            .map(f64::to_bits)
    }

    /// M_nom, the nominal model of SPEC §1.
    pub const fn nominal() -> Self {
        PlantParameters {
            motor_inertia_kg_m2: 0.005,
            arm_inertia_kg_m2: [0.002, 0.02, 0.02],
            gear_stiffness_high_nm_per_rad: 100.0,
            gear_stiffness_low_nm_per_rad: 100.0 / 6.0,
            gear_breakpoint_scale: 1.0,
            arm_stiffness_nm_per_rad: [110.0, 80.0],
            damping_nm_s_per_rad: [0.08, 0.06, 0.08],
            motor_friction_nm_s_per_rad: 0.006,
            arm_friction_nm_s_per_rad: [0.001, 0.001, 0.001],
            gear_ratio: 220.0,
            arm_lengths_mm: [20.0, 600.0, 1530.0],
            loop_gain: 1.0,
            measurement_delay_s: 0.5e-3,
        }
    }

    /// The nominal model with every parameter multiplied by its factor (SPEC §2).
    pub fn perturbed(factors: &ModelFactors) -> Self {
        let n = Self::nominal();
        PlantParameters {
            motor_inertia_kg_m2: n.motor_inertia_kg_m2 * factors.jm,
            arm_inertia_kg_m2: [
                n.arm_inertia_kg_m2[0] * factors.ja1,
                n.arm_inertia_kg_m2[1] * factors.ja2,
                n.arm_inertia_kg_m2[2] * factors.ja3,
            ],
            gear_stiffness_high_nm_per_rad: n.gear_stiffness_high_nm_per_rad * factors.k1,
            // k_low has its own factor: it does not follow k1 (SPEC §2).
            gear_stiffness_low_nm_per_rad: n.gear_stiffness_low_nm_per_rad * factors.k1_low,
            gear_breakpoint_scale: n.gear_breakpoint_scale * factors.k1_pos,
            arm_stiffness_nm_per_rad: [
                n.arm_stiffness_nm_per_rad[0] * factors.k2,
                n.arm_stiffness_nm_per_rad[1] * factors.k3,
            ],
            damping_nm_s_per_rad: [
                n.damping_nm_s_per_rad[0] * factors.d1,
                n.damping_nm_s_per_rad[1] * factors.d2,
                n.damping_nm_s_per_rad[2] * factors.d3,
            ],
            motor_friction_nm_s_per_rad: n.motor_friction_nm_s_per_rad * factors.fm,
            arm_friction_nm_s_per_rad: [
                n.arm_friction_nm_s_per_rad[0] * factors.fa1,
                n.arm_friction_nm_s_per_rad[1] * factors.fa2,
                n.arm_friction_nm_s_per_rad[2] * factors.fa3,
            ],
            gear_ratio: n.gear_ratio,
            arm_lengths_mm: n.arm_lengths_mm,
            loop_gain: n.loop_gain * factors.gain,
            measurement_delay_s: n.measurement_delay_s * factors.delay,
        }
    }
}

/// The 18 multiplicative factors that make a model of M1 or M2 (SPEC §2), in the column order
/// `Jm Ja1 Ja2 Ja3 k1 k2 k3 d1 d2 d3 fm fa1 fa2 fa3 gain delay k1_low k1_pos`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelFactors {
    pub jm: f64,
    pub ja1: f64,
    pub ja2: f64,
    pub ja3: f64,
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    pub d1: f64,
    pub d2: f64,
    pub d3: f64,
    pub fm: f64,
    pub fa1: f64,
    pub fa2: f64,
    pub fa3: f64,
    pub gain: f64,
    pub delay: f64,
    pub k1_low: f64,
    pub k1_pos: f64,
}

impl ModelFactors {
    /// The column names of the published tables, in order.
    pub const COLUMNS: [&'static str; 18] = [
        "Jm", "Ja1", "Ja2", "Ja3", "k1", "k2", "k3", "d1", "d2", "d3", "fm", "fa1", "fa2", "fa3",
        "gain", "delay", "k1_low", "k1_pos",
    ];

    pub const fn from_columns(c: [f64; 18]) -> Self {
        ModelFactors {
            jm: c[0],
            ja1: c[1],
            ja2: c[2],
            ja3: c[3],
            k1: c[4],
            k2: c[5],
            k3: c[6],
            d1: c[7],
            d2: c[8],
            d3: c[9],
            fm: c[10],
            fa1: c[11],
            fa2: c[12],
            fa3: c[13],
            gain: c[14],
            delay: c[15],
            k1_low: c[16],
            k1_pos: c[17],
        }
    }

    pub const fn columns(&self) -> [f64; 18] {
        [
            self.jm, self.ja1, self.ja2, self.ja3, self.k1, self.k2, self.k3, self.d1, self.d2,
            self.d3, self.fm, self.fa1, self.fa2, self.fa3, self.gain, self.delay, self.k1_low,
            self.k1_pos,
        ]
    }
}

/// The benchmark's model sets (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModelSet {
    /// M_nom alone.
    Nominal,
    /// Ten models with small variations; settling band ±0.1 mm, limit 3 s.
    M1,
    /// Ten models with large variations; settling band ±0.3 mm, limit 4 s.
    M2,
}

impl ModelSet {
    pub const ALL: [ModelSet; 3] = [ModelSet::Nominal, ModelSet::M1, ModelSet::M2];

    pub fn factors(self) -> &'static [ModelFactors] {
        match self {
            ModelSet::Nominal => &[],
            ModelSet::M1 => &crate::model_sets::M1_FACTORS,
            ModelSet::M2 => &crate::model_sets::M2_FACTORS,
        }
    }

    /// Half-width of the band the settling times are measured in, mm (SPEC §6).
    pub fn settling_band_mm(self) -> f64 {
        match self {
            ModelSet::Nominal | ModelSet::M1 => 0.1,
            ModelSet::M2 => 0.3,
        }
    }

    /// The settling time every Ts_i must stay under, s (SPEC §6).
    pub fn settling_limit_s(self) -> f64 {
        match self {
            ModelSet::Nominal | ModelSet::M1 => 3.0,
            ModelSet::M2 => 4.0,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            ModelSet::Nominal => "M_nom",
            ModelSet::M1 => "M1",
            ModelSet::M2 => "M2",
        }
    }

}

/// One simulated model: a member of a set, or one of the two stability-margin variants of M_nom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModelId {
    Nominal,
    /// Index into M1's table, 0-based (labels are 1-based, as the tables are numbered).
    M1(u8),
    M2(u8),
    /// M_nom with the loop gain multiplied by 2.5.
    GainMargin,
    /// M_nom with the measurement delay multiplied by 4 (2 ms).
    DelayMargin,
}

impl ModelId {
    pub const GAIN_MARGIN_FACTOR: f64 = 2.5;
    pub const DELAY_MARGIN_FACTOR: f64 = 4.0;

    pub fn set(self) -> ModelSet {
        match self {
            ModelId::M1(_) => ModelSet::M1,
            ModelId::M2(_) => ModelSet::M2,
            ModelId::Nominal | ModelId::GainMargin | ModelId::DelayMargin => ModelSet::Nominal,
        }
    }

    /// Every model of a set, in table order.
    pub fn all_of(set: ModelSet) -> Vec<ModelId> {
        match set {
            ModelSet::Nominal => vec![ModelId::Nominal],
            ModelSet::M1 => (0..10).map(ModelId::M1).collect(),
            ModelSet::M2 => (0..10).map(ModelId::M2).collect(),
        }
    }

    pub fn parameters(self) -> PlantParameters {
        let nominal = PlantParameters::nominal();
        match self {
            ModelId::Nominal => nominal,
            ModelId::M1(i) => PlantParameters::perturbed(&ModelSet::M1.factors()[i as usize]),
            ModelId::M2(i) => PlantParameters::perturbed(&ModelSet::M2.factors()[i as usize]),
            ModelId::GainMargin => PlantParameters {
                loop_gain: nominal.loop_gain * Self::GAIN_MARGIN_FACTOR,
                ..nominal
            },
            ModelId::DelayMargin => PlantParameters {
                measurement_delay_s: nominal.measurement_delay_s * Self::DELAY_MARGIN_FACTOR,
                ..nominal
            },
        }
    }

    /// Every run an entry's controllers can be judged on.
    pub fn all() -> impl Iterator<Item = ModelId> {
        [ModelId::Nominal, ModelId::GainMargin, ModelId::DelayMargin]
            .into_iter()
            .chain(Self::all_of(ModelSet::M1))
            .chain(Self::all_of(ModelSet::M2))
    }

    /// The model with this [`key`](Self::key).
    pub fn from_key(key: &str) -> Option<ModelId> {
        Self::all().find(|m| m.key() == key)
    }

    /// The model with this label (its `Display`: `M_nom`, `M1 #3`, `M_nom, delay x4`).
    pub fn from_label(label: &str) -> Option<ModelId> {
        Self::all().find(|m| m.to_string() == label)
    }

    /// A stable machine-readable key: `nom`, `m1.3`, `m2.10`, `nom.gain_x2.5`, `nom.delay_x4`.
    pub fn key(self) -> String {
        match self {
            ModelId::Nominal => "nom".into(),
            ModelId::M1(i) => format!("m1.{}", i + 1),
            ModelId::M2(i) => format!("m2.{}", i + 1),
            ModelId::GainMargin => "nom.gain_x2.5".into(),
            ModelId::DelayMargin => "nom.delay_x4".into(),
        }
    }
}

impl fmt::Display for ModelId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelId::Nominal => f.write_str("M_nom"),
            ModelId::M1(i) => write!(f, "M1 #{}", i + 1),
            ModelId::M2(i) => write!(f, "M2 #{}", i + 1),
            ModelId::GainMargin => f.write_str("M_nom, loop gain x2.5"),
            ModelId::DelayMargin => f.write_str("M_nom, delay x4"),
        }
    }
}

/// `s = n / 60 / 180 * pi`: the gear spring's deflection scale for gear ratio `n` (SPEC §1).
pub fn gear_deflection_scale_rad(gear_ratio: f64) -> f64 {
    gear_ratio / 60.0 / 180.0 * PI
}
