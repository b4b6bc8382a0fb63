//! The plant frozen at one gear-spring slope (SPEC §9): a linear, time-invariant system that
//! the loop analysis (`margins`) can take frequency responses and eigenvalues of.
//!
//! **Why a slope and not an operating point.** The gear spring is piecewise linear (SPEC §1),
//! so within one segment the plant is exactly affine: its Jacobian is the same everywhere in
//! that segment and [`LinearPlant::a`] is that Jacobian, entry by entry the derivative of
//! [`Plant::derivative`](crate::plant::Plant::derivative) with `tau1` replaced by the
//! segment's slope. Around zero deflection (the least stiff segment) the offset is zero and the
//! linear plant *is* the nonlinear one; in the outer segments it describes small motions about
//! a deflected state. The loop is analysed at every slope of a model
//! ([`LinearPlant::at_every_slope`]), least stiff first, as SPEC §9 quotes M_nom's least stiff
//! and stiffest segments.
//!
//! **Inputs and outputs.** `b_torque` is per Nm *at the motor*, i.e. after the loop gain
//! (what [`PlantInputs::motor_torque_nm`](crate::plant::PlantInputs) carries); the loop gain
//! and the measurement delay are kept beside the matrices, because SPEC §9 writes them as
//! separate factors of the loop, `L = Gain · K · Dly · G`.
//!
//! **Sampling.** The controller's torque is held over each 0.5 ms sample (SPEC §3), so the
//! sampled plant is the exact zero-order-hold discretisation, computed from the matrix
//! exponential of the augmented matrix `[[A, B], [0, 0]] Ts` (Padé with scaling and squaring,
//! nalgebra's `Matrix::exp`). The disturbances are discretised the same way, which is exact for
//! a disturbance held over the sample (a pulse) and an approximation for a chirp.
//!
//! **Frequency responses.** [`HessenbergForm`] evaluates `c (zI − A)⁻¹ b + d` of a
//! single-input single-output system in O(n²) per frequency after one orthogonal reduction of
//! `A` to upper Hessenberg form (Laub's method): the margin search evaluates the plant at a few
//! hundred frequencies for each of ~115 (model, slope) pairs, and the identified controllers
//! can have an order up to 64. The reduction is orthogonal, so it does not worsen conditioning,
//! and the per-frequency solve pivots, so poles close to the unit circle (the rigid-body mode at
//! z = 1) cost accuracy only where the response itself is large.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, DVector, RowDVector, RowSVector, SMatrix, SVector};

use crate::gear_spring::GearSpring;
use crate::model::PlantParameters;
use crate::scenario::SAMPLE_TIME_S;

/// An 8×8 plant matrix (states as in [`PlantState`](crate::plant::PlantState)).
pub type PlantMatrix = SMatrix<f64, 8, 8>;
/// A column of 8 (an input matrix).
pub type PlantColumn = SVector<f64, 8>;
/// A row of 8 (an output matrix).
pub type PlantRow = RowSVector<f64, 8>;

/// The continuous-time plant with the gear spring frozen at one slope:
/// `dx/dt = a x + b_torque u + b_motor_disturbance w + b_tool_disturbance v`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPlant {
    /// The gear spring's slope this plant is frozen at, Nm/rad.
    pub spring_slope_nm_per_rad: f64,
    /// The Jacobian of the equations of motion (SPEC §1) at that slope.
    pub a: PlantMatrix,
    /// Per Nm of motor torque after the loop gain.
    pub b_torque: PlantColumn,
    /// Per Nm of motor disturbance w (the same column as `b_torque`).
    pub b_motor_disturbance: PlantColumn,
    /// Per Nm of tool disturbance v.
    pub b_tool_disturbance: PlantColumn,
    /// The measured output, the motor angle qm, rad.
    pub c_motor_angle: PlantRow,
    /// The controlled output, the tool position `z = (l1 qa1 + l2 qa2 + l3 qa3) / n`, mm.
    pub c_tool_position_mm: PlantRow,
    /// Multiplies the controller's (clamped) torque before it reaches the motor.
    pub loop_gain: f64,
    /// Td, s.
    pub measurement_delay_s: f64,
}

