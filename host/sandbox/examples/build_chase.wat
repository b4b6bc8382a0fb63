;; A random cycle through the 16 MiB in 64-byte lines (Sattolo's shuffle), so each load of
  ;; the chase misses the caches and, mostly, the TLB.
  (func $build_chase (local $i i32) (local $j i32) (local $r i32) (local $t i32)
    (local.set $i (i32.const 0))
    (loop $fill
      (i32.store (i32.shl (local.get $i) (i32.const 6)) (i32.shl (local.get $i) (i32.const 6)))
      (local.set $i (i32.add (local.get $i) (i32.const 1)))
      (br_if $fill (i32.lt_u (local.get $i) (i32.const 262144))))
    (local.set $i (i32.const 262143))
    (local.set $r (i32.const 12345))
    (loop $shuffle
      (local.set $r (i32.add (i32.mul (local.get $r) (i32.const 1103515245)) (i32.const 12345)))
      (local.set $j (i32.rem_u (i32.shr_u (local.get $r) (i32.const 4)) (local.get $i)))
      (local.set $t (i32.load (i32.shl (local.get $i) (i32.const 6))))
      (i32.store (i32.shl (local.get $i) (i32.const 6)) (i32.load (i32.shl (local.get $j) (i32.const 6))))
      (i32.store (i32.shl (local.get $j) (i32.const 6)) (local.get $t))
      (local.set $i (i32.sub (local.get $i) (i32.const 1)))
      (br_if $shuffle (local.get $i))))
