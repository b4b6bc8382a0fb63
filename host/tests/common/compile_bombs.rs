//! Modules within every structural limit that are still slow to turn into machine code, made
//! in the tests rather than committed (they are megabytes).

/// The text parser's quadratic case: `depth` nested named blocks and `branches` `br`s to the
/// outermost from inside (80 000 of each: 1.8 MB, about 6 s to parse; the text's nesting limit
/// refuses it before parsing).
pub fn label_search(depth: usize, branches: usize) -> String {
    let mut wat = String::from(
        "(module (func (export \"armbench_abi_version\") (result i32) (i32.const 1)) (func (export \"step\") (param f64) (result f64)",
    );
    for i in 0..depth {
        wat.push_str(&format!("(block $b{i} "));
    }
    wat.push_str(&"br $b0\n".repeat(branches));
    wat.push_str(&")".repeat(depth));
    wat.push_str(" local.get 0))");
    wat
}

/// `functions` functions of `operations` `f64` multiplications each over 100 locals (7 bytes an
/// operation): the slowest code to compile per byte that the structural limits let through
/// (4 × 36 000: 1 MB, about 5–7 s and 230 MB). Its `step` is `u = y`.
pub fn arithmetic(functions: usize, operations: usize) -> String {
    let mut wat = String::from(
        "(module (func (export \"armbench_abi_version\") (result i32) (i32.const 1))\n",
    );
    for _ in 0..functions {
        // Returning a local keeps the chain of multiplications that leads to it alive.
        wat.push_str("(func (result f64) (local");
        wat.push_str(&" f64".repeat(100));
        wat.push(')');
        for k in 0..operations {
            let (a, b, c) = (k % 100, (k * 7 + 3) % 100, (k * 13 + 5) % 100);
            wat.push_str(&format!(
                " local.get {a} local.get {b} f64.mul local.set {c}"
            ));
        }
        wat.push_str(" local.get 0)\n");
    }
    wat.push_str("(func (export \"step\") (param f64) (result f64) (local.get 0)))");
    wat
}
