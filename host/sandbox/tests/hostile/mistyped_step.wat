;; `step` on integers: a C controller compiled with the wrong prototype.
(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param i32) (result i32) (local.get 0)))
