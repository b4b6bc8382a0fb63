//! The text report explains a score: each criterion's weighted cost and share, and why a run did
//! not complete.

use armbench_core::controller::Controller;
use armbench_core::criteria::Criterion;
use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
use armbench_results::report::{ReportOptions, render};

fn judge_noise_free(controller: &(dyn Fn() -> Box<dyn Controller> + Sync)) -> armbench_core::Evaluation {
    let factory = || Boxed(controller());
    Judge::new(JudgeOptions { noise: false, ..Default::default() }).evaluate(Entry::single(&factory))
}

struct Boxed(Box<dyn Controller>);
impl Controller for Boxed {
    fn step(&mut self, y: f64) -> f64 {
        self.0.step(y)
    }
}

#[test]
fn the_breakdown_gives_every_criterion_its_weighted_cost_and_share_summing_to_k() {
    let e = judge_noise_free(&|| Box::new(armbench_sdk::ExamplePid::new()));
    let worst = e.nominal.worst.unwrap();
    let contributions = worst.contributions();
    let total: f64 = Criterion::ALL.iter().map(|&c| contributions[c]).sum();
    assert!((total - worst.cost()).abs() < 1e-12 * worst.cost());
    let shares = worst.shares();
    let share_sum: f64 = Criterion::ALL.iter().map(|&c| shares[c]).sum();
    assert!((share_sum - 1.0).abs() < 1e-12);
    // e1 on M_nom: 0.702 · 1 · 9.75 mm.
    assert!((contributions[Criterion::E1] - 0.702 * worst[Criterion::E1]).abs() < 1e-15);
    let text = render("pid", &e, ReportOptions::default());
    assert!(text.contains("Cost per criterion, 0.702 · weight · value"), "{text}");
    let line = text.lines().find(|l| l.starts_with("weight")).expect("a weight row");
    assert_eq!(line.split_whitespace().count(), 1 + Criterion::COUNT, "{line}");
    assert!(text.contains("  share"), "{text}");
}

/// Positive feedback: the tool runs away on every model.
struct Runaway;
impl Controller for Runaway {
    fn step(&mut self, y: f64) -> f64 {
        50.0 * y
    }
}

#[test]
fn a_run_that_did_not_complete_is_listed_with_its_reason() {
    let e = judge_noise_free(&|| Box::new(Runaway));
    let text = render("runaway", &e, ReportOptions::default());
    assert!(text.contains("(not scored: a run did not complete, see below)"), "{text}");
    let section = text.split("Runs that did not complete").nth(1).expect("the section");
    assert!(section.contains("R1=R2 on M_nom: diverged: the tool passed"), "{section}");
}

#[test]
fn the_verdict_of_a_diverged_controller_names_the_divergence_first() {
    let e = judge_noise_free(&|| Box::new(Runaway));
    let text = render("runaway", &e, ReportOptions::default());
    let verdict = text.lines().find(|l| l.starts_with("Verdict: ")).expect("a verdict line");
    assert!(
        verdict.starts_with(&format!(
            "Verdict: not valid: {} requirement(s) missed, first by cause: R1=R2 unstable on M_nom: diverged",
            e.failed_requirements().count()
        )),
        "{verdict}"
    );
}

#[test]
fn each_sets_figure_names_the_run_that_gave_it_and_when() {
    let factory = armbench_sdk::ExamplePid::new;
    let e = Judge::new(JudgeOptions { noise: false, keep_traces: true, ..Default::default() })
        .evaluate(Entry::single(&factory));
    for score in [&e.nominal, &e.m1, &e.m2] {
        let worst = score.worst.unwrap();
        let worst_at = score.worst_at.expect("every run completed");
        for c in Criterion::ALL {
            let w = worst_at[c as usize];
            let run = e.runs.iter().find(|r| r.model == w.model).expect("the named model's run");
            // The named run has the set's figure itself: it is the maximum's source.
            assert_eq!(run.criteria.unwrap()[c], worst[c], "{c:?} of {:?}", score.set);
            assert!(w.span.from_s <= w.span.to_s && (0.0..=55.0).contains(&w.span.to_s));
        }
        // T_MAX's instant is the sample of the run's largest torque (no pause: run time is
        // benchmark time).
        let w = worst_at[Criterion::TMax as usize];
        let run = e.runs.iter().find(|r| r.model == w.model).unwrap();
        let u = &run.trace.as_ref().unwrap().motor_torque_nm;
        let k = (w.span.from_s / 0.0005).round() as usize;
        assert_eq!(u[k].abs(), worst[Criterion::TMax], "{:?}", score.set);
    }
    let text = render("pid", &e, ReportOptions::default());
    let section = text.split("When each figure happened").nth(1).expect("the section");
    let w = e.m1.worst_at.unwrap()[Criterion::TMax as usize];
    let line = section.lines().find(|l| l.starts_with("T_MAX")).expect("a T_MAX row");
    assert!(line.contains(&format!("{} {:.4}", w.model, w.span.from_s)), "{line}");
}
