;; Unbounded, non-tail recursion. The many live f64 values make each frame big, so the stack
;; runs out long before the step's fuel does.
(module
  (func $deeper (param $x f64) (result f64)
    (f64.add
      (f64.add (f64.add (local.get $x) (f64.const 1)) (f64.add (local.get $x) (f64.const 2)))
      (call $deeper (f64.add (local.get $x) (f64.const 1)))))
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param $y f64) (result f64) (call $deeper (local.get $y))))
