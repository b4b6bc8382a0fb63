//! The contract between the armbench judge and a controller module, version 1.
//!
//! The constants below are what the judge and the SDK compile against, so the two cannot
//! drift; the text that follows (this crate's README) is the contract for people writing
//! controllers in any language.
//!
#![doc = include_str!("../README.md")]
#![no_std]

/// The ABI version this crate describes. A module declares the version it was written for by
/// exporting [`ABI_VERSION_EXPORT`] returning this number.
pub const ABI_VERSION: i32 = 1;

/// `() -> i32`: required; returns the ABI version the module implements.
pub const ABI_VERSION_EXPORT: &str = "armbench_abi_version";
/// `(f64) -> f64`: required; one sample: delayed noisy motor angle (rad) in, torque (Nm) out.
pub const STEP_EXPORT: &str = "step";
/// `() -> ()`: optional; called once per run after instantiation and before the first `step`.
pub const INIT_EXPORT: &str = "armbench_init";

/// The sample time the module is called at, s.
pub const SAMPLE_TIME_S: f64 = 0.5e-3;
/// The judge clamps every returned torque to ±this, Nm.
pub const TORQUE_LIMIT_NM: f64 = 20.0;
/// Calls of `step` in one run: samples at t = 0, 0.5 ms, …, 55 s.
pub const SAMPLES_PER_RUN: u32 = 110_001;

/// Limits the judge enforces. Breaking one disqualifies the entry with a verdict naming it.
pub mod limits {
    /// Largest accepted module file, bytes.
    pub const MAX_MODULE_BYTES: usize = 8 * 1024 * 1024;
    /// Largest linear memory, bytes (32 pages of 64 KiB). Small on purpose: a load that misses
    /// every cache costs one unit of fuel like any other, and the smaller the memory, the less a
    /// miss costs (README §5: the dearest unit, and so a run's time, follows from this cap).
    pub const MAX_MEMORY_BYTES: usize = 2 * 1024 * 1024;
    /// Most elements in any table.
    pub const MAX_TABLE_ELEMENTS: usize = 10_000;
    /// Largest WebAssembly stack, bytes.
    pub const MAX_WASM_STACK_BYTES: usize = 512 * 1024;
    /// Fuel (about one unit per WebAssembly instruction) for one call of `step`.
    pub const STEP_FUEL: u64 = 100_000;
    /// Fuel for instantiation (the start function) plus the optional init export, together.
    pub const SETUP_FUEL: u64 = 100_000_000;
    /// Fuel for all the steps of one run together: 20 000 units a step on average, so a step
    /// may use up to [`STEP_FUEL`] but a run cannot use it at every step. With the setup fuel it
    /// bounds a run's judging time on every machine (README §5).
    pub const RUN_FUEL: u64 = 20_000 * super::SAMPLES_PER_RUN as u64;
    /// Wall-clock backstop for one whole run (110 001 steps), seconds: only a judge bug can
    /// reach it, since fuel bounds every legal run far below it (README §5).
    pub const RUN_WALL_CLOCK_S: u64 = 900;
    /// CPU time for turning a module's text into its binary, and again for compiling the
    /// binary (each in a process of its own), seconds.
    pub const COMPILE_CPU_TIME_S: u64 = 30;
    /// Address space of each of those processes, bytes.
    pub const COMPILE_ADDRESS_SPACE_BYTES: u64 = 2 << 30;
}

#[cfg(test)]
mod tests {
    extern crate std;
    use std::format;
    use std::string::{String, ToString};

    use super::*;

    const README: &str = include_str!("../README.md");
    const MINIMAL_WAT: &str = include_str!("../examples/minimal.wat");

    #[test]
    fn readme_quotes_the_minimal_example_verbatim() {
        assert!(
            README.contains(MINIMAL_WAT.trim_end()),
            "README §8 differs from examples/minimal.wat"
        );
    }

    /// `n` as the README writes it: groups of three digits apart by a space (`2 200 020 000`).
    fn spaced(n: u64) -> String {
        let digits = n.to_string();
        let mut out = String::new();
        for (i, d) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i) % 3 == 0 {
                out.push(' ');
            }
            out.push(d);
        }
        out
    }

    /// Bytes as the README writes them: a whole number of GiB, MiB or KiB.
    fn bytes(n: u64) -> String {
        match n {
            n if n % (1 << 30) == 0 => format!("{} GiB", n >> 30),
            n if n % (1 << 20) == 0 => format!("{} MiB", n >> 20),
            n => format!("{} KiB", n >> 10),
        }
    }

    /// Every figure the README's tables state is made from the constant it names, so changing a
    /// constant fails this test until the README says the new value.
    #[test]
    fn readme_states_the_numbers_of_this_crate() {
        let memory_pages = limits::MAX_MEMORY_BYTES / 65_536;
        for needle in [
            format!("**{ABI_VERSION}**"),
            format!("| {} |", bytes(limits::MAX_MODULE_BYTES as u64)),
            format!("| {} ({memory_pages} pages of 64 KiB) |", bytes(limits::MAX_MEMORY_BYTES as u64)),
            format!("| {} |", spaced(limits::MAX_TABLE_ELEMENTS as u64)),
            format!("| {} |", bytes(limits::MAX_WASM_STACK_BYTES as u64)),
            format!("| {} |", spaced(limits::STEP_FUEL)),
            format!("| {} |", spaced(limits::SETUP_FUEL)),
            format!("| {} |", spaced(limits::RUN_FUEL)),
            format!("| {} s |", limits::RUN_WALL_CLOCK_S),
            format!(
                "{} s of CPU time and {} of address space",
                limits::COMPILE_CPU_TIME_S,
                bytes(limits::COMPILE_ADDRESS_SPACE_BYTES)
            ),
            format!("±{TORQUE_LIMIT_NM} Nm"),
            format!("**{} ms**", SAMPLE_TIME_S * 1e3),
            format!("**{}**", spaced(u64::from(SAMPLES_PER_RUN))),
        ] {
            assert!(README.contains(&needle), "README lacks {needle:?}");
        }
        assert_eq!(f64::from(SAMPLES_PER_RUN - 1) * SAMPLE_TIME_S, 55.0);
    }
}
