//! What the reveal of a secret scenario leaves in the batch folder (`OUT/reveal.json`, schema
//! `armbench-reveal/v1`): the organisers published the secret after the deadline, `armbench
//! reveal` checked it against the commitment the batch recorded, judged every entry again on
//! the now-known scenario to keep the traces the secret batch could not, and found every
//! K_total and torque fingerprint bit for bit the recorded one.
//!
//! It records the scenario's timeline (the pauses, which are public once the secret is) and
//! noise seed, so that the site can draw the runs on their own clock with the pauses shaded
//! and the scoring windows where they were; and, per entry, what was verified and what the
//! results withheld because it depends on the pauses (the fuel over every call of `step`). It never
//! records the secret itself: its commitment, which the secret was checked against, is enough
//! to tie the document to the batch, and the secret is published by the organisers.

use armbench_core::scenario::{SAMPLE_TIME_S, sample_index};
use armbench_core::schedule::{Pause, Schedule};
use armbench_core::secret::{Scenario, ScenarioKind};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// `schema` of a reveal document.
pub const REVEAL_SCHEMA: &str = "armbench-reveal/v1";

/// The file name of the reveal document in the batch folder.
pub const REVEAL_FILE: &str = "reveal.json";

/// The reveal of a secret batch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RevealDoc {
    /// Always `armbench-reveal/v1` ([`REVEAL_SCHEMA`]).
    #[schemars(extend("const" = REVEAL_SCHEMA))]
    pub schema: String,
    /// The judge's version ([`crate::JUDGE_VERSION`]).
    pub judge_version: String,
    /// The scoring revision of the judge that verified the results (the results' own).
    pub scoring_revision: u32,
    /// SHA-256 of the published secret (hex): the commitment the batch recorded, which the
    /// secret was checked against.
    pub commitment_sha256: String,
    /// The secret scenario's noise seed (public once the secret is).
    pub noise_seed: u64,
    /// The secret scenario's pauses, in order: before which event of the benchmark's clock,
    /// and how many samples long.
    pub pauses: Vec<PauseDoc>,
    /// Every entry of the leaderboard, in its order, with what the reveal verified.
    pub entries: Vec<RevealedEntryDoc>,
}

/// One pause of the revealed scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct PauseDoc {
    /// The event it precedes, s on the benchmark's clock (0, 5, 10.5, … 43).
    pub before_s: f64,
    /// Its length in samples of 0.5 ms.
    pub samples: usize,
}

/// What the reveal did with one entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RevealedEntryDoc {
    /// The entry id (the leaderboard's).
    pub id: String,
    /// Judged again on the revealed scenario, its K_total (null when it has none) and torque
    /// fingerprint found bit for bit the recorded ones; false for an entry that was not judged
    /// (nothing to replay).
    pub rejudged: bool,
    /// The recorded K_total, which the replay gave to the bit.
    pub k_total: Option<f64>,
    /// The traces the replay kept (`traces/<id>.json`), relative to the batch folder.
    pub traces_file: Option<String>,
    /// The fuel over every call of `step`, the pauses' samples included: what the result,
    /// counted at the benchmark's samples so as to tell nothing of the pauses, leaves out
    /// (its `steps` are the result's plus the pauses' samples of every run); null for an entry
    /// that was not judged.
    #[serde(default)]
    pub fuel_every_call: Option<crate::FuelByController>,
}

impl RevealDoc {
    /// The document of `scenario` (a secret one: its commitment, seed and pauses), for these
    /// entries.
    pub fn new(scenario: &Scenario, entries: Vec<RevealedEntryDoc>) -> RevealDoc {
        let commitment_sha256 = match &scenario.kind {
            ScenarioKind::Secret { commitment_sha256 } => commitment_sha256.clone(),
            ScenarioKind::Standard => String::new(),
        };
        RevealDoc {
            schema: REVEAL_SCHEMA.into(),
            judge_version: crate::JUDGE_VERSION.into(),
            scoring_revision: crate::SCORING_REVISION,
            commitment_sha256,
            noise_seed: scenario.noise_seed,
            pauses: scenario
                .schedule
                .pauses()
                .iter()
                .map(|p| PauseDoc { before_s: p.before as f64 * SAMPLE_TIME_S, samples: p.samples })
                .collect(),
            entries,
        }
    }

    /// The revealed timeline, rebuilt by the core's rule; the reason in words when a pause is
    /// not one the core allows.
    pub fn schedule(&self) -> Result<Schedule, String> {
        let pauses = self
            .pauses
            .iter()
            .map(|p| {
                let before = sample_index(p.before_s);
                if !p.before_s.is_finite() || (before as f64 * SAMPLE_TIME_S - p.before_s).abs() > 1e-9 {
                    return Err(format!("pause before {} s is not on the 0.5 ms grid", p.before_s));
                }
                // A secret's pauses are of its drawn lengths: a longer one is no secret's (and
                // would stretch every drawn timeline).
                if !armbench_core::secret::PAUSE_SAMPLES.contains(&p.samples) {
                    return Err(format!(
                        "pause before {} s: {} samples, a secret's are {}–{}",
                        p.before_s,
                        p.samples,
                        armbench_core::secret::PAUSE_SAMPLES.start(),
                        armbench_core::secret::PAUSE_SAMPLES.end()
                    ));
                }
                Ok(Pause { before, samples: p.samples })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Schedule::with_pauses(pauses).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armbench_core::secret::Secret;

    #[test]
    fn the_document_carries_the_secret_s_timeline_and_never_the_secret() {
        let secret = Secret::new("reveal-doc-test-secret-9a8b7c6d5e4f").unwrap();
        let scenario = Scenario::secret(&secret);
        let doc = RevealDoc::new(&scenario, Vec::new());
        assert_eq!(doc.commitment_sha256, secret.commitment_sha256());
        assert_eq!(doc.noise_seed, scenario.noise_seed);
        assert_eq!(doc.schedule().unwrap(), scenario.schedule, "the timeline rebuilt bit for bit");
        let text = serde_json::to_string(&doc).unwrap();
        let back: RevealDoc = serde_json::from_str(&text).unwrap();
        assert_eq!(back, doc);
        assert!(!doc.pauses.is_empty(), "a secret scenario has pauses");
        let mut off_grid = doc.clone();
        off_grid.pauses[0].before_s = 1.23456;
        assert!(off_grid.schedule().is_err());
        // A pause longer than any secret draws would stretch every drawn timeline: refused.
        let mut long = doc.clone();
        long.pauses[0].samples = 1 << 40;
        assert!(long.schedule().unwrap_err().contains("a secret's are"));
    }
}