impl LinearPlant {
    /// The model `p` with the gear spring's `tau1(delta)` replaced by
    /// `spring_slope_nm_per_rad * delta`.
    pub fn new(p: &PlantParameters, spring_slope_nm_per_rad: f64) -> Self {
        let k1 = spring_slope_nm_per_rad;
        let [k2, k3] = p.arm_stiffness_nm_per_rad;
        let [d1, d2, d3] = p.damping_nm_s_per_rad;
        let fm = p.motor_friction_nm_s_per_rad;
        let [fa1, fa2, fa3] = p.arm_friction_nm_s_per_rad;
        let im = 1.0 / p.motor_inertia_kg_m2;
        let [i1, i2, i3] = p.arm_inertia_kg_m2.map(|j| 1.0 / j);

        let mut a = PlantMatrix::zeros();
        for i in 0..4 {
            a[(i, i + 4)] = 1.0;
        }
        // Jm ddqm = u + w - k1 (qm - qa1) - d1 (dqm - dqa1) - fm dqm
        a[(4, 0)] = -k1 * im;
        a[(4, 1)] = k1 * im;
        a[(4, 4)] = -(d1 + fm) * im;
        a[(4, 5)] = d1 * im;
        // Ja1 ddqa1 = k1 (qm - qa1) + d1 (dqm - dqa1) - k2 (qa1 - qa2) - d2 (dqa1 - dqa2) - fa1 dqa1
        a[(5, 0)] = k1 * i1;
        a[(5, 1)] = -(k1 + k2) * i1;
        a[(5, 2)] = k2 * i1;
        a[(5, 4)] = d1 * i1;
        a[(5, 5)] = -(d1 + d2 + fa1) * i1;
        a[(5, 6)] = d2 * i1;
        // Ja2 ddqa2 = k2 (qa1 - qa2) + d2 (dqa1 - dqa2) - k3 (qa2 - qa3) - d3 (dqa2 - dqa3) - fa2 dqa2
        a[(6, 1)] = k2 * i2;
        a[(6, 2)] = -(k2 + k3) * i2;
        a[(6, 3)] = k3 * i2;
        a[(6, 5)] = d2 * i2;
        a[(6, 6)] = -(d2 + d3 + fa2) * i2;
        a[(6, 7)] = d3 * i2;
        // Ja3 ddqa3 = k3 (qa2 - qa3) + d3 (dqa2 - dqa3) - fa3 dqa3 + v
        a[(7, 2)] = k3 * i3;
        a[(7, 3)] = -k3 * i3;
        a[(7, 6)] = d3 * i3;
        a[(7, 7)] = -(d3 + fa3) * i3;

        let mut b_torque = PlantColumn::zeros();
        b_torque[4] = im;
        let mut b_tool_disturbance = PlantColumn::zeros();
        b_tool_disturbance[7] = i3;
        let mut c_motor_angle = PlantRow::zeros();
        c_motor_angle[0] = 1.0;
        let mut c_tool_position_mm = PlantRow::zeros();
        for (i, l) in p.arm_lengths_mm.iter().enumerate() {
            c_tool_position_mm[1 + i] = l / p.gear_ratio;
        }
        LinearPlant {
            spring_slope_nm_per_rad,
            a,
            b_torque,
            b_motor_disturbance: b_torque,
            b_tool_disturbance,
            c_motor_angle,
            c_tool_position_mm,
            loop_gain: p.loop_gain,
            measurement_delay_s: p.measurement_delay_s,
        }
    }

    /// The model frozen at each of its spring's five segment slopes, least stiff first.
    pub fn at_every_slope(p: &PlantParameters) -> Vec<LinearPlant> {
        let mut slopes = GearSpring::new(p).slopes_nm_per_rad();
        slopes.sort_by(f64::total_cmp);
        slopes.iter().map(|&k| LinearPlant::new(p, k)).collect()
    }

    /// The zero-order-hold discretisation at the benchmark's sample time.
    pub fn discretise(&self) -> DiscretePlant {
        self.discretise_at(SAMPLE_TIME_S)
    }

