//! The JSON Schemas of the documents, generated from their types (draft 2020-12).
//!
//! The files in `host/results/jsonschemas/` are this module's output, committed so that other
//! tools can read them without building armbench. The test
//! `the_committed_schemas_are_the_generated_ones` fails when a type changed and the files did
//! not; after changing a document type, rewrite them with
//!
//! ```text
//! ARMBENCH_BLESS=1 cargo test --workspace --test results -- json_schemas
//! ```
//!
//! and commit the files with the change.
//!
//! The schemas of the result, traces and leaderboard documents describe exactly what this judge
//! writes (schemars' serialisation contract): every field it always writes is required, every
//! object is closed (`additionalProperties: false`) and each document's `schema` field is its
//! constant. (The types read more leniently: serde ignores unknown fields and takes a missing
//! `Option` as `None`.) The entry manifest's schema describes what the batch accepts (the
//! deserialisation contract), unknown fields rejected as [`EntryManifest`] does.

use schemars::{JsonSchema, SchemaGenerator, generate::SchemaSettings};
use serde_json::Value;

use crate::{
    EntryManifest, LEADERBOARD_SCHEMA, LeaderboardDoc, RESULT_SCHEMA, ResultDoc, TRACES_SCHEMA,
    TracesDoc,
};

/// The file name and schema of each top-level document, in the order: result, traces,
/// leaderboard, entry manifest.
pub fn schemas() -> Vec<(&'static str, Value)> {
    vec![
        ("result-v6.json", written::<ResultDoc>(RESULT_SCHEMA, "armbench result of one entry")),
        (
            "traces-v3.json",
            written::<TracesDoc>(TRACES_SCHEMA, "armbench plot traces of one entry"),
        ),
        (
            "leaderboard-v4.json",
            written::<LeaderboardDoc>(LEADERBOARD_SCHEMA, "armbench leaderboard"),
        ),
        (
            "entry-manifest-v1.json",
            schema_of::<EntryManifest>(
                SchemaSettings::draft2020_12().for_deserialize(),
                "armbench-entry-manifest/v1",
                "armbench entry manifest",
            ),
        ),
        ("model-v1.json", written::<crate::ModelDoc>(crate::MODEL_SCHEMA, "armbench plant model")),
        ("shard-v2.json", written::<crate::ShardDoc>(crate::SHARD_SCHEMA, "armbench shard of a batch")),
        ("reveal-v1.json", written::<crate::RevealDoc>(crate::REVEAL_SCHEMA, "armbench reveal of a secret batch")),
    ]
}

/// The schema of a document the judge writes: of what serialising `T` gives (so an `Option`
/// field is required, null or not, unless it is skipped when `None`).
fn written<T: JsonSchema>(version: &str, title: &str) -> Value {
    schema_of::<T>(SchemaSettings::draft2020_12().for_serialize(), version, title)
}

/// `T`'s root schema, with an `$id` and a title naming `version` (`armbench-result/v2`).
/// (serde_json sorts object keys, so the files list properties alphabetically; `required` keeps
/// the fields' order.)
fn schema_of<T: JsonSchema>(settings: SchemaSettings, version: &str, title: &str) -> Value {
    let generator = SchemaGenerator::new(settings);
    let mut schema = generator.into_root_schema_for::<T>();
    schema.insert("$id".into(), format!("{}.json", version.replace('/', "-")).into());
    schema.insert("title".into(), format!("{title} ({version})").into());
    schema.to_value()
}
