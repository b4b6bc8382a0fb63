//! Results must be the same bits on every processor. Arithmetic and `sqrt` are IEEE-exact in
//! Rust (no fused multiply-add is contracted), but `f64::sin`, `cos`, `ln`, `exp`, ... call the
//! platform's libm, which may pick a variant by CPU (glibc's `__sin_fma` on a processor with
//! FMA) whose last bit can differ. So every source that decides a figure or a verdict takes
//! them from the `libm` crate instead; this test reads those sources and refuses a platform call.
//! (The loop margins, which are reported but decide nothing, are not in the list.)

const SCORING_SOURCES: &[(&str, &str)] = &[
    ("scenario.rs", include_str!("../src/scenario.rs")),
    ("noise.rs", include_str!("../src/noise.rs")),
    ("schedule.rs", include_str!("../src/schedule.rs")),
    ("closed_loop.rs", include_str!("../src/closed_loop.rs")),
    ("plant.rs", include_str!("../src/plant.rs")),
    ("gear_spring.rs", include_str!("../src/gear_spring.rs")),
    (
        "discretisation.rs",
        include_str!("../src/discretisation.rs"),
    ),
    ("criteria.rs", include_str!("../src/criteria.rs")),
    ("stability.rs", include_str!("../src/stability.rs")),
    ("evaluation.rs", include_str!("../src/evaluation.rs")),
    ("audit.rs", include_str!("../src/audit.rs")),
    ("noise_spread.rs", include_str!("../src/noise_spread.rs")),
    ("secret.rs", include_str!("../src/secret.rs")),
    ("model.rs", include_str!("../src/model.rs")),
];

/// Methods of `f64` that go to the platform's libm.
const PLATFORM_CALLS: &[&str] = &[
    ".sin()",
    ".cos()",
    ".tan()",
    ".sin_cos()",
    ".asin()",
    ".acos()",
    ".atan()",
    ".atan2(",
    ".sinh()",
    ".cosh()",
    ".tanh()",
    ".ln()",
    ".log(",
    ".log2()",
    ".log10()",
    ".ln_1p()",
    ".exp()",
    ".exp2()",
    ".exp_m1()",
    ".powf(",
    ".cbrt()",
    ".hypot(",
];

/// Calls that look like one but are not: nalgebra's matrix exponential (Padé, plain arithmetic).
const ALLOWED: &[&str] = &["let e = m.exp();"];

#[test]
fn the_sources_that_decide_results_use_no_transcendental_function_of_the_platform() {
    let mut found = Vec::new();
    for (file, source) in SCORING_SOURCES {
        // The unit tests at the end of a file may use anything.
        let code = source.split("#[cfg(test)]").next().unwrap_or(source);
        for (i, line) in code.lines().enumerate() {
            let line = line.trim();
            if line.starts_with("//") || ALLOWED.contains(&line) {
                continue;
            }
            for call in PLATFORM_CALLS {
                if line.contains(call) {
                    found.push(format!("{file}:{}: {line}", i + 1));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "calls into the platform's libm (use the libm crate):\n{}",
        found.join("\n")
    );
}

#[test]
fn the_libm_crate_is_what_the_noise_and_the_chirps_use() {
    assert!(include_str!("../src/noise.rs").contains("libm::log("));
    assert!(include_str!("../src/scenario.rs").contains("libm::sin("));
}
