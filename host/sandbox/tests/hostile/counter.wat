;; A well-behaved module whose output depends on state kept in a global, in linear memory and
;; in what armbench_init wrote: fresh instances must give identical sequences. The loop makes
;; the fuel of a step vary, so max > mean.
(module
  (memory 1)
  (global $calls (mut i32) (i32.const 0))
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "armbench_init")
    (i32.store (i32.const 0) (i32.const 100)))
  (func (export "step") (param $y f64) (result f64)
    (local $i i32)
    (global.set $calls (i32.add (global.get $calls) (i32.const 1)))
    (i32.store (i32.const 0) (i32.add (i32.load (i32.const 0)) (i32.const 1)))
    ;; (calls mod 7) idle iterations
    (local.set $i (i32.rem_u (global.get $calls) (i32.const 7)))
    (block $done
      (loop $again
        (br_if $done (i32.eqz (local.get $i)))
        (local.set $i (i32.sub (local.get $i) (i32.const 1)))
        (br $again)))
    (f64.add
      (f64.add (f64.convert_i32_u (global.get $calls)) (local.get $y))
      (f64.mul (f64.convert_i32_u (i32.load (i32.const 0))) (f64.const 1000)))))
