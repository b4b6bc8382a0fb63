//! NaN canonicalisation at the points where a module can observe a NaN's bits, instead of
//! after every floating-point instruction.
//!
//! WebAssembly leaves the sign and payload of a NaN produced by arithmetic to the CPU (x86
//! makes `0/0` negative, Arm positive, and the two propagate payloads differently). A module
//! that looks at those bits would behave differently on different machines, so the judge must
//! hide them. Cranelift's `nan_canonicalization` does that by rewriting the result of *every*
//! float operation; on a small controller that is most of the time spent inside the module
//! (15 ns of a PID's 33 ns per step on this project's bench machine), because each rewrite sits
//! on the dependency chain from `y` to `u`.
//!
//! But a NaN's bits only matter where they leave the floating-point domain. Without SIMD a
//! core module can observe them in exactly four ways:
//!
//! - `i64.reinterpret_f64` / `i32.reinterpret_f32`;
//! - `f64.store` / `f32.store`, after which integer loads read the bytes;
//! - the sign operand of `f64.copysign` / `f32.copysign`, whose sign bit lands in a result
//!   that need not be a NaN;
//! - the value `step` returns, which the host canonicalises itself.
//!
//! Everything else either does not look at a NaN's bits (comparisons are false, `trunc_sat`
//! gives 0, the trapping conversions trap), or yields another NaN whose bits are only
//! observable through one of those points later (arithmetic, `neg`, `abs`, `promote`, locals,
//! globals, parameters). So `instrument` rewrites the module to replace a NaN by the
//! canonical one (`0x7ff8_0000_0000_0000`, `0x7fc0_0000`) just before each of the first three
//! points, and such modules are compiled without engine-wide canonicalisation. The guarantee
//! is "every NaN a module can observe as bits is canonical", which is what reproducibility
//! needs; the stores are off the critical path, so it costs almost nothing.
//!
//! Modules that use SIMD are left alone (`instrument` returns `None`): lanes can be
//! reinterpreted by dozens of vector instructions, and those modules go to the engine that
//! canonicalises everything. So does anything this pass does not understand.
//!
//! **Fuel does not change.** The rewrite is built only from `local.get`/`local.tee` and SIMD
//! instructions, which cost nothing in the instrumenting engine (`operator_cost`): the
//! module had no SIMD instruction of its own (it would not have been instrumented), and each
//! of its own `local.get`/`local.tee` is followed by an inserted `i32.const 0; drop`, which
//! costs the one unit the local access no longer does and compiles to no code at all. The
//! fuel of every basic block is therefore the same as the original's, and so are the per-step
//! fuel figures and the point where a step runs out (a test checks both engines agree).
//!
//! **Trap locations** refer to the instrumented binary; [`OffsetMap`] translates them back to
//! the contestant's file.

use wasm_encoder::{Encode, Instruction};
use wasmparser::{
    CompositeInnerType, FunctionBody, Operator, Parser, Payload, Validator, WasmFeatures,
};

/// The canonical NaNs, as the WebAssembly spec names them (positive, quiet bit only).
pub const CANONICAL_NAN_F64: u64 = 0x7ff8_0000_0000_0000;
pub const CANONICAL_NAN_F32: u32 = 0x7fc0_0000;

/// The code section's id in the binary format.
const CODE_SECTION_ID: u8 = 10;

/// A module rewritten by [`instrument`], with the way back to the original's offsets.
#[derive(Debug)]
pub(crate) struct Instrumented {
    pub bytes: Vec<u8>,
    pub offsets: OffsetMap,
}

/// Maps code offsets of an instrumented binary to the offsets of the binary it was made from.
/// The identity for modules that were not instrumented.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OffsetMap {
    /// Where each stretch of the instrumented code starts, sorted by that offset.
    segments: Vec<Segment>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    /// Offset in the instrumented binary.
    instrumented: usize,
    /// Offset of the original instruction the stretch is, or serves.
    original: usize,
    /// The stretch is the original instruction's bytes (so offsets inside it map one to one),
    /// not inserted code (which maps to the instruction's start).
    copied: bool,
}

impl OffsetMap {
    /// The identity map (a module compiled as submitted).
    pub fn identity() -> Self {
        OffsetMap::default()
    }

