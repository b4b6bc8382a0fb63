//! The module, written in the WebAssembly binary format directly.
//!
//! Layout: two types (`() -> i32`, `(f64) -> f64`), two functions, one mutable `f64` global per
//! state (initial value `+0.0`), two exports. No imports, no memory, no table, no start
//! function. `step` is straight-line code: no branches, no calls, so its fuel is the same on
//! every sample (about `4(n + 1)² + 3n` units for `n` states: 16 900 at 64).
//!
//! Every coefficient goes in as `f64.const` with its eight bytes copied from the `f64`, so the
//! module holds exactly the numbers the document was read into: nothing passes through text.

use armbench_controller_abi::{ABI_VERSION, ABI_VERSION_EXPORT, STEP_EXPORT};

use crate::{Input, LinearController};

const MAGIC_AND_VERSION: [u8; 8] = [0x00, 0x61, 0x73, 0x6d, 0x01, 0x00, 0x00, 0x00];

const SECTION_TYPE: u8 = 1;
const SECTION_FUNCTION: u8 = 3;
const SECTION_GLOBAL: u8 = 6;
const SECTION_EXPORT: u8 = 7;
const SECTION_CODE: u8 = 10;

const TYPE_FUNC: u8 = 0x60;
const I32: u8 = 0x7f;
const F64: u8 = 0x7c;
const MUTABLE: u8 = 0x01;
const EXPORT_FUNC: u8 = 0x00;

const END: u8 = 0x0b;
const SELECT: u8 = 0x1b;
const LOCAL_GET: u8 = 0x20;
const LOCAL_SET: u8 = 0x21;
const GLOBAL_GET: u8 = 0x23;
const GLOBAL_SET: u8 = 0x24;
const I32_CONST: u8 = 0x41;
const F64_CONST: u8 = 0x44;
const F64_LT: u8 = 0x63;
const F64_GT: u8 = 0x64;
const F64_ADD: u8 = 0xa0;
const F64_SUB: u8 = 0xa1;
const F64_MUL: u8 = 0xa2;

/// The module for `k` (see the crate documentation for the arithmetic).
pub(crate) fn encode(k: &LinearController) -> Vec<u8> {
    let n = k.order();
    let mut out = MAGIC_AND_VERSION.to_vec();

    // Types: 0 = () -> i32 (armbench_abi_version), 1 = (f64) -> f64 (step).
    let mut types = Vec::new();
    uleb(&mut types, 2);
    types.extend([TYPE_FUNC, 0, 1, I32]);
    types.extend([TYPE_FUNC, 1, F64, 1, F64]);
    section(&mut out, SECTION_TYPE, &types);

    // Functions: 0 has type 0, 1 has type 1.
    section(&mut out, SECTION_FUNCTION, &[2, 0, 1]);

    // Globals: the state, mutable f64 from +0.0.
    if n > 0 {
        let mut globals = Vec::new();
        uleb(&mut globals, n as u64);
        for _ in 0..n {
            globals.extend([F64, MUTABLE]);
            f64_const(&mut globals, 0.0);
            globals.push(END);
        }
        section(&mut out, SECTION_GLOBAL, &globals);
    }

    let mut exports = Vec::new();
    uleb(&mut exports, 2);
    for (name, index) in [(ABI_VERSION_EXPORT, 0), (STEP_EXPORT, 1)] {
        uleb(&mut exports, name.len() as u64);
        exports.extend(name.as_bytes());
        exports.push(EXPORT_FUNC);
        uleb(&mut exports, index);
    }
    section(&mut out, SECTION_EXPORT, &exports);

    let mut code = Vec::new();
    uleb(&mut code, 2);
    let mut version = vec![0]; // no locals
    version.push(I32_CONST);
    sleb(&mut version, ABI_VERSION.into());
    version.push(END);
    body(&mut code, &version);
    body(&mut code, &step_body(k));
    section(&mut out, SECTION_CODE, &code);
    out
}

/// `step`'s body. Locals: 0 = the parameter (overwritten by v = 0 - y for an error input),
/// 1 = u (`u_raw` with an anti-windup), 2 .. 2+n = the next state; with an anti-windup also
/// 2+n = the clamped u and 3+n = their difference (without one, the body is what it was before
/// the anti-windup existed, byte for byte).
fn step_body(k: &LinearController) -> Vec<u8> {
    let Some(gain) = &k.anti_windup_gain else { return plain_step_body(k) };
    let (lo, hi) = k.output_limits_nm.expect("an anti-windup comes with a clamp");
    let n = k.order();
    const V: u64 = 0;
    const U_RAW: u64 = 1;
    let next = |i: usize| 2 + i as u64;
    let clamped = 2 + n as u64;
    let difference = 3 + n as u64;
    let mut f = Vec::new();
    uleb(&mut f, 1); // one run of locals
    uleb(&mut f, 3 + n as u64);
    f.push(F64);

    if k.input == Input::Error {
        f64_const(&mut f, 0.0);
        op_index(&mut f, LOCAL_GET, V);
        f.push(F64_SUB);
        op_index(&mut f, LOCAL_SET, V);
    }
    dot(&mut f, &k.c, k.d);
    op_index(&mut f, LOCAL_SET, U_RAW);
    clamp(&mut f, U_RAW, lo, hi);
    op_index(&mut f, LOCAL_SET, clamped);
    op_index(&mut f, LOCAL_GET, clamped);
    op_index(&mut f, LOCAL_GET, U_RAW);
    f.push(F64_SUB);
    op_index(&mut f, LOCAL_SET, difference);
    for i in 0..n {
        dot(&mut f, &k.a[i * n..(i + 1) * n], k.b[i]);
        f64_const(&mut f, gain[i]);
        op_index(&mut f, LOCAL_GET, difference);
        f.push(F64_MUL);
        f.push(F64_ADD);
        op_index(&mut f, LOCAL_SET, next(i));
    }
    for i in 0..n {
        op_index(&mut f, LOCAL_GET, next(i));
        op_index(&mut f, GLOBAL_SET, i as u64);
    }
    op_index(&mut f, LOCAL_GET, clamped);
    f.push(END);
    f
}

