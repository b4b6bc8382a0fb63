//! `armbench bench`: speed figures printed, never asserted (timings belong in benchmarks, not
//! tests). Ratios are taken within one run so that the machine's speed cancels out.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;

use armbench::evaluation::{Entry, Judge, JudgeOptions};
use armbench::sandbox::WasmModule;
use armbench::scenario::SAMPLES;

#[derive(Args)]
pub struct BenchArgs {
    /// The example PID built to WebAssembly, to compare against the native PID.
    #[arg(long, value_name = "FILE")]
    pub wasm: Option<PathBuf>,
    /// Repetitions; the figure printed is the median.
    #[arg(long, default_value_t = 7)]
    pub repeat: usize,
    /// Entries in the batch figure: N copies of the example PID (its WAT, or `--wasm`) judged
    /// as `armbench batch` does (noise, traces kept) into a temporary folder; 0 skips it.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub batch: usize,
}

/// The example PID in WebAssembly text, for the batch figure without a built module.
const PID_WAT: &str = include_str!("../../sample-controllers/pid-wat/pid.wat");

/// A module file, read as the judge reads one (capped at the ABI's size limit).
fn read_module(path: &std::path::Path) -> Result<Vec<u8>> {
    armbench::batch::submission::read_capped(path, armbench::sandbox::SandboxLimits::ABI_V1.max_module_bytes)
        .with_context(|| format!("reading {}", path.display()))
}

/// Entries judged per second by `armbench::batch` on `n` copies of one module.
fn batch_figure(n: usize, wasm: Option<&PathBuf>) -> Result<()> {
    let (file, bytes) = match wasm {
        Some(path) => {
            ("controller.wasm", read_module(path)?)
        }
        None => ("controller.wat", PID_WAT.as_bytes().to_vec()),
    };
    let tmp = tempfile::tempdir().context("making a temporary folder")?;
    let entries = tmp.path().join("entries");
    for i in 0..n {
        let dir = entries.join(format!("pid-{i:04}"));
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join(file), &bytes)?;
        let manifest = format!(r#"{{"name": "pid {i}", "team": "bench", "r1": "{file}"}}"#);
        std::fs::write(dir.join(armbench::batch::MANIFEST_FILE), manifest)?;
    }
    let options = armbench::batch::BatchOptions::new(&entries, tmp.path().join("out"));
    let summary = armbench::batch::run_batch(&options, &|_| {})?;
    println!(
        "batch of {n} copies of the example PID ({file}, noise, traces kept, {} lanes): {:.2} entries/s, {:.0} ms per entry (wall / entries)",
        rayon::current_num_threads(),
        summary.entries_per_second(),
        summary.elapsed.as_secs_f64() * 1e3 / n.max(1) as f64
    );
    Ok(())
}

/// The sandbox's own cost: `try_step` on a module whose `step` returns its input, so nearly
/// all the time is the host-to-wasm call, the fuel refill and the bookkeeping.
fn sandbox_overhead_figure() -> Result<f64> {
    use armbench::controller::FallibleController;
    let engine = armbench::sandbox::WasmEngine::new().context("starting the WebAssembly engine")?;
    let wat = r#"(module
        (func (export "armbench_abi_version") (result i32) (i32.const 1))
        (func (export "step") (param f64) (result f64) (local.get 0)))"#;
    let module = armbench::sandbox::WasmModule::from_bytes(&engine, wat.as_bytes())
        .map_err(|e| anyhow::anyhow!("the identity module: {e}"))?;
    let mut controller = module.instantiate_controller().map_err(|e| anyhow::anyhow!("{e}"))?;
    let n = 2_000_000;
    let per_step = (0..5)
        .map(|_| {
            let t = Instant::now();
            let mut acc = 0.0;
            for k in 0..n {
                acc += controller.try_step(std::hint::black_box(k as f64)).unwrap_or(0.0);
            }
            std::hint::black_box(acc);
            t.elapsed()
        })
        .min()
        .unwrap_or_default();
    let t = Instant::now();
    let instances = 1000;
    for _ in 0..instances {
        std::hint::black_box(module.instantiate_controller().map_err(|e| anyhow::anyhow!("{e}"))?);
    }
    let per_step_ns = per_step.as_secs_f64() * 1e9 / n as f64;
    println!(
        "sandbox: {per_step_ns:.1} ns per step of an identity module (best of 5 x {n}): the call floor; {:.1} us per fresh instance",
        t.elapsed().as_secs_f64() * 1e6 / instances as f64
    );
    Ok(per_step_ns)
}

