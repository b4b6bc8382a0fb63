;; 33 pages of 64 KiB: one page over the 2 MiB cap before any code runs.
(module
  (memory 33)
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64) (f64.const 0)))
