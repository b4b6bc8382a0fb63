//! A full evaluation of one entry (SPEC §3, §6): every run, in parallel, then the costs and the
//! requirements with their measured figures.

use std::borrow::Cow;
use std::fmt;
use std::sync::Arc;

use rayon::prelude::*;

use crate::closed_loop::{self, Integration, Lane, RunEnd, RunRecord, Trace};
use crate::controller::{ControllerFactory, ControllerFault, StepCost};
use crate::criteria::{Criteria, Criterion, LIMIT_CYCLE_THRESHOLD_MM, Spans, Worst};
pub use crate::criteria::TORQUE_NOISE_LIMIT_NM;
use crate::audit::Audit;
use crate::margins::{ControllerAnalysis, analyse};
use crate::noise_spread::NoiseSpread;
use crate::model::{ModelId, ModelSet};
use crate::scenario::{DisturbanceTable, HeldDisturbanceTable};
use crate::secret::{Scenario, ScenarioKind};
pub use crate::stability::Stability;

/// `K_total = 0.6 K_nom + 1.0 K1 + 0.3 K2`.
pub const K_TOTAL_WEIGHTS: (f64, f64, f64) = (0.6, 1.0, 0.3);

/// RK4's sub-steps per 0.5 ms sample when [`Integrator::Rk4`] is chosen without a number:
/// converged to about 1e-6 (see `tests/it/benchmark_core.rs`).
pub const DEFAULT_SUBSTEPS: usize = 2;

/// How the judge integrates the plant between samples. Results of different integrators (or of
/// RK4 with different sub-steps) differ in the last digits, so a result records which it used
/// and a batch never reuses one for another.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Integrator {
    /// Exact per gear-spring segment, one step per sample ([`crate::discretisation`]).
    #[default]
    Exact,
    /// Classic RK4 on [`JudgeOptions::substeps`] sub-steps per sample: the cross-check.
    Rk4,
}

impl Integrator {
    pub const ALL: [Integrator; 2] = [Integrator::Exact, Integrator::Rk4];

    /// `exact` or `rk4`: how documents and the command line name it.
    pub fn key(self) -> &'static str {
        match self {
            Integrator::Exact => "exact",
            Integrator::Rk4 => "rk4",
        }
    }

    pub fn from_key(key: &str) -> Option<Integrator> {
        Self::ALL.into_iter().find(|i| i.key() == key)
    }
}

impl fmt::Display for Integrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// Which of an entry's two controllers a run judges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ControllerRole {
    /// Judged on M_nom only.
    R1,
    /// Judged on M_nom, M1 and M2.
    R2,
}

impl ControllerRole {
    pub fn key(self) -> &'static str {
        match self {
            ControllerRole::R1 => "R1",
            ControllerRole::R2 => "R2",
        }
    }
}

impl fmt::Display for ControllerRole {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// The controllers a run counts for: one of them, or both when they are the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Roles {
    Only(ControllerRole),
    Both,
}

impl Roles {
    pub const ALL: [Roles; 3] = [Roles::Only(ControllerRole::R1), Roles::Only(ControllerRole::R2), Roles::Both];

    pub fn includes(self, role: ControllerRole) -> bool {
        match self {
            Roles::Only(r) => r == role,
            Roles::Both => true,
        }
    }

    /// `R1`, `R2`, or `R1=R2`: how documents name it.
    pub fn key(self) -> &'static str {
        match self {
            Roles::Only(r) => r.key(),
            Roles::Both => "R1=R2",
        }
    }

    pub fn from_key(key: &str) -> Option<Roles> {
        Self::ALL.into_iter().find(|r| r.key() == key)
    }
}

impl fmt::Display for Roles {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// An entry: R1 and R2. When they are the same controller, the runs they share are done once.
#[derive(Clone, Copy)]
pub struct Entry<'a> {
    pub r1: &'a dyn ControllerFactory,
    pub r2: &'a dyn ControllerFactory,
    pub same_controller: bool,
}

impl<'a> Entry<'a> {
    /// One controller serving as R1 and R2.
    pub fn single(controller: &'a dyn ControllerFactory) -> Self {
        Entry { r1: controller, r2: controller, same_controller: true }
    }

    pub fn pair(r1: &'a dyn ControllerFactory, r2: &'a dyn ControllerFactory) -> Self {
        Entry { r1, r2, same_controller: false }
    }
}

/// How the judge runs an evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JudgeOptions {
    /// The benchmark's measurement noise; off gives the deterministic figures of SPEC §8.
    pub noise: bool,
    /// How the plant is integrated between samples.
    pub integrator: Integrator,
    /// RK4 sub-steps per sample, with [`Integrator::Rk4`]; the exact integrator takes one step
    /// per sample and ignores it (see [`JudgeOptions::steps_per_sample`]).
    pub substeps: usize,
    /// Keep every run's signals (for plots); otherwise they are dropped once scored.
    pub keep_traces: bool,
    /// The seed of the measurement noise: [`crate::noise::BENCHMARK_SEED`] for the benchmark's
    /// own sequence (what every published figure and the leaderboard use); another seed judges
    /// the same entry on another noise realisation, to see how much of a score is luck.
    pub noise_seed: u64,
    /// Audit the entry for knowledge of the schedule or the noise ([`crate::audit`]).
    pub audit: bool,
    /// Judge the entry's costs on this many more noise seeds ([`crate::noise_spread`]); 0 or 1:
    /// no spread.
    pub seeds: usize,
    /// The linear analysis of each controller (identification by probing and the loop margins
    /// of SPEC §9, [`Evaluation::analysis`]). It never enters K or the verdict, so an optimiser
    /// that only reads the costs turns it off (`armbench judge --fast`); every run, figure and
    /// verdict is the same either way.
    pub margins: bool,
    /// Hash each run's torque ([`RunResult::torque_sha256`], [`Evaluation::torque_fingerprint`]):
    /// what marks a copy in a ranking. It enters no cost and no verdict, and hashing every
    /// sample's torque is a sixth of a noise-free judgement's time, so a cost-only judgement
    /// for an optimiser turns it off; a batch never does.
    pub fingerprint: bool,
}

impl JudgeOptions {
    /// Integration steps per sample: RK4's sub-steps, or 1 for the exact integrator. What a
    /// result records, so that exact results never differ by an unused number.
    pub fn steps_per_sample(&self) -> usize {
        match self.integrator {
            Integrator::Exact => 1,
            Integrator::Rk4 => self.substeps,
        }
    }
}

