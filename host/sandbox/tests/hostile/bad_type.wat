;; Syntactically fine, fails validation: `step` returns an i32 where its type says f64.
(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64) (i32.const 0)))
