//! Everything armbench writes for other programs: the result document of one entry, the trace
//! document for plots, and the leaderboard. These types are the only place that knows JSON;
//! their JSON Schemas are in `host/jsonschemas/`, and a test checks that the two agree.
//!
//! Names are stable: other tools build on them. A change that removes or renames a field bumps
//! the schema version.

use serde::{Deserialize, Serialize};

use armbench_core::closed_loop::{RunEnd, Trace};
use armbench_core::controller::StepCost;
use armbench_core::criteria::Criteria;
use armbench_core::evaluation::{Evaluation, Requirement, RunResult, SetScore};

pub mod report;

/// `schema` of a result document.
pub const RESULT_SCHEMA: &str = "armbench-result/v1";
/// `schema` of a trace document.
pub const TRACES_SCHEMA: &str = "armbench-traces/v1";
/// `schema` of a leaderboard.
pub const LEADERBOARD_SCHEMA: &str = "armbench-leaderboard/v1";

/// The judge's version, recorded in every document (results are re-judged when it changes).
pub const JUDGE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The fifteen criteria of one run (or, for M1/M2, their maxima over the ten models).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CriteriaDoc {
    pub e1: f64,
    pub e2: f64,
    pub e3: f64,
    pub e4: f64,
    pub e5: f64,
    pub e6: f64,
    pub e7: f64,
    pub e8: f64,
    pub ts1: f64,
    pub ts2: f64,
    pub ts3: f64,
    pub ts4: f64,
    pub t_noise: f64,
    pub t_max: f64,
    pub t_rms: f64,
}

impl From<&Criteria> for CriteriaDoc {
    fn from(c: &Criteria) -> Self {
        let v = c.values();
        CriteriaDoc {
            e1: v[0],
            e2: v[1],
            e3: v[2],
            e4: v[3],
            e5: v[4],
            e6: v[5],
            e7: v[6],
            e8: v[7],
            ts1: v[8],
            ts2: v[9],
            ts3: v[10],
            ts4: v[11],
            t_noise: v[12],
            t_max: v[13],
            t_rms: v[14],
        }
    }
}

impl CriteriaDoc {
    /// The values in [`Criterion::ALL`](armbench_core::criteria::Criterion::ALL) order.
    pub fn values(&self) -> [f64; 15] {
        [
            self.e1, self.e2, self.e3, self.e4, self.e5, self.e6, self.e7, self.e8, self.ts1,
            self.ts2, self.ts3, self.ts4, self.t_noise, self.t_max, self.t_rms,
        ]
    }
}

/// One model's score inside a set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelScoreDoc {
    /// `m1.1` … `m2.10`.
    pub model: String,
    pub k: Option<f64>,
    pub criteria: Option<CriteriaDoc>,
}

/// One model set's score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetDoc {
    pub k: Option<f64>,
    /// For M1/M2, criterion by criterion the maximum over the ten models.
    pub criteria: Option<CriteriaDoc>,
    /// For M1/M2, every model in table order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<Vec<ModelScoreDoc>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetsDoc {
    /// R1 on M_nom: K_nom.
    pub nom: SetDoc,
    /// R2 on M_nom, when R2 is not R1 (a requirement, not in the cost).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r2_nom: Option<SetDoc>,
    pub m1: SetDoc,
    pub m2: SetDoc,
}

/// A requirement of SPEC §6 with its measured figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RequirementDoc {
    /// `ts1`..`ts4`, `t_noise`, `stable`.
    pub name: String,
    /// `R1`, `R2` or `R1=R2`.
    pub controller: String,
    /// What it covers: `M_nom`, `M1`, `M2`, `M_nom, loop gain x2.5`, `M_nom, delay x4`.
    pub scope: String,
    /// The model with the worst figure.
    pub model: String,
    pub passed: bool,
    /// The worst figure (s, Nm, or mm of sustained oscillation); null if a run gave none.
    pub value: Option<f64>,
    /// The figure must be below this.
    pub limit: f64,
}

impl From<&Requirement> for RequirementDoc {
    fn from(r: &Requirement) -> Self {
        RequirementDoc {
            name: r.name.into(),
            controller: r.controller.to_string(),
            scope: r.scope.clone(),
            model: r.model.clone(),
            passed: r.passed,
            value: r.value,
            limit: r.limit,
        }
    }
}

/// Fuel per call of `step` (WebAssembly controllers only): the measurable complexity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FuelDoc {
    pub mean_per_step: f64,
    pub max_per_step: u64,
    pub steps: u64,
}

