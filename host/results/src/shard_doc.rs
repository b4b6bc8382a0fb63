//! What one shard of a sharded batch leaves beside its results (`OUT_K/shard.json`, schema
//! `armbench-shard/v1`), so that `armbench merge` can check that the shards are one batch and
//! every entry was judged exactly once without reading the entries folder again.
//!
//! `armbench batch ENTRIES --out OUT_K --shard K/N` removes the file when it starts and writes
//! it last, once every entry of the shard has its result on disk: a shard folder without it is
//! unfinished (or was killed), and running the same command again finishes it.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{OptionsDoc, ScenarioDoc};

/// `schema` of a shard document.
pub const SHARD_SCHEMA: &str = "armbench-shard/v1";

/// The rule that assigns entries to shards, as recorded in every shard document.
pub const SHARD_ASSIGNMENT: &str = "sha256-of-entry-id-mod-n/v1";

/// One shard of a batch: which shard, judged how, on which entries.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ShardDoc {
    /// Always `armbench-shard/v1` ([`SHARD_SCHEMA`]).
    #[schemars(extend("const" = SHARD_SCHEMA))]
    pub schema: String,
    /// The judge's version that wrote it (for people).
    pub judge_version: String,
    /// K of `--shard K/N`: this shard, from 0.
    pub shard_index: u32,
    /// N of `--shard K/N`: how many shards the batch has.
    pub shard_count: u32,
    /// How entries are assigned to shards: `sha256-of-entry-id-mod-n/v1` (the first 8 bytes
    /// of SHA-256 of the entry id, big-endian, modulo N).
    pub assignment: String,
    /// The scoring revision every result of the shard was judged with.
    pub scoring_revision: u32,
    /// The options that change results, as every result of the shard records them.
    pub options: OptionsDoc,
    /// The scenario every result of the shard was judged on.
    pub scenario: ScenarioDoc,
    /// Traces were kept (`traces/<id>.json` for every entry that was judged).
    pub traces: bool,
    /// Every entry id of the whole batch (all shards), in the entries folder's order: what the
    /// merge checks completeness against.
    pub batch_entries: Vec<String>,
    /// The entries of this shard, in the entries folder's order.
    pub entries: Vec<ShardEntryDoc>,
}

/// One entry a shard judged (or reused).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ShardEntryDoc {
    /// The entry id: `results/<id>.json`.
    pub id: String,
    /// SHA-256 (hex) of `results/<id>.json` as the shard wrote it.
    pub result_sha256: String,
    /// `traces/<id>.json` was written for it.
    pub traces: bool,
}
