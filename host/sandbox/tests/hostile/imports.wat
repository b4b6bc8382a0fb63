;; Asks the host for a print function: the ABI allows no imports at all.
(module
  (import "env" "print" (func $print (param f64)))
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param $y f64) (result f64)
    (call $print (local.get $y))
    (f64.const 0)))
