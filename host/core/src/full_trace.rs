//! One run's signals at every sample, as the loop saw them (for `armbench judge --trace-csv`):
//! the measurement the controller was given, its clamped torque, the tool position, both
//! disturbance torques and the gear deflection. Rebuilt from the run's [`Trace`] and what the
//! run shared with every other (its model's delay, the noise sequence, the schedule), so a run
//! keeps no more than it does for scoring.

use crate::closed_loop::{MeasurementDelay, Trace};
use crate::model::PlantParameters;
use crate::scenario::{motor_disturbance, sample_time_s, tool_disturbance};
use crate::schedule::{IntervalSource, Schedule};

/// The signals of one sample `k` of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow {
    /// The run's time t_k, s (on a schedule with pauses, the run's clock, not the benchmark's).
    pub t_s: f64,
    /// The delayed noisy measurement the controller was given at t_k, rad (bit for bit).
    pub y_rad: f64,
    /// The clamped torque held over [t_k, t_k+1), Nm (before the loop gain).
    pub u_nm: f64,
    /// The tool position z at t_k, mm.
    pub z_mm: f64,
    /// The motor disturbance torque w at t_k, Nm.
    pub w_nm: f64,
    /// The tool disturbance torque v at t_k, Nm.
    pub v_nm: f64,
    /// The gear deflection `qm - qa1` at t_k, rad.
    pub gear_deflection_rad: f64,
}