impl Default for JudgeOptions {
    fn default() -> Self {
        JudgeOptions {
            noise: true,
            integrator: Integrator::default(),
            substeps: DEFAULT_SUBSTEPS,
            keep_traces: false,
            noise_seed: crate::noise::BENCHMARK_SEED,
            audit: false,
            seeds: 0,
            margins: true,
            fingerprint: true,
        }
    }
}

/// The disturbances tabulated for the chosen integrator (the standard schedule's exact table
/// is the process's shared one).
enum Tables {
    Exact(Cow<'static, HeldDisturbanceTable>),
    Rk4(DisturbanceTable),
}

/// The shared, read-only ingredients of every run: build once, evaluate many entries.
pub struct Judge {
    options: JudgeOptions,
    scenario: Scenario,
    tables: Tables,
    noise_rad: Arc<[f64]>,
}

/// One scored run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    pub model: ModelId,
    pub roles: Roles,
    pub end: RunEnd,
    pub stability: Stability,
    /// Present when the run completed.
    pub criteria: Option<Criteria>,
    /// When each criterion's figure happened; present when the run completed.
    pub spans: Option<Spans>,
    pub step_cost: Option<StepCost>,
    /// Present when [`JudgeOptions::keep_traces`] is set.
    pub trace: Option<Trace>,
    /// SHA-256 of the torque the run applied ([`torque_sha256`]), kept whether or not the
    /// trace is: what tells two entries whose runs are the same bit for bit. `None` when
    /// [`JudgeOptions::fingerprint`] is off.
    pub torque_sha256: Option<[u8; 32]>,
}

/// SHA-256 of a run's torque sequence: every sample's clamped torque as its `f64` bits,
/// little-endian, in sample order. Hashed once the run is over, from the stored trace: the
/// sample loop is not touched.
pub fn torque_sha256(motor_torque_nm: &[f64]) -> [u8; 32] {
    torque_sha256_of_parts([motor_torque_nm])
}

/// [`torque_sha256`] of a run on `schedule`, over the torque at the benchmark's samples only
/// (every sample on the standard schedule). The pauses' samples stay out: the hash of a
/// torque one can predict (a controller that always returns 0) would give their number away
/// to anyone who tries the few thousand lengths a secret's pauses can add up to.
pub fn torque_sha256_on(motor_torque_nm: &[f64], schedule: &crate::schedule::Schedule) -> [u8; 32] {
    torque_sha256_of_parts(schedule.benchmark_ranges(motor_torque_nm.len()).into_iter().map(|r| &motor_torque_nm[r]))
}

/// SHA-256 of the torques of `parts` one after the other.
fn torque_sha256_of_parts<'t>(parts: impl IntoIterator<Item = &'t [f64]>) -> [u8; 32] {
    use sha2::{Digest, Sha256};
    let mut hasher = Sha256::new();
    // In blocks: one `update` per sample would cost more than the hashing itself.
    let mut block = [0u8; 8 * 512];
    for part in parts {
        for chunk in part.chunks(512) {
            for (bytes, u) in block.chunks_exact_mut(8).zip(chunk) {
                bytes.copy_from_slice(&u.to_bits().to_le_bytes());
            }
            hasher.update(&block[..8 * chunk.len()]);
        }
    }
    hasher.finalize().into()
}

/// The score of one model set: criteria per model, their maxima, and K.
#[derive(Debug, Clone, PartialEq)]
pub struct SetScore {
    pub set: ModelSet,
    /// Per model in table order; `None` where the run did not complete.
    pub models: Vec<Option<Criteria>>,
    /// Criterion by criterion, the maximum over the models (for M_nom, its one run).
    pub worst: Option<Criteria>,
    /// Criterion by criterion, the run `worst` came from and when it happened there.
    pub worst_at: Option<[Worst; Criterion::COUNT]>,
    pub k: Option<f64>,
}

impl SetScore {
    /// The set's score from its models' runs, in table order (`None`: a run that is missing).
    fn of_runs(set: ModelSet, runs: &[(ModelId, Option<&RunResult>)]) -> Self {
        let models: Vec<Option<Criteria>> = runs.iter().map(|(_, r)| r.and_then(|r| r.criteria)).collect();
        let worst = models
            .iter()
            .copied()
            .collect::<Option<Vec<Criteria>>>()
            .and_then(|all| Criteria::worst_of(&all));
        let worst_at = worst.and_then(|worst| {
            let spans: Option<Vec<Spans>> = runs.iter().map(|(_, r)| r.and_then(|r| r.spans)).collect();
            let spans = spans?;
            Some(Criterion::ALL.map(|c| {
                // `worst_of` keeps one of the values, so one model has it exactly.
                let i = models.iter().position(|m| m.is_some_and(|m| m[c] == worst[c])).unwrap_or(0);
                Worst { model: runs[i].0, span: spans[i][c] }
            }))
        });
        SetScore { set, k: worst.map(|c| c.cost()), models, worst, worst_at }
    }
}

/// What a requirement of SPEC §6 demands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RequirementKind {
    /// A criterion that carries a limit in the table ([`crate::criteria::CriterionSpec::requirement`]):
    /// the settling times and the torque noise.
    Criterion(Criterion),
    /// Every run's whole loop stable ([`crate::stability`]): no divergence, no sustained
    /// oscillation of the tool over [`LIMIT_CYCLE_THRESHOLD_MM`] peak to peak, and a noise-free
    /// loop that comes to rest whenever the disturbances are constant.
    Stable,
}

impl RequirementKind {
    /// Every kind, in report order.
    pub fn all() -> impl Iterator<Item = RequirementKind> {
        Criterion::required().map(RequirementKind::Criterion).chain([RequirementKind::Stable])
    }

    /// The name documents use: the criterion's key, or `stable`.
    pub fn key(self) -> &'static str {
        match self {
            RequirementKind::Criterion(c) => c.key(),
            RequirementKind::Stable => "stable",
        }
    }

    pub fn from_key(key: &str) -> Option<RequirementKind> {
        Self::all().find(|k| k.key() == key)
    }

    /// What it measures, for people.
    pub fn label(self) -> &'static str {
        match self {
            RequirementKind::Criterion(c) => c.spec().description,
            RequirementKind::Stable => "whole loop stable; figure: sustained oscillation of the tool (peak-to-peak z, last 3 s)",
        }
    }

    /// The unit of its figure.
    pub fn unit(self) -> &'static str {
        match self {
            RequirementKind::Criterion(c) => c.unit(),
            RequirementKind::Stable => "mm",
        }
    }
}

/// What a requirement covers: a model set, or one run (the margin runs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scope {
    Set(ModelSet),
    Run(ModelId),
}

