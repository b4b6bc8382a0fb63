(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func $step (export "step") (param f64) (result f64) (unreachable)))