/// The rows of a run: one per sample at which the loop closed (every sample of a run that
/// completed; up to the last torque the controller gave in one that did not).
///
/// `parameters` are the run's model (its measurement delay), `noise_rad` the sequence the run
/// was given (`None` with the noise off), `schedule` the run's timeline. A pause repeats the
/// disturbances of the interval before its event, so w and v are constant there.
pub fn rows(
    trace: &Trace,
    parameters: &PlantParameters,
    noise_rad: Option<&[f64]>,
    schedule: &Schedule,
) -> Vec<TraceRow> {
    let delay = MeasurementDelay::new(parameters.measurement_delay_s);
    let n = trace.motor_torque_nm.len().min(trace.len());
    // The records exactly as the loop made them: `qm + noise`, and `qm + 0.0` without noise.
    let records: Vec<f64> = trace.motor_angle_rad[..n]
        .iter()
        .enumerate()
        .map(|(k, qm)| qm + noise_rad.map_or(0.0, |e| e[k]))
        .collect();
    let (w, v) = (motor_disturbance(), tool_disturbance());
    (0..n)
        .map(|k| {
            let (w_nm, v_nm) = match schedule.interval_source(k) {
                IntervalSource::Benchmark(m) => {
                    (w.torque_nm(sample_time_s(m)), v.torque_nm(sample_time_s(m)))
                }
                IntervalSource::Rest => (0.0, 0.0),
            };
            TraceRow {
                t_s: sample_time_s(k),
                y_rad: delay.read(&records, k),
                u_nm: trace.motor_torque_nm[k],
                z_mm: trace.tool_position_mm[k],
                w_nm,
                v_nm,
                gear_deflection_rad: trace.gear_deflection_rad[k],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::{self, Integration, LoopSetup, RunEnd};
    use crate::controller::{ControllerFault, FallibleController};
    use crate::model::{ModelId, ModelSet};
    use crate::scenario::{
        HeldDisturbanceTable, SAMPLE_TIME_S, SAMPLES, TORQUE_LIMIT_NM, sample_index,
    };
    use crate::schedule::Pause;

    /// A controller that writes down every measurement it is given and every torque it asks.
    struct Recording<C> {
        inner: C,
        seen_y: Vec<f64>,
        asked_u: Vec<f64>,
    }

    impl<C: FallibleController> FallibleController for Recording<C> {
        fn try_step(&mut self, y: f64) -> Result<f64, ControllerFault> {
            self.seen_y.push(y);
            let u = self.inner.try_step(y)?;
            self.asked_u.push(u);
            Ok(u)
        }
    }

    /// The example PID asking for 40 Nm every 10 000th step, so that the clamp is tested too.
    struct Kicked {
        pid: armbench_sdk::ExamplePid,
        steps: usize,
    }

    impl FallibleController for Kicked {
        fn try_step(&mut self, y: f64) -> Result<f64, ControllerFault> {
            self.steps += 1;
            let u = self.pid.try_step(y)?;
            Ok(if self.steps.is_multiple_of(10_000) {
                40.0
            } else {
                u
            })
        }
    }

    fn simulate(
        parameters: &PlantParameters,
        noise: Option<&[f64]>,
        schedule: &Schedule,
    ) -> (closed_loop::RunRecord, Recording<Kicked>) {
        let table = HeldDisturbanceTable::for_schedule(schedule);
        let mut controller = Recording {
            inner: Kicked {
                pid: armbench_sdk::ExamplePid::new(),
                steps: 0,
            },
            seen_y: vec![],
            asked_u: vec![],
        };
        let setup = LoopSetup {
            integration: Integration::Exact(&table),
            noise_rad: noise,
        };
        let record = closed_loop::simulate(parameters, &mut controller, setup);
        (record, controller)
    }

    /// y is what the loop handed the controller, to the bit, on models with whole and
    /// fractional delays, with and without noise, on the standard schedule and with pauses.
    #[test]
    fn y_is_bit_for_bit_what_the_controller_was_given() {
        let paused = Schedule::with_pauses([
            Pause {
                before: 0,
                samples: 5,
            },
            Pause {
                before: sample_index(25.0),
                samples: 1_234,
            },
        ])
        .unwrap();
        let models = [
            ModelId::Nominal,
            ModelId::DelayMargin,
            ModelId::all_of(ModelSet::M2)[3],
        ];
        for (model, schedule) in models
            .iter()
            .zip([Schedule::standard(), paused.clone(), paused])
        {
            let parameters = model.parameters();
            let noise = schedule.noise_rad(crate::noise::BENCHMARK_SEED);
            for noise in [Some(&noise[..]), None] {
                let (record, controller) = simulate(&parameters, noise, &schedule);
                assert_eq!(record.end, RunEnd::Completed, "{model}");
                let rows = rows(&record.trace, &parameters, noise, &schedule);
                assert_eq!(rows.len(), schedule.samples());
                assert_eq!(controller.seen_y.len(), rows.len());
                for (k, (row, &y)) in rows.iter().zip(&controller.seen_y).enumerate() {
                    assert_eq!(
                        row.y_rad.to_bits(),
                        y.to_bits(),
                        "{model}, noise {}, sample {k}",
                        noise.is_some()
                    );
                    let clamped = controller.asked_u[k].clamp(-TORQUE_LIMIT_NM, TORQUE_LIMIT_NM);
                    assert_eq!(row.u_nm.to_bits(), clamped.to_bits(), "{model}, sample {k}");
                }
                assert!(
                    rows.iter().any(|r| r.u_nm.abs() == TORQUE_LIMIT_NM),
                    "{model}: the clamp was hit"
                );
                // Nothing has arrived before t = Td; then the noisy record of t_0 does.
                let first = (parameters.measurement_delay_s / SAMPLE_TIME_S - 1e-9).ceil() as usize;
                assert!(rows[..first].iter().all(|r| r.y_rad == 0.0), "{model}");
                if noise.is_some() {
                    assert_ne!(rows[first].y_rad, 0.0, "{model}");
                }
            }
        }
    }

    #[test]
    fn the_disturbances_follow_the_schedule_and_pause_at_their_last_value() {
        let trace = |n: usize| Trace {
            tool_position_mm: vec![0.0; n],
            motor_torque_nm: vec![0.0; n],
            motor_angle_rad: vec![0.0; n],
            gear_deflection_rad: vec![0.0; n],
        };
        let p = ModelId::Nominal.parameters();
        let standard = rows(&trace(SAMPLES), &p, None, &Schedule::standard());
        let at = |t: f64| standard[sample_index(t)];
        assert_eq!((at(0.2).w_nm, at(0.2).v_nm), (0.0, 5.0));
        assert_eq!((at(5.2).w_nm, at(5.2).v_nm), (3.5, 0.0));
        assert_eq!((at(32.2).w_nm, at(32.2).v_nm), (11.5, -7.0));
        assert_eq!(at(55.0).t_s, 55.0);
        let (w, v) = (motor_disturbance(), tool_disturbance());
        for row in &standard {
            assert_eq!(
                (row.w_nm, row.v_nm),
                (w.torque_nm(row.t_s), v.torque_nm(row.t_s))
            );
        }
        let schedule = Schedule::with_pauses([
            Pause {
                before: 0,
                samples: 3,
            },
            Pause {
                before: sample_index(5.0),
                samples: 7,
            },
        ])
        .unwrap();
        let paused = rows(&trace(schedule.samples()), &p, None, &schedule);
        assert_eq!(paused.len(), SAMPLES + 10);
        // Before the first event: nothing, not even the tool pulse that starts at 0 s.
        assert!(paused[..3].iter().all(|r| (r.w_nm, r.v_nm) == (0.0, 0.0)));
        assert_eq!(paused[3].v_nm, 5.0);
        for m in (0..SAMPLES).step_by(97) {
            let row = paused[schedule.run_index(m)];
            assert_eq!(
                (row.w_nm, row.v_nm),
                (standard[m].w_nm, standard[m].v_nm),
                "benchmark sample {m}"
            );
        }
        // The pause before the motor pulse at 5 s holds the quiet value before it, then the pulse.
        let pulse = schedule.run_index(sample_index(5.0));
        assert!(paused[pulse - 8..pulse].iter().all(|r| r.w_nm == 0.0));
        assert_eq!(paused[pulse].w_nm, 3.5);
        assert_eq!(paused[pulse].t_s, sample_time_s(sample_index(5.0) + 10));
    }

    #[test]
    fn a_run_that_did_not_complete_has_the_samples_at_which_the_loop_closed() {
        // The controller failed at sample 4: z was logged, no torque came back.
        let trace = Trace {
            tool_position_mm: vec![1.0; 5],
            motor_torque_nm: vec![2.0; 4],
            motor_angle_rad: vec![0.5; 5],
            gear_deflection_rad: vec![0.1; 5],
        };
        let rows = rows(
            &trace,
            &ModelId::Nominal.parameters(),
            None,
            &Schedule::standard(),
        );
        assert_eq!(rows.len(), 4);
        assert_eq!(rows[0].y_rad, 0.0);
        assert_eq!(rows[3].y_rad, 0.5);
        assert_eq!(
            (rows[3].u_nm, rows[3].z_mm, rows[3].gear_deflection_rad),
            (2.0, 1.0, 0.1)
        );
    }
}