    /// The zero-order-hold discretisation at sample time `ts_s`: `exp([[A, B], [0, 0]] ts)`
    /// holds `Phi = exp(A ts)` and `Gamma = ∫₀^ts exp(A s) ds B` in its top rows.
    pub fn discretise_at(&self, ts_s: f64) -> DiscretePlant {
        let mut m = SMatrix::<f64, 11, 11>::zeros();
        m.fixed_view_mut::<8, 8>(0, 0).copy_from(&(self.a * ts_s));
        m.fixed_view_mut::<8, 1>(0, 8).copy_from(&(self.b_torque * ts_s));
        m.fixed_view_mut::<8, 1>(0, 9).copy_from(&(self.b_motor_disturbance * ts_s));
        m.fixed_view_mut::<8, 1>(0, 10).copy_from(&(self.b_tool_disturbance * ts_s));
        let e = m.exp();
        DiscretePlant {
            spring_slope_nm_per_rad: self.spring_slope_nm_per_rad,
            sample_time_s: ts_s,
            phi: e.fixed_view::<8, 8>(0, 0).into_owned(),
            gamma_torque: e.fixed_view::<8, 1>(0, 8).into_owned(),
            gamma_motor_disturbance: e.fixed_view::<8, 1>(0, 9).into_owned(),
            gamma_tool_disturbance: e.fixed_view::<8, 1>(0, 10).into_owned(),
            c_motor_angle: self.c_motor_angle,
            c_tool_position_mm: self.c_tool_position_mm,
            loop_gain: self.loop_gain,
            measurement_delay_s: self.measurement_delay_s,
        }
    }

    /// `output (sI − A)⁻¹ input` at `s = j 2π f`.
    pub fn frequency_response(&self, output: &PlantRow, input: &PlantColumn, f_hz: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * f_hz);
        let m = SMatrix::<Complex<f64>, 8, 8>::identity() * s - self.a.map(Complex::from);
        let rhs = input.map(Complex::from);
        match m.lu().solve(&rhs) {
            Some(x) => (output.map(Complex::from) * x)[0],
            None => Complex::new(f64::INFINITY, 0.0),
        }
    }

    /// Motor angle per motor torque `Qm(s)/U(s)` at `s = j 2π f`, rad/Nm (infinite at 0 Hz:
    /// the rigid-body mode).
    pub fn motor_angle_per_torque(&self, f_hz: f64) -> Complex<f64> {
        self.frequency_response(&self.c_motor_angle, &self.b_torque, f_hz)
    }

    /// Motor acceleration per motor torque `s² Qm(s)/U(s)` at `s = j 2π f`, (rad/s²)/Nm: the
    /// amplitude the benchmark paper's Figures 4–6 plot. `f_hz` must be positive.
    pub fn motor_acceleration_per_torque(&self, f_hz: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * f_hz);
        s * s * self.motor_angle_per_torque(f_hz)
    }

    /// Tool position per motor torque `Z(s)/U(s)` at `s = j 2π f`, mm/Nm.
    pub fn tool_position_per_torque(&self, f_hz: f64) -> Complex<f64> {
        self.frequency_response(&self.c_tool_position_mm, &self.b_torque, f_hz)
    }

    /// Tool acceleration per motor torque `s² Z(s)/U(s)`, (mm/s²)/Nm; `f_hz` must be positive.
    pub fn tool_acceleration_per_torque(&self, f_hz: f64) -> Complex<f64> {
        let s = Complex::new(0.0, 2.0 * PI * f_hz);
        s * s * self.tool_position_per_torque(f_hz)
    }
}

/// The plant sampled with a zero-order hold:
/// `x[k+1] = phi x[k] + gamma_torque u[k] + gamma_motor_disturbance w[k] + gamma_tool_disturbance v[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscretePlant {
    pub spring_slope_nm_per_rad: f64,
    pub sample_time_s: f64,
    pub phi: PlantMatrix,
    /// Per Nm of motor torque after the loop gain, held over the sample.
    pub gamma_torque: PlantColumn,
    pub gamma_motor_disturbance: PlantColumn,
    pub gamma_tool_disturbance: PlantColumn,
    pub c_motor_angle: PlantRow,
    pub c_tool_position_mm: PlantRow,
    pub loop_gain: f64,
    pub measurement_delay_s: f64,
}

