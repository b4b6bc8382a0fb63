//! What one shard of a sharded batch leaves beside its results (`OUT_K/shard.json`, schema
//! `armbench-shard/v2`), so that `armbench merge` can check that the shards are one batch,
//! judged from one copy of the entries folder, that every entry was judged exactly once by the
//! shard it belongs to, and that every file it places is the one its shard wrote.
//!
//! `armbench batch ENTRIES --out OUT_K --shard K/N` removes the file when it starts and writes
//! it last, once every entry of the shard has its result on disk: a shard folder without it is
//! unfinished (or was killed), and running the same command again finishes it.
//!
//! Version 2 records each entry's input hashes (so that shards judged from different copies of
//! the entries folder disagree), the SHA-256 of every traces file besides every result, and an
//! optional HMAC-SHA256 over the document ([`ShardDoc::signed_bytes`]).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{OptionsDoc, ScenarioDoc};

/// `schema` of a shard document.
pub const SHARD_SCHEMA: &str = "armbench-shard/v2";

/// The rule that assigns entries to shards, as recorded in every shard document.
pub const SHARD_ASSIGNMENT: &str = "sha256-of-entry-id-mod-n/v1";

/// One shard of a batch: which shard, judged how, on which entries.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ShardDoc {
    /// Always `armbench-shard/v2` ([`SHARD_SCHEMA`]).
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
    /// Every entry of the whole batch (all shards), in the entries folder's order, with the
    /// hashes of its inputs as this shard read them before judging: what the merge checks
    /// completeness and the sameness of the entries folder against.
    pub batch_entries: Vec<BatchEntryDoc>,
    /// The entries of this shard, in the entries folder's order.
    pub entries: Vec<ShardEntryDoc>,
    /// HMAC-SHA256 (hex) of [`ShardDoc::signed_bytes`] under the organisers' shard key
    /// (`--shard-key`); null when the shard was run without one.
    pub hmac_sha256: Option<String>,
}

impl ShardDoc {
    /// The bytes the signature covers: the document as compact JSON with `hmac_sha256` null.
    /// Computed from the parsed document, so that a reader verifies what it will use.
    pub fn signed_bytes(&self) -> Vec<u8> {
        let unsigned = ShardDoc { hmac_sha256: None, ..self.clone() };
        serde_json::to_vec(&unsigned).expect("a shard document always serialises")
    }
}

/// One entry of the batch and what it was read from: the same hashes a result records in its
/// inputs (null where a file could not be read or the manifest was refused before it named
/// its modules).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct BatchEntryDoc {
    /// The entry id.
    pub id: String,
    /// SHA-256 of the entry's `entry.json`.
    pub manifest_sha256: Option<String>,
    /// SHA-256 of R1's module.
    pub r1_sha256: Option<String>,
    /// SHA-256 of R2's module (R1's when the entry has one controller).
    pub r2_sha256: Option<String>,
}

/// One entry a shard judged (or reused).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ShardEntryDoc {
    /// The entry id: `results/<id>.json`.
    pub id: String,
    /// SHA-256 (hex) of `results/<id>.json` as the shard wrote it.
    pub result_sha256: String,
    /// SHA-256 (hex) of `traces/<id>.json` as the shard wrote it; null when it has none.
    pub traces_sha256: Option<String>,
}