    /// The offset in the submitted binary of the instruction at `offset` in the compiled one.
    /// An offset inside an inserted sequence maps to the instruction the sequence serves.
    pub fn original(&self, offset: usize) -> usize {
        match self.segments.partition_point(|s| s.instrumented <= offset) {
            0 => offset,
            i => {
                let segment = self.segments[i - 1];
                if segment.copied {
                    segment.original + (offset - segment.instrumented)
                } else {
                    segment.original
                }
            }
        }
    }
}

/// Fuel costs for the instrumenting engine: the instructions the rewrite inserts are free, and
/// the module's own `local.get`/`local.tee` pay through the `i32.const` inserted after them.
pub(crate) fn operator_cost() -> wasmtime::OperatorCost {
    let mut cost = wasmtime::OperatorCost::new();
    cost.LocalGet = 0;
    cost.LocalTee = 0;
    cost.V128Const = 0;
    cost.F64x2Splat = 0;
    cost.F32x4Splat = 0;
    cost.F64x2Le = 0;
    cost.F32x4Le = 0;
    cost.V128Bitselect = 0;
    cost.F64x2ExtractLane = 0;
    cost.F32x4ExtractLane = 0;
    cost
}

/// The features a module may use to be instrumented: wasmparser's defaults without SIMD, and
/// without what the judge's engine turns off anyway.
fn scalar_features() -> WasmFeatures {
    let mut features = WasmFeatures::default();
    features.remove(WasmFeatures::SIMD);
    features.remove(WasmFeatures::RELAXED_SIMD);
    features.remove(WasmFeatures::THREADS);
    features.remove(WasmFeatures::SHARED_EVERYTHING_THREADS);
    features.remove(WasmFeatures::MULTI_MEMORY);
    features.remove(WasmFeatures::MEMORY64);
    features
}

/// The module rewritten with NaN canonicalisation at every observation point, or `None` if it
/// is not a valid scalar core module (it uses SIMD, is invalid, is a component, ...). `None` is
/// never an error: the caller compiles the original with engine-wide canonicalisation, which
/// also reports whatever is wrong with it.
pub(crate) fn instrument(binary: &[u8]) -> Option<Instrumented> {
    Validator::new_with_features(scalar_features())
        .validate_all(binary)
        .ok()?;
    rewrite(binary).ok()
}

#[derive(Clone, Copy)]
enum Float {
    F32,
    F64,
}

/// Why a rewrite was abandoned; only ever turned into "not instrumented".
#[derive(Debug)]
struct Unsupported;

impl From<wasmparser::BinaryReaderError> for Unsupported {
    fn from(_: wasmparser::BinaryReaderError) -> Self {
        Unsupported
    }
}

fn rewrite(binary: &[u8]) -> Result<Instrumented, Unsupported> {
    let mut out = Vec::with_capacity(binary.len() + binary.len() / 4);
    let mut segments = Vec::new();
    // Parameter count of every type, `None` for non-function types.
    let mut type_params: Vec<Option<u32>> = Vec::new();
    let mut function_types: Vec<u32> = Vec::new();
    let mut code: Option<CodeSection> = None;

    for payload in Parser::new(0).parse_all(binary) {
        let payload = payload?;
        match &payload {
            Payload::Version { range, encoding, .. } => {
                if *encoding != wasmparser::Encoding::Module {
                    return Err(Unsupported);
                }
                out.extend_from_slice(&binary[range.clone()]);
                continue;
            }
            Payload::TypeSection(reader) => {
                for group in reader.clone() {
                    for sub in group?.into_types() {
                        type_params.push(match &sub.composite_type.inner {
                            CompositeInnerType::Func(f) => Some(f.params().len() as u32),
                            _ => None,
                        });
                    }
                }
            }
            Payload::FunctionSection(reader) => {
                for ty in reader.clone() {
                    function_types.push(ty?);
                }
            }
            // An empty code section (allowed, if odd) is copied like any other.
            Payload::CodeSectionStart { count, .. } if *count > 0 => {
                code = Some(CodeSection {
                    count: *count,
                    contents: Vec::new(),
                    segments: Vec::new(),
                    index: 0,
                });
                continue;
            }
            Payload::CodeSectionEntry(body) => {
                let section = code.as_mut().ok_or(Unsupported)?;
                let ty = *function_types.get(section.index).ok_or(Unsupported)?;
                let params = type_params
                    .get(ty as usize)
                    .copied()
                    .flatten()
                    .ok_or(Unsupported)?;
                section.index += 1;
                rewrite_body(body, params, binary, section)?;
                if section.index == section.count as usize {
                    // The last body: emit the section, now that its size is known.
                    let section = code.take().ok_or(Unsupported)?;
                    let mut contents = Vec::new();
                    section.count.encode(&mut contents);
                    let prefix = contents.len();
                    contents.extend_from_slice(&section.contents);
                    out.push(CODE_SECTION_ID);
                    (contents.len() as u32).encode(&mut out);
                    let base = out.len() + prefix;
                    segments.extend(section.segments.iter().map(|s| Segment {
                        instrumented: base + s.instrumented,
                        ..*s
                    }));
                    out.extend_from_slice(&contents);
                }
                continue;
            }
            Payload::End(_) => break,
            _ => {}
        }
        match payload.as_section() {
            Some((id, range)) => copy_section(&mut out, id, &binary[range]),
            // Only components have payloads without a section range.
            None => return Err(Unsupported),
        }
    }
    if code.is_some() {
        return Err(Unsupported);
    }
    Ok(Instrumented {
        bytes: out,
        offsets: OffsetMap { segments },
    })
}

