//! Results must be the same bits on every processor. Arithmetic and `sqrt` are IEEE-exact in
//! Rust (no fused multiply-add is contracted), but `f64::sin`, `cos`, `ln`, `exp`, ... call the
//! platform's libm, which may pick a variant by CPU (glibc's `__sin_fma` on a processor with
//! FMA) whose last bit can differ. So every source that decides a figure or a verdict takes
//! them from the `libm` crate instead; this test reads those sources and refuses a platform call.
//! (The loop margins, which are reported but decide nothing, are not in the list.)

const SCORING_SOURCES: &[(&str, &str)] = &[
    ("scenario.rs", include_str!("../../src/scenario.rs")),
    ("noise.rs", include_str!("../../src/noise.rs")),
    ("schedule.rs", include_str!("../../src/schedule.rs")),
    ("closed_loop.rs", include_str!("../../src/closed_loop.rs")),
    ("plant.rs", include_str!("../../src/plant.rs")),
    ("gear_spring.rs", include_str!("../../src/gear_spring.rs")),
    (
        "discretisation.rs",
        include_str!("../../src/discretisation.rs"),
    ),
    ("criteria.rs", include_str!("../../src/criteria.rs")),
    ("stability.rs", include_str!("../../src/stability.rs")),
    ("evaluation.rs", include_str!("../../src/evaluation.rs")),
    ("audit.rs", include_str!("../../src/audit.rs")),
    ("noise_spread.rs", include_str!("../../src/noise_spread.rs")),
    ("secret.rs", include_str!("../../src/secret.rs")),
    ("model.rs", include_str!("../../src/model.rs")),
];

/// Methods of `f64` that go to the platform's libm, as methods (`.sin()`) and as paths
/// (`f64::sin(x)`, `.map(f64::ln)`).
const PLATFORM_FUNCTIONS: &[&str] = &[
    "sin", "cos", "tan", "sin_cos", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "ln",
    "log", "log2", "log10", "ln_1p", "exp", "exp2", "exp_m1", "powf", "cbrt", "hypot",
];

fn platform_call(line: &str) -> Option<String> {
    PLATFORM_FUNCTIONS.iter().find_map(|f| {
        let method = [format!(".{f}()"), format!(".{f}(")];
        let path = [
            format!("f64::{f}("),
            format!("f64::{f})"),
            format!("f64::{f},"),
        ];
        // `.log(` and `.powf(` take an argument; the rest are called with none.
        let takes_argument = matches!(*f, "log" | "atan2" | "powf" | "hypot");
        let as_method = if takes_argument {
            &method[1]
        } else {
            &method[0]
        };
        (line.contains(as_method.as_str()) || path.iter().any(|p| line.contains(p.as_str())))
            .then(|| f.to_string())
    })
}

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
            if let Some(function) = platform_call(line) {
                found.push(format!("{file}:{}: {line} (f64::{function})", i + 1));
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
fn the_scan_sees_methods_and_paths() {
    assert_eq!(
        platform_call("let s = phase.sin();").as_deref(),
        Some("sin")
    );
    assert_eq!(
        platform_call("xs.iter().map(f64::ln).sum()").as_deref(),
        Some("ln")
    );
    assert_eq!(
        platform_call("let r = f64::exp(x);").as_deref(),
        Some("exp")
    );
    assert_eq!(platform_call("let p = a.powf(b);").as_deref(), Some("powf"));
    assert_eq!(platform_call("let s = libm::sin(phase);"), None);
    assert_eq!(platform_call("let r = x.sqrt();"), None);
}

#[test]
fn the_libm_crate_is_what_the_noise_and_the_chirps_use() {
    assert!(include_str!("../../src/noise.rs").contains("libm::log("));
    assert!(include_str!("../../src/scenario.rs").contains("libm::sin("));
}
