//! The module, in the WebAssembly binary format, written with `wasm-encoder` (the Bytecode
//! Alliance's encoder, which wasmtime itself builds on): sections, opcodes and LEB128 come
//! from it; what is left here is the controller's instructions.
//!
//! Layout: two types (`() -> i32`, `(f64) -> f64`), two functions, one mutable `f64` global per
//! state (initial value `+0.0`), two exports. No imports, no memory, no table, no start
//! function. `step` is straight-line code: no branches, no calls, so its fuel is the same on
//! every sample (about `4(n + 1)² + 3n` units for `n` states: 16 900 at 64).
//!
//! Every coefficient goes in as `f64.const` with its bit pattern copied from the `f64`
//! ([`Ieee64`]), so the module holds exactly the numbers the document was read into: nothing
//! passes through text.

use armbench_controller_abi::{ABI_VERSION, ABI_VERSION_EXPORT, STEP_EXPORT};
use wasm_encoder::{
    CodeSection, ConstExpr, ExportKind, ExportSection, Function, FunctionSection, GlobalSection, GlobalType, Ieee64,
    InstructionSink, Module, TypeSection, ValType,
};

use crate::{Input, LinearController};

const ABI_VERSION_TYPE: u32 = 0;
const STEP_TYPE: u32 = 1;
const ABI_VERSION_FUNCTION: u32 = 0;
const STEP_FUNCTION: u32 = 1;

/// `step`'s parameter, the measured `y`; overwritten by `v = 0 − y` for an error input.
const V: u32 = 0;

/// The module for `k` (see the crate documentation for the arithmetic).
pub(crate) fn encode(k: &LinearController) -> Vec<u8> {
    let n = k.order();
    let mut module = Module::new();

    let mut types = TypeSection::new();
    types.ty().function([], [ValType::I32]);
    types.ty().function([ValType::F64], [ValType::F64]);
    module.section(&types);

    let mut functions = FunctionSection::new();
    functions.function(ABI_VERSION_TYPE);
    functions.function(STEP_TYPE);
    module.section(&functions);

    // The state, mutable f64 from +0.0. A module without state has no global section at all
    // (an empty one would be legal, but would change the bytes of order-0 modules).
    if n > 0 {
        let mut globals = GlobalSection::new();
        let state = GlobalType { val_type: ValType::F64, mutable: true, shared: false };
        for _ in 0..n {
            globals.global(state, &ConstExpr::f64_const(Ieee64::from(0.0)));
        }
        module.section(&globals);
    }

    let mut exports = ExportSection::new();
    exports.export(ABI_VERSION_EXPORT, ExportKind::Func, ABI_VERSION_FUNCTION);
    exports.export(STEP_EXPORT, ExportKind::Func, STEP_FUNCTION);
    module.section(&exports);

    let mut version = Function::new([]);
    version.instructions().i32_const(ABI_VERSION.into()).end();
    let mut code = CodeSection::new();
    code.function(&version);
    code.function(&step_function(k));
    module.section(&code);
    module.finish()
}

/// A local's or a global's index (the order is at most [`crate::MAX_ORDER`], so they are small).
fn index(i: usize) -> u32 {
    u32::try_from(i).expect("the order is at most MAX_ORDER")
}

/// `step`. Locals: 0 = the parameter ([`V`]), 1 = u (`u_raw` with an anti-windup),
/// 2 .. 2+n = the next state; with an anti-windup also 2+n = the clamped u and 3+n = their
/// difference (without one, the body is what it was before the anti-windup existed, byte for
/// byte).
fn step_function(k: &LinearController) -> Function {
    let Some(gain) = &k.anti_windup_gain else { return plain_step_function(k) };
    let (lo, hi) = k.output_limits_nm.expect("an anti-windup comes with a clamp");
    let n = k.order();
    const U_RAW: u32 = 1;
    let next = |i: usize| index(2 + i);
    let clamped = index(2 + n);
    let difference = index(3 + n);
    let mut f = Function::new([(index(3 + n), ValType::F64)]);
    let mut s = f.instructions();

    input(&mut s, k.input);
    dot(&mut s, &k.c, k.d);
    s.local_set(U_RAW);
    clamp(&mut s, U_RAW, lo, hi);
    s.local_set(clamped);
    s.local_get(clamped).local_get(U_RAW).f64_sub().local_set(difference);
    for i in 0..n {
        dot(&mut s, &k.a[i * n..(i + 1) * n], k.b[i]);
        s.f64_const(gain[i].into()).local_get(difference).f64_mul().f64_add();
        s.local_set(next(i));
    }
    for i in 0..n {
        s.local_get(next(i)).global_set(index(i));
    }
    s.local_get(clamped).end();
    f
}

/// `step` without an anti-windup.
fn plain_step_function(k: &LinearController) -> Function {
    let n = k.order();
    const U: u32 = 1;
    let next = |i: usize| index(2 + i);
    let mut f = Function::new([(index(1 + n), ValType::F64)]);
    let mut s = f.instructions();

    input(&mut s, k.input);
    dot(&mut s, &k.c, k.d);
    s.local_set(U);
    for i in 0..n {
        dot(&mut s, &k.a[i * n..(i + 1) * n], k.b[i]);
        s.local_set(next(i));
    }
    for i in 0..n {
        s.local_get(next(i)).global_set(index(i));
    }
    match k.output_limits_nm {
        None => s.local_get(U),
        Some((lo, hi)) => clamp(&mut s, U, lo, hi),
    };
    s.end();
    f
}

/// For an error input, `v = 0 − y` into [`V`]; nothing for `y` itself.
fn input(s: &mut InstructionSink<'_>, input: Input) {
    if input == Input::Error {
        s.f64_const(0.0.into()).local_get(V).f64_sub().local_set(V);
    }
}

/// Leaves `local u` clamped to `[lo, hi]` on the stack: `u < lo ? lo : (u > hi ? hi : u)`
/// (`select(a, b, c)` is `c ? a : b`).
fn clamp<'s, 'f>(s: &'s mut InstructionSink<'f>, u: u32, lo: f64, hi: f64) -> &'s mut InstructionSink<'f> {
    s.f64_const(lo.into()).f64_const(hi.into());
    s.local_get(u).local_get(u).f64_const(hi.into()).f64_gt().select();
    s.local_get(u).f64_const(lo.into()).f64_lt().select()
}

/// Leaves `((row₀·x₀ + row₁·x₁) + …) + g·v` on the stack (`g·v` for an empty row), with the
/// state read from the globals.
fn dot(s: &mut InstructionSink<'_>, row: &[f64], g: f64) {
    for (j, &r) in row.iter().enumerate() {
        s.f64_const(r.into()).global_get(index(j)).f64_mul();
        if j > 0 {
            s.f64_add();
        }
    }
    s.f64_const(g.into()).local_get(V).f64_mul();
    if !row.is_empty() {
        s.f64_add();
    }
}
