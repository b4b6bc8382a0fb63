;; A random cycle through the whole memory in 64-byte lines (Sattolo's shuffle), so each load
  ;; of the chase misses the caches and, mostly, the TLB.
  (func $build_chase (local $i i32) (local $j i32) (local $r i32) (local $t i32) (local $lines i32)
    ;; 1024 lines of 64 bytes a 64 KiB page.
    (local.set $lines (i32.shl (memory.size) (i32.const 10)))
    (local.set $i (i32.const 0))
    (loop $fill
      (i32.store (i32.shl (local.get $i) (i32.const 6)) (i32.shl (local.get $i) (i32.const 6)))
      (local.set $i (i32.add (local.get $i) (i32.const 1)))
      (br_if $fill (i32.lt_u (local.get $i) (local.get $lines))))
    (local.set $i (i32.sub (local.get $lines) (i32.const 1)))
    (local.set $r (i32.const 12345))
    (loop $shuffle
      (local.set $r (i32.add (i32.mul (local.get $r) (i32.const 1103515245)) (i32.const 12345)))
      (local.set $j (i32.rem_u (i32.shr_u (local.get $r) (i32.const 4)) (local.get $i)))
      (local.set $t (i32.load (i32.shl (local.get $i) (i32.const 6))))
      (i32.store (i32.shl (local.get $i) (i32.const 6)) (i32.load (i32.shl (local.get $j) (i32.const 6))))
      (i32.store (i32.shl (local.get $j) (i32.const 6)) (local.get $t))
      (local.set $i (i32.sub (local.get $i) (i32.const 1)))
      (br_if $shuffle (local.get $i))))
