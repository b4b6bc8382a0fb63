//! armbench: the judge of the ABB flexible-arm regulator benchmark.
//!
//! The physics (`model`, `gear_spring`, `plant`, `scenario`, `noise`, `closed_loop`,
//! `criteria`, `evaluation`) does no I/O; `output` is the only module that knows JSON.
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
