//! The four-mass flexible arm (SPEC §1): its equations of motion and the RK4 step.
//!
//! Between two samples the controller torque is held (zero-order hold) while the disturbances
//! keep changing (chirps), and the gear spring can change segment mid-sample. The judge's
//! default integrator is exact per spring segment (`discretisation`); classic fixed-step
//! Runge–Kutta (RK4) on a sub-grid of the sample time stays available as a cross-check
//! (`evaluation::Integrator::Rk4`), and the two agree to about 1e-7 on every criterion
//! (`tests/it/discretisation.rs`).

use nalgebra::SVector;

use crate::gear_spring::GearSpring;
use crate::model::PlantParameters;

/// `[qm, qa1, qa2, qa3, dqm, dqa1, dqa2, dqa3]`: motor angle, three arm angles (rad, motor
/// side of the gear) and their rates (rad/s).
pub type PlantState = SVector<f64, 8>;

/// The torques that act on the plant during one (sub-)step, Nm.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantInputs {
    /// Motor torque after the clamp and the loop gain.
    pub motor_torque_nm: f64,
    /// Disturbance torque on the motor, w.
    pub motor_disturbance_nm: f64,
    /// Disturbance torque on the tool (last arm mass), v.
    pub tool_disturbance_nm: f64,
}

/// The equations of motion of one model, with everything that does not change precomputed.
#[derive(Debug, Clone)]
pub struct Plant {
    spring: GearSpring,
    inv_jm: f64,
    inv_ja: [f64; 3],
    k2: f64,
    k3: f64,
    d: [f64; 3],
    fm: f64,
    fa: [f64; 3],
    /// `l_i / n`: tool position per arm angle, mm/rad.
    tool_gain_mm_per_rad: [f64; 3],
}

impl Plant {
    pub fn new(p: &PlantParameters) -> Self {
        Plant {
            spring: GearSpring::new(p),
            inv_jm: 1.0 / p.motor_inertia_kg_m2,
            inv_ja: p.arm_inertia_kg_m2.map(|j| 1.0 / j),
            k2: p.arm_stiffness_nm_per_rad[0],
            k3: p.arm_stiffness_nm_per_rad[1],
            d: p.damping_nm_s_per_rad,
            fm: p.motor_friction_nm_s_per_rad,
            fa: p.arm_friction_nm_s_per_rad,
            tool_gain_mm_per_rad: p.arm_lengths_mm.map(|l| l / p.gear_ratio),
        }
    }

    pub fn gear_spring(&self) -> &GearSpring {
        &self.spring
    }

    /// `dx/dt`.
    #[inline(always)]
    pub fn derivative(&self, x: &PlantState, inputs: &PlantInputs) -> PlantState {
        PlantState::from(self.derivative_by(&x.data.0[0], inputs, |deflection| self.spring.torque_nm(deflection)))
    }

    /// `dx/dt` with the gear spring replaced by the affine `slope * delta + offset`: the plant
    /// within one spring segment (the exact integrator's Taylor steps, `discretisation`).
    #[inline(always)]
    pub fn affine_derivative(&self, x: &[f64; 8], inputs: &PlantInputs, slope_nm_per_rad: f64, offset_nm: f64) -> [f64; 8] {
        self.derivative_by(x, inputs, |deflection| slope_nm_per_rad * deflection + offset_nm)
    }

    #[inline(always)]
    fn derivative_by(&self, x: &[f64; 8], inputs: &PlantInputs, spring: impl Fn(f64) -> f64) -> [f64; 8] {
        let [qm, qa1, qa2, qa3, dqm, dqa1, dqa2, dqa3] = *x;
        let gear = spring(qm - qa1) + self.d[0] * (dqm - dqa1);
        let arm1 = self.k2 * (qa1 - qa2) + self.d[1] * (dqa1 - dqa2);
        let arm2 = self.k3 * (qa2 - qa3) + self.d[2] * (dqa2 - dqa3);
        let ddqm = (inputs.motor_torque_nm + inputs.motor_disturbance_nm - gear - self.fm * dqm)
            * self.inv_jm;
        let ddqa1 = (gear - arm1 - self.fa[0] * dqa1) * self.inv_ja[0];
        let ddqa2 = (arm1 - arm2 - self.fa[1] * dqa2) * self.inv_ja[1];
        let ddqa3 = (arm2 - self.fa[2] * dqa3 + inputs.tool_disturbance_nm) * self.inv_ja[2];
        [dqm, dqa1, dqa2, dqa3, ddqm, ddqa1, ddqa2, ddqa3]
    }

    /// One RK4 step of length `h_s`; the inputs at the step's start, middle and end are given
    /// because the disturbances vary within a step while the motor torque is held.
    #[inline(always)]
    pub fn rk4_step(
        &self,
        x: &PlantState,
        h_s: f64,
        start: &PlantInputs,
        middle: &PlantInputs,
        end: &PlantInputs,
    ) -> PlantState {
        let k1 = self.derivative(x, start);
        let k2 = self.derivative(&(x + k1 * (0.5 * h_s)), middle);
        let k3 = self.derivative(&(x + k2 * (0.5 * h_s)), middle);
        let k4 = self.derivative(&(x + k3 * h_s), end);
        x + (k1 + (k2 + k3) * 2.0 + k4) * (h_s / 6.0)
    }

