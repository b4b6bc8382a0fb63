//! The `armbench` CLI's exit codes.

/// Judged, and every requirement met (for `batch`: the batch ran to the end).
pub const VALID: i32 = 0;
/// Judged to the end, but a requirement was missed (the entry has no valid K_total).
pub const REQUIREMENT_MISSED: i32 = 1;
/// Not judged: an unusable module (invalid, hostile, disqualified mid-run) or bad arguments.
pub const NOT_JUDGED: i32 = 2;
