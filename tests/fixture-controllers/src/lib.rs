//! Controllers for the judge's own tests, never for contestants.
//!
//! - [`rule_breakers`]: controllers that break the rule "no knowledge of deterministic nature
//!   about the noise and disturbances can be used in the controller": they count samples
//!   against the published schedule or replay the published noise. On the standard scenario
//!   they beat honest controllers; the audit must flag them and the secret scenario must take
//!   their advantage away.
//! - [`honest`]: honest controllers of kinds the sample controllers do not cover (model-based,
//!   time-varying), on which the audit's limits are calibrated.
#![cfg_attr(target_arch = "wasm32", no_std)]

pub mod honest;
pub mod rule_breakers;