    /// [`rk4_step`](Self::rk4_step) on two independent states, stage by stage, each with
    /// exactly the arithmetic of `rk4_step` (bit-identical results). One state's stages depend
    /// on each other; the two states' do not, so interleaving them lets the processor overlap
    /// two dependency chains (a run and its noise-free companion cost far less than two runs).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn rk4_step_pair(
        &self,
        a: &PlantState,
        b: &PlantState,
        h_s: f64,
        start: (&PlantInputs, &PlantInputs),
        middle: (&PlantInputs, &PlantInputs),
        end: (&PlantInputs, &PlantInputs),
    ) -> (PlantState, PlantState) {
        let k1a = self.derivative(a, start.0);
        let k1b = self.derivative(b, start.1);
        let k2a = self.derivative(&(a + k1a * (0.5 * h_s)), middle.0);
        let k2b = self.derivative(&(b + k1b * (0.5 * h_s)), middle.1);
        let k3a = self.derivative(&(a + k2a * (0.5 * h_s)), middle.0);
        let k3b = self.derivative(&(b + k2b * (0.5 * h_s)), middle.1);
        let k4a = self.derivative(&(a + k3a * h_s), end.0);
        let k4b = self.derivative(&(b + k3b * h_s), end.1);
        (
            a + (k1a + (k2a + k3a) * 2.0 + k4a) * (h_s / 6.0),
            b + (k1b + (k2b + k3b) * 2.0 + k4b) * (h_s / 6.0),
        )
    }

    /// The motor angle, the measured output, rad.
    #[inline(always)]
    pub fn motor_angle_rad(x: &PlantState) -> f64 {
        x[0]
    }

    /// The gear spring's deflection `qm - qa1`, rad.
    #[inline(always)]
    pub fn gear_deflection_rad(x: &PlantState) -> f64 {
        x[0] - x[1]
    }

    /// The controlled output `z = (l1 qa1 + l2 qa2 + l3 qa3) / n`, mm.
    #[inline(always)]
    pub fn tool_position_mm(&self, x: &PlantState) -> f64 {
        let g = &self.tool_gain_mm_per_rad;
        g[0] * x[1] + g[1] * x[2] + g[2] * x[3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_rest_without_torque_the_plant_stays_at_rest() {
        let plant = Plant::new(&PlantParameters::nominal());
        let x = PlantState::zeros();
        let i = PlantInputs::default();
        assert_eq!(plant.rk4_step(&x, 1e-4, &i, &i, &i), x);
    }

    #[test]
    fn a_constant_motor_torque_accelerates_the_whole_axis_by_torque_over_total_inertia() {
        // With the springs settled, the axis moves as one rigid body: after the transients,
        // the mean acceleration is u / (Jm + Ja1 + Ja2 + Ja3) less what friction takes.
        let p = PlantParameters::nominal();
        let plant = Plant::new(&p);
        let u = PlantInputs { motor_torque_nm: 1.0, ..Default::default() };
        let mut x = PlantState::zeros();
        let h = 1.25e-4;
        let steps = 8000; // 1 s
        for _ in 0..steps {
            x = plant.rk4_step(&x, h, &u, &u, &u);
        }
        let j_total = p.motor_inertia_kg_m2 + p.arm_inertia_kg_m2.iter().sum::<f64>();
        // Friction is small: over 1 s the rigid-body rate is within 10 % of u t / J.
        let rigid = 1.0 / j_total;
        assert!((x[4] - rigid).abs() / rigid < 0.1, "dqm = {}, rigid {rigid}", x[4]);
        assert!((x[7] - rigid).abs() / rigid < 0.1, "dqa3 = {}", x[7]);
    }

    proptest::proptest! {
        #[test]
        fn a_pair_step_is_two_single_steps_to_the_bit(
            a in proptest::array::uniform8(-0.2f64..0.2),
            b in proptest::array::uniform8(-0.2f64..0.2),
            u in (-20.0f64..20.0, -20.0f64..20.0),
            w in -10.0f64..10.0,
        ) {
            let plant = Plant::new(&PlantParameters::nominal());
            let (a, b) = (PlantState::from(a), PlantState::from(b));
            let ia = PlantInputs { motor_torque_nm: u.0, motor_disturbance_nm: w, tool_disturbance_nm: -w };
            let ib = PlantInputs { motor_torque_nm: u.1, motor_disturbance_nm: w * 0.5, tool_disturbance_nm: w };
            let (pa, pb) = plant.rk4_step_pair(&a, &b, 2.5e-4, (&ia, &ib), (&ia, &ib), (&ib, &ia));
            let sa = plant.rk4_step(&a, 2.5e-4, &ia, &ia, &ib);
            let sb = plant.rk4_step(&b, 2.5e-4, &ib, &ib, &ia);
            for i in 0..8 {
                proptest::prop_assert_eq!(pa[i].to_bits(), sa[i].to_bits());
                proptest::prop_assert_eq!(pb[i].to_bits(), sb[i].to_bits());
            }
        }
    }

    #[test]
    fn tool_position_weights_the_arm_angles_by_lever_over_gear_ratio() {
        let plant = Plant::new(&PlantParameters::nominal());
        let x = PlantState::from([0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((plant.tool_position_mm(&x) - 20.0 / 220.0).abs() < 1e-15);
        let x = PlantState::from([0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((plant.tool_position_mm(&x) - 2150.0 / 220.0).abs() < 1e-12);
    }
}
