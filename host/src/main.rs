//! The `armbench` command line: parses the arguments and hands them to a command; every
//! command is a thin shell over the library crates, and exit codes come from one place
//! ([`armbench::exit_code`]).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod commands;

/// The judge of the ABB flexible-arm regulator benchmark.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Judge one entry: a .wasm used as R1 and R2, `--r1 A.wasm --r2 B.wasm`, or `--builtin pid`.
    ///
    /// Exit code 0: every requirement met; 1: judged but a requirement missed; 2: not judged
    /// (unusable or disqualified module, bad arguments); 3: judged, but an output file could
    /// not be written.
    Judge(commands::judge::JudgeArgs),
    /// Show a module's exports, imports, ABI version, size and whether the judge accepts it.
    Inspect(commands::inspect::InspectArgs),
    /// Print speed figures: one full evaluation natively and as WebAssembly.
    Bench(bench::BenchArgs),
    /// Judge every entry folder of ENTRIES_DIR (each with an entry.json manifest) into OUT_DIR:
    /// results/<id>.json, traces/<id>.json and leaderboard.json.
    ///
    /// Resumable: a result whose inputs are unchanged (scoring revision, options, manifest,
    /// modules) is reused, so a batch killed half-way and run again judges only what is missing.
    /// Exit code 0: the batch ran to the end, whatever the entries' verdicts; 2: bad arguments
    /// or an unusable folder; 3: a result or the leaderboard could not be written.
    /// With --shard K/N: only shard K's entries, and OUT_DIR/shard.json instead of the
    /// leaderboard (see `merge`).
    Batch(commands::batch::BatchArgs),
    /// Join the N shard folders of a sharded batch (`batch --shard K/N`) into OUT_DIR:
    /// results/, traces/ and leaderboard.json, byte for byte those of the batch on one machine.
    ///
    /// Refuses, naming what and where, unless every shard 0..N-1 is there once and finished,
    /// all with the same scoring revision, options, scenario and entries, and every entry was
    /// judged exactly once. Exit code 0: merged; 4: refused (nothing written); 3: the merged
    /// files could not all be written (run it again).
    Merge(commands::merge::MergeArgs),
    /// After the deadline of a secret batch (`batch --secret-file`): check the published secret
    /// against the batch's commitment, judge every entry again on the revealed scenario to keep
    /// its traces, and build the site with every plot.
    ///
    /// `armbench reveal OUT_DIR --secret-file SECRET --entries ENTRIES_DIR`. Refuses, in one line
    /// naming the file and the reason, and writes nothing, when the secret's SHA-256 is not the
    /// commitment the batch recorded, an entry's manifest or modules are not the ones its result
    /// records, or a replay does not give its recorded K_total, verdict and torque fingerprint
    /// bit for bit. Otherwise it writes OUT_DIR/traces/<id>.json, OUT_DIR/leaderboard.json
    /// (the same rows, now naming their traces; results are left as they are), OUT_DIR/reveal.json
    /// (the commitment, the scenario's pauses and noise seed) and the site OUT_DIR/site/, whose
    /// pages say the secret was revealed and verified. Exit code 0: revealed; 5: refused
    /// (nothing written); 3: verified, but a file could not be written (run it again).
    Reveal(commands::reveal::RevealArgs),
    /// Export the plant linearised at every gear-spring slope, for every model: continuous and
    /// 0.5 ms zero-order-hold matrices, the measurement delay's states, poles, frequency responses.
    ///
    /// Exit code 0: printed (or written); 2: an unknown --model; 3: --out could not be written.
    Model(commands::model::ModelArgs),
    /// Turn a linear controller (discrete state space or transfer function at 0.5 ms, an
    /// armbench-controller/v1 JSON document) into a module: `build-controller CTRL.json -o CTRL.wasm`.
    ///
    /// Exit code 0: the module was written; 2: the document was refused (one line naming the
    /// field and the reason), or the module could not be written.
    BuildController(commands::build_controller::BuildControllerArgs),
}

fn main() -> ExitCode {
    // The compile worker: this program started by itself to compile one module in a process
    // of its own, under CPU-time and address-space bounds (armbench_sandbox::isolate_compilation).
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    if args.get(1).is_some_and(|a| a == armbench::sandbox::WORKER_ARG) {
        return ExitCode::from(armbench::sandbox::compile_worker_main(&args[2..]) as u8);
    }
    // Every module this process judges is compiled in such a worker.
    match armbench::sandbox::CompileWorker::current_exe(armbench::sandbox::CompileBounds::ABI_V1) {
        Ok(worker) => {
            let _ = armbench::sandbox::isolate_compilation(worker);
        }
        Err(e) => {
            eprintln!("armbench: cannot find this program's own path to compile modules in child processes: {e}");
            return ExitCode::from(armbench::exit_code::NOT_JUDGED as u8);
        }
    }
    let result = match Cli::parse().command {
        Command::Judge(args) => commands::judge::run(args),
        Command::Inspect(args) => commands::inspect::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Batch(args) => commands::batch::run(args),
        Command::Merge(args) => commands::merge::run(args),
        Command::BuildController(args) => commands::build_controller::run(args),
        Command::Model(args) => commands::model::run(args),
        Command::Reveal(args) => commands::reveal::run(args),
    };
    match result {
        Ok(code) => ExitCode::from(code as u8),
        Err(e) => {
            // One line: each cause once, sanitised and bounded, never a backtrace.
            eprintln!("armbench: {}", armbench::error_line::error_line(&e));
            ExitCode::from(armbench::exit_code::of_error(&e) as u8)
        }
    }
}
