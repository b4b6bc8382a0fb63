//! The factor tables of the model sets M1 and M2 (SPEC §2), carried inside the judge so that it
//! never reads the benchmark folder at run time. `host/core/data/model-sets.json` is the same data as
//! published; a test checks the two agree.

use crate::model::ModelFactors;

/// M1: small variations, in table order.
pub const M1_FACTORS: [ModelFactors; 10] = [
    ModelFactors::from_columns([1.1, 0.9, 1.35, 0.45, 1.15, 0.8625, 1.4375, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 0.8, 1.5]),
    ModelFactors::from_columns([0.9, 0.9, 1.62, 0.18, 1.15, 0.828, 1.472, 0.5, 1.5, 0.5, 2.0, 2.0, 0.0, 0.0, 0.9, 1.1, 1.5, 0.5]),
    ModelFactors::from_columns([1.1, 0.9, 0.45, 1.35, 1.15, 1.61, 1.495, 1.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 0.8, 0.5]),
    ModelFactors::from_columns([0.9, 0.9, 0.9, 0.9, 1.15, 1.955, 0.6325, 0.5, 0.5, 1.5, 0.2, 0.2, 0.0, 0.0, 0.9, 1.1, 1.5, 1.5]),
    ModelFactors::from_columns([1.0, 1.1, 0.05, 1.95, 0.85, 2.0, 0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 0.9, 1.1, 0.8, 1.5]),
    ModelFactors::from_columns([0.9, 1.1, 1.1, 1.1, 0.85, 0.68, 1.87, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 1.5, 0.5]),
    ModelFactors::from_columns([1.1, 1.1, 1.65, 0.55, 0.85, 0.765, 0.34, 1.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 0.9, 1.1, 0.8, 0.5]),
    ModelFactors::from_columns([0.9, 1.1, 0.55, 1.65, 0.85, 0.935, 1.53, 0.5, 1.5, 0.5, 2.0, 2.0, 0.0, 0.0, 1.1, 1.1, 1.5, 1.5]),
    ModelFactors::from_columns([1.1, 1.1, 0.9, 1.1, 0.85, 0.85, 1.15, 0.5, 0.5, 1.0, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 0.8, 1.5]),
    ModelFactors::from_columns([1.0, 1.0, 1.4, 0.6, 1.0, 1.4, 0.25, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 1.5, 0.5]),
];
/// M2: large variations, in table order.
pub const M2_FACTORS: [ModelFactors; 10] = [
    ModelFactors::from_columns([1.1, 0.9, 0.75, 0.25, 1.3, 0.975, 1.625, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 0.5, 1.5]),
    ModelFactors::from_columns([0.9, 0.9, 0.9, 0.1, 1.3, 0.936, 1.664, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 0.9, 1.1, 1.5, 0.5]),
    ModelFactors::from_columns([1.1, 0.9, 0.25, 0.75, 1.3, 1.82, 1.69, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 0.5, 0.5]),
    ModelFactors::from_columns([0.9, 0.9, 0.5, 0.5, 1.3, 2.21, 0.715, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 0.9, 1.1, 1.5, 1.5]),
    ModelFactors::from_columns([1.0, 1.1, 0.05, 1.95, 0.7, 2.6, 0.4, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 0.9, 1.1, 0.8, 1.5]),
    ModelFactors::from_columns([0.9, 1.5, 1.5, 1.5, 0.7, 0.56, 1.54, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 1.5, 0.5]),
    ModelFactors::from_columns([1.1, 1.5, 2.25, 0.75, 0.7, 0.63, 0.28, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 0.9, 1.1, 0.5, 0.5]),
    ModelFactors::from_columns([0.9, 1.5, 0.75, 2.25, 0.7, 0.77, 1.26, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 1.5, 1.5]),
    ModelFactors::from_columns([1.1, 1.0, 1.5, 1.5, 0.7, 0.7, 0.7, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 0.9, 1.1, 0.5, 0.5]),
    ModelFactors::from_columns([1.0, 1.0, 0.7, 0.3, 1.3, 1.82, 0.325, 0.5, 0.5, 0.5, 0.2, 0.2, 0.0, 0.0, 1.1, 1.1, 1.5, 0.5]),
];
