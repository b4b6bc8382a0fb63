//! Modules within every structural limit that are still slow to turn into machine code, made
//! in the tests rather than committed (they are megabytes).

/// The text parser's quadratic case: `depth` nested named blocks and as many `br`s to the
/// outermost from inside (80 000 of each: 1.8 MB, about 6 s to parse).
pub fn label_search(depth: usize) -> String {
    let mut wat = String::from(
        "(module (func (export \"armbench_abi_version\") (result i32) (i32.const 1)) (func (export \"step\") (param f64) (result f64)",
    );
    for i in 0..depth {
        wat.push_str(&format!("(block $b{i} "));
    }
    wat.push_str(&"br $b0\n".repeat(depth));
    wat.push_str(&")".repeat(depth));
    wat.push_str(" local.get 0))");
    wat
}

/// `functions` functions of `calls` plain `call`s each: the slowest code to compile per byte
/// that the structural limits let through (4 × 120 000: 960 kB, about 6 s and 420 MB).
pub fn calls(functions: usize, calls: usize) -> String {
    let mut wat = String::from(
        "(module (func $f) (func (export \"armbench_abi_version\") (result i32) (i32.const 1))\n",
    );
    for _ in 0..functions {
        wat.push_str("(func ");
        wat.push_str(&"call $f ".repeat(calls));
        wat.push_str(")\n");
    }
    wat.push_str("(func (export \"step\") (param f64) (result f64) (local.get 0)))");
    wat
}
