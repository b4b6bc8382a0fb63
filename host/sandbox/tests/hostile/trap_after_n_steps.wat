;; Works for 5 steps, then divides by zero on the 6th.
(module
  (global $calls (mut i32) (i32.const 0))
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64)
    (global.set $calls (i32.add (global.get $calls) (i32.const 1)))
    (drop (i32.div_u (i32.const 1) (i32.sub (i32.const 6) (global.get $calls))))
    (f64.const 0.5)))