impl From<StepCost> for FuelDoc {
    fn from(c: StepCost) -> Self {
        FuelDoc { mean_per_step: c.mean_fuel(), max_per_step: c.max_fuel, steps: c.steps }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FuelByController {
    pub r1: Option<FuelDoc>,
    pub r2: Option<FuelDoc>,
}

/// Why an entry was disqualified: which controller failed where, and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisqualifiedDoc {
    /// `R1`, `R2`, `R1=R2`, or `entry` when the entry could not be loaded at all.
    pub controller: String,
    /// The run's model key (`nom`, `m1.3`, …); null when the entry could not be loaded.
    pub run: Option<String>,
    pub sample: Option<usize>,
    /// One line, naming the cause.
    pub reason: String,
}

/// One run as listed in a result document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunDoc {
    /// `nom`, `m1.1` … `m2.10`, `nom.gain_x2.5`, `nom.delay_x4`.
    pub model: String,
    pub controller: String,
    /// `completed`, `diverged` or `controller_failed`.
    pub ended: String,
    pub stable: bool,
    /// One line: stable, limit cycle, diverged, or unknown.
    pub stability: String,
    /// Smallest peak-to-peak z over the last three one-second windows, mm.
    pub sustained_oscillation_mm: Option<f64>,
    pub k: Option<f64>,
}

impl From<&RunResult> for RunDoc {
    fn from(r: &RunResult) -> Self {
        use armbench_core::evaluation::Stability;
        RunDoc {
            model: r.model.key(),
            controller: r.roles.to_string(),
            ended: match r.end {
                RunEnd::Completed => "completed",
                RunEnd::Diverged { .. } => "diverged",
                RunEnd::ControllerFailed { .. } => "controller_failed",
            }
            .into(),
            stable: r.stability.is_stable(),
            stability: r.stability.to_string(),
            sustained_oscillation_mm: match r.stability {
                Stability::Stable { sustained_oscillation_mm }
                | Stability::LimitCycle { sustained_oscillation_mm } => Some(sustained_oscillation_mm),
                _ => None,
            },
            k: r.criteria.map(|c| c.cost()),
        }
    }
}

/// Where a controller came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModuleDoc {
    /// `builtin:pid`, or the module's path as given.
    pub source: String,
    /// SHA-256 of the module's bytes (hex); null for built-in controllers.
    pub sha256: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EntryDoc {
    pub name: String,
    #[serde(default)]
    pub team: Option<String>,
    #[serde(default)]
    pub source_url: Option<String>,
    pub r1: ModuleDoc,
    pub r2: ModuleDoc,
    pub same_controller: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct OptionsDoc {
    pub noise: bool,
    pub substeps: usize,
}

/// The result of judging one entry (`armbench judge --json`, and one file per entry in a batch).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultDoc {
    /// [`RESULT_SCHEMA`].
    pub schema: String,
    pub judge_version: String,
    pub entry: EntryDoc,
    pub options: OptionsDoc,
    /// Judged to the end and every requirement met.
    pub valid: bool,
    pub disqualified: Option<DisqualifiedDoc>,
    pub k_nom: Option<f64>,
    pub k1: Option<f64>,
    pub k2: Option<f64>,
    /// `0.6 K_nom + 1.0 K1 + 0.3 K2`; present even when a requirement is missed (then it does
    /// not rank), null when a set could not be scored.
    pub k_total: Option<f64>,
    pub sets: SetsDoc,
    pub requirements: Vec<RequirementDoc>,
    pub fuel: FuelByController,
    pub runs: Vec<RunDoc>,
}

fn set_doc(score: &SetScore, with_models: bool) -> SetDoc {
    SetDoc {
        k: score.k,
        criteria: score.worst.as_ref().map(CriteriaDoc::from),
        models: with_models.then(|| {
            armbench_core::model::ModelId::all_of(score.set)
                .into_iter()
                .zip(&score.models)
                .map(|(id, c)| ModelScoreDoc {
                    model: id.key(),
                    k: c.map(|c| c.cost()),
                    criteria: c.as_ref().map(CriteriaDoc::from),
                })
                .collect()
        }),
    }
}

