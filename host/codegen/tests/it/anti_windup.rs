//! `anti_windup_gain` does what it is for: a PI whose output saturates, told the clamped output
//! (the conditioned form `L = B/D`), comes back from saturation sooner and overshoots less than
//! the same PI behind a plain clamp, which winds up.

use armbench_codegen::parse;

const TS: f64 = 0.0005;

/// A PI from the error (`u = KP·e + KI·x`, `x ← x + Ts·e`) clamped to ±2 Nm, with the
/// conditioned anti-windup or without one.
fn saturating_pi(anti_windup: bool) -> armbench_codegen::LinearController {
    let (kp, ki) = (10.0, 50.0);
    let mut doc = serde_json::json!({
        "schema": "armbench-controller/v1", "sample_time_s": TS, "input": "error",
        "state_space": {"a": [[1.0]], "b": [TS], "c": [ki], "d": kp},
        "output_limits_nm": [-2.0, 2.0],
    });
    if anti_windup {
        doc["anti_windup_gain"] = serde_json::json!([TS / kp]); // L = B/D
    }
    parse(&doc.to_string()).unwrap()
}

/// An integrating plant (`y' = u`, 1 rad/s per Nm) released from y = 1 rad: the controller
/// saturates at once. Returns the time after which |y| stays below 0.01 rad and the largest
/// overshoot below zero, over 5 s.
fn recovery(anti_windup: bool) -> (f64, f64) {
    let mut controller = saturating_pi(anti_windup).reference();
    let mut y = 1.0f64;
    let (mut last_outside, mut overshoot, mut saturated) = (0, 0.0f64, 0);
    for k in 0..10_000 {
        let u = controller.step(y);
        saturated += usize::from(u.abs() == 2.0);
        y += TS * u;
        if y.abs() >= 0.01 {
            last_outside = k + 1;
        }
        overshoot = overshoot.max(-y);
    }
    assert!(saturated > 500, "the test is about saturation: the clamp acted on {saturated} samples");
    (last_outside as f64 * TS, overshoot)
}

#[test]
fn a_saturating_pi_with_anti_windup_recovers_sooner_and_overshoots_less() {
    let (settled_plain_s, overshoot_plain) = recovery(false);
    let (settled_anti_windup_s, overshoot_anti_windup) = recovery(true);
    assert!(
        settled_anti_windup_s < 0.75 * settled_plain_s,
        "settled after {settled_anti_windup_s} s with the anti-windup, {settled_plain_s} s without"
    );
    assert!(
        overshoot_anti_windup < 0.5 * overshoot_plain,
        "overshoot {overshoot_anti_windup} rad with the anti-windup, {overshoot_plain} rad without"
    );
}

#[test]
fn while_the_clamp_does_not_act_the_anti_windup_changes_nothing() {
    let (mut plain, mut told) = (saturating_pi(false).reference(), saturating_pi(true).reference());
    for k in 0..2000 {
        let y = 0.05 * (k as f64 * 0.01).sin(); // |u| stays well inside ±2 Nm
        assert_eq!(plain.step(y).to_bits(), told.step(y).to_bits(), "sample {k}");
        assert_eq!(plain.state(), told.state());
    }
}
