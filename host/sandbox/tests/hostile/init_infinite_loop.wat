(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "armbench_init") (loop $forever (br $forever)))
  (func (export "step") (param f64) (result f64) (f64.const 0)))
