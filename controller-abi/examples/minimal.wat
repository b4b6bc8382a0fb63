;; A complete armbench controller, ABI version 1: a proportional controller u = -KP * y.
;; The judge accepts it (`armbench inspect` says "accepted") and judges it, but a proportional
;; controller alone does not meet the benchmark's requirements: it is a template for the ABI,
;; not a controller to hand in (see sample-controllers/pid-wat/pid.wat for the example PID).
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