/// The code section while it is being rebuilt.
struct CodeSection {
    count: u32,
    /// The section's contents after the function count.
    contents: Vec<u8>,
    /// The segments, with offsets relative to `contents`.
    segments: Vec<Segment>,
    index: usize,
}

fn copy_section(out: &mut Vec<u8>, id: u8, contents: &[u8]) {
    out.push(id);
    (contents.len() as u32).encode(out);
    out.extend_from_slice(contents);
}

fn rewrite_body(
    body: &FunctionBody<'_>,
    params: u32,
    binary: &[u8],
    section: &mut CodeSection,
) -> Result<(), Unsupported> {
    let mut locals = body.get_locals_reader()?;
    let groups = locals.get_count();
    let groups_start = locals.original_position();
    let mut declared: u64 = 0;
    for _ in 0..groups {
        declared += u64::from(locals.read()?.0);
    }
    let mut ops = body.get_operators_reader()?;
    let ops_start = ops.original_position();
    // The one scratch local every inserted sequence uses: a v128 after all the others.
    let scratch = u32::try_from(u64::from(params) + declared).map_err(|_| Unsupported)?;

    // The instructions first, with segments relative to their start: whether the locals
    // declaration gets the scratch local depends on whether any was needed.
    let mut code = Vec::with_capacity(body.range().len() * 5 / 4);
    let mut segments = Vec::new();
    let mut segment = |at: usize, original: usize, copied: bool| {
        segments.push(Segment { instrumented: at, original, copied });
    };
    let mut has_sites = false;
    while !ops.eof() {
        let (op, offset) = ops.read_with_offset()?;
        let end = ops.original_position();
        if let Some(float) = observation_point(&op) {
            has_sites = true;
            segment(code.len(), offset, false);
            canonicalise_top(float, scratch, &mut code);
        }
        segment(code.len(), offset, true);
        code.extend_from_slice(&binary[offset..end]);
        if matches!(op, Operator::LocalGet { .. } | Operator::LocalTee { .. }) {
            segment(code.len(), offset, false);
            // The unit of fuel the local access no longer costs; no code is generated for it.
            Instruction::I32Const(0).encode(&mut code);
            Instruction::Drop.encode(&mut code);
        }
    }

    // Only a function with an observation point gets the scratch local, so that the others'
    // frames stay exactly as they were.
    let mut header = Vec::new();
    if has_sites {
        (groups.checked_add(1).ok_or(Unsupported)?).encode(&mut header);
        header.extend_from_slice(&binary[groups_start..ops_start]);
        1u32.encode(&mut header);
        wasm_encoder::ValType::V128.encode(&mut header);
    } else {
        header.extend_from_slice(&binary[body.range().start..ops_start]);
    }

    ((header.len() + code.len()) as u32).encode(&mut section.contents);
    let base = section.contents.len() + header.len();
    section.segments.extend(segments.into_iter().map(|s| Segment {
        instrumented: base + s.instrumented,
        ..s
    }));
    section.contents.extend_from_slice(&header);
    section.contents.extend_from_slice(&code);
    Ok(())
}