impl ResultDoc {
    pub fn new(entry: EntryDoc, evaluation: &Evaluation) -> Self {
        ResultDoc {
            schema: RESULT_SCHEMA.into(),
            judge_version: JUDGE_VERSION.into(),
            entry,
            options: OptionsDoc {
                noise: evaluation.options.noise,
                substeps: evaluation.options.substeps,
            },
            valid: evaluation.valid(),
            disqualified: evaluation.disqualification.as_ref().map(|d| DisqualifiedDoc {
                controller: d.controller.to_string(),
                run: Some(d.model.key()),
                sample: d.sample,
                reason: d.to_string(),
            }),
            k_nom: evaluation.k_nom(),
            k1: evaluation.k1(),
            k2: evaluation.k2(),
            k_total: evaluation.k_total(),
            sets: SetsDoc {
                nom: set_doc(&evaluation.nominal, false),
                r2_nom: evaluation.r2_nominal.as_ref().map(|s| set_doc(s, false)),
                m1: set_doc(&evaluation.m1, true),
                m2: set_doc(&evaluation.m2, true),
            },
            requirements: evaluation.requirements.iter().map(RequirementDoc::from).collect(),
            fuel: FuelByController {
                r1: evaluation.fuel_r1.map(FuelDoc::from),
                r2: evaluation.fuel_r2.map(FuelDoc::from),
            },
            runs: evaluation.runs.iter().map(RunDoc::from).collect(),
        }
    }

    /// A document for an entry that could not be judged at all (unloadable module, bad
    /// manifest): disqualified, with the reason, so a batch still lists it.
    pub fn not_judged(entry: EntryDoc, options: OptionsDoc, reason: String) -> Self {
        let empty = || SetDoc { k: None, criteria: None, models: None };
        ResultDoc {
            schema: RESULT_SCHEMA.into(),
            judge_version: JUDGE_VERSION.into(),
            entry,
            options,
            valid: false,
            disqualified: Some(DisqualifiedDoc {
                controller: "entry".into(),
                run: None,
                sample: None,
                reason,
            }),
            k_nom: None,
            k1: None,
            k2: None,
            k_total: None,
            sets: SetsDoc { nom: empty(), r2_nom: None, m1: empty(), m2: empty() },
            requirements: Vec::new(),
            fuel: FuelByController::default(),
            runs: Vec::new(),
        }
    }

    /// One line per reason the entry does not rank (empty when valid).
    pub fn reasons(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(d) = &self.disqualified {
            out.push(format!("disqualified: {}", d.reason));
        }
        for r in self.requirements.iter().filter(|r| !r.passed) {
            let value = r.value.map_or("none".to_string(), |v| format!("{v:.4}"));
            out.push(format!(
                "{} {} on {} ({}): {} not below {}",
                r.controller, r.name, r.scope, r.model, value, r.limit
            ));
        }
        out
    }
}

/// Signals of one run reduced for plotting: per bucket of [`TRACE_BUCKET_SAMPLES`] samples
/// their minimum and maximum, so that peaks survive the reduction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunTraceDoc {
    pub model: String,
    pub controller: String,
    pub tool_position_mm_min: Vec<f64>,
    pub tool_position_mm_max: Vec<f64>,
    pub motor_torque_nm_min: Vec<f64>,
    pub motor_torque_nm_max: Vec<f64>,
}

/// 50 ms buckets: 1101 points per signal, fine enough for a page-wide plot of 55 s.
pub const TRACE_BUCKET_SAMPLES: usize = 100;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TracesDoc {
    /// [`TRACES_SCHEMA`].
    pub schema: String,
    /// The time of bucket i is `i * bucket_s` (its first sample).
    pub bucket_s: f64,
    pub runs: Vec<RunTraceDoc>,
}

fn envelope(values: &[f64]) -> (Vec<f64>, Vec<f64>) {
    values
        .chunks(TRACE_BUCKET_SAMPLES)
        .map(|c| {
            c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)))
        })
        .unzip()
}

impl TracesDoc {
    /// The traces of every run that kept one (see `JudgeOptions::keep_traces`).
    pub fn new(evaluation: &Evaluation) -> Self {
        let runs = evaluation
            .runs
            .iter()
            .filter_map(|r| r.trace.as_ref().map(|t| (r, t)))
            .map(|(r, t): (&RunResult, &Trace)| {
                let (z_min, z_max) = envelope(&t.tool_position_mm);
                let (u_min, u_max) = envelope(&t.motor_torque_nm);
                RunTraceDoc {
                    model: r.model.key(),
                    controller: r.roles.to_string(),
                    tool_position_mm_min: z_min,
                    tool_position_mm_max: z_max,
                    motor_torque_nm_min: u_min,
                    motor_torque_nm_max: u_max,
                }
            })
            .collect();
        TracesDoc {
            schema: TRACES_SCHEMA.into(),
            bucket_s: TRACE_BUCKET_SAMPLES as f64 * armbench_core::scenario::SAMPLE_TIME_S,
            runs,
        }
    }
}