/// Leaves `local u` clamped to `[lo, hi]` on the stack: `u < lo ? lo : (u > hi ? hi : u)`
/// (`select(a, b, c)` is `c ? a : b`).
fn clamp(f: &mut Vec<u8>, u: u64, lo: f64, hi: f64) {
    f64_const(f, lo);
    f64_const(f, hi);
    op_index(f, LOCAL_GET, u);
    op_index(f, LOCAL_GET, u);
    f64_const(f, hi);
    f.push(F64_GT);
    f.push(SELECT);
    op_index(f, LOCAL_GET, u);
    f64_const(f, lo);
    f.push(F64_LT);
    f.push(SELECT);
}

/// `step`'s body without an anti-windup.
fn plain_step_body(k: &LinearController) -> Vec<u8> {
    let n = k.order();
    const V: u64 = 0;
    const U: u64 = 1;
    let next = |i: usize| 2 + i as u64;
    let mut f = Vec::new();
    uleb(&mut f, 1); // one run of locals
    uleb(&mut f, 1 + n as u64);
    f.push(F64);

    if k.input == Input::Error {
        f64_const(&mut f, 0.0);
        op_index(&mut f, LOCAL_GET, V);
        f.push(F64_SUB);
        op_index(&mut f, LOCAL_SET, V);
    }
    dot(&mut f, &k.c, k.d);
    op_index(&mut f, LOCAL_SET, U);
    for i in 0..n {
        dot(&mut f, &k.a[i * n..(i + 1) * n], k.b[i]);
        op_index(&mut f, LOCAL_SET, next(i));
    }
    for i in 0..n {
        op_index(&mut f, LOCAL_GET, next(i));
        op_index(&mut f, GLOBAL_SET, i as u64);
    }
    match k.output_limits_nm {
        None => op_index(&mut f, LOCAL_GET, U),
        Some((lo, hi)) => clamp(&mut f, U, lo, hi),
    }
    f.push(END);
    f
}

/// Leaves `((row₀·x₀ + row₁·x₁) + …) + g·v` on the stack (`g·v` for an empty row), with the
/// state read from the globals.
fn dot(f: &mut Vec<u8>, row: &[f64], g: f64) {
    for (j, &r) in row.iter().enumerate() {
        f64_const(f, r);
        op_index(f, GLOBAL_GET, j as u64);
        f.push(F64_MUL);
        if j > 0 {
            f.push(F64_ADD);
        }
    }
    f64_const(f, g);
    op_index(f, LOCAL_GET, 0);
    f.push(F64_MUL);
    if !row.is_empty() {
        f.push(F64_ADD);
    }
}

fn op_index(f: &mut Vec<u8>, op: u8, index: u64) {
    f.push(op);
    uleb(f, index);
}

fn f64_const(f: &mut Vec<u8>, v: f64) {
    f.push(F64_CONST);
    f.extend(v.to_le_bytes());
}

fn body(code: &mut Vec<u8>, body: &[u8]) {
    uleb(code, body.len() as u64);
    code.extend(body);
}

fn section(out: &mut Vec<u8>, id: u8, payload: &[u8]) {
    out.push(id);
    uleb(out, payload.len() as u64);
    out.extend(payload);
}

fn uleb(out: &mut Vec<u8>, mut v: u64) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

fn sleb(out: &mut Vec<u8>, mut v: i64) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        let done = (v == 0 && byte & 0x40 == 0) || (v == -1 && byte & 0x40 != 0);
        if done {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leb128_of_edge_values() {
        let u = |v| {
            let mut o = Vec::new();
            uleb(&mut o, v);
            o
        };
        let s = |v| {
            let mut o = Vec::new();
            sleb(&mut o, v);
            o
        };
        assert_eq!(u(0), [0]);
        assert_eq!(u(127), [0x7f]);
        assert_eq!(u(128), [0x80, 0x01]);
        assert_eq!(u(624_485), [0xe5, 0x8e, 0x26]);
        assert_eq!(s(1), [0x01]);
        assert_eq!(s(63), [0x3f]);
        assert_eq!(s(64), [0xc0, 0x00]);
        assert_eq!(s(-1), [0x7f]);
        assert_eq!(s(-64), [0x40]);
        assert_eq!(s(-65), [0xbf, 0x7f]);
    }
}
