//! The "judge natively from your own crate's tests" workflow: the real judge, with the noise on
//! (the default options) and off, on this controller and on the organisers' example PID; and
//! the linear loop margins (SPEC §9) on every model.

use armbench_core::evaluation::{Entry, Evaluation, Judge, JudgeOptions};
use armbench_core::margins::analyse;
use armbench_core::model::{ModelId, ModelSet};
use armbench_sdk::ExamplePid;
use sample_filtered_pid::FilteredPid;

/// The margin floors the constants were tuned under (see the crate's source).
const GAIN_MARGIN_MIN: f64 = 3.5;
const DELAY_MARGIN_MIN_S: f64 = 2.0e-3;
const PHASE_MARGIN_MIN_DEG: f64 = 30.0;

fn judged(noise: bool) -> (Evaluation, Evaluation) {
    let judge = Judge::new(JudgeOptions { noise, ..Default::default() });
    (judge.evaluate(Entry::single(&FilteredPid::new)), judge.evaluate(Entry::single(&ExamplePid::new)))
}

fn valid_stable_and_better(noise: bool) {
    let (ours, example) = judged(noise);
    let failed: Vec<_> = ours.failed_requirements().collect();
    assert!(
        ours.valid(),
        "noise {noise}: failed requirements: {failed:#?}\ndisqualification: {:?}",
        ours.disqualification
    );
    assert!(example.valid());
    // Every run stable under the whole-loop verdict, the two margin runs named explicitly.
    for r in &ours.runs {
        assert!(r.stability.is_stable(), "noise {noise}: {} is not stable: {:?}", r.model, r.stability);
    }
    for model in [ModelId::GainMargin, ModelId::DelayMargin] {
        assert!(ours.runs.iter().any(|r| r.model == model && r.stability.is_stable()), "{model}");
    }

    let (k, k_example) = (ours.k_total().unwrap(), example.k_total().unwrap());
    eprintln!(
        "noise {noise}: filtered PID: K_total {k:.2} (K_nom {:.2}, K1 {:.2}, K2 {:.2}); example PID: K_total {k_example:.2}",
        ours.k_nom().unwrap(),
        ours.k1().unwrap(),
        ours.k2().unwrap()
    );
    assert!(k < k_example, "K_total {k} is not below the example PID's {k_example}");
    // Better in each of the three parts, not only in their weighted sum.
    assert!(ours.k_nom().unwrap() < example.k_nom().unwrap());
    assert!(ours.k1().unwrap() < example.k1().unwrap());
    assert!(ours.k2().unwrap() < example.k2().unwrap());
}

#[test]
fn valid_and_better_than_the_example_pid_with_noise() {
    valid_stable_and_better(true);
}

#[test]
fn valid_and_better_than_the_example_pid_without_noise() {
    valid_stable_and_better(false);
}

#[test]
fn has_real_margins_on_every_model_and_slope() {
    let models: Vec<ModelId> = ModelSet::ALL.iter().flat_map(|&s| ModelId::all_of(s)).collect();
    let analysis = analyse(&FilteredPid::new, &models);
    assert!(analysis.identification.model().is_some(), "not identified: {:?}", analysis.identification);
    // Five slopes per model.
    assert!(analysis.margins.len() >= 5 * models.len(), "{} rows", analysis.margins.len());
    for set in ModelSet::ALL {
        let (mut gm, mut pm, mut dm) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for row in analysis.margins.iter().filter(|r| r.model.set() == set) {
            let m = &row.margins;
            let at = format!("{} at slope {:.3} Nm/rad", row.model, m.spring_slope_nm_per_rad);
            assert!(m.closed_loop_stable, "closed loop unstable on {at}");
            // None: no phase crossing (an infinite gain margin); a PID on this plant has them.
            let g = m.gain_margin.unwrap_or(f64::INFINITY);
            let p = m.phase_margin_deg.expect("a gain crossing");
            let d = m.delay_margin_s.expect("a gain crossing");
            assert!(g >= GAIN_MARGIN_MIN, "gain margin {g} on {at}");
            assert!(p >= PHASE_MARGIN_MIN_DEG, "phase margin {p}° on {at}");
            assert!(d >= DELAY_MARGIN_MIN_S, "delay margin {d} s on {at}");
            (gm, pm, dm) = (gm.min(g), pm.min(p), dm.min(d));
        }
        eprintln!("{}: worst gain margin {gm:.3}, phase margin {pm:.1}°, delay margin {:.3} ms", set.label(), dm * 1e3);
    }
}