impl Scope {
    /// `M_nom`, `M1`, `M2`, `M_nom, loop gain x2.5`, `M_nom, delay x4`: how documents name it.
    pub fn label(self) -> String {
        match self {
            Scope::Set(set) => set.label().into(),
            Scope::Run(model) => model.to_string(),
        }
    }

    /// Every scope a requirement can have, in report order.
    pub fn all() -> impl Iterator<Item = Scope> {
        ModelSet::ALL.into_iter().map(Scope::Set).chain([ModelId::GainMargin, ModelId::DelayMargin].map(Scope::Run))
    }

    pub fn from_label(label: &str) -> Option<Scope> {
        Self::all().find(|s| s.label() == label)
    }
}

impl fmt::Display for Scope {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.label())
    }
}

/// A requirement of SPEC §6 with the measured figure it was judged on.
#[derive(Debug, Clone, PartialEq)]
pub struct Requirement {
    pub kind: RequirementKind,
    pub controller: Roles,
    pub scope: Scope,
    /// The model that gave the worst figure.
    pub model: ModelId,
    /// The worst figure (s, Nm, or mm of sustained oscillation); `None` when a run gave none.
    pub value: Option<f64>,
    /// The figure must be below this (for [`RequirementKind::Stable`], the published z rule;
    /// the verdict also weighs the whole loop, see [`crate::stability`]).
    pub limit: f64,
    pub passed: bool,
    /// Why, in words (the stability reason of the run the row names).
    pub detail: Option<String>,
}

/// The failed rows of a requirement list in the order that explains them: cause first. A
/// failed stability row is the cause of what else failed for its controller and scope (a run
/// that diverged or oscillates has no settling time, or a bad one), so each (controller, scope)
/// whose stability failed comes first, its stability row leading its other failed rows; the
/// failures that stand on their own follow, in the list's order. `row` reads a row's passed
/// flag, kind, controller and scope, so that the core's rows and the documents' share the rule.
pub fn failed_by_cause<T>(rows: &[T], row: impl Fn(&T) -> (bool, RequirementKind, Roles, Scope)) -> Vec<&T> {
    let failed: Vec<(&T, RequirementKind, (Roles, Scope))> = rows
        .iter()
        .filter_map(|t| {
            let (passed, kind, controller, scope) = row(t);
            (!passed).then_some((t, kind, (controller, scope)))
        })
        .collect();
    let mut groups: Vec<(Roles, Scope)> = Vec::new();
    for (_, _, group) in &failed {
        if !groups.contains(group) {
            groups.push(*group);
        }
    }
    let unstable = |group: &(Roles, Scope)| failed.iter().any(|(_, k, g)| g == group && *k == RequirementKind::Stable);
    let (causes, rest): (Vec<(Roles, Scope)>, Vec<(Roles, Scope)>) = groups.into_iter().partition(|g| unstable(g));
    let mut out = Vec::with_capacity(failed.len());
    for group in causes {
        let members = failed.iter().filter(|(_, _, g)| *g == group);
        out.extend(members.clone().filter(|(_, k, _)| *k == RequirementKind::Stable).map(|(t, _, _)| *t));
        out.extend(members.filter(|(_, k, _)| *k != RequirementKind::Stable).map(|(t, _, _)| *t));
    }
    for group in rest {
        out.extend(failed.iter().filter(|(_, _, g)| *g == group).map(|(t, _, _)| *t));
    }
    out
}

/// How an entry came out. An evaluation decides it once ([`Evaluation::verdict`]); documents,
/// reports, exit codes and the site read it instead of deriving it again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// Judged to the end and every requirement met: ranked by K_total.
    Valid,
    /// Judged to the end, but a requirement was missed: not ranked.
    RequirementMissed,
    /// A controller failed during a run (trap, fuel, limits, a non-finite torque).
    Disqualified,
    /// Not judged at all: the entry could not be loaded (bad manifest, unusable module) or the
    /// judge failed. Never the verdict of an [`Evaluation`].
    NotJudged,
}

impl Verdict {
    pub const ALL: [Verdict; 4] =
        [Verdict::Valid, Verdict::RequirementMissed, Verdict::Disqualified, Verdict::NotJudged];

    /// `valid`, `requirement_missed`, `disqualified`, `not_judged`: how documents name it.
    pub fn key(self) -> &'static str {
        match self {
            Verdict::Valid => "valid",
            Verdict::RequirementMissed => "requirement_missed",
            Verdict::Disqualified => "disqualified",
            Verdict::NotJudged => "not_judged",
        }
    }

    pub fn from_key(key: &str) -> Option<Verdict> {
        Self::ALL.into_iter().find(|v| v.key() == key)
    }

    /// For people: `valid`, `requirement missed`, `disqualified`, `not judged`.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Valid => "valid",
            Verdict::RequirementMissed => "requirement missed",
            Verdict::Disqualified => "disqualified",
            Verdict::NotJudged => "not judged",
        }
    }

    /// Ranked entries first, then those that missed a requirement, then the rest.
    pub fn ranking_class(self) -> u8 {
        match self {
            Verdict::Valid => 0,
            Verdict::RequirementMissed => 1,
            Verdict::Disqualified | Verdict::NotJudged => 2,
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// Why an entry was not judged to the end: its controller failed.
#[derive(Debug, Clone, PartialEq)]
pub struct Disqualification {
    pub controller: Roles,
    pub model: ModelId,
    /// The sample at which it failed, on the benchmark's clock
    /// ([`crate::schedule::Schedule::benchmark_sample`]: a secret schedule's pauses do not
    /// show); `None` when it could not be instantiated.
    pub sample: Option<usize>,
    pub fault: ControllerFault,
}

impl fmt::Display for Disqualification {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} on {}", self.controller, self.model)?;
        if let Some(k) = self.sample {
            write!(f, " at sample {k} (t = {:.4} s)", crate::scenario::sample_time_s(k))?;
        }
        write!(f, ": {}", self.fault)
    }
}

