//! The plant frozen at one gear-spring slope (SPEC §9) against the plant the judge simulates
//! (SPEC §1): the Jacobian, the zero-order-hold sampling, the frequency responses.

use armbench_core::gear_spring::GearSpring;
use armbench_core::linearisation::{HessenbergForm, LinearPlant, PlantColumn};
use armbench_core::model::{ModelId, PlantParameters};
use armbench_core::plant::{Plant, PlantInputs, PlantState};
use armbench_core::scenario::SAMPLE_TIME_S;
use nalgebra::{Complex, DMatrix, DVector, RowDVector};

/// A state with the gear deflection `deflection` and everything else small and irregular.
fn state_with_deflection(deflection: f64) -> PlantState {
    let qa1 = 0.013;
    PlantState::from([qa1 + deflection, qa1, 0.011, 0.007, 0.3, -0.2, 0.1, 0.05])
}

#[test]
fn a_is_the_jacobian_of_the_equations_of_motion_in_every_segment_of_every_model() {
    let h = 1e-7;
    for model in ModelId::all() {
        let p = model.parameters();
        let plant = Plant::new(&p);
        let spring = GearSpring::new(&p);
        let dx = spring.last_breakpoint_rad() / 4.0;
        let linear = LinearPlant::at_every_slope(&p);
        for (segment, lp) in linear.iter().enumerate() {
            // Middle of the segment (of the last one: half a spacing past its start), either sign.
            for sign in [1.0, -1.0] {
                let x = state_with_deflection(sign * (segment as f64 + 0.5) * dx);
                assert_eq!(spring.stiffness_nm_per_rad(x[0] - x[1]), lp.spring_slope_nm_per_rad);
                let none = PlantInputs::default();
                for j in 0..8 {
                    let mut e = PlantState::zeros();
                    e[j] = h;
                    let column = (plant.derivative(&(x + e), &none) - plant.derivative(&(x - e), &none)) / (2.0 * h);
                    let scale = lp.a.column(j).amax().max(1.0);
                    for i in 0..8 {
                        // Affine within a segment: the central difference is exact but for
                        // rounding, |f| eps / h ≈ 1e-4 of the column's largest entry at most.
                        assert!(
                            (column[i] - lp.a[(i, j)]).abs() <= 1e-6 * scale,
                            "{model}, segment {segment}: d f_{i} / d x_{j} = {} by differences, A has {}",
                            column[i],
                            lp.a[(i, j)]
                        );
                    }
                }
                // The inputs enter linearly: the B columns are exact differences.
                let at = |u: f64, w: f64, v: f64| {
                    plant.derivative(&x, &PlantInputs { motor_torque_nm: u, motor_disturbance_nm: w, tool_disturbance_nm: v })
                };
                let base = at(0.0, 0.0, 0.0);
                for (column, b) in [(at(1.0, 0.0, 0.0) - base, lp.b_torque), (at(0.0, 1.0, 0.0) - base, lp.b_motor_disturbance), (at(0.0, 0.0, 1.0) - base, lp.b_tool_disturbance)] {
                    assert!((column - b).amax() <= 1e-9 * b.amax(), "{model}: B {b} vs {column}");
                }
            }
        }
    }
}

#[test]
fn in_the_least_stiff_segment_the_linear_plant_is_the_plant() {
    // There tau1(delta) = k_low delta exactly: no offset, f(x, u) = A x + B u.
    let p = PlantParameters::nominal();
    let plant = Plant::new(&p);
    let lp = &LinearPlant::at_every_slope(&p)[0];
    let x = state_with_deflection(0.004);
    let inputs = PlantInputs { motor_torque_nm: 1.5, motor_disturbance_nm: -0.5, tool_disturbance_nm: 2.0 };
    let linear = lp.a * x + lp.b_torque * 1.5 + lp.b_motor_disturbance * -0.5 + lp.b_tool_disturbance * 2.0;
    let exact = plant.derivative(&x, &inputs);
    assert!((linear - exact).amax() <= 1e-12 * exact.amax(), "{linear} vs {exact}");
    assert_eq!((lp.c_motor_angle * x)[0], x[0]);
    assert!(((lp.c_tool_position_mm * x)[0] - plant.tool_position_mm(&x)).abs() < 1e-15);
}

