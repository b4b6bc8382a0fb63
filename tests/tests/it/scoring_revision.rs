//! `SCORING_REVISION` changes whenever results can change. This test judges the samples (the
//! native example PID with and without noise, the WAT PID and the filtered PID as WebAssembly)
//! and reduces every figure a result holds (criteria, costs, stability, requirements, the
//! verdict, fuel) to one SHA-256. It fails when that changes while the revision stays.
//!
//! If it fails after a change that is meant to change results: bump
//! `armbench_core::SCORING_REVISION` (with a line in its doc comment saying why) and record the
//! printed fingerprint here under the new revision. If results changed and should not have,
//! that is the bug this test exists to catch. (A change to a document's shape alone does not
//! move the fingerprint: it is computed from the evaluation, not from JSON.)

use armbench::SCORING_REVISION;
use armbench::evaluation::{Entry, Evaluation, Judge, JudgeOptions};
use armbench::sandbox::{WasmEngine, WasmModule};
use armbench_e2e::sample_module;
use sha2::{Digest, Sha256};

/// The fingerprint of the samples' results under each revision. A revision may keep the
/// previous fingerprint: 2 changed what a module can observe of NaN bits, which no sample does.
/// 3 changed the stability verdict, the fuel counts (companions), added the linear analysis, and
/// came with the filtered PID's retuning. 4 integrates the plant exactly per spring segment: every
/// figure moves in its last digits (K_total by ~1e-9), the filtered PID's fuel by 0.001 %, no
/// verdict, stability or requirement outcome of the samples changes. 5 refuses modules beyond the
/// structural limits before compiling (none of the samples is near one). 6 prices the runtime
/// operators and gives every run a total (the samples use neither), and takes the chirps' and the
/// noise's sin, cos and log from the `libm` crate, the same bits on every processor: every figure
/// moves in its last digits. 7 steps the plant in each segment's modal coordinates: every figure
/// moves in its last digits again (~1e-13), no verdict, stability or requirement outcome changes.
const FINGERPRINTS: &[(u32, &str)] = &[
    (1, "a97dc346969c5c1239975551b750ec26de95273f79edc91afa1e474d12dc5fe6"),
    (2, "a97dc346969c5c1239975551b750ec26de95273f79edc91afa1e474d12dc5fe6"),
    (3, "1bff74e1b53b0c562447f4c4a57677775d10b67a3bba9b9e2b5df810b830ed29"),
    (4, "56a87bcdda828857560e6d0dcecf3d66555953685f61370c8a0ef3f61ef706c9"),
    (5, "56a87bcdda828857560e6d0dcecf3d66555953685f61370c8a0ef3f61ef706c9"),
    (6, "b2fe5dcebea8f9452c401acf783be20d7c7b244e3c9b7bb612ceef5d5b203b32"),
    (7, "99e741a1b49512e795411be1767bf99fef3d698f0dd1ce612800788bec241a29"),
    // 8: the audit's calibrated schedule limit; no figure of the samples moves.
    (8, "99e741a1b49512e795411be1767bf99fef3d698f0dd1ce612800788bec241a29"),
    // 9: the 2 MiB memory cap and secret runs' figures on the benchmark's clock; no figure of
    // the samples moves, but the lines hashed name two new fields (a rest check's span on the
    // benchmark's clock, a step cost's pause counts, all equal or zero on the standard schedule).
    (9, "ebe5a864886e2d1e201053058e17274a42b86b40f10d80836118bf183925e5b6"),
];

/// Every figure of an evaluation, as exact bits, in a fixed order.
fn figures(e: &Evaluation, out: &mut Vec<String>) {
    let bits = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:016x}", v.to_bits()));
    out.push(format!("verdict {:?}", e.verdict));
    out.push(format!("k {} {} {} {}", bits(e.k_nom()), bits(e.k1()), bits(e.k2()), bits(e.k_total())));
    for r in &e.runs {
        let criteria = r.criteria.map(|c| c.values().iter().map(|v| format!("{:016x}", v.to_bits())).collect::<Vec<_>>());
        out.push(format!("run {} {} {:?} {:?} {:?} {:?}", r.model.key(), r.roles, r.end, r.stability, criteria, r.step_cost));
    }
    for q in &e.requirements {
        out.push(format!(
            "req {} {} {} {} {} {:016x} {}",
            q.kind.key(),
            q.controller,
            q.scope,
            q.model,
            bits(q.value),
            q.limit.to_bits(),
            q.passed
        ));
    }
    out.push(format!("disq {:?}", e.disqualification));
    for (roles, a) in &e.analysis {
        out.push(format!("analysis {roles} {:?}", a.identification));
        for row in &a.margins {
            out.push(format!("margins {} {:?}", row.model.key(), row.margins));
        }
    }
    out.push(format!("fuel {:?} {:?}", e.fuel_r1, e.fuel_r2));
}

#[test]
fn the_scoring_revision_changes_when_the_samples_results_do() {
    let engine = WasmEngine::new().unwrap();
    let mut lines = Vec::new();
    for noise in [true, false] {
        let judge = Judge::new(JudgeOptions { noise, ..Default::default() });
        figures(&judge.evaluate(Entry::single(&armbench_sdk::ExamplePid::new)), &mut lines);
        for file in ["pid.wat", "sample_filtered_pid.wasm"] {
            let module = WasmModule::from_file(&engine, sample_module(file)).unwrap();
            figures(&judge.evaluate(Entry::single(&module)), &mut lines);
        }
    }
    let fingerprint: String =
        Sha256::digest(lines.join("\n").as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
    let recorded = FINGERPRINTS.iter().find(|(r, _)| *r == SCORING_REVISION).map(|(_, f)| *f);
    assert_eq!(
        recorded,
        Some(fingerprint.as_str()),
        "the samples' results under SCORING_REVISION {SCORING_REVISION} are {fingerprint}; if results were \
         meant to change, bump SCORING_REVISION and record the new fingerprint in FINGERPRINTS"
    );
}
