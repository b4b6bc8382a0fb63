(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "control") (param f64) (result f64) (local.get 0)))