#[test]
fn every_model_has_its_five_slopes_least_stiff_first() {
    for model in ModelId::all() {
        let p = model.parameters();
        let slopes: Vec<f64> = LinearPlant::at_every_slope(&p).iter().map(|l| l.spring_slope_nm_per_rad).collect();
        assert_eq!(slopes.len(), 5);
        assert_eq!(slopes[0], p.gear_stiffness_low_nm_per_rad, "{model}");
        assert_eq!(slopes[4], p.gear_stiffness_high_nm_per_rad, "{model}");
        assert!(slopes.windows(2).all(|w| w[0] <= w[1]), "{model}: {slopes:?}");
    }
    let nominal: Vec<f64> = LinearPlant::at_every_slope(&PlantParameters::nominal()).iter().map(|l| l.spring_slope_nm_per_rad).collect();
    for (k, expected) in nominal.iter().zip([100.0 / 6.0, 37.5, 58.333_333, 79.166_667, 100.0]) {
        assert!((k - expected).abs() < 1e-5);
    }
}

/// `n` RK4 steps of `dx/dt = A x + B u` over one sample, with everything held.
fn rk4_one_sample(lp: &LinearPlant, x0: &PlantColumn, u: f64, w: f64, v: f64, n: usize) -> PlantColumn {
    let f = |x: &PlantColumn| lp.a * x + lp.b_torque * u + lp.b_motor_disturbance * w + lp.b_tool_disturbance * v;
    let h = SAMPLE_TIME_S / n as f64;
    let mut x = *x0;
    for _ in 0..n {
        let k1 = f(&x);
        let k2 = f(&(x + k1 * (h / 2.0)));
        let k3 = f(&(x + k2 * (h / 2.0)));
        let k4 = f(&(x + k3 * h));
        x += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
    }
    x
}

#[test]
fn the_zero_order_hold_sampling_is_one_sample_of_the_linear_plant_with_everything_held() {
    for model in [ModelId::Nominal, ModelId::M1(3), ModelId::M2(6)] {
        for lp in LinearPlant::at_every_slope(&model.parameters()) {
            let d = lp.discretise();
            let x0 = state_with_deflection(0.002);
            let (u, w, v) = (2.0, -1.0, 0.5);
            // 400 RK4 steps of 1.25 µs: the error is ~(λh)^5 / 120 per step, far below 1e-13.
            let fine = rk4_one_sample(&lp, &x0, u, w, v, 400);
            let sampled = d.step(&x0, u, w, v);
            let err = (sampled - fine).amax() / fine.amax();
            assert!(err < 1e-12, "{model}, slope {}: relative error {err:e}", lp.spring_slope_nm_per_rad);
        }
    }
}

#[test]
fn the_sampled_nominal_plant_in_its_least_stiff_segment_is_the_judges_integrator() {
    // The judge integrates the nonlinear plant with RK4 on a sub-grid; with the deflection
    // inside the least stiff segment for the whole sample, that is the linear plant.
    let p = PlantParameters::nominal();
    let plant = Plant::new(&p);
    let d = LinearPlant::at_every_slope(&p)[0].discretise();
    let x0 = state_with_deflection(0.003);
    let inputs = PlantInputs { motor_torque_nm: 1.0, motor_disturbance_nm: 0.0, tool_disturbance_nm: 0.0 };
    let mut x = x0;
    let n = 64;
    for _ in 0..n {
        x = plant.rk4_step(&x, SAMPLE_TIME_S / n as f64, &inputs, &inputs, &inputs);
    }
    let sampled = d.step(&x0, 1.0, 0.0, 0.0);
    assert!((sampled - x).amax() < 1e-12 * x.amax(), "{sampled} vs {x}");
}