/// Everything the judge found about one entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// As judged; `noise_seed` is the scenario's (a secret one's is not for publication).
    pub options: JudgeOptions,
    /// The scenario judged on: the standard one, or a secret one (with its commitment).
    pub scenario: ScenarioKind,
    /// In a fixed order (see [`Judge::planned_runs`]), whatever the thread count.
    pub runs: Vec<RunResult>,
    /// R1 on M_nom.
    pub nominal: SetScore,
    /// R2 on M_nom when R2 is another controller (met as a requirement, not in the cost).
    pub r2_nominal: Option<SetScore>,
    pub m1: SetScore,
    pub m2: SetScore,
    pub requirements: Vec<Requirement>,
    pub disqualification: Option<Disqualification>,
    /// Decided from the disqualification and the requirements, once.
    pub verdict: Verdict,
    /// Fuel per step over all runs of each controller (WebAssembly only).
    pub fuel_r1: Option<StepCost>,
    pub fuel_r2: Option<StepCost>,
    /// The linear analysis of each controller (one entry when R1 = R2): identified from fresh
    /// instances, with its loop margins on every model it is judged on, at every gear slope.
    /// Reported, never part of the verdict (see [`crate::margins`]).
    pub analysis: Vec<(Roles, ControllerAnalysis)>,
    /// With [`JudgeOptions::audit`]: the audit (`None` too when the entry has no K_total).
    pub audit: Option<Audit>,
    /// With [`JudgeOptions::seeds`] ≥ 2: the costs over that many more seeds, on this
    /// scenario's schedule.
    pub noise_spread: Option<NoiseSpread>,
}

impl Evaluation {
    pub fn k_nom(&self) -> Option<f64> {
        self.nominal.k
    }
    pub fn k1(&self) -> Option<f64> {
        self.m1.k
    }
    pub fn k2(&self) -> Option<f64> {
        self.m2.k
    }

    /// `0.6 K_nom + 1.0 K1 + 0.3 K2`, when all three exist (valid or not).
    pub fn k_total(&self) -> Option<f64> {
        let (a, b, c) = K_TOTAL_WEIGHTS;
        Some(a * self.k_nom()? + b * self.k1()? + c * self.k2()?)
    }

    /// Judged to the end and every requirement met.
    pub fn valid(&self) -> bool {
        self.verdict == Verdict::Valid
    }

    pub fn failed_requirements(&self) -> impl Iterator<Item = &Requirement> {
        self.requirements.iter().filter(|r| !r.passed)
    }

    /// The failed requirements, cause first ([`failed_by_cause`]).
    pub fn failed_requirements_by_cause(&self) -> Vec<&Requirement> {
        failed_by_cause(&self.requirements, |r| (r.passed, r.kind, r.controller, r.scope))
    }

    /// The fingerprint of the torques of every judged run: SHA-256 over each run's
    /// [`RunResult::torque_sha256`] in the order of [`Evaluation::runs`]. Two entries with the
    /// same fingerprint applied the same torque, bit for bit, in every run (so every figure
    /// and verdict of theirs is the same). `None` for a disqualified entry: runs that stopped
    /// at a failure say little about the controller, and two broken entries would match; and
    /// when judged without [`JudgeOptions::fingerprint`].
    pub fn torque_fingerprint(&self) -> Option<[u8; 32]> {
        use sha2::{Digest, Sha256};
        if self.disqualification.is_some() {
            return None;
        }
        let mut hasher = Sha256::new();
        for run in &self.runs {
            hasher.update(run.torque_sha256?);
        }
        Some(hasher.finalize().into())
    }

    /// Its costs as [`Judge::costs`] gives them on the same scenario, when they are the same:
    /// no controller failed (a run's criteria are then those of its judged lane alone, which is
    /// what `costs` simulates) and the noise was on. `None` otherwise.
    pub fn costs(&self) -> Option<Costs> {
        (self.options.noise && self.disqualification.is_none()).then(|| Costs {
            k_nom: self.k_nom(),
            k1: self.k1(),
            k2: self.k2(),
            k_total: self.k_total(),
            criteria: [self.nominal.worst, self.m1.worst, self.m2.worst],
        })
    }
}

/// An entry's costs on one scenario ([`Judge::costs`]); `None` where a run did not complete.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Costs {
    pub k_nom: Option<f64>,
    pub k1: Option<f64>,
    pub k2: Option<f64>,
    pub k_total: Option<f64>,
    /// The worst criteria of M_nom (R1), M1 and M2 (R2), the costs' ingredients.
    pub criteria: [Option<Criteria>; 3],
}

impl Costs {
    /// The costs from the criteria of `runs` (`None` where a run did not complete).
    fn of(runs: &[PlannedRun], criteria: &[Option<Criteria>]) -> Costs {
        let worst = |set: ModelSet, role: ControllerRole| -> Option<Criteria> {
            let members: Option<Vec<Criteria>> = runs
                .iter()
                .zip(criteria)
                .filter(|(p, _)| p.model.set() == set && p.roles.includes(role))
                .map(|(_, c)| *c)
                .collect();
            Criteria::worst_of(&members?)
        };
        let criteria = [
            worst(ModelSet::Nominal, ControllerRole::R1),
            worst(ModelSet::M1, ControllerRole::R2),
            worst(ModelSet::M2, ControllerRole::R2),
        ];
        let [k_nom, k1, k2] = criteria.map(|c| c.map(|c| c.cost()));
        let (a, b, c) = K_TOTAL_WEIGHTS;
        let k_total = match (k_nom, k1, k2) {
            (Some(n), Some(m1), Some(m2)) => Some(a * n + b * m1 + c * m2),
            _ => None,
        };
        Costs { k_nom, k1, k2, k_total, criteria }
    }
}

/// Noise seeds whose runs on one model [`Judge::costs_over_seeds`] steps together.
pub const SEED_LANES: usize = 3;

/// Runs on different models that share one pass of the sample loop where they have no
/// companion (noise-free evaluations, [`Judge::costs`]). A lone loop waits on its own chain of
/// measurement, controller and step; two overlap (`armbench bench` measures both).
pub const RUN_LANES: usize = 2;

/// The most loops [`simulate_pass`] steps together.
const MAX_PASS_LANES: usize = 4;

/// One loop of a pass: its model, its controller instance (or the fault that kept it from
/// being made), its noise.
struct PassLoop<'a> {
    parameters: crate::model::PlantParameters,
    controller: Result<Box<dyn crate::controller::FallibleController + 'a>, ControllerFault>,
    noise_rad: Option<&'a [f64]>,
}

/// A controller on a schedule with pauses, its calls at the pauses' samples counted apart
/// ([`StepCost::pause_steps`], [`StepCost::pause_fuel`]) so that a document can give its fuel
/// at the benchmark's samples. The sample loop calls it once a sample, in order, from sample 0,
/// so its calls count the run's samples. The standard schedule's controllers are not wrapped:
/// its runs pay nothing for it.
struct PauseMetered<'a> {
    inner: Box<dyn crate::controller::FallibleController + 'a>,
    /// The pauses as run samples, in order.
    pauses: Vec<std::ops::Range<usize>>,
    /// The first pause that has not ended before `sample`.
    next_pause: usize,
    /// The run's sample of the next call.
    sample: usize,
    pause_steps: u64,
    pause_fuel: u64,
}

