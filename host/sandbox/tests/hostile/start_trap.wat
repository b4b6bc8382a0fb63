;; The start function traps: the module cannot even be instantiated.
(module
  (func $start (unreachable))
  (start $start)
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64) (f64.const 0)))