#[test]
fn the_motor_sees_its_own_inertia_at_high_frequency_and_the_whole_axis_at_low_frequency() {
    let p = PlantParameters::nominal();
    let j_total = p.motor_inertia_kg_m2 + p.arm_inertia_kg_m2.iter().sum::<f64>();
    for lp in LinearPlant::at_every_slope(&p) {
        // Far above the resonances (≤ ~50 Hz) the arm does not follow: 1/Jm.
        let high = lp.motor_acceleration_per_torque(2000.0).norm();
        assert!((high * p.motor_inertia_kg_m2 - 1.0).abs() < 0.01, "{high}");
        // Between the friction corner (~0.03 Hz) and the first antiresonance (≥ 2 Hz): rigid body.
        let low = lp.motor_acceleration_per_torque(0.3).norm();
        assert!((low * j_total - 1.0).abs() < 0.03, "{low} vs {}", 1.0 / j_total);
        // Tool position per torque follows the rigid body too: z = (l1 + l2 + l3)/n qm there.
        let rigid_tool = lp.tool_position_per_torque(0.3) / lp.motor_angle_per_torque(0.3);
        assert!((rigid_tool.norm() - 2150.0 / 220.0).abs() < 0.05 * 2150.0 / 220.0, "{rigid_tool}");
    }
}

#[test]
fn the_discrete_response_is_the_continuous_one_at_low_frequency() {
    // Far below the Nyquist frequency the hold is a half-sample delay: G(e^{jωT}) ≈ G(jω) e^{-jωT/2}.
    let lp = LinearPlant::new(&PlantParameters::nominal(), 100.0);
    let d = lp.discretise();
    for f in [0.5, 2.0, 10.0] {
        let w = 2.0 * std::f64::consts::PI * f;
        let expected = lp.motor_angle_per_torque(f) * Complex::from_polar(1.0, -w * SAMPLE_TIME_S / 2.0);
        let got = d.motor_angle_per_torque(f);
        assert!((got - expected).norm() < 1e-3 * expected.norm(), "{f} Hz: {got} vs {expected}");
    }
}

#[test]
fn the_hessenberg_evaluation_agrees_with_a_dense_solve() {
    // A deterministic, non-symmetric system of order 20 and the sampled plant.
    let n = 20;
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let a = DMatrix::from_fn(n, n, |_, _| next() * 0.3);
    let b = DVector::from_fn(n, |_, _| next());
    let c = RowDVector::from_fn(n, |_, _| next());
    let d = next();
    let plant = LinearPlant::new(&PlantParameters::nominal(), 37.5).discretise();
    let systems = [
        (a.clone(), b.clone(), c.clone(), d),
        (
            DMatrix::from_column_slice(8, 8, plant.phi.as_slice()),
            DVector::from_column_slice(plant.gamma_torque.as_slice()),
            RowDVector::from_row_slice(plant.c_motor_angle.as_slice()),
            0.0,
        ),
    ];
    for (a, b, c, d) in systems {
        let form = HessenbergForm::new(&a, &b, &c, d);
        let ac = a.map(Complex::from);
        for theta in [1e-6, 1e-3, 0.1, 1.0, 2.5, std::f64::consts::PI] {
            let z = Complex::from_polar(1.0, theta);
            let m = DMatrix::<Complex<f64>>::identity(a.nrows(), a.nrows()) * z - &ac;
            let x = m.lu().solve(&b.map(Complex::from)).unwrap();
            let dense = (c.map(Complex::from) * x)[0] + d;
            let fast = form.at(z);
            // Near the sampled plant's pole at z = 1 both solves lose ~eps / |z − 1| to rounding.
            let tolerance = f64::max(1e-10, 1e-14 / theta);
            assert!((fast - dense).norm() <= tolerance * dense.norm().max(1.0), "θ = {theta}: {fast} vs {dense}");
        }
    }
}
