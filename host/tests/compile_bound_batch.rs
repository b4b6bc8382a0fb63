//! A batch whose compile bound fires (its own test binary, because the worker is registered
//! for the whole process, as the command line does): the bound is the entry's verdict, it is
//! recorded, and a resumed batch does not compile the entry again.

use std::time::Instant;

use armbench::batch::{BatchOptions, run_batch};
use armbench::sandbox::{CompileBounds, CompileWorker, isolate_compilation};
use armbench_core::evaluation::Verdict;

#[allow(dead_code)]
mod common {
    pub mod compile_bombs;
}
use common::compile_bombs::arithmetic;

#[test]
fn a_compile_bound_that_fires_is_recorded_and_not_compiled_again_on_resume() {
    // One second of CPU for each compilation, so the slowest code to compile per byte that the
    // structural limits let through (4 functions of 36 000 multiplications: 5–7 s) goes over it.
    let bounds = CompileBounds {
        cpu_time_s: 1,
        ..CompileBounds::ABI_V1
    };
    isolate_compilation(CompileWorker {
        program: env!("CARGO_BIN_EXE_armbench").into(),
        bounds,
    })
    .expect("the first registration");
    let tmp = tempfile::tempdir().unwrap();
    let entries = tmp.path().join("entries");
    let entry = |id: &str, text: &str| {
        std::fs::create_dir_all(entries.join(id)).unwrap();
        std::fs::write(entries.join(id).join("c.wat"), text).unwrap();
        std::fs::write(
            entries.join(id).join("entry.json"),
            format!(r#"{{"name": "{id}", "r1": "c.wat"}}"#),
        )
        .unwrap();
    };
    entry(
        "pid",
        include_str!("../../sample-controllers/pid-wat/pid.wat"),
    );
    entry("slow", &arithmetic(4, 36_000));

    let options = BatchOptions {
        noise: false,
        keep_traces: false,
        ..BatchOptions::new(&entries, tmp.path().join("out"))
    };
    let summary = run_batch(&options, &|_| {}).unwrap();
    let report = |id: &str| summary.reports.iter().find(|r| r.id == id).unwrap().clone();
    assert_eq!(report("pid").verdict, Verdict::Valid);
    assert_eq!(report("slow").verdict, Verdict::NotJudged);
    assert!(
        report("slow")
            .to_string()
            .contains("compiling the module went over the judge's bound of 1 s of CPU time"),
        "{}",
        report("slow")
    );
    let leaderboard = std::fs::read(summary.leaderboard.as_ref().unwrap()).unwrap();

    let start = Instant::now();
    let again = run_batch(&options, &|_| {}).unwrap();
    assert_eq!(
        (again.judged(), again.reused()),
        (0, 2),
        "the bound's verdict is reused"
    );
    assert!(
        start.elapsed().as_secs_f64() < 1.0,
        "nothing compiled again: {:.1?}",
        start.elapsed()
    );
    assert_eq!(
        std::fs::read(again.leaderboard.as_ref().unwrap()).unwrap(),
        leaderboard
    );
}
