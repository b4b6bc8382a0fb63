//! `armbench judge --trace-csv RUN=FILE`: one run at every sample, as the loop saw it.

use std::path::{Path, PathBuf};
use std::process::Command;

use armbench::controller::Controller;
use armbench::evaluation::{Judge, JudgeOptions, PlannedRun, Roles};
use armbench::model::ModelId;
use armbench::scenario::{SAMPLE_TIME_S, SAMPLES, TORQUE_LIMIT_NM, sample_index};

const HEADER: &str = "t_s,y_rad,u_nm,z_mm,w_nm,v_nm,gear_deflection_rad";

fn armbench(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_armbench"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let dir =
            std::env::temp_dir().join(format!("armbench-trace-csv-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn file(&self, name: &str) -> String {
        self.0.join(name).to_str().unwrap().to_owned()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The CSV's columns, every number parsed back to its bits.
struct Csv {
    t: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
    z: Vec<f64>,
    w: Vec<f64>,
    v: Vec<f64>,
    gear: Vec<f64>,
}

fn read_csv(path: &str) -> Csv {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER), "{path}: header");
    let mut csv = Csv {
        t: vec![],
        y: vec![],
        u: vec![],
        z: vec![],
        w: vec![],
        v: vec![],
        gear: vec![],
    };
    for (i, line) in lines.enumerate() {
        let values: Vec<f64> = line
            .split(',')
            .map(|x| {
                x.parse()
                    .unwrap_or_else(|e| panic!("{path}: row {i}: {x:?}: {e}"))
            })
            .collect();
        assert_eq!(values.len(), 7, "{path}: row {i}: {line}");
        for (column, value) in [
            &mut csv.t,
            &mut csv.y,
            &mut csv.u,
            &mut csv.z,
            &mut csv.w,
            &mut csv.v,
            &mut csv.gear,
        ]
        .into_iter()
        .zip(values)
        {
            column.push(value);
        }
    }
    assert!(text.ends_with('\n'), "{path}: the last row is a whole line");
    csv
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn the_nominal_run_at_every_sample_is_what_the_loop_saw() {
    let dir = TempDir::new("nominal");
    let (nom, delay, m2) = (
        dir.file("nom.csv"),
        dir.file("delay.csv"),
        dir.file("m2-4.csv"),
    );
    let (code, out, err) = armbench(&[
        "judge",
        "--builtin",
        "pid",
        "--trace-csv",
        &format!("nom={nom}"),
        "--trace-csv",
        &format!("nom.delay_x4={delay}"),
        "--trace-csv",
        &format!("m2.4={m2}"),
    ]);
    assert_eq!(code, armbench::exit_code::VALID, "{err}");
    assert!(out.contains("Verdict: valid"), "the report as usual: {out}");

    let csv = read_csv(&nom);
    assert_eq!(csv.t.len(), SAMPLES);
    for (k, &t) in csv.t.iter().enumerate() {
        assert_eq!(t, k as f64 * SAMPLE_TIME_S, "t at row {k}");
    }
    // The same run judged here, natively (the example PID is the built-in one).
    let judge = Judge::new(JudgeOptions {
        keep_traces: true,
        ..Default::default()
    });
    let run = judge.run(
        &armbench_sdk::ExamplePid::new,
        PlannedRun {
            model: ModelId::Nominal,
            roles: Roles::Both,
        },
    );
    let trace = run.trace.unwrap();
    assert_eq!(bits(&csv.z), bits(&trace.tool_position_mm));
    assert_eq!(bits(&csv.u), bits(&trace.motor_torque_nm));
    assert_eq!(bits(&csv.gear), bits(&trace.gear_deflection_rad));
    // y: 0 before the delay (0.5 ms), then the noisy motor angle one sample earlier.
    let noise = armbench::noise::benchmark_noise();
    assert_eq!(csv.y[0], 0.0);
    for k in 1..SAMPLES {
        assert_eq!(
            csv.y[k].to_bits(),
            (trace.motor_angle_rad[k - 1] + noise[k - 1]).to_bits(),
            "y at row {k}"
        );
    }
    // u is the clamped torque of the controller fed the y column.
    let mut pid = armbench_sdk::ExamplePid::new();
    for (k, (&y, &u)) in csv.y.iter().zip(&csv.u).enumerate() {
        assert_eq!(
            pid.step(y)
                .clamp(-TORQUE_LIMIT_NM, TORQUE_LIMIT_NM)
                .to_bits(),
            u.to_bits(),
            "u at row {k}"
        );
    }
    // w and v on the published schedule (docs/benchmark.md §4).
    let at = |column: &[f64], t: f64| column[sample_index(t)];
    assert_eq!((at(&csv.w, 0.2), at(&csv.v, 0.2)), (0.0, 5.0));
    assert_eq!((at(&csv.w, 0.5), at(&csv.v, 0.5)), (0.0, 0.0));
    assert_eq!((at(&csv.w, 5.2), at(&csv.v, 5.2)), (3.5, 0.0));
    assert_eq!((at(&csv.w, 6.0), at(&csv.w, 24.9995)), (3.5, 3.5));
    assert_eq!((at(&csv.w, 27.2), at(&csv.v, 27.2)), (7.0, -2.0));
    assert_eq!((at(&csv.w, 32.2), at(&csv.v, 32.2)), (11.5, -7.0));
    assert_eq!((at(&csv.w, 55.0), at(&csv.v, 55.0)), (7.0, -7.0));
    // The chirps: 1.5 Nm about the step they ride on, zero at their start.
    assert_eq!(at(&csv.v, 10.5), 0.0);
    let chirp = &csv.v[sample_index(10.5)..sample_index(15.5)];
    let peak = chirp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 1.49 && peak <= 1.5, "{peak}");

    // The delay margin run: nothing arrives for 2 ms (four samples). M2 #4's 0.55 ms: nothing
    // at 0.5 ms, then 0.9 of the record before and 0.1 of the one before that.
    let delayed = read_csv(&delay);
    assert_eq!(delayed.y.len(), SAMPLES);
    assert!(delayed.y[..4].iter().all(|&y| y == 0.0) && delayed.y[4] != 0.0);
    assert_eq!(
        delayed.y[4].to_bits(),
        noise[0].to_bits(),
        "qm is 0 at t = 0"
    );
    let m2 = read_csv(&m2);
    assert_eq!(m2.y.len(), SAMPLES);
    assert_eq!(m2.y[1], 0.0, "0.5 ms < Td = 0.55 ms");
    let m2_4 = ModelId::from_key("m2.4").unwrap();
    assert!((m2_4.parameters().measurement_delay_s - 0.55e-3).abs() < 1e-15);
    let run = judge.run(
        &armbench_sdk::ExamplePid::new,
        PlannedRun {
            model: m2_4,
            roles: Roles::Both,
        },
    );
    let qm = run.trace.unwrap().motor_angle_rad;
    let record = |k: usize| qm[k] + noise[k];
    for k in 2..SAMPLES {
        let expected = 0.9 * record(k - 1) + 0.1 * record(k - 2);
        assert!(
            (m2.y[k] - expected).abs() <= 1e-15 * expected.abs().max(1e-3),
            "y at row {k}"
        );
    }
    assert_eq!(bits(&m2.w), bits(&csv.w));
}

#[test]
fn a_bad_run_name_fails_at_once_in_one_line_naming_it() {
    let dir = TempDir::new("bad");
    let file = dir.file("x.csv");
    for (arg, needle) in [
        (format!("bogus={file}"), "unknown run `bogus`"),
        (format!("m1.11={file}"), "unknown run `m1.11`"),
        (format!("nom@R3={file}"), "unknown controller `R3`"),
        ("nom".to_string(), "expected RUN=FILE"),
        ("nom=".to_string(), "no FILE"),
    ] {
        let (code, out, err) = armbench(&["judge", "--builtin", "pid", "--trace-csv", &arg]);
        assert_eq!(code, armbench::exit_code::NOT_JUDGED, "{arg}: {err}");
        assert!(out.is_empty(), "{arg}: failed before judging: {out}");
        assert!(
            err.contains(needle) && err.trim().lines().count() == 1,
            "{arg}: {err}"
        );
    }
    assert!(!Path::new(&file).exists());
    // Known runs are listed.
    let (_, _, err) = armbench(&["judge", "--builtin", "pid", "--trace-csv", "m3.1=x.csv"]);
    assert!(
        err.contains("(known: nom, nom.gain_x2.5, nom.delay_x4, m1.1,") && err.contains("m2.10)"),
        "{err}"
    );
}

#[test]
fn a_run_the_controller_does_not_do_is_refused_before_judging() {
    let dir = TempDir::new("pair");
    // Two different modules: R1 outputs nothing, R2 its measurement's negative.
    let module = |name: &str, body: &str| {
        let path = dir.file(name);
        std::fs::write(
            &path,
            format!(
                "(module (func (export \"armbench_abi_version\") (result i32) i32.const 1)\n\
                 (func (export \"step\") (param f64) (result f64) {body}))"
            ),
        )
        .unwrap();
        path
    };
    let (r1, r2) = (
        module("r1.wat", "f64.const 0"),
        module("r2.wat", "local.get 0 f64.neg"),
    );
    let file = dir.file("x.csv");
    let (code, out, err) = armbench(&[
        "judge",
        "--r1",
        &r1,
        "--r2",
        &r2,
        "--trace-csv",
        &format!("m1.3@R1={file}"),
    ]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED, "{err}");
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("R1 is not judged on M1 #3") && err.trim().lines().count() == 1,
        "{err}"
    );
}