/// Whether `op` can observe the bits of a NaN on top of the stack, and of which width.
fn observation_point(op: &Operator<'_>) -> Option<Float> {
    match op {
        Operator::F64Store { .. } | Operator::I64ReinterpretF64 | Operator::F64Copysign => {
            Some(Float::F64)
        }
        Operator::F32Store { .. } | Operator::I32ReinterpretF32 | Operator::F32Copysign => {
            Some(Float::F32)
        }
        _ => None,
    }
}

/// Replaces the float on top of the stack by the canonical NaN if it is a NaN, leaving any
/// other value bit for bit as it was: `bitselect(v, NaN, v <= +inf)` on a splat, lane 0.
fn canonicalise_top(float: Float, scratch: u32, out: &mut Vec<u8>) {
    let (splat, le, lane, nan, inf) = match float {
        Float::F64 => (
            Instruction::F64x2Splat,
            Instruction::F64x2Le,
            Instruction::F64x2ExtractLane(0),
            splat_u64(CANONICAL_NAN_F64),
            splat_u64(f64::INFINITY.to_bits()),
        ),
        Float::F32 => (
            Instruction::F32x4Splat,
            Instruction::F32x4Le,
            Instruction::F32x4ExtractLane(0),
            splat_u32(CANONICAL_NAN_F32),
            splat_u32(f32::INFINITY.to_bits()),
        ),
    };
    for instruction in [
        splat,
        Instruction::LocalTee(scratch),
        Instruction::V128Const(nan),
        Instruction::LocalGet(scratch),
        Instruction::V128Const(inf),
        le,
        Instruction::V128Bitselect,
        lane,
    ] {
        instruction.encode(out);
    }
}

fn splat_u64(bits: u64) -> i128 {
    let lane = u128::from(bits);
    ((lane << 64) | lane) as i128
}