impl crate::controller::FallibleController for PauseMetered<'_> {
    fn try_step(&mut self, y: f64) -> Result<f64, ControllerFault> {
        let k = self.sample;
        self.sample += 1;
        while self.pauses.get(self.next_pause).is_some_and(|p| p.end <= k) {
            self.next_pause += 1;
        }
        if !self.pauses.get(self.next_pause).is_some_and(|p| p.contains(&k)) {
            return self.inner.try_step(y);
        }
        let before = self.inner.step_cost();
        let out = self.inner.try_step(y);
        if let (Some(before), Some(after)) = (before, self.inner.step_cost()) {
            self.pause_steps += after.steps - before.steps;
            self.pause_fuel += after.total_fuel - before.total_fuel;
        }
        out
    }

    fn step_cost(&self) -> Option<StepCost> {
        self.inner
            .step_cost()
            .map(|c| StepCost { pause_steps: self.pause_steps, pause_fuel: self.pause_fuel, ..c })
    }
}

/// A fresh controller of `factory` for a run on `schedule`, its pauses metered apart.
fn instantiate_on<'f>(
    factory: &'f dyn ControllerFactory,
    schedule: &crate::schedule::Schedule,
) -> Result<Box<dyn crate::controller::FallibleController + 'f>, ControllerFault> {
    let inner = factory.instantiate()?;
    if schedule.is_standard() {
        return Ok(inner);
    }
    let pauses = schedule.pause_ranges();
    Ok(Box::new(PauseMetered { inner, pauses, next_pause: 0, sample: 0, pause_steps: 0, pause_fuel: 0 }))
}

/// Simulates `loops` in one pass of the sample loop ([`closed_loop::simulate_lanes`]); a loop
/// without a controller ends at once with its fault. Each record is what the loop gives alone.
fn simulate_pass(integration: Integration<'_>, loops: &mut [PassLoop<'_>]) -> Vec<RunRecord> {
    fn pass<const N: usize>(lanes: Vec<Lane<'_, '_>>, integration: Integration<'_>) -> Vec<RunRecord> {
        let Ok(lanes) = <[Lane<'_, '_>; N]>::try_from(lanes) else { unreachable!("a pass of {N} lanes") };
        closed_loop::simulate_lanes(lanes, integration).into()
    }
    let lanes: Vec<Lane<'_, '_>> = loops
        .iter_mut()
        .filter_map(|l| {
            let controller = l.controller.as_mut().ok()?;
            Some(Lane { parameters: &l.parameters, controller: controller.as_mut(), noise_rad: l.noise_rad })
        })
        .collect();
    let mut records = match lanes.len() {
        0 => Vec::new(),
        1 => pass::<1>(lanes, integration),
        2 => pass::<2>(lanes, integration),
        3 => pass::<3>(lanes, integration),
        4 => pass::<4>(lanes, integration),
        n => unreachable!("{n} loops in one pass: at most {MAX_PASS_LANES}"),
    }
    .into_iter();
    loops
        .iter()
        .map(|l| match &l.controller {
            Ok(_) => records.next().expect("one record per lane"),
            Err(fault) => RunRecord {
                end: RunEnd::ControllerFailed { sample: None, fault: fault.clone() },
                trace: Trace::default(),
                step_cost: None,
            },
        })
        .collect()
}

/// The measurement noise of a run on `schedule` with `seed` (the standard schedule's shared).
fn noise_of(schedule: &crate::schedule::Schedule, seed: u64) -> Arc<[f64]> {
    if schedule.is_standard() { crate::noise::shared_sequence(seed) } else { schedule.noise_rad(seed).into() }
}

/// The controller that judges a run of `roles`.
fn factory_of<'a>(entry: Entry<'a>, roles: Roles) -> &'a dyn ControllerFactory {
    if roles.includes(ControllerRole::R1) { entry.r1 } else { entry.r2 }
}

/// One run the judge plans to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlannedRun {
    pub model: ModelId,
    pub roles: Roles,
}

impl Judge {
    /// A judge of the standard scenario with the noise of `options.noise_seed`.
    pub fn new(options: JudgeOptions) -> Self {
        Self::on(options, Scenario::standard(options.noise_seed))
    }

    /// A judge of `scenario`: its schedule, and its noise seed in place of `options.noise_seed`.
    pub fn on(options: JudgeOptions, scenario: Scenario) -> Self {
        let options = JudgeOptions { noise_seed: scenario.noise_seed, ..options };
        let schedule = &scenario.schedule;
        let tables = match options.integrator {
            Integrator::Exact if schedule.is_standard() => Tables::Exact(Cow::Borrowed(HeldDisturbanceTable::standard())),
            Integrator::Exact => Tables::Exact(Cow::Owned(HeldDisturbanceTable::for_schedule(schedule))),
            Integrator::Rk4 => Tables::Rk4(DisturbanceTable::for_schedule(options.substeps, schedule)),
        };
        // With the noise off no run reads it ([`Judge::noise_rad`] is `None`).
        let noise_rad = if options.noise { noise_of(schedule, scenario.noise_seed) } else { Arc::from([]) };
        Judge { options, scenario, tables, noise_rad }
    }

