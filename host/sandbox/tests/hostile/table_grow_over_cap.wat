(module
  (table $t 10 funcref)
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64)
    (drop (table.grow $t (ref.null func) (i32.const 20000)))
    (f64.const 0)))
