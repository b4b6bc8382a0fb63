//! The physics and the scoring of ABB's flexible-arm benchmark, and nothing else: no file
//! system, no JSON, no WebAssembly. Everything the benchmark defines (plant, model sets,
//! disturbances, noise, the closed loop, criteria, requirements, the verdict) lives here, so
//! a contestant can judge a native controller from their own crate's tests without compiling
//! a WebAssembly runtime, and the leaderboard can read results without one.
//!
//! ```
//! use armbench_core::evaluation::{Entry, Judge, JudgeOptions};
//! use armbench_core::criteria::Criterion;
//!
//! // The organisers' example PID, with the noise off: the deterministic figures of SPEC §8.
//! let judge = Judge::new(JudgeOptions { noise: false, ..Default::default() });
//! let evaluation = judge.evaluate(Entry::single(&armbench_sdk::ExamplePid::new));
//! assert!(evaluation.valid());
//! let nominal = evaluation.nominal.worst.unwrap();
//! assert!((nominal[Criterion::E1] - 9.7512).abs() < 1e-3);
//! println!("K_total = {:.1}", evaluation.k_total().unwrap());
//! ```
//!
//! See `ARCHITECTURE.md` at the repository's root for the map of crates and the invariants.
pub mod audit;
pub mod closed_loop;
pub mod controller;
pub mod criteria;
pub mod discretisation;
pub mod evaluation;
pub mod frequency_response;
pub mod full_trace;
pub mod gear_spring;
pub mod identification;
pub mod linearisation;
pub mod margins;
pub mod modal_form;
pub mod model;
pub mod model_sets;
pub mod noise;
pub mod noise_spread;
pub mod plant;
pub mod scenario;
pub mod schedule;
pub mod secret;
pub mod stability;

pub use evaluation::{Entry, Evaluation, Judge, JudgeOptions, judge_native};

/// The revision of everything that decides a result: the plant and its integration, the
/// scenario and noise, the criteria and requirements, the verdicts, and the sandbox's semantics
/// and fuel metering. Every result document records it, and a batch re-judges a stored result
/// of another revision.
///
/// Bump it in any change after which some entry could get a different figure, fuel count or
/// verdict. The fingerprint test (`tests/tests/it/scoring_revision.rs`) judges the samples and
/// fails when their results change while this stays the same.
///
/// - 1: the judge as of armbench 0.1 (RK4, two sub-steps; the NaN rewrite).
/// - 2: one wasm engine with wasmtime's NaN canonicalisation for every module (a module can
///   now observe NaN sign and payload bits exactly as the WebAssembly spec defines them).
/// - 3: stability of the whole loop (`stability`): every run has a noise-free companion that
///   must come to rest whenever the disturbances are constant, so a loop held by the clamp is
///   unstable however calm z looks; fuel counts include the companions; results carry the
///   linear analysis (identified controller, loop margins).
/// - 4: the plant is integrated exactly per gear-spring segment (`discretisation`) instead of
///   by RK4 with two sub-steps: every figure moves in its last digits (within 2.4e-8 of RK4 at
///   16 sub-steps, where RK4 at two was within 1.1e-6); no verdict of the samples changes.
/// - 5: modules beyond the sandbox's structural limits (functions, locals, nesting, loops,
///   element entries, …; controller-abi §5) are refused before compiling, where some loaded
///   before; a failure of the judge's own (an allocation, a reservation) is no longer a verdict.
///   No figure of the samples changes.
/// - 6: fuel means time (controller-abi §5): the operators that call into the runtime
///   (`memory.grow`, `ref.func`, `table.*`, the bulk operations, ...) cost their price instead
///   of one unit, every run has a total for its steps (`RUN_FUEL`), the code section and one
///   function body have size limits, and compilation runs under CPU and address-space bounds.
///   Fuel counts of modules that use those operators change; a module that spends the run's
///   total is stopped. And the chirps and the noise take sin, cos and log from the `libm`
///   crate instead of the platform's library, whose FMA variant (picked by CPU) could differ
///   in the last bit: the samples' figures move in their last digits.
/// - 7: the exact per-segment step works in modal coordinates of each segment (`modal_form`):
///   a step is a few multiply-adds on 2×2 blocks instead of a dense 8×8 product, so rounding
///   differs; the samples' figures move in their last digits (~1e-13 relative; still within
///   2.5e-8 of RK4 at 16 sub-steps), no verdict changes.
/// - 8: the audit's schedule test is judged against the entry's own sensitivity (the larger of
///   1 % and 8 standard deviations of its K_total over the noise seeds): honest loops still
///   moving at the events (limit cycles, slow modes) are no longer flagged. No figure moves; an
///   audit flag may. With it: a controller gain past 2^500 makes an unstable loop in the margins
///   (it hung, or passed as stable), and a module's names are quoted cut to 200 characters in
///   reasons.
/// - 9: a module's memory is capped at 2 MiB instead of 16 MiB (controller-abi §5): a chase of
///   cache-missing loads through 16 MiB cost 260–290 ns a unit, so the wall clock could end a
///   legal run before its fuel did, depending on the machine. A module that declares or grows
///   past 2 MiB is disqualified now. Before compiling, the structural limits also count what
///   calls, blocks and branches carry (a chain of calls passing 100 values each compiled for
///   26 s in 540 MB within every other limit), so such modules are refused. On a secret
///   schedule, a run's fuel and torque fingerprint are counted at the benchmark's samples only
///   and its times and samples are on the benchmark's clock (they told the pauses); K and
///   verdicts do not move. A manifest's names are stored in NFC, and a name stacking more than
///   four combining marks on a character is refused, and a module's text that holds more than
///   1 000 blocks open at once is refused before it is parsed (its binary would be over the
///   nesting limit; the parse took seconds). No figure of the samples moves.
pub const SCORING_REVISION: u32 = 9;