    /// The scenario every run of this judge is on.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The integration every run of this judge uses.
    pub fn integration(&self) -> Integration<'_> {
        match &self.tables {
            Tables::Exact(t) => Integration::Exact(t.as_ref()),
            Tables::Rk4(t) => Integration::Rk4(t),
        }
    }

    pub fn options(&self) -> JudgeOptions {
        self.options
    }

    /// The measurement noise every run of this judge is given (`None` with the noise off).
    pub fn noise_rad(&self) -> Option<&[f64]> {
        self.options.noise.then_some(&self.noise_rad[..])
    }

    /// The runs of an entry, in the order results are reported.
    pub fn planned_runs(same_controller: bool) -> Vec<PlannedRun> {
        let margins = [ModelId::Nominal, ModelId::GainMargin, ModelId::DelayMargin];
        let mut runs = Vec::new();
        if same_controller {
            runs.extend(margins.map(|model| PlannedRun { model, roles: Roles::Both }));
        } else {
            for role in [ControllerRole::R1, ControllerRole::R2] {
                runs.extend(margins.map(|model| PlannedRun { model, roles: Roles::Only(role) }));
            }
        }
        let r2 = if same_controller { Roles::Both } else { Roles::Only(ControllerRole::R2) };
        for set in [ModelSet::M1, ModelSet::M2] {
            runs.extend(ModelId::all_of(set).into_iter().map(|model| PlannedRun { model, roles: r2 }));
        }
        runs
    }

    /// Simulates and scores one run with a fresh controller; with the noise on, also its
    /// noise-free companion (another fresh instance), the evidence of the stability verdict
    /// (see [`crate::stability`]).
    pub fn run(&self, factory: &dyn ControllerFactory, planned: PlannedRun) -> RunResult {
        self.runs(&[(factory, planned)]).pop().expect("one result per run")
    }

    /// [`Judge::run`] for each of a few runs, in one pass of the sample loop (the same results
    /// as one by one: every lane does its own arithmetic).
    fn runs(&self, group: &[(&dyn ControllerFactory, PlannedRun)]) -> Vec<RunResult> {
        let noise = self.noise_rad();
        let mut loops = Vec::with_capacity(2 * group.len());
        let mut with_companion = Vec::with_capacity(group.len());
        let instantiate = |factory| instantiate_on(factory, &self.scenario.schedule);
        for &(factory, planned) in group {
            let parameters = planned.model.parameters();
            let judged = match instantiate(factory) {
                Ok(judged) if self.options.noise => judged,
                other => {
                    loops.push(PassLoop { parameters, controller: other, noise_rad: noise });
                    with_companion.push(false);
                    continue;
                }
            };
            // A controller that cannot be made for the companion fails the run: the judge needs
            // both, so the judged instance is not run either.
            match instantiate(factory) {
                Ok(twin) => {
                    loops.push(PassLoop { parameters, controller: Ok(judged), noise_rad: noise });
                    loops.push(PassLoop { parameters, controller: Ok(twin), noise_rad: None });
                    with_companion.push(true);
                }
                Err(fault) => {
                    loops.push(PassLoop { parameters, controller: Err(fault), noise_rad: noise });
                    with_companion.push(false);
                }
            }
        }
        let mut records = simulate_pass(self.integration(), &mut loops).into_iter();
        group
            .iter()
            .zip(with_companion)
            .map(|(&(_, planned), with_companion)| {
                let record = records.next().expect("one record per loop");
                let companion = with_companion.then(|| records.next().expect("one record per companion"));
                self.finish(planned, record, companion)
            })
            .collect()
    }

    /// A run's result from its record and, with the noise on, its companion's.
    fn finish(&self, planned: PlannedRun, record: RunRecord, companion: Option<RunRecord>) -> RunResult {
        let parameters = planned.model.parameters();
        let schedule = &self.scenario.schedule;
        let stability = crate::stability::assess_on(&parameters, &record, companion.as_ref(), schedule);
        // A controller that fails in the companion fails the run: the judge needs both.
        let end = match companion.as_ref().map(|c| &c.end) {
            Some(failed @ RunEnd::ControllerFailed { .. }) if record.end == RunEnd::Completed => failed.clone(),
            _ => record.end.clone(),
        };
        let completed = end == RunEnd::Completed;
        let set = planned.model.set();
        let criteria = completed.then(|| Criteria::of_run_on(&record.trace, set, schedule));
        let spans = criteria.as_ref().map(|c| Spans::of_run_on(&record.trace, c, schedule));
        let step_cost = match (record.step_cost, companion.as_ref().and_then(|c| c.step_cost)) {
            (Some(a), Some(b)) => Some(a.merge(b)),
            (a, b) => a.or(b),
        };
        if let Some(companion) = companion {
            companion.trace.recycle();
        }
        let torque_sha256 = self.options.fingerprint.then(|| torque_sha256_on(&record.trace.motor_torque_nm, schedule));
        let trace = if self.options.keep_traces {
            Some(record.trace)
        } else {
            record.trace.recycle();
            None
        };
        RunResult { model: planned.model, roles: planned.roles, end, stability, criteria, spans, step_cost, trace, torque_sha256 }
    }

    /// Runs [`Judge::runs`] steps in one pass: with the noise on a run and its companion fill
    /// the pass; noise-free, [`RUN_LANES`] runs on different models share it.
    fn runs_per_pass(&self) -> usize {
        if self.options.noise { 1 } else { RUN_LANES }
    }

    /// Every run of [`Judge::planned_runs`] simulated and scored, in parallel (rayon) and in
    /// that order: the simulation half of [`Judge::evaluate`], without the linear analysis.
    pub fn judged_runs(&self, entry: Entry<'_>) -> Vec<RunResult> {
        let runs: Vec<(&dyn ControllerFactory, PlannedRun)> =
            Self::planned_runs(entry.same_controller).into_iter().map(|p| (factory_of(entry, p.roles), p)).collect();
        let groups: Vec<Vec<RunResult>> = runs.par_chunks(self.runs_per_pass()).map(|group| self.runs(group)).collect();
        groups.into_iter().flatten().collect()
    }

    /// Judges an entry: every run in parallel (rayon), then costs and requirements. The result
    /// does not depend on the number of threads: runs are independent and collected in order.
    ///
    /// The linear analysis of each controller runs alongside when [`JudgeOptions::margins`] is
    /// set; it probes fresh instances of its own and does not enter the verdict.
    pub fn evaluate(&self, entry: Entry<'_>) -> Evaluation {
        let analysis = || if self.options.margins { Self::analyse(entry) } else { Vec::new() };
        let (runs, analysis) = rayon::join(|| self.judged_runs(entry), analysis);
        let mut evaluation = score(self.options, runs);
        evaluation.scenario = self.scenario.kind.clone();
        if let Some(d) = &mut evaluation.disqualification {
            d.sample = d.sample.map(|j| self.scenario.schedule.benchmark_sample(j));
        }
        evaluation.analysis = analysis;
        let key = &self.scenario.key;
        // The audit's standard scenario is this one when it is the standard schedule with the
        // benchmark's noise: its costs are already judged.
        let standard = (self.scenario.schedule.is_standard() && self.scenario.noise_seed == crate::noise::BENCHMARK_SEED)
            .then(|| evaluation.costs())
            .flatten();
        let (audit, spread) = rayon::join(
            || self.options.audit.then(|| crate::audit::audit_given(self.options, key, entry, standard)).flatten(),
            || {
                (self.options.seeds >= 2)
                    .then(|| NoiseSpread::judge(self.options, &self.scenario.schedule, key, self.options.seeds, entry))
            },
        );
        evaluation.audit = audit;
        evaluation.noise_spread = spread;
        evaluation
    }

    /// The options the example PID is judged with beside an entry judged with `options`: the
    /// same, less what the comparison with it never reads (its audit, its spread, its traces,
    /// its linear analysis, its fingerprint).
    pub fn example_options(options: JudgeOptions) -> JudgeOptions {
        JudgeOptions { audit: false, seeds: 0, keep_traces: false, margins: false, fingerprint: false, ..options }
    }

    /// The organisers' example PID (SPEC §7) judged on this judge's scenario with
    /// [`Judge::example_options`]: what an entry's figures are compared with.
    pub fn evaluate_example(&self) -> Evaluation {
        Judge::on(Self::example_options(self.options), self.scenario.clone())
            .evaluate(Entry::single(&armbench_sdk::ExamplePid::new))
    }

    /// The example PID's evaluation read off an evaluation of the example PID itself with this
    /// judge's options: the same controller, options and scenario give the same bits, so an
    /// entry that is the example needs no second evaluation.
    pub fn example_from_own(evaluation: &Evaluation) -> Evaluation {
        Evaluation {
            options: Self::example_options(evaluation.options),
            runs: evaluation.runs.iter().map(|r| RunResult { trace: None, torque_sha256: None, ..r.clone() }).collect(),
            analysis: Vec::new(),
            audit: None,
            noise_spread: None,
            ..evaluation.clone()
        }
    }

    /// An entry's evaluation and the example PID's beside it ([`Judge::evaluate_example`]),
    /// judged alongside so that the cores stay busy. `entry_is_example`: the entry is the
    /// example PID, whose own evaluation then serves for both ([`Judge::example_from_own`]).
    pub fn evaluate_with_example(&self, entry: Entry<'_>, entry_is_example: bool) -> (Evaluation, Evaluation) {
        let (evaluation, example) =
            rayon::join(|| self.evaluate(entry), || (!entry_is_example).then(|| self.evaluate_example()));
        let example = example.unwrap_or_else(|| Self::example_from_own(&evaluation));
        (evaluation, example)
    }

    /// The runs the costs are made of: R1 on M_nom, R2 on M1 and M2 (the margin runs and R2's
    /// own nominal run are requirements, not costs), in the order of [`Judge::planned_runs`].
    fn cost_runs(same_controller: bool) -> Vec<PlannedRun> {
        Self::planned_runs(same_controller)
            .into_iter()
            .filter(|p| match p.model {
                ModelId::Nominal => p.roles.includes(ControllerRole::R1),
                model => model.set() != ModelSet::Nominal,
            })
            .collect()
    }

    /// The criteria of a run that completed (its trace given back once scored).
    fn criteria_of(&self, record: RunRecord, model: ModelId) -> Option<Criteria> {
        let criteria = (record.end == RunEnd::Completed)
            .then(|| Criteria::of_run_on(&record.trace, model.set(), &self.scenario.schedule));
        record.trace.recycle();
        criteria
    }

    /// The costs alone: every run of [`Judge::planned_runs`] without its noise-free companion,
    /// without the linear analysis, and without requirements. What the audit and the noise
    /// spread compare; the same figures as [`Judge::evaluate`]'s (the companion changes none).
    pub fn costs(&self, entry: Entry<'_>) -> Costs {
        let runs = Self::cost_runs(entry.same_controller);
        let noise = self.noise_rad();
        let groups: Vec<Vec<Option<Criteria>>> = runs
            .par_chunks(RUN_LANES)
            .map(|group| {
                let mut loops: Vec<PassLoop<'_>> = group
                    .iter()
                    .map(|p| PassLoop {
                        parameters: p.model.parameters(),
                        controller: factory_of(entry, p.roles).instantiate(),
                        noise_rad: noise,
                    })
                    .collect();
                let records = simulate_pass(self.integration(), &mut loops);
                records.into_iter().zip(group).map(|(record, p)| self.criteria_of(record, p.model)).collect()
            })
            .collect();
        let criteria: Vec<Option<Criteria>> = groups.into_iter().flatten().collect();
        Costs::of(&runs, &criteria)
    }

    /// [`Judge::costs`] on this judge's schedule with each of `seeds` as the noise seed: seed by
    /// seed, the same figures as a judge of that scenario gives (bit for bit). The runs of up to
    /// [`SEED_LANES`] seeds on one model share one pass through the loop
    /// ([`closed_loop::simulate_lanes`]); each keeps its own controller instance and noise.
    pub fn costs_over_seeds(&self, entry: Entry<'_>, seeds: &[u64]) -> Vec<Costs> {
        let schedule = &self.scenario.schedule;
        let noises: Vec<Arc<[f64]>> = seeds.par_iter().map(|&seed| noise_of(schedule, seed)).collect();
        let runs = Self::cost_runs(entry.same_controller);
        let chunks: Vec<&[Arc<[f64]>]> = noises.chunks(SEED_LANES).collect();
        let tasks: Vec<(PlannedRun, &[Arc<[f64]>])> =
            runs.iter().flat_map(|&p| chunks.iter().map(move |&c| (p, c))).collect();
        let criteria: Vec<Vec<Option<Criteria>>> =
            tasks.par_iter().map(|&(p, noises)| self.criteria_on_noises(factory_of(entry, p.roles), p.model, noises)).collect();
        (0..seeds.len())
            .map(|i| {
                let of_seed: Vec<Option<Criteria>> =
                    (0..runs.len()).map(|r| criteria[r * chunks.len() + i / SEED_LANES][i % SEED_LANES]).collect();
                Costs::of(&runs, &of_seed)
            })
            .collect()
    }

    /// One cost run of `model` with each of `noises`, the lanes in one pass.
    fn criteria_on_noises(&self, factory: &dyn ControllerFactory, model: ModelId, noises: &[Arc<[f64]>]) -> Vec<Option<Criteria>> {
        let parameters = model.parameters();
        let mut loops: Vec<PassLoop<'_>> = noises
            .iter()
            .map(|noise| PassLoop { parameters, controller: factory.instantiate(), noise_rad: Some(&noise[..]) })
            .collect();
        let records = simulate_pass(self.integration(), &mut loops);
        records.into_iter().map(|record| self.criteria_of(record, model)).collect()
    }

    /// The linear analysis of an entry's controllers on the models each is judged on.
    pub fn analyse(entry: Entry<'_>) -> Vec<(Roles, ControllerAnalysis)> {
        let margin_runs = [ModelId::Nominal, ModelId::GainMargin, ModelId::DelayMargin];
        let every_model: Vec<ModelId> = ModelId::all().collect();
        if entry.same_controller {
            vec![(Roles::Both, analyse(entry.r1, &every_model))]
        } else {
            let (r1, r2) = rayon::join(|| analyse(entry.r1, &margin_runs), || analyse(entry.r2, &every_model));
            vec![(Roles::Only(ControllerRole::R1), r1), (Roles::Only(ControllerRole::R2), r2)]
        }
    }
}

