//! The exact integrator (`discretisation`) against RK4 at 16 sub-steps, and its compiled copies
//! against each other.

use armbench_core::closed_loop::{Integration, Kernel, Lane, LoopSetup, simulate, simulate_lanes_on};
use armbench_core::criteria::Criterion;
use armbench_core::evaluation::{Entry, Evaluation, Integrator, Judge, JudgeOptions};
use armbench_core::model::ModelId;
use armbench_core::noise::benchmark_noise;
use armbench_core::scenario::{DisturbanceTable, HeldDisturbanceTable};
use armbench_sdk::ExamplePid;

fn evaluate(noise: bool, integrator: Integrator, substeps: usize) -> Evaluation {
    Judge::new(JudgeOptions { noise, integrator, substeps, keep_traces: false, ..Default::default() }).evaluate(Entry::single(&ExamplePid::new))
}

/// The largest relative difference of any criterion of any run, and where.
fn largest_difference(a: &Evaluation, b: &Evaluation, skip: &[Criterion]) -> (f64, String) {
    let mut worst = (0.0f64, String::new());
    for (ra, rb) in a.runs.iter().zip(&b.runs) {
        let (ca, cb) = (ra.criteria.unwrap(), rb.criteria.unwrap());
        for c in Criterion::ALL.into_iter().filter(|c| !skip.contains(c)) {
            let d = ((ca[c] - cb[c]) / cb[c]).abs();
            if d > worst.0 {
                worst = (d, format!("{} {}: {} vs {}", ra.model, c.key(), ca[c], cb[c]));
            }
        }
    }
    worst
}

#[test]
fn every_criterion_of_every_run_is_within_1e_6_of_rk4_at_16_substeps() {
    for noise in [false, true] {
        let exact = evaluate(noise, Integrator::Exact, 1);
        let rk4 = evaluate(noise, Integrator::Rk4, 16);
        // Without noise T_NOISE is ~1e-5 Nm of numerical residue, not a figure: compared absolutely.
        let skip = if noise { vec![] } else { vec![Criterion::TNoise] };
        let (worst, at) = largest_difference(&exact, &rk4, &skip);
        println!("noise {noise}: largest relative difference to RK4 x16 {worst:.2e} ({at})");
        assert!(worst <= 1e-6, "noise {noise}: {worst:.2e} at {at}");
        if !noise {
            for (ra, rb) in exact.runs.iter().zip(&rk4.runs) {
                let (a, b) = (ra.criteria.unwrap()[Criterion::TNoise], rb.criteria.unwrap()[Criterion::TNoise]);
                assert!((a - b).abs() < 1e-8, "{} t_noise {a} vs {b}", ra.model);
            }
        }
        assert_eq!(exact.verdict, rk4.verdict);
        for (ra, rb) in exact.runs.iter().zip(&rk4.runs) {
            assert_eq!(ra.stability.is_stable(), rb.stability.is_stable(), "{}", ra.model);
        }
    }
}

/// A PID that drives the gear hard: its deflection crosses segment boundaries often.
struct Aggressive {
    pid: ExamplePid,
}

impl armbench_core::controller::Controller for Aggressive {
    fn step(&mut self, y: f64) -> f64 {
        4.0 * self.pid.step(y) + if y > 0.0 { -3.0 } else { 3.0 }
    }
}

#[test]
fn the_portable_and_the_vector_copies_of_the_loop_give_the_same_bits() {
    let table = HeldDisturbanceTable::new();
    let noise = benchmark_noise();
    let kernels = Kernel::available();
    println!("kernels on this processor: {kernels:?}");
    for model in [ModelId::Nominal, ModelId::M2(3), ModelId::DelayMargin] {
        let parameters = model.parameters();
        let records: Vec<_> = kernels
            .iter()
            .map(|&kernel| {
                let (mut a, mut b) = (ExamplePid::new(), Aggressive { pid: ExamplePid::new() });
                simulate_lanes_on(
                    kernel,
                    [
                        Lane { parameters: &parameters, controller: &mut a, noise_rad: Some(&noise) },
                        Lane { parameters: &parameters, controller: &mut b, noise_rad: None },
                    ],
                    Integration::Exact(&table),
                )
            })
            .collect();
        for r in &records[1..] {
            assert_eq!(r, &records[0], "{model}");
        }
    }
}

/// Lanes on different models (different delays, loop gains, springs) in one pass: each lane's
/// record is the one its loop gives alone, bit for bit, with either integrator and either
/// compiled copy; a lane that ends early (the aggressive PID on the delay-margin model
/// diverges or not, either way) leaves the others as they were.
#[test]
fn lanes_on_different_models_give_what_each_gives_alone() {
    let held = HeldDisturbanceTable::new();
    let rk4 = DisturbanceTable::new(2);
    let noise = benchmark_noise();
    let models = [ModelId::Nominal, ModelId::DelayMargin, ModelId::M1(7), ModelId::GainMargin];
    let parameters = models.map(ModelId::parameters);
    for integration in [Integration::Exact(&held), Integration::Rk4(&rk4)] {
        let alone: Vec<_> = (0..4)
            .map(|i| {
                let setup = LoopSetup { integration, noise_rad: (i % 2 == 0).then_some(&noise[..]) };
                if i == 1 {
                    simulate(&parameters[i], &mut Aggressive { pid: ExamplePid::new() }, setup)
                } else {
                    simulate(&parameters[i], &mut ExamplePid::new(), setup)
                }
            })
            .collect();
        for kernel in Kernel::available() {
            let (mut a, mut b, mut c, mut d) =
                (ExamplePid::new(), Aggressive { pid: ExamplePid::new() }, ExamplePid::new(), ExamplePid::new());
            let together = simulate_lanes_on(
                kernel,
                [
                    Lane { parameters: &parameters[0], controller: &mut a, noise_rad: Some(&noise) },
                    Lane { parameters: &parameters[1], controller: &mut b, noise_rad: None },
                    Lane { parameters: &parameters[2], controller: &mut c, noise_rad: Some(&noise) },
                    Lane { parameters: &parameters[3], controller: &mut d, noise_rad: None },
                ],
                integration,
            );
            for (i, record) in together.iter().enumerate() {
                assert_eq!(record, &alone[i], "{} in lane {i}, {kernel:?}, {integration:?}", models[i]);
            }
        }
    }
}
