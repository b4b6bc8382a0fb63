;; Grows memory a page at a time until memory.grow fails, then traps: if the judge merely
;; refused the growth, the verdict would be that trap instead of the memory cap.
(module
  (memory 1)
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param f64) (result f64)
    (loop $grow
      (br_if $grow (i32.ne (memory.grow (i32.const 1)) (i32.const -1))))
    (unreachable)))