fn score(options: JudgeOptions, runs: Vec<RunResult>) -> Evaluation {
    let find = |model: ModelId, role: ControllerRole| {
        runs.iter().find(|r| r.model == model && r.roles.includes(role))
    };
    let set_score = |set: ModelSet| {
        let models: Vec<_> = ModelId::all_of(set).into_iter().map(|m| (m, find(m, ControllerRole::R2))).collect();
        SetScore::of_runs(set, &models)
    };
    let nominal_r1 = find(ModelId::Nominal, ControllerRole::R1).expect("R1 runs on M_nom");
    let nominal = SetScore::of_runs(ModelSet::Nominal, &[(ModelId::Nominal, Some(nominal_r1))]);
    let r2_nominal_run = find(ModelId::Nominal, ControllerRole::R2).expect("R2 runs on M_nom");
    let r2_nominal = (r2_nominal_run.roles != Roles::Both)
        .then(|| SetScore::of_runs(ModelSet::Nominal, &[(ModelId::Nominal, Some(r2_nominal_run))]));

    let disqualification = runs.iter().find_map(|r| match &r.end {
        RunEnd::ControllerFailed { sample, fault } => Some(Disqualification {
            controller: r.roles,
            model: r.model,
            sample: *sample,
            fault: fault.clone(),
        }),
        _ => None,
    });

    let fuel_of = |role: ControllerRole| {
        runs.iter()
            .filter(|r| r.roles.includes(role))
            .filter_map(|r| r.step_cost)
            .reduce(StepCost::merge)
    };

    let requirements = requirements(&runs);
    let verdict = if disqualification.is_some() {
        Verdict::Disqualified
    } else if requirements.iter().all(|r| r.passed) {
        Verdict::Valid
    } else {
        Verdict::RequirementMissed
    };
    Evaluation {
        verdict,
        options,
        scenario: ScenarioKind::Standard,
        nominal,
        r2_nominal,
        m1: set_score(ModelSet::M1),
        m2: set_score(ModelSet::M2),
        requirements,
        disqualification,
        fuel_r1: fuel_of(ControllerRole::R1),
        fuel_r2: fuel_of(ControllerRole::R2),
        runs,
        analysis: Vec::new(),
        audit: None,
        noise_spread: None,
    }
}

