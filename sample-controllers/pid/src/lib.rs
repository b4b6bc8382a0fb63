//! placeholder until the SDK macro lands
