//! armbench: the judge of the ABB flexible-arm regulator benchmark.
pub mod controller;
pub mod sandbox;