/// One row of the leaderboard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeaderboardRow {
    /// 1, 2, … for valid entries by K_total; null for the rest.
    pub rank: Option<usize>,
    pub name: String,
    pub team: Option<String>,
    pub valid: bool,
    /// The entry's controller failed or it could not be loaded (it was not judged to the end).
    pub disqualified: bool,
    pub k_total: Option<f64>,
    pub k_nom: Option<f64>,
    pub k1: Option<f64>,
    pub k2: Option<f64>,
    /// Why the entry does not rank; empty when valid.
    pub reasons: Vec<String>,
    pub r1_sha256: Option<String>,
    pub r2_sha256: Option<String>,
    pub source_url: Option<String>,
    pub fuel: FuelByController,
    /// The entry's id in the batch (its folder name), unique and safe as a file name.
    pub id: String,
    /// The entry's result document, relative to the leaderboard.
    pub result_file: String,
    /// Its plot traces (`TracesDoc`), relative to the leaderboard; null if none were kept.
    pub traces_file: Option<String>,
    /// Names of the requirements and whether each passed, in the result document's order.
    pub requirements: Vec<RequirementBadge>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RequirementBadge {
    pub name: String,
    pub controller: String,
    pub scope: String,
    pub passed: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeaderboardDoc {
    /// [`LEADERBOARD_SCHEMA`].
    pub schema: String,
    pub judge_version: String,
    pub entries: Vec<LeaderboardRow>,
}

impl LeaderboardDoc {
    /// Ranks judged entries: valid ones by K_total, then those that missed a requirement (by
    /// K_total), then the disqualified ones; ties by name and id, so the order never depends
    /// on the order of judging.
    /// `results` holds `(id, result, has_traces)`.
    pub fn rank(results: &[(String, ResultDoc, bool)]) -> LeaderboardDoc {
        let mut rows: Vec<LeaderboardRow> = results
            .iter()
            .map(|(id, r, has_traces)| LeaderboardRow {
                rank: None,
                name: r.entry.name.clone(),
                team: r.entry.team.clone(),
                valid: r.valid,
                disqualified: r.disqualified.is_some(),
                k_total: r.k_total,
                k_nom: r.k_nom,
                k1: r.k1,
                k2: r.k2,
                reasons: r.reasons(),
                r1_sha256: r.entry.r1.sha256.clone(),
                r2_sha256: r.entry.r2.sha256.clone(),
                source_url: r.entry.source_url.clone(),
                fuel: r.fuel,
                id: id.clone(),
                result_file: format!("results/{id}.json"),
                traces_file: has_traces.then(|| format!("traces/{id}.json")),
                requirements: r
                    .requirements
                    .iter()
                    .map(|q| RequirementBadge {
                        name: q.name.clone(),
                        controller: q.controller.clone(),
                        scope: q.scope.clone(),
                        passed: q.passed,
                    })
                    .collect(),
            })
            .collect();
        let class = |r: &LeaderboardRow| match (r.valid && r.k_total.is_some(), r.disqualified) {
            (true, _) => 0,
            (false, false) => 1,
            (false, true) => 2,
        };
        rows.sort_by(|a, b| {
            class(a)
                .cmp(&class(b))
                .then_with(|| {
                    // NaN never occurs (non-finite runs are not scored); None sorts last.
                    let k = |r: &LeaderboardRow| r.k_total.unwrap_or(f64::INFINITY);
                    k(a).total_cmp(&k(b))
                })
                .then_with(|| a.name.cmp(&b.name))
                .then_with(|| a.id.cmp(&b.id))
        });
        for (i, row) in rows.iter_mut().filter(|r| class(r) == 0).enumerate() {
            row.rank = Some(i + 1);
        }
        LeaderboardDoc {
            schema: LEADERBOARD_SCHEMA.into(),
            judge_version: JUDGE_VERSION.into(),
            entries: rows,
        }
    }
}

/// An entry's manifest, `entry.json` in its folder (read by `armbench batch`). The module paths
/// are relative to the folder and must stay inside it; `r2` left out means R2 is R1.
///
/// ```json
/// {"name": "Notch + PID", "team": "team-x", "r1": "controller.wasm",
///  "source_url": "https://example.org/team-x/controller"}
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntryManifest {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub team: Option<String>,
    /// The module judged as R1 (M_nom), relative to the entry's folder.
    pub r1: String,
    /// The module judged as R2 (M_nom, M1, M2); left out, R1 serves as R2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r2: Option<String>,
    /// Where the controller's source can be read (`https://` or `http://`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source_url: Option<String>,
}
