//! One module per subcommand (`bench` is in `../bench.rs`).
pub mod batch;
pub mod build_controller;
pub mod inspect;
pub mod judge;
pub mod merge;
pub mod model;
pub mod reveal;