#[test]
fn an_unwritable_file_exits_3_after_the_report_naming_it() {
    let missing = std::env::temp_dir()
        .join(format!("armbench-no-such-dir-{}", std::process::id()))
        .join("t.csv");
    let missing = missing.to_str().unwrap();
    let (code, out, err) = armbench(&[
        "judge",
        "--builtin",
        "pid",
        "--no-noise",
        "--trace-csv",
        &format!("nom.gain_x2.5={missing}"),
    ]);
    assert_eq!(code, armbench::exit_code::OUTPUT_NOT_WRITTEN, "{err}");
    assert!(
        out.contains("Verdict: valid"),
        "the report is printed first: {out}"
    );
    assert!(
        err.contains("the trace of run nom.gain_x2.5") && err.contains(missing),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn without_noise_y_is_the_delayed_motor_angle_and_a_secret_scenario_is_refused() {
    let dir = TempDir::new("quiet");
    let file = dir.file("nom.csv");
    let (code, _, err) = armbench(&[
        "judge",
        "--builtin",
        "pid",
        "--no-noise",
        "--trace-csv",
        &format!("nom={file}"),
    ]);
    assert_eq!(code, armbench::exit_code::VALID, "{err}");
    let csv = read_csv(&file);
    let judge = Judge::new(JudgeOptions {
        keep_traces: true,
        noise: false,
        ..Default::default()
    });
    let run = judge.run(
        &armbench_sdk::ExamplePid::new,
        PlannedRun {
            model: ModelId::Nominal,
            roles: Roles::Both,
        },
    );
    let qm = run.trace.unwrap().motor_angle_rad;
    for k in 1..SAMPLES {
        assert_eq!(
            csv.y[k].to_bits(),
            (qm[k - 1] + 0.0).to_bits(),
            "y at row {k}"
        );
    }
    // w and v would show the secret schedule's pauses.
    let (code, _, err) = armbench(&[
        "judge",
        "--builtin",
        "pid",
        "--secret",
        "s3cret-s3cret",
        "--trace-csv",
        &format!("nom={file}"),
    ]);
    assert_eq!(code, armbench::exit_code::NOT_JUDGED);
    assert!(
        err.contains("--trace-csv") && err.contains("--secret"),
        "{err}"
    );
}
