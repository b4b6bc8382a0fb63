;; y == 0: a NaN constant with a payload and the sign bit set (no arithmetic, so the engine's
;; canonicalisation does not touch it); otherwise 0/0 computed at run time (x86 gives the
;; negative "default NaN" 0xfff8...).
(module
  (func (export "armbench_abi_version") (result i32) (i32.const 1))
  (func (export "step") (param $y f64) (result f64)
    (if (result f64) (f64.eq (local.get $y) (f64.const 0))
      (then (f64.const -nan:0x4))
      (else (f64.div (f64.sub (local.get $y) (local.get $y))
                     (f64.sub (local.get $y) (local.get $y)))))))
