//! The "judge natively from your own crate's tests" workflow: the real judge, default options
//! (noise on), on this controller and on the organisers' example PID.

use armbench_sdk::ExamplePid;
use sample_filtered_pid::FilteredPid;

#[test]
fn valid_and_better_than_the_example_pid() {
    let ours = armbench_core::judge_native(FilteredPid::new);
    let failed: Vec<_> = ours.failed_requirements().collect();
    assert!(ours.valid(), "failed requirements: {failed:#?}\ndisqualification: {:?}", ours.disqualification);

    let example = armbench_core::judge_native(ExamplePid::new);
    assert!(example.valid());

    let (k, k_example) = (ours.k_total().unwrap(), example.k_total().unwrap());
    eprintln!(
        "filtered PID: K_total {k:.2} (K_nom {:.2}, K1 {:.2}, K2 {:.2}); example PID: K_total {k_example:.2}",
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