/// The cost of the audit and of a 20-seed noise spread per entry, against one full evaluation
/// (`full`, timed above) of the same entry.
fn integrity_figure(entries: &[Entry<'_>], full: &[Duration], repeat: usize) {
    let options = JudgeOptions::default();
    let with_audit = Judge::new(JudgeOptions { audit: true, ..options });
    let key = armbench::secret::ScenarioKey::public();
    let schedule = armbench::schedule::Schedule::standard();
    let names = ["native PID", "wasm PID"];
    for ((entry, full), name) in entries.iter().zip(full).zip(names) {
        let audit = median(
            (0..repeat.max(1))
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(armbench::audit::audit(options, &key, *entry));
                    t.elapsed()
                })
                .collect(),
        );
        let evaluation_with_audit = median(
            (0..repeat.max(1))
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(with_audit.evaluate(*entry));
                    t.elapsed()
                })
                .collect(),
        );
        let seeds = median(
            (0..repeat.max(1))
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(armbench::noise_spread::NoiseSpread::judge(options, &schedule, &key, 20, *entry));
                    t.elapsed()
                })
                .collect(),
        );
        println!(
            "{name}: audit alone {:.0} ms ({:.1}x a full evaluation; 13 cost-only evaluations, the {} seeds' runs in {} passes of up to {} seeds); full evaluation with the audit {:.0} ms (the standard costs taken from the evaluation); 20 noise seeds {:.0} ms ({:.1}x; {} passes of up to {} seeds per run)",
            audit.as_secs_f64() * 1e3,
            audit.as_secs_f64() / full.as_secs_f64(),
            armbench::audit::AUDIT_SEEDS,
            armbench::audit::AUDIT_SEEDS.div_ceil(armbench::evaluation::SEED_LANES),
            armbench::evaluation::SEED_LANES,
            evaluation_with_audit.as_secs_f64() * 1e3,
            seeds.as_secs_f64() * 1e3,
            seeds.as_secs_f64() / full.as_secs_f64(),
            20usize.div_ceil(armbench::evaluation::SEED_LANES),
            armbench::evaluation::SEED_LANES,
        );
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Median wall time of a full evaluation of each entry. The entries take turns, round after
/// round, so a change in the machine's speed during the run (frequency, a neighbour's load)
/// falls on all of them alike and the ratios stay fair.
fn time_evaluations(judge: &Judge, entries: &[Entry<'_>], repeat: usize) -> Vec<Duration> {
    let mut times = vec![Vec::new(); entries.len()];
    for _ in 0..repeat.max(1) {
        for (entry, times) in entries.iter().zip(&mut times) {
            let t = Instant::now();
            let e = judge.evaluate(*entry);
            times.push(t.elapsed());
            std::hint::black_box(e);
        }
    }
    times.into_iter().map(median).collect()
}

/// The one-thread figures, from runs timed in pairs.
struct PairedRuns {
    /// ns per simulated sample of the native and of the wasm runs: for each planned run the
    /// best of the rounds, then the median over the planned runs.
    native_ns: f64,
    wasm_ns: f64,
    /// For each planned run, best wasm minus best native; the median over the planned runs.
    added_ns: f64,
    /// The same difference taken pair by pair: median and quartiles over all pairs, to show
    /// how noisy the machine was.
    paired_median_ns: f64,
    paired_quartiles_ns: (f64, f64),
    pairs: usize,
    runs: usize,
    rounds: usize,
}

fn quantile(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Times every planned run of an entry once with each controller, back to back on the
/// calling thread, `rounds` times; which one goes first alternates. Each pair runs the same
/// model with the same noise and the same torques (the two PIDs are bit-identical), so the
/// physics and the scoring are the same work and the difference is what the WebAssembly call
/// costs over the native one. A pair lasts a few tens of milliseconds, so a change in the
/// machine's speed falls on both of its halves alike; what other processes take only adds
/// time, so the figure compares each run's best time, wasm against native.
fn paired_runs(
    judge: &Judge,
    native: &dyn armbench::controller::ControllerFactory,
    wasm: &dyn armbench::controller::ControllerFactory,
    rounds: usize,
) -> PairedRuns {
    let per_sample = |d: Duration| d.as_secs_f64() * 1e9 / SAMPLES as f64;
    let time = |factory: &dyn armbench::controller::ControllerFactory, run| {
        let t = Instant::now();
        std::hint::black_box(judge.run(factory, run));
        per_sample(t.elapsed())
    };
    let planned = Judge::planned_runs(true);
    let rounds = rounds.max(1);
    let mut best = vec![(f64::INFINITY, f64::INFINITY); planned.len()];
    let mut paired = Vec::new();
    for round in 0..rounds {
        for (i, &run) in planned.iter().enumerate() {
            let (n, w) = if (round + i) % 2 == 0 {
                let n = time(native, run);
                (n, time(wasm, run))
            } else {
                let w = time(wasm, run);
                (time(native, run), w)
            };
            best[i] = (best[i].0.min(n), best[i].1.min(w));
            paired.push(w - n);
        }
    }
    let native_best: Vec<f64> = best.iter().map(|b| b.0).collect();
    let wasm_best: Vec<f64> = best.iter().map(|b| b.1).collect();
    let added: Vec<f64> = best.iter().map(|b| b.1 - b.0).collect();
    PairedRuns {
        native_ns: quantile(&native_best, 0.5),
        wasm_ns: quantile(&wasm_best, 0.5),
        added_ns: quantile(&added, 0.5),
        paired_median_ns: quantile(&paired, 0.5),
        paired_quartiles_ns: (quantile(&paired, 0.25), quantile(&paired, 0.75)),
        pairs: paired.len(),
        runs: planned.len(),
        rounds,
    }
}

/// The cost of the stability evidence and of the linear analysis, against the evaluation
/// without them: the noise-free companion is what noise on costs over noise off (the
/// judged run is then its own companion); the analysis is timed alone.
fn new_checks_figure(entries: &[Entry<'_>], repeat: usize) {
    let noise_off = Judge::new(JudgeOptions { noise: false, ..JudgeOptions::default() });
    let noise_on = Judge::new(JudgeOptions::default());
    let analysis = |entry: Entry<'_>| {
        let mut t = Vec::new();
        for _ in 0..repeat.max(1) {
            let start = Instant::now();
            std::hint::black_box(Judge::analyse(entry));
            t.push(start.elapsed());
        }
        median(t)
    };
    for (i, entry) in entries.iter().enumerate() {
        let which = if i == 0 { "native PID" } else { "wasm PID" };
        let with = time_evaluations(&noise_on, std::slice::from_ref(entry), repeat)[0];
        let without = time_evaluations(&noise_off, std::slice::from_ref(entry), repeat)[0];
        let a = analysis(*entry);
        println!(
            "{which}: evaluation with noise (judged runs + noise-free companions) {:.1} ms, without noise (no companion needed) {:.1} ms: the companions add {:.0} %; linear analysis (identification + margins on {} models x 5 slopes) {:.2} ms on one thread",
            with.as_secs_f64() * 1e3,
            without.as_secs_f64() * 1e3,
            (with.as_secs_f64() / without.as_secs_f64() - 1.0) * 100.0,
            armbench::model::ModelId::all().count(),
            a.as_secs_f64() * 1e3,
        );
    }
}

/// The native PID's noise-free nominal torques replayed through the exact plant step.
fn replay(
    exact: &armbench_core::discretisation::ExactPlant,
    table: &armbench_core::scenario::HeldDisturbanceTable,
    torques_nm: &[f64],
    avx2: bool,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn with_avx2(
        exact: &armbench_core::discretisation::ExactPlant,
        table: &armbench_core::scenario::HeldDisturbanceTable,
        torques_nm: &[f64],
    ) -> f64 {
        // SAFETY: only called where the processor has AVX2.
        body(torques_nm, |s, k| unsafe { exact.step_avx2::<true>(s, torques_nm[k], table.interval(k)) }, exact)
    }
    #[inline(always)]
    fn body(
        torques_nm: &[f64],
        step: impl Fn(&mut armbench_core::discretisation::ModalState, usize),
        exact: &armbench_core::discretisation::ExactPlant,
    ) -> f64 {
        let mut s = exact.at_rest();
        for k in 0..torques_nm.len() - 1 {
            step(&mut s, k);
        }
        s.motor_angle_rad()
    }
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: the caller asks for AVX2 only where `Kernel::available` lists it.
        return unsafe { with_avx2(exact, table, torques_nm) };
    }
    let _ = avx2;
    body(torques_nm, |s, k| exact.step(s, torques_nm[k], table.interval(k)), exact)
}

/// One thread: the plant alone (the recorded torques of the native PID's noise-free nominal
/// run replayed through the exact step, for each compiled copy of it), and the whole loop per
/// simulated sample (plant, controller, measurement, traces) for a noise-free run alone and for
/// a run with its noise-free companion, best of `repeat` rounds.
fn plant_and_loop_figure(repeat: usize, wasm: Option<&WasmModule>) -> Result<LoopFigures> {
    use armbench::closed_loop::{Integration, Kernel, LoopSetup, simulate};
    use armbench::evaluation::{PlannedRun, Roles};
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().context("making a one-thread pool")?;
    let parameters = armbench::model::ModelId::Nominal.parameters();
    let table = armbench_core::scenario::HeldDisturbanceTable::new();
    let record = simulate(
        &parameters,
        &mut armbench_sdk::ExamplePid::new(),
        LoopSetup { integration: Integration::Exact(&table), noise_rad: None },
    );
    let torques_nm: Vec<f64> = record.trace.motor_torque_nm.iter().map(|t| t * parameters.loop_gain).collect();
    let exact = armbench_core::discretisation::ExactPlant::new(&parameters);
    let per_sample = |d: Duration| d.as_secs_f64() * 1e9 / SAMPLES as f64;
    let best = |f: &dyn Fn()| {
        (0..repeat.max(1))
            .map(|_| {
                let t = Instant::now();
                f();
                per_sample(t.elapsed())
            })
            .fold(f64::INFINITY, f64::min)
    };
    let plant: Vec<String> = Kernel::available()
        .into_iter()
        .map(|kernel| {
            let ns = best(&|| {
                std::hint::black_box(replay(&exact, &table, &torques_nm, kernel == Kernel::Avx2));
            });
            format!("{kernel:?} {ns:.1} ns")
        })
        .collect();
    println!("one thread, the exact plant step alone (replayed torques): {} per sample", plant.join(", "));
    let pid = armbench_sdk::ExamplePid::new;
    let run = PlannedRun { model: armbench::model::ModelId::Nominal, roles: Roles::Both };
    let noise_off = Judge::new(JudgeOptions { noise: false, ..JudgeOptions::default() });
    let noise_on = Judge::new(JudgeOptions::default());
    let alone = one_thread.install(|| {
        best(&|| {
            std::hint::black_box(noise_off.run(&pid, run));
        })
    });
    let paired = one_thread.install(|| {
        best(&|| {
            std::hint::black_box(noise_on.run(&pid, run));
        })
    });
    // What the issue's figure measures: all of an evaluation's noise-free runs with every
    // criterion, on one thread, as the judge steps them (runs on different models share passes).
    let planned = Judge::planned_runs(true).len();
    let evaluation_runs = one_thread.install(|| {
        best(&|| {
            std::hint::black_box(noise_off.judged_runs(Entry::single(&pid)));
        })
    }) / planned as f64;
    println!(
        "one thread, native PID, the {planned} noise-free runs of an evaluation with every criterion ({} per pass; no linear analysis): {evaluation_runs:.1} ns per simulated sample",
        armbench::evaluation::RUN_LANES
    );
    println!(
        "one thread, native PID on M_nom, the whole loop and its scoring: {alone:.1} ns per sample noise-free (one lane), {paired:.1} ns per sample with the noise and its companion (two lanes, {:.1} ns per lane)",
        paired / 2.0
    );
    // Runs of one model stepped together (the noise seeds of the audit and the spread): per
    // lane and sample, the noise on in every lane.
    let noise = armbench::noise::benchmark_noise();
    fn lanes<const N: usize>(parameters: &armbench::model::PlantParameters, table: &armbench_core::scenario::HeldDisturbanceTable, noise: &[f64]) {
        let mut pids: [armbench_sdk::ExamplePid; N] = std::array::from_fn(|_| armbench_sdk::ExamplePid::new());
        let mut it = pids.iter_mut();
        let lanes: [armbench::closed_loop::Lane<'_, '_>; N] = std::array::from_fn(|_| armbench::closed_loop::Lane {
            parameters,
            controller: it.next().expect("one PID per lane"),
            noise_rad: Some(noise),
        });
        for record in armbench::closed_loop::simulate_lanes(lanes, Integration::Exact(table)) {
            std::hint::black_box(&record);
            record.trace.recycle();
        }
    }
    let per_lane = [
        (1, best(&|| lanes::<1>(&parameters, &table, &noise))),
        (2, best(&|| lanes::<2>(&parameters, &table, &noise)) / 2.0),
        (3, best(&|| lanes::<3>(&parameters, &table, &noise)) / 3.0),
        (4, best(&|| lanes::<4>(&parameters, &table, &noise)) / 4.0),
    ];
    let shown: Vec<String> = per_lane.iter().map(|(n, ns)| format!("{n} lane(s) {ns:.1} ns")).collect();
    println!("one thread, native PID on M_nom with noise, the loop without scoring, per lane and sample: {}", shown.join(", "));
    // Noise-free runs on different models stepped together (a noise-free evaluation, the costs
    // of the audit's schedules): per lane and sample.
    fn models<const N: usize>(table: &armbench_core::scenario::HeldDisturbanceTable) {
        use armbench::model::ModelId;
        let parameters = [ModelId::Nominal, ModelId::M1(1), ModelId::M1(2), ModelId::M2(1)].map(ModelId::parameters);
        let mut pids: [armbench_sdk::ExamplePid; N] = std::array::from_fn(|_| armbench_sdk::ExamplePid::new());
        let mut it = pids.iter_mut().zip(&parameters);
        let lanes: [armbench::closed_loop::Lane<'_, '_>; N] = std::array::from_fn(|_| {
            let (controller, parameters) = it.next().expect("one PID per lane");
            armbench::closed_loop::Lane { parameters, controller, noise_rad: None }
        });
        for record in armbench::closed_loop::simulate_lanes(lanes, Integration::Exact(table)) {
            std::hint::black_box(&record);
            record.trace.recycle();
        }
    }
    let per_model_lane = [
        (1, best(&|| models::<1>(&table))),
        (2, best(&|| models::<2>(&table)) / 2.0),
        (3, best(&|| models::<3>(&table)) / 3.0),
        (4, best(&|| models::<4>(&table)) / 4.0),
    ];
    let shown: Vec<String> = per_model_lane.iter().map(|(n, ns)| format!("{n} lane(s) {ns:.1} ns")).collect();
    println!(
        "one thread, native PID noise-free on 1-4 different models, the loop without scoring, per lane and sample: {}",
        shown.join(", ")
    );
    let wasm_alone = wasm.map(|module| {
        one_thread.install(|| {
            best(&|| {
                std::hint::black_box(noise_off.run(module, run));
            })
        })
    });
    if let Some(w) = wasm_alone {
        println!("one thread, wasm PID on M_nom, the whole loop and its scoring: {w:.1} ns per sample noise-free (one lane)");
    }
    // The controllers alone, on the measurements their run on M_nom hands them (the same for
    // both: their torques are bit-identical), with no plant: the loop's split into the
    // controller's share and the rest. Each repetition takes a fresh instance, as a run does
    // (its 1.5 us are nothing beside 110 001 steps).
    let schedule = armbench::schedule::Schedule::standard();
    let measured: Vec<f64> =
        armbench::full_trace::rows(&record.trace, &parameters, None, &schedule).iter().map(|row| row.y_rad).collect();
    let native_call = best(&|| {
        std::hint::black_box(steps_alone(&mut armbench_sdk::ExamplePid::new(), &measured));
    });
    // The wasm PID's evaluation runs and its steps alone, timed in turn, round by round: the
    // split is their difference, and this VM's speed can drift twofold within a minute.
    let best_in_turn = |a: &dyn Fn(), b: &dyn Fn()| {
        let (mut best_a, mut best_b) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..repeat.max(1) {
            let t = Instant::now();
            a();
            best_a = best_a.min(per_sample(t.elapsed()));
            let t = Instant::now();
            b();
            best_b = best_b.min(per_sample(t.elapsed()));
        }
        (best_a, best_b)
    };
    let (wasm_evaluation_runs, wasm_call) = match wasm {
        Some(module) => {
            // Instantiated once here so that a failure is this command's error, not a panic.
            module.instantiate_controller().map_err(|e| anyhow::anyhow!("the wasm PID: {e}"))?;
            let (runs, call) = one_thread.install(|| {
                best_in_turn(
                    &|| {
                        std::hint::black_box(noise_off.judged_runs(Entry::single(module)));
                    },
                    &|| {
                        let mut controller = module.instantiate_controller().expect("instantiated above");
                        std::hint::black_box(steps_alone(&mut controller, &measured));
                    },
                )
            });
            println!(
                "one thread, wasm PID, the {planned} noise-free runs of an evaluation with every criterion ({} per pass): {:.1} ns per simulated sample",
                armbench::evaluation::RUN_LANES,
                runs / planned as f64
            );
            (Some(runs / planned as f64), Some(call))
        }
        None => (None, None),
    };
    println!(
        "one thread, the controller alone on its run's measurements (no plant): native PID {native_call:.1} ns{} per step",
        wasm_call.map(|w| format!(", wasm PID {w:.1} ns")).unwrap_or_default()
    );
    Ok(LoopFigures {
        native_ns: alone,
        evaluation_runs_ns: evaluation_runs,
        wasm_ns: wasm_alone,
        wasm_evaluation_runs_ns: wasm_evaluation_runs,
        wasm_call_ns: wasm_call,
    })
}

/// The whole loop per simulated sample, one thread, noise-free: a lone run on M_nom, and all
/// of an evaluation's runs as the judge steps them.
struct LoopFigures {
    native_ns: f64,
    evaluation_runs_ns: f64,
    wasm_ns: Option<f64>,
    wasm_evaluation_runs_ns: Option<f64>,
    /// The wasm PID's steps alone, with no plant: its own call floor.
    wasm_call_ns: Option<f64>,
}

/// Steps `controller` through `measured` the way the loop does, and what its torques sum to.
fn steps_alone(controller: &mut dyn armbench::controller::FallibleController, measured: &[f64]) -> f64 {
    let mut fault = None;
    let mut sum = 0.0;
    for &y in measured {
        sum += controller.step_or_fault(std::hint::black_box(y), &mut fault);
    }
    assert!(fault.is_none(), "the controller failed on its own run's measurements");
    sum
}

/// The issue's target for the whole loop of the native example PID, ns per simulated sample.
pub const LOOP_TARGET_NS: f64 = 15.0;

/// What WebAssembly may add to a step of the example PID, on one thread, over the same PID
/// run natively: the guard of the sandbox's speed (README, "Speed").
pub const WASM_STEP_GUARD_NS: f64 = 40.0;

pub fn run(args: BenchArgs) -> Result<i32> {
    let t = Instant::now();
    let judge = Judge::new(JudgeOptions::default());
    println!(
        "judge set-up (disturbance table, noise): {:.1} ms; integrator {} ({} step(s) per sample), vector copy of the loop: {:?}",
        t.elapsed().as_secs_f64() * 1e3,
        judge.options().integrator,
        judge.options().steps_per_sample(),
        armbench::closed_loop::Kernel::detect()
    );
    let runs = Judge::planned_runs(true).len();
    let samples = (runs * SAMPLES) as f64;
    println!(
        "threads: {}; runs per evaluation (R1 = R2): {runs}; samples per evaluation: {samples}",
        rayon::current_num_threads()
    );

    let native_pid = armbench_sdk::ExamplePid::new;
    let mut entries = vec![Entry::single(&native_pid)];
    let module = match &args.wasm {
        Some(path) => {
            let engine =
                armbench::sandbox::WasmEngine::new().context("starting the WebAssembly engine")?;
            let bytes = read_module(path)?;
            Some(WasmModule::from_bytes(&engine, &bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?)
        }
        None => None,
    };
    if let Some(module) = &module {
        entries.push(Entry::single(module));
    }
    let times = time_evaluations(&judge, &entries, args.repeat);
    println!(
        "native PID: full evaluation {:.1} ms (median of {}; every run with its noise-free companion, and the linear analysis), {:.1} ns per judged sample (wall / samples)",
        times[0].as_secs_f64() * 1e3,
        args.repeat,
        times[0].as_secs_f64() * 1e9 / samples
    );
    new_checks_figure(&entries, args.repeat);
    integrity_figure(&entries, &times, args.repeat.min(3));
    let figures = plant_and_loop_figure(args.repeat, module.as_ref())?;
    if let (Some(path), Some(wasm)) = (&args.wasm, times.get(1)) {
        println!(
            "wasm PID ({}): full evaluation {:.1} ms, {:.1} ns per simulated sample",
            path.display(),
            wasm.as_secs_f64() * 1e3,
            wasm.as_secs_f64() * 1e9 / samples
        );
        // Per step on one thread: the cost of a call into the module, free of how the runs
        // share the cores (and of how fast the physics is, which a ratio would depend on).
        let one_thread = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .context("making a one-thread pool")?;
        let p = one_thread.install(|| paired_runs(&judge, entries[0].r1, entries[1].r1, args.repeat));
        // With the noise on, every sample steps the controller twice: the judged run and its
        // noise-free companion.
        let steps_per_sample = if judge.options().noise { 2.0 } else { 1.0 };
        let added = p.added_ns / steps_per_sample;
        println!(
            "one thread: native {:.1} ns, wasm {:.1} ns per simulated sample; wasm adds {added:.1} ns per step (guard <= {WASM_STEP_GUARD_NS} ns: {})",
            p.native_ns,
            p.wasm_ns,
            if added <= WASM_STEP_GUARD_NS { "met" } else { "NOT MET" }
        );
        println!(
            "  (per run, best of {} rounds, wasm minus native; median over the {} runs. Pair by pair: median {:.1} ns, quartiles {:.1} .. {:.1} ns over {} pairs)",
            p.rounds,
            p.runs,
            p.paired_median_ns,
            p.paired_quartiles_ns.0,
            p.paired_quartiles_ns.1,
            p.pairs
        );
    }
    let floor_ns = sandbox_overhead_figure()?;
    let verdict = |met: bool| if met { "met" } else { "NOT MET" };
    println!(
        "target: native PID, one thread, an evaluation's noise-free runs {:.1} ns per simulated sample (<= {LOOP_TARGET_NS} ns: {}); a lone run {:.1} ns",
        figures.evaluation_runs_ns,
        verdict(figures.evaluation_runs_ns <= LOOP_TARGET_NS),
        figures.native_ns
    );
    if let (Some(lone), Some(w), Some(call)) = (figures.wasm_ns, figures.wasm_evaluation_runs_ns, figures.wasm_call_ns) {
        println!(
            "target: wasm PID, one thread, an evaluation's noise-free runs {w:.1} ns per simulated sample (<= the call floor {floor_ns:.1} + {LOOP_TARGET_NS} = {:.1} ns: {}); a lone run {lone:.1} ns",
            floor_ns + LOOP_TARGET_NS,
            verdict(w <= floor_ns + LOOP_TARGET_NS),
        );
        println!(
            "  the split: the PID's own steps with no plant {call:.1} ns ({:.1} ns above the identity module's), the rest of its loop {:.1} ns (<= {LOOP_TARGET_NS} ns: {})",
            call - floor_ns,
            w - call,
            verdict(w - call <= LOOP_TARGET_NS)
        );
    }
    if args.batch > 0 {
        batch_figure(args.batch, args.wasm.as_ref())?;
    }
    Ok(armbench::exit_code::VALID)
}