impl DiscretePlant {
    /// One sample with the motor torque `torque_nm` (after the loop gain) and the disturbances
    /// held.
    pub fn step(&self, x: &PlantColumn, torque_nm: f64, motor_disturbance_nm: f64, tool_disturbance_nm: f64) -> PlantColumn {
        self.phi * x
            + self.gamma_torque * torque_nm
            + self.gamma_motor_disturbance * motor_disturbance_nm
            + self.gamma_tool_disturbance * tool_disturbance_nm
    }

    /// `G(z)`, held motor torque (after the loop gain) to sampled motor angle, prepared for
    /// evaluation at many frequencies.
    pub fn torque_to_motor_angle(&self) -> HessenbergForm {
        HessenbergForm::new(
            &DMatrix::from_column_slice(8, 8, self.phi.as_slice()),
            &DVector::from_column_slice(self.gamma_torque.as_slice()),
            &RowDVector::from_row_slice(self.c_motor_angle.as_slice()),
            0.0,
        )
    }

    /// `G(e^{j 2π f Ts})`, rad/Nm (one evaluation; use [`torque_to_motor_angle`](Self::torque_to_motor_angle)
    /// for many).
    pub fn motor_angle_per_torque(&self, f_hz: f64) -> Complex<f64> {
        self.torque_to_motor_angle().at(unit_circle(f_hz, self.sample_time_s))
    }
}

/// `e^{j 2π f ts}`.
pub fn unit_circle(f_hz: f64, ts_s: f64) -> Complex<f64> {
    Complex::from_polar(1.0, 2.0 * PI * f_hz * ts_s)
}

/// A single-input single-output system `c (zI − A)⁻¹ b + d` with `A` reduced to upper
/// Hessenberg form by an orthogonal similarity, so that each evaluation is one O(n²) pivoted
/// elimination instead of an O(n³) dense solve.
#[derive(Debug, Clone, PartialEq)]
pub struct HessenbergForm {
    n: usize,
    /// `Qᵀ A Q`, row-major, zero below the first subdiagonal.
    h: Vec<f64>,
    /// `Qᵀ b`.
    b: Vec<f64>,
    /// `c Q`.
    c: Vec<f64>,
    d: f64,
}