fn splat_u32(bits: u32) -> i128 {
    let lane = u128::from(bits);
    ((lane << 96) | (lane << 64) | (lane << 32) | lane) as i128
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wat(text: &str) -> Vec<u8> {
        wat::parse_str(text).unwrap()
    }

    #[test]
    fn a_scalar_module_is_instrumented_and_still_valid() {
        let original = wat(r#"(module (memory 1)
            (func (export "step") (param f64) (result f64)
              (f64.store (i32.const 8) (local.get 0))
              (f64.copysign (f64.const 1) (local.get 0))
              (i64.reinterpret_f64 (local.get 0)) drop))"#);
        let instrumented = instrument(&original).expect("a scalar module");
        assert!(instrumented.bytes.len() > original.len());
        let mut features = WasmFeatures::default();
        features.insert(WasmFeatures::SIMD);
        Validator::new_with_features(features)
            .validate_all(&instrumented.bytes)
            .expect("the rewrite validates");
    }

    #[test]
    fn a_module_using_simd_is_left_to_the_engine() {
        let simd = wat(r#"(module (func (export "step") (param f64) (result f64)
              (f64x2.extract_lane 0 (f64x2.splat (local.get 0)))))"#);
        assert!(instrument(&simd).is_none());
        let v128_global = wat(r#"(module (global v128 (v128.const i64x2 0 0)))"#);
        assert!(instrument(&v128_global).is_none());
    }

    #[test]
    fn an_empty_code_section_is_copied() {
        // type section (no types), function section (no functions), code section (none)
        let module = b"\0asm\x01\0\0\0\x01\x01\x00\x03\x01\x00\x0a\x01\x00";
        Validator::new().validate_all(module).unwrap();
        assert_eq!(instrument(module).unwrap().bytes, module.to_vec());
    }

    #[test]
    fn invalid_bytes_and_components_are_not_instrumented() {
        assert!(instrument(b"\0asm\x01\0\0\0\x0a").is_none());
        assert!(instrument(b"not wasm").is_none());
        assert!(instrument(&wat("(component)")).is_none());
    }

    #[test]
    fn every_original_instruction_maps_back_to_its_offset() {
        let original = wat(r#"(module (memory 1)
            (func (param f64) (result f64) (local i32)
              (f64.store (i32.const 8) (local.get 0))
              (f32.store (i32.const 4) (f32.demote_f64 (local.get 0)))
              (local.get 0))
            (func (export "step") (param f64) (result f64) (call 0 (local.get 0))))"#);
        let instrumented = instrument(&original).unwrap();
        let mut sequence = Vec::new();
        canonicalise_top(Float::F64, 0, &mut sequence);
        let inserted = sequence.len();
        let mut original_ops = Vec::new();
        for body in code_bodies(&original) {
            let mut ops = body.get_operators_reader().unwrap();
            while !ops.eof() {
                let (_, offset) = ops.read_with_offset().unwrap();
                original_ops.push((offset, ops.original_position()));
            }
        }
        let segments = &instrumented.offsets.segments;
        let copied: Vec<_> = segments.iter().filter(|s| s.copied).collect();
        assert_eq!(copied.len(), original_ops.len());
        for (segment, &(start, end)) in copied.into_iter().zip(&original_ops) {
            assert_eq!(segment.original, start);
            let bytes = &original[start..end];
            let at = segment.instrumented;
            assert!(instrumented.bytes[at..].starts_with(bytes), "instruction at {start:#x}");
            let map = &instrumented.offsets;
            assert_eq!(map.original(at), start);
            assert_eq!(map.original(at + bytes.len() - 1), end - 1);
        }
        // Inserted code maps to the instruction it serves: each store's canonicalisation to
        // the store, each `i32.const 0; drop` to the `local.get` before it.
        let inserted_at: Vec<_> = segments.iter().filter(|s| !s.copied).collect();
        assert_eq!(inserted_at.len(), 2 + 4);
        for segment in inserted_at {
            let map = &instrumented.offsets;
            assert_eq!(map.original(segment.instrumented), segment.original);
            assert_eq!(map.original(segment.instrumented + 2), segment.original);
        }
        assert!(sequence.len() > 2 && inserted > 2);
    }

    fn code_bodies(binary: &[u8]) -> Vec<FunctionBody<'_>> {
        Parser::new(0)
            .parse_all(binary)
            .filter_map(|p| match p.unwrap() {
                Payload::CodeSectionEntry(body) => Some(body),
                _ => None,
            })
            .collect()
    }

    /// Random valid modules without SIMD (wasm-smith: every instruction kind the judge's
    /// engine accepts, blocks with params, `br_table`, non-minimal LEB128s, custom sections),
    /// rewritten, compiled and run on both engines: the rewrite must always apply, always
    /// validate and compile, and every exported function must trap or return alike and use
    /// the same fuel. Results are compared bit for bit except NaN payloads, which the two
    /// engines are free to differ in where the module flips a NaN's sign itself (`neg`,
    /// `abs`, `copysign` of a NaN), and so are control flow and fuel *after* such a
    /// difference; the comparison stops at the first one. It also stops at a stack overflow,
    /// which both must report but not necessarily at the same depth: a function with an
    /// observation point has one more local, and frame sizes are the compiler's business
    /// (the stack cap is a backstop, like the wall clock, not a metered budget).
    #[test]
    fn random_scalar_modules_are_rewritten_and_metered_alike() {
        use wasmtime::{Linker, Store, Val};
        let engine = crate::sandbox::WasmEngine::new().unwrap();
        let mut state = 0x2004_u64;
        let mut next = || {
            // SplitMix64, so the test's modules are the same on every run.
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        let (mut modules, mut calls, mut float_ops, mut compared) = (0, 0, 0, 0);
        for _ in 0..600 {
            let seed: Vec<u8> = (0..4096).flat_map(|_| next().to_le_bytes()).collect();
            let mut u = arbitrary::Unstructured::new(&seed);
            let config = wasm_smith::Config {
                simd_enabled: false,
                relaxed_simd_enabled: false,
                threads_enabled: false,
                shared_everything_threads_enabled: false,
                memory64_enabled: false,
                gc_enabled: false,
                // externref needs wasmtime's GC, which the judge is built without
                reference_types_enabled: false,
                exceptions_enabled: false,
                custom_descriptors_enabled: false,
                custom_page_sizes_enabled: false,
                wide_arithmetic_enabled: false,
                max_memories: 1,
                max_imports: 0,
                export_everything: true,
                canonicalize_nans: false,
                min_uleb_size: (next() % 3) as u8,
                // Functions that run to the end exercise more of the rewrite than traps do.
                disallow_traps: next() % 4 != 0,
                allow_start_export: false,
                min_funcs: 2,
                ..wasm_smith::Config::default()
            };
            let Ok(module) = wasm_smith::Module::new(config, &mut u) else { continue };
            let original = module.to_bytes();
            let Ok(compiled) = wasmtime::Module::new(engine.engine(), &original) else {
                continue; // a feature the judge's engine has off
            };
            let rewritten = instrument(&original).expect("a valid scalar module is rewritten");
            let rewritten_compiled =
                wasmtime::Module::new(engine.instrumented_engine(), &rewritten.bytes)
                    .expect("the rewrite compiles");
            modules += 1;
            float_ops += rewritten.bytes.len() - original.len();

            let run = |module: &wasmtime::Module| {
                let mut store = Store::new(module.engine(), ());
                store.set_fuel(1_000_000).unwrap();
                // The engines interrupt at the epoch deadline, which starts at "now".
                store.set_epoch_deadline(1 << 40);
                let mut outcomes = Vec::new();
                let instance = match Linker::new(module.engine()).instantiate(&mut store, module) {
                    Ok(instance) => instance,
                    Err(e) => return vec![format!("instantiation: {}", e.downcast_ref::<wasmtime::Trap>().map_or("error".into(), |t| t.to_string()))],
                };
                let exports: Vec<_> = instance
                    .exports(&mut store)
                    .filter_map(|e| e.into_func())
                    .collect();
                for func in exports {
                    let ty = func.ty(&store);
                    let Some(params) = ty
                        .params()
                        .map(|p| Val::default_for_ty(&p))
                        .collect::<Option<Vec<_>>>()
                    else {
                        continue;
                    };
                    let mut results: Vec<Val> = ty.results().map(|_| Val::I32(0)).collect();
                    store.set_fuel(100_000).unwrap();
                    let outcome = match func.call(&mut store, &params, &mut results) {
                        Ok(()) => results
                            .iter()
                            .map(|v| match v {
                                Val::I32(x) => format!("i32 {x}"),
                                Val::I64(x) => format!("i64 {x}"),
                                Val::F32(b) if f32::from_bits(*b).is_nan() => "f32 NaN".into(),
                                Val::F64(b) if f64::from_bits(*b).is_nan() => "f64 NaN".into(),
                                Val::F32(b) => format!("f32 {b:#x}"),
                                Val::F64(b) => format!("f64 {b:#x}"),
                                other => format!("{other:?}").chars().take(8).collect(),
                            })
                            .collect::<Vec<_>>()
                            .join(", "),
                        Err(e) => format!(
                            "trap {}",
                            e.downcast_ref::<wasmtime::Trap>().map_or("error".into(), |t| t.to_string())
                        ),
                    };
                    let fuel = 100_000 - store.get_fuel().unwrap();
                    outcomes.push(format!("{outcome} (fuel {fuel})"));
                }
                outcomes
            };
            let (a, b) = (run(&compiled), run(&rewritten_compiled));
            calls += a.len();
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                let overflow = "call stack exhausted";
                if x.contains(overflow) && y.contains(overflow) {
                    break; // see the test's doc
                }
                if x != y && (x.contains("NaN") || y.contains("NaN")) {
                    break; // see the test's doc
                }
                assert_eq!(x, y, "module {modules}: {original:?}");
                compared += 1;
            }
        }
        eprintln!("{modules} modules, {calls} calls, {compared} compared to the end");
        assert!(modules > 200 && calls > 300, "{modules} modules, {calls} calls");
        assert!(float_ops > 0);
    }

    #[test]
    fn the_identity_map_changes_nothing() {
        assert_eq!(OffsetMap::identity().original(0x2f), 0x2f);
    }
}
