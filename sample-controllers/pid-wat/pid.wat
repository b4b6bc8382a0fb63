;; The organisers' example PID (benchmark SPEC §7), written by hand in WebAssembly text.
;;
;;   e_k = 0 - y_k
;;   S_k = S_(k-1) + e_k
;;   D_k = FF D_(k-1) + (1 - FF) KD (e_k - e_(k-1)) / TS
;;   u_k = KP e_k + KI TS S_k + D_k
;;
;; KP = 12, KI = 30, KD = 1.2, FF = 0.5, TS = 0.5e-3, every state zero at the start.
;;
;; Every floating-point operation is the one armbench-sdk's ExamplePid
;; (sdk/src/example_pid.rs) performs, in the same order and with the same operands, so the
;; torques are bit-identical to the judge's built-in PID. In Rust, `a * b * c / d` is
;; `((a * b) * c) / d` and `a + b + c` is `(a + b) + c`; the products of constants
;; ((1 - FF) KD and KI TS) are computed here at run time exactly as Rust computes them, so
;; whether a compiler folds them or not, the result is the same double.
(module
  ;; The three states of ExamplePid.
  (global $error_sum (mut f64) (f64.const 0))
  (global $derivative (mut f64) (f64.const 0))
  (global $previous_error (mut f64) (f64.const 0))

  (func (export "armbench_abi_version") (result i32)
    i32.const 1)

  ;; Called by the judge once per run before the first step. A fresh instance already has
  ;; every state at zero; resetting here also makes the module correct under a host that
  ;; reuses an instance.
  (func (export "armbench_init")
    (global.set $error_sum (f64.const 0))
    (global.set $derivative (f64.const 0))
    (global.set $previous_error (f64.const 0)))

  (func (export "step") (param $y f64) (result f64)
    (local $e f64)
    ;; let e = 0.0 - y;
    (local.set $e (f64.sub (f64.const 0) (local.get $y)))
    ;; self.error_sum += e;
    (global.set $error_sum (f64.add (global.get $error_sum) (local.get $e)))
    ;; self.derivative = FF * self.derivative
    ;;     + (1.0 - FF) * KD * (e - self.previous_error) / TS;
    (global.set $derivative
      (f64.add
        (f64.mul (f64.const 0.5) (global.get $derivative))
        (f64.div
          (f64.mul
            (f64.mul (f64.sub (f64.const 1) (f64.const 0.5)) (f64.const 1.2))
            (f64.sub (local.get $e) (global.get $previous_error)))
          (f64.const 0.5e-3))))
    ;; self.previous_error = e;
    (global.set $previous_error (local.get $e))
    ;; KP * e + KI * TS * self.error_sum + self.derivative
    (f64.add
      (f64.add
        (f64.mul (f64.const 12) (local.get $e))
        (f64.mul (f64.mul (f64.const 30) (f64.const 0.5e-3)) (global.get $error_sum)))
      (global.get $derivative))))
