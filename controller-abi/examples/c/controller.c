/* controller.c: the organisers' example PID (docs/benchmark.md §7), state in globals.
 * Every floating-point operation is the one of armbench_sdk::ExamplePid, in the same order,
 * so the torques are bit-identical to the judge's built-in PID. */
static double error_sum, derivative, previous_error;

int armbench_abi_version(void) { return 1; }

void armbench_init(void) {
    error_sum = 0.0;
    derivative = 0.0;
    previous_error = 0.0;
}

double step(double y) {
    const double KP = 12.0, KI = 30.0, KD = 1.2, FF = 0.5, TS = 0.5e-3;
    double e = 0.0 - y;
    error_sum += e;
    derivative = FF * derivative + (1.0 - FF) * KD * (e - previous_error) / TS;
    previous_error = e;
    return KP * e + KI * TS * error_sum + derivative;
}