/// The worst of `runs` by `figure` (`None` counts as worst), as a requirement row.
fn worst_requirement(
    kind: RequirementKind,
    controller: Roles,
    scope: Scope,
    runs: &[&RunResult],
    figure: impl Fn(&RunResult) -> Option<f64>,
    limit: f64,
) -> Requirement {
    let mut worst: Option<(&RunResult, Option<f64>)> = None;
    for &r in runs {
        let v = figure(r);
        let worse = match worst {
            None => true,
            Some((_, None)) => false,
            Some((_, Some(w))) => v.is_none_or(|v| v > w),
        };
        if worse {
            worst = Some((r, v));
        }
    }
    let (run, value) = worst.expect("a requirement covers at least one run");
    Requirement {
        kind,
        controller,
        scope,
        model: run.model,
        value,
        limit,
        passed: value.is_some_and(|v| v < limit),
        detail: None,
    }
}

/// Every run of `runs` stable; the row names the first unstable run (or, when all are stable,
/// the one with the largest z tail) and carries its z tail figure and its reason.
fn stability_requirement(controller: Roles, scope: Scope, runs: &[&RunResult]) -> Requirement {
    let unstable = runs.iter().find(|r| !r.stability.is_stable());
    let shown = unstable.copied().unwrap_or_else(|| {
        runs.iter()
            .copied()
            .max_by(|a, b| {
                let tail = |r: &RunResult| r.stability.tool_tail_mm().unwrap_or(f64::INFINITY);
                tail(a).total_cmp(&tail(b))
            })
            .expect("a requirement covers at least one run")
    });
    Requirement {
        kind: RequirementKind::Stable,
        controller,
        scope,
        model: shown.model,
        value: shown.stability.tool_tail_mm(),
        limit: LIMIT_CYCLE_THRESHOLD_MM,
        passed: unstable.is_none(),
        detail: Some(shown.stability.to_string()),
    }
}

fn requirements(runs: &[RunResult]) -> Vec<Requirement> {
    let mut out = Vec::new();
    // The sets in which settling, torque noise and stability are required, in report order.
    let mut scopes: Vec<(Roles, ModelSet, Vec<&RunResult>)> = Vec::new();
    for r in runs.iter().filter(|r| r.model == ModelId::Nominal) {
        scopes.push((r.roles, ModelSet::Nominal, vec![r]));
    }
    for set in [ModelSet::M1, ModelSet::M2] {
        let members: Vec<&RunResult> = runs.iter().filter(|r| r.model.set() == set).collect();
        scopes.push((members[0].roles, set, members));
    }
    for (roles, set, members) in &scopes {
        for kind in RequirementKind::all() {
            let requirement = match kind {
                RequirementKind::Criterion(c) => {
                    let limit = c.spec().requirement.expect("required criteria carry a limit");
                    worst_requirement(
                        kind,
                        *roles,
                        Scope::Set(*set),
                        members,
                        |r| r.criteria.map(|k| k[c]),
                        limit.for_set(*set),
                    )
                }
                RequirementKind::Stable => stability_requirement(*roles, Scope::Set(*set), members),
            };
            out.push(requirement);
        }
    }
    for r in runs.iter().filter(|r| matches!(r.model, ModelId::GainMargin | ModelId::DelayMargin)) {
        out.push(stability_requirement(r.roles, Scope::Run(r.model), &[r]));
    }
    out
}

/// Judges a native controller with the default options: what a contestant calls from the
/// tests of their own crate before building the WebAssembly module.
///
/// ```no_run
/// let evaluation = armbench_core::judge_native(armbench_sdk::ExamplePid::new);
/// assert!(evaluation.valid());
/// println!("K_total = {:.1}", evaluation.k_total().unwrap());
/// ```
pub fn judge_native<F, C>(make_controller: F) -> Evaluation
where
    F: Fn() -> C + Sync,
    C: crate::controller::Controller + 'static,
{
    Judge::new(JudgeOptions::default()).evaluate(Entry::single(&make_controller))
}
