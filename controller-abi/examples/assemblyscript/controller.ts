// controller.ts: the organisers' example PID (docs/benchmark.md §7), state in globals.
// Every floating-point operation is the one of armbench_sdk::ExamplePid, in the same order,
// so the torques are bit-identical to the judge's built-in PID.
const KP: f64 = 12.0;
const KI: f64 = 30.0;
const KD: f64 = 1.2;
const FF: f64 = 0.5;
const TS: f64 = 0.5e-3;

let error_sum: f64 = 0.0;
let derivative: f64 = 0.0;
let previous_error: f64 = 0.0;

export function armbench_abi_version(): i32 {
  return 1;
}

export function armbench_init(): void {
  error_sum = 0.0;
  derivative = 0.0;
  previous_error = 0.0;
}

export function step(y: f64): f64 {
  const e: f64 = 0.0 - y;
  error_sum += e;
  derivative = FF * derivative + (1.0 - FF) * KD * (e - previous_error) / TS;
  previous_error = e;
  return KP * e + KI * TS * error_sum + derivative;
}
