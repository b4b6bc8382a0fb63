//! armbench: the judge of the ABB flexible-arm regulator benchmark.
//!
//! The physics (`model`, `gear_spring`, `plant`, `scenario`, `noise`, `closed_loop`,
//! `criteria`, `evaluation`) does no I/O; `output` is the only module that knows JSON. See
//! `ARCHITECTURE.md` at the repository's root for the map and the invariants.
//!
//! Judging a native controller, as a contestant would from their own crate's tests:
//!
//! ```
//! use armbench::evaluation::{Entry, Judge, JudgeOptions};
//! use armbench::criteria::Criterion;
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
//! A WebAssembly module is judged the same way through [`sandbox::WasmModule`], which is a
//! [`controller::ControllerFactory`] like the closure above.
pub mod closed_loop;
pub mod controller;
pub mod criteria;
pub mod evaluation;
pub mod gear_spring;
pub mod model;
pub mod model_sets;
pub mod noise;
pub mod plant;
pub mod sandbox;
pub mod scenario;

pub use evaluation::{Entry, Evaluation, Judge, JudgeOptions, judge_native};
pub mod output;
pub mod report;
pub mod submission;
pub mod exit_code;
pub mod batch;