impl HessenbergForm {
    pub fn new(a: &DMatrix<f64>, b: &DVector<f64>, c: &RowDVector<f64>, d: f64) -> Self {
        let n = a.nrows();
        assert!(a.is_square() && b.len() == n && c.len() == n, "inconsistent state-space dimensions");
        let (q, h) = if n <= 2 {
            (DMatrix::identity(n, n), a.clone())
        } else {
            a.clone().hessenberg().unpack()
        };
        let bq = q.transpose() * b;
        let cq = c * &q;
        let mut hr = vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                hr[i * n + j] = h[(i, j)];
            }
        }
        HessenbergForm { n, h: hr, b: bq.as_slice().to_vec(), c: cq.iter().copied().collect(), d }
    }

    /// The state dimension.
    pub fn order(&self) -> usize {
        self.n
    }

    /// The response at `z` (infinite or NaN at a pole).
    pub fn at(&self, z: Complex<f64>) -> Complex<f64> {
        let mut scratch = Vec::new();
        self.at_with(z, &mut scratch)
    }

    /// The response at `e^{j 2π f Ts}` with the benchmark's sample time.
    pub fn at_hz(&self, f_hz: f64) -> Complex<f64> {
        self.at(unit_circle(f_hz, SAMPLE_TIME_S))
    }

    /// [`at`](Self::at) with a caller's scratch space (reused across calls: no allocation once
    /// it has grown to size).
    ///
    /// Gaussian elimination of `zI − H` with partial pivoting, where pivoting only ever
    /// chooses between the row carried down so far and the next row of `H` (the only two rows
    /// with an entry in the column being eliminated), then back substitution. Real and
    /// imaginary parts are kept apart: the rows of `H` are real, only `z` on the diagonal is not.
    pub fn at_with(&self, z: Complex<f64>, scratch: &mut Vec<f64>) -> Complex<f64> {
        let n = self.n;
        if n == 0 {
            return Complex::new(self.d, 0.0);
        }
        scratch.resize(2 * n * n + 4 * n, 0.0);
        // The plant's order, as a constant the compiler can unroll for.
        if n == 8 { self.eliminate(8, z, scratch) } else { self.eliminate(n, z, scratch) }
    }

    #[inline(always)]
    fn eliminate(&self, n: usize, z: Complex<f64>, scratch: &mut [f64]) -> Complex<f64> {
        let (ure, rest) = scratch.split_at_mut(n * n);
        let (uim, rest) = rest.split_at_mut(n * n);
        let (rre, rest) = rest.split_at_mut(n);
        let (rim, rest) = rest.split_at_mut(n);
        let (cre, cim) = rest.split_at_mut(n);
        let h = &self.h[..n * n];
        let b = &self.b[..n];

        // The carried row starts as row 0 of zI - H.
        for j in 0..n {
            cre[j] = -h[j];
            cim[j] = 0.0;
        }
        cre[0] += z.re;
        cim[0] = z.im;
        let (mut cr, mut ci) = (b[0], 0.0);
        for k in 0..n - 1 {
            let next = &h[(k + 1) * n..(k + 2) * n];
            let sub = -next[k]; // the next row's entry in column k: real
            let (pr, pi) = (cre[k], cim[k]);
            let u_re = &mut ure[k * n..(k + 1) * n];
            let u_im = &mut uim[k * n..(k + 1) * n];
            if sub * sub > pr * pr + pi * pi {
                // The next row is the pivot row; the carried row minus l times it is carried on.
                let (lr, li) = (pr / sub, pi / sub);
                u_re[k] = sub;
                u_im[k] = 0.0;
                for j in k + 1..n {
                    let (mut nr, mut ni) = (-next[j], 0.0);
                    if j == k + 1 {
                        nr += z.re;
                        ni = z.im;
                    }
                    u_re[j] = nr;
                    u_im[j] = ni;
                    cre[j] -= lr * nr - li * ni;
                    cim[j] -= lr * ni + li * nr;
                }
                rre[k] = b[k + 1];
                rim[k] = 0.0;
                cr -= lr * b[k + 1];
                ci -= li * b[k + 1];
            } else {
                // The carried row is the pivot row; the next row minus l times it is carried on.
                let inv = 1.0 / (pr * pr + pi * pi);
                let (lr, li) = (sub * pr * inv, -sub * pi * inv);
                u_re[k] = pr;
                u_im[k] = pi;
                for j in k + 1..n {
                    let (mut nr, mut ni) = (-next[j], 0.0);
                    if j == k + 1 {
                        nr += z.re;
                        ni = z.im;
                    }
                    let (qr, qi) = (cre[j], cim[j]);
                    u_re[j] = qr;
                    u_im[j] = qi;
                    cre[j] = nr - (lr * qr - li * qi);
                    cim[j] = ni - (lr * qi + li * qr);
                }
                rre[k] = cr;
                rim[k] = ci;
                let (br, bi) = (b[k + 1], 0.0);
                let (ncr, nci) = (br - (lr * cr - li * ci), bi - (lr * ci + li * cr));
                cr = ncr;
                ci = nci;
            }
        }
        ure[(n - 1) * n + n - 1] = cre[n - 1];
        uim[(n - 1) * n + n - 1] = cim[n - 1];
        rre[n - 1] = cr;
        rim[n - 1] = ci;

        // Back substitution (the solution overwrites r), then c x + d.
        let (mut yr, mut yi) = (self.d, 0.0);
        for i in (0..n).rev() {
            let (mut sr, mut si) = (rre[i], rim[i]);
            let u_re = &ure[i * n..(i + 1) * n];
            let u_im = &uim[i * n..(i + 1) * n];
            for j in i + 1..n {
                sr -= u_re[j] * rre[j] - u_im[j] * rim[j];
                si -= u_re[j] * rim[j] + u_im[j] * rre[j];
            }
            let (dr, di) = (u_re[i], u_im[i]);
            let inv = 1.0 / (dr * dr + di * di);
            let (xr, xi) = ((sr * dr + si * di) * inv, (si * dr - sr * di) * inv);
            rre[i] = xr;
            rim[i] = xi;
            yr += self.c[i] * xr;
            yi += self.c[i] * xi;
        }
        Complex::new(yr, yi)
    }
}
