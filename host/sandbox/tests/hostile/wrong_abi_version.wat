(module
  (func (export "armbench_abi_version") (result i32) (i32.const 2))
  (func (export "step") (param f64) (result f64) (f64.const 0)))
