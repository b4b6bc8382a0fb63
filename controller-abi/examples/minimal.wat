;; A complete armbench controller, ABI version 1: a proportional controller u = -KP * y.
;; (It passes the judge's checks; it is far from a competitive controller.)
(module
  ;; Required: the ABI version this module was written for.
  (func (export "armbench_abi_version") (result i32)
    i32.const 1)

  ;; Required: one 0.5 ms sample. $y is the delayed, noisy motor angle in rad (the reference
  ;; is 0); the result is the motor torque in Nm, which the judge clamps to +-20 Nm.
  (func (export "step") (param $y f64) (result f64)
    ;; e = 0 - y, u = KP * e with KP = 12 Nm/rad
    (f64.mul
      (f64.const 12.0)
      (f64.sub (f64.const 0.0) (local.get $y)))))
