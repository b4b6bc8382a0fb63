//! The structural limits (issue 11, defect 1): modules built to make the compiler take minutes
//! and gigabytes are refused by reading them, before anything is compiled; each limit is
//! refused exactly past its number; normal controllers are untouched; the ABI states every
//! number. The bombs are generated here (never committed): each is the one the issue measured.
//!
//! No test asserts a wall time (the machine is shared); each prints how long its verdict took
//! (`cargo test --workspace --test sandbox -- structural_limits --nocapture`).

use std::sync::LazyLock;
use std::time::Instant;

use armbench_sandbox::{
    FunctionCount, ModuleCount, ModuleError, SandboxLimits, StructuralLimits, StructureError,
    WasmEngine, WasmModule, inspect, module_shape,
};

static ENGINE: LazyLock<WasmEngine> = LazyLock::new(|| WasmEngine::new().expect("engine"));

// ---------------------------------------------------------------------------------------------
// Enough of the binary format for the bombs, as bytes: the bombs are exactly the bytes an
// attacker sends, so they are spelt out; LEB128 and the section frame come from wasm-encoder.

fn leb(out: &mut Vec<u8>, value: u64) {
    wasm_encoder::Encode::encode(&value, out);
}

fn section(out: &mut Vec<u8>, id: u8, body: &[u8]) {
    wasm_encoder::Section::append_to(&wasm_encoder::RawSection { id, data: body }, out);
}

/// The export section of the ABI: `armbench_abi_version` is function 0, `step` function 1.
fn abi_exports(m: &mut Vec<u8>) {
    let mut exports = vec![2];
    for (name, index) in [("armbench_abi_version", 0u8), ("step", 1)] {
        exports.push(name.len() as u8);
        exports.extend_from_slice(name.as_bytes());
        exports.extend_from_slice(&[0x00, index]);
    }
    section(m, 7, &exports);
}

const F64: u8 = 0x7c;
const LOOP: [u8; 2] = [0x03, 0x40];
const END: u8 = 0x0b;

/// A module with the ABI's two exports: function 0 `armbench_abi_version` (returns 1), function
/// 1 `step` (`(f64) -> f64`) whose body is `locals` f64 locals and then `code` (which must leave
/// an f64 on the stack; its final `end` is added), then `extra` more functions `() -> ()`, each
/// with an empty body, and an optional element section.
struct Builder {
    step_locals: u64,
    step_code: Vec<u8>,
    extra_functions: u64,
    elements: Option<Vec<u8>>,
}

impl Builder {
    fn step(locals: u64, code: Vec<u8>) -> Self {
        Builder {
            step_locals: locals,
            step_code: code,
            extra_functions: 0,
            elements: None,
        }
    }

    fn build(&self) -> Vec<u8> {
        let mut m = b"\0asm\x01\0\0\0".to_vec();
        // Types: 0 = () -> i32, 1 = (f64) -> f64, 2 = () -> ().
        section(
            &mut m,
            1,
            &[3, 0x60, 0, 1, 0x7f, 0x60, 1, F64, 1, F64, 0x60, 0, 0],
        );
        let mut functions = Vec::new();
        leb(&mut functions, 2 + self.extra_functions);
        functions.extend_from_slice(&[0, 1]);
        functions.extend(std::iter::repeat_n(2u8, self.extra_functions as usize));
        section(&mut m, 3, &functions);
        abi_exports(&mut m);
        if let Some(elements) = &self.elements {
            section(&mut m, 9, elements);
        }
        let mut code = Vec::new();
        leb(&mut code, 2 + self.extra_functions);
        let version = [0u8, 0x41, 1, END];
        leb(&mut code, version.len() as u64);
        code.extend_from_slice(&version);
        let mut step = Vec::new();
        if self.step_locals == 0 {
            step.push(0);
        } else {
            step.push(1);
            leb(&mut step, self.step_locals);
            step.push(F64);
        }
        step.extend_from_slice(&self.step_code);
        step.push(END);
        leb(&mut code, step.len() as u64);
        code.extend_from_slice(&step);
        for _ in 0..self.extra_functions {
            code.extend_from_slice(&[2, 0, END]);
        }
        section(&mut m, 10, &code);
        m
    }
}

fn f64_const(code: &mut Vec<u8>, value: f64) {
    code.push(0x44);
    code.extend_from_slice(&value.to_le_bytes());
}

/// Loads the bytes on the ABI engine, printing how long the verdict took.
fn load(name: &str, bytes: &[u8]) -> Result<WasmModule, ModuleError> {
    let start = Instant::now();
    let result = WasmModule::from_bytes(&ENGINE, bytes);
    eprintln!(
        "{name}: {} bytes, verdict in {:.1?}: {}",
        bytes.len(),
        start.elapsed(),
        match &result {
            Ok(_) => "accepted".to_owned(),
            Err(e) => e.to_string(),
        }
    );
    result
}

fn structure_error(name: &str, bytes: &[u8]) -> StructureError {
    match load(name, bytes) {
        Err(ModuleError::Structure(e)) => {
            // `inspect` gives the same reason (and does not compile either).
            let inspection = inspect(&ENGINE, bytes);
            assert_eq!(inspection.problems, vec![ModuleError::Structure(e.clone())]);
            e
        }
        Err(other) => panic!("{name}: expected a structural limit, got {other}"),
        Ok(_) => panic!("{name}: expected a structural limit, but it was accepted"),
    }
}

// ---------------------------------------------------------------------------------------------
// The bombs of issue 11.

/// 1000 nested loops whose innermost body reads 40 000 f64 locals (186 KB): compiling it was
/// killed at 600 s and 1.6 GiB.
#[test]
fn nested_loops_over_forty_thousand_locals_are_refused() {
    let mut code = Vec::new();
    for _ in 0..1000 {
        code.extend_from_slice(&LOOP);
    }
    for i in 0..40_000 {
        code.push(0x20); // local.get
        leb(&mut code, 1 + i); // after the parameter
        code.push(0x1a); // drop
    }
    code.extend(std::iter::repeat_n(END, 1000));
    f64_const(&mut code, 0.0);
    let bytes = Builder::step(40_000, code).build();
    assert!((180_000..190_000).contains(&bytes.len()), "{}", bytes.len());
    let e = structure_error("1000 loops x 40 000 locals", &bytes);
    assert_eq!(
        e,
        StructureError::Function {
            function: 1,
            what: FunctionCount::Locals,
            count: 40_001,
            limit: 5_000
        }
    );
    assert_eq!(
        e.to_string(),
        "function #1 has 40001 locals (parameters included), over the limit of 5000"
    );

    // The same loop nest with few locals is still refused: 1000 loops of 51 locals (50 and the
    // parameter) are over the product of locals and loops.
    let mut code = Vec::new();
    for _ in 0..1000 {
        code.extend_from_slice(&LOOP);
    }
    code.extend(std::iter::repeat_n(END, 1000));
    f64_const(&mut code, 0.0);
    let e = structure_error("1000 loops x 51 locals", &Builder::step(50, code).build());
    assert!(
        matches!(
            e,
            StructureError::Function {
                function: 1,
                what: FunctionCount::LocalsTimesLoops,
                limit: 50_000,
                ..
            }
        ),
        "{e}"
    );
}

/// 2.5 million nested loops (7.5 MB): compiling was killed at 600 s and 5.3 GiB. All in one
/// function, so the code section's size is over its limit first (read before the body); the
/// same nest cut to fit in one body is over the nesting depth.
#[test]
fn millions_of_nested_loops_are_refused() {
    let nest = |depth: usize| {
        let mut code = Vec::with_capacity(3 * depth + 16);
        for _ in 0..depth {
            code.extend_from_slice(&LOOP);
        }
        code.extend(std::iter::repeat_n(END, depth));
        f64_const(&mut code, 0.0);
        Builder::step(0, code).build()
    };
    let bytes = nest(2_500_000);
    assert!(bytes.len() > 7_500_000 && bytes.len() <= 8 << 20);
    let e = structure_error("2.5 M nested loops", &bytes);
    assert!(
        matches!(
            e,
            StructureError::Module {
                what: ModuleCount::CodeBytes,
                limit: 1_048_576,
                ..
            }
        ),
        "{e}"
    );
    let e = structure_error("80 000 nested loops", &nest(80_000));
    assert_eq!(
        e,
        StructureError::Function {
            function: 1,
            what: FunctionCount::NestingDepth,
            count: 1_001,
            limit: 1_000
        }
    );
}

/// One passive element segment of 8.4 million `ref.func` entries: over 6 GiB after 41 s, and
/// with a memory limit the judge aborted.
#[test]
fn an_element_segment_of_millions_of_entries_is_refused() {
    let entries = 8_380_000u64;
    let mut elements = vec![1, 0x01, 0x00]; // one segment: passive, elemkind funcref
    leb(&mut elements, entries);
    elements.extend(std::iter::repeat_n(0u8, entries as usize)); // function 0, each
    let mut builder = Builder::step(0, Vec::new());
    builder.step_code = {
        let mut code = Vec::new();
        f64_const(&mut code, 0.0);
        code
    };
    builder.elements = Some(elements);
    let bytes = builder.build();
    assert!(bytes.len() <= 8 << 20, "{}", bytes.len());
    let e = structure_error("8.4 M element entries", &bytes);
    assert_eq!(
        e,
        StructureError::Module {
            what: ModuleCount::ElementEntries,
            count: entries,
            limit: 100_000
        }
    );
}

/// A million functions (4 MB): 80–96 s and 5.8 GiB to compile.
#[test]
fn a_million_functions_are_refused() {
    let mut builder = Builder::step(0, Vec::new());
    f64_const(&mut builder.step_code, 0.0);
    builder.extra_functions = 1_000_000 - 2;
    let bytes = builder.build();
    let e = structure_error("1 M functions", &bytes);
    assert_eq!(
        e,
        StructureError::Module {
            what: ModuleCount::Functions,
            count: 1_000_000,
            limit: 10_000
        }
    );
}

/// Found while measuring: the number of loops (or blocks, or ifs) of one function makes
/// Cranelift quadratic on its own, without any locals: 10 000 empty loops in a row (30 KB) took
/// 12 s, 100 000 empty `if`s more than a minute.
#[test]
fn long_runs_of_loops_and_ifs_in_one_function_are_refused() {
    let mut code = Vec::new();
    for _ in 0..10_000 {
        code.extend_from_slice(&LOOP);
        code.push(END);
    }
    f64_const(&mut code, 0.0);
    let e = structure_error("10 000 loops in a row", &Builder::step(0, code).build());
    assert_eq!(
        e,
        StructureError::Function {
            function: 1,
            what: FunctionCount::Loops,
            count: 1_001,
            limit: 1_000
        }
    );

    let mut code = Vec::new();
    for _ in 0..50_000 {
        code.extend_from_slice(&[0x41, 0x00, 0x04, 0x40, END]); // i32.const 0, if, end
    }
    f64_const(&mut code, 0.0);
    let e = structure_error("50 000 ifs in a row", &Builder::step(0, code).build());
    assert_eq!(
        e,
        StructureError::Function {
            function: 1,
            what: FunctionCount::Blocks,
            count: 5_001,
            limit: 5_000
        }
    );
}

/// A module whose functions 2.. all have type `(i64 × values) -> (i64 × values)`, each body
/// pushing its parameters and then `body` (which must leave them on the stack).
fn multi_value_module(values: usize, functions: usize, body: impl Fn(usize) -> Vec<u8>) -> Vec<u8> {
    let mut m = b"\0asm\x01\0\0\0".to_vec();
    let mut types = vec![3, 0x60, 0, 1, 0x7f, 0x60, 1, F64, 1, F64, 0x60];
    for _ in 0..2 {
        leb(&mut types, values as u64);
        types.extend(std::iter::repeat_n(0x7e, values));
    }
    section(&mut m, 1, &types);
    let mut list = Vec::new();
    leb(&mut list, 2 + functions as u64);
    list.extend_from_slice(&[0, 1]);
    list.extend(std::iter::repeat_n(2u8, functions));
    section(&mut m, 3, &list);
    abi_exports(&mut m);
    let mut code = Vec::new();
    leb(&mut code, 2 + functions as u64);
    code.extend_from_slice(&[4, 0, 0x41, 1, END, 4, 0, 0x20, 0, END]);
    for k in 0..functions {
        let mut f = vec![0];
        for i in 0..values {
            f.push(0x20); // local.get
            leb(&mut f, i as u64);
        }
        f.extend(body(k));
        f.push(END);
        leb(&mut code, f.len() as u64);
        code.extend_from_slice(&f);
    }
    section(&mut m, 10, &code);
    m
}

/// The second red team's bomb: four functions of type `(i64 × 100) -> (i64 × 100)`, each
/// calling the next 4000 times, every call passing on the previous one's results (two bytes a
/// call, 33 kB in all, within every limit that counted only sizes, functions, locals and
/// blocks): compiling took 26 s of CPU and 540 MB here, and 1.8 GiB and 19 s under the red
/// team's load. Counting what each call passes refuses it before compiling.
#[test]
fn a_chain_of_calls_passing_a_hundred_values_each_is_refused() {
    let bytes = multi_value_module(100, 4, |k| {
        [0x10, 2 + ((k as u8 + 1) % 4)].repeat(4000) // call the next function
    });
    assert!(bytes.len() < 40_000, "{}", bytes.len());
    let start = Instant::now();
    let e = structure_error("4 x 4000 calls of 100 values", &bytes);
    assert!(
        start.elapsed().as_secs_f64() < 1.0,
        "{:.1?}",
        start.elapsed()
    );
    assert_eq!(
        e,
        StructureError::Function {
            function: 2,
            what: FunctionCount::CallValues,
            count: 20_100,
            limit: 20_000
        }
    );
    assert_eq!(
        e.to_string(),
        "function #2 has 20100 call values (each call one, plus its callee's parameters and \
         results), over the limit of 20000"
    );
    // Within every other limit: only what the calls pass stops it.
    let shape = module_shape(&bytes).unwrap();
    assert_eq!(
        (shape.max_function_call_values, shape.call_values),
        (4000 * 201, 4 * 4000 * 201)
    );
    assert_eq!(
        (
            shape.blocks,
            shape.branches,
            shape.max_function_carried_values
        ),
        (0, 0, 0)
    );
}

/// Found while measuring the chain: blocks that carry many values make the compiler's memory
/// grow with those values times the function's blocks. 4000 blocks in a row of type
/// `(i64 × 100) -> (i64 × 100)` (12 kB) ran into the 2 GiB bound; 16 000 `br_if`s carrying
/// 100 values each took 4 s.
#[test]
fn blocks_and_branches_carrying_many_values_are_refused() {
    let blocks = multi_value_module(100, 1, |_| [0x02, 0x02, END].repeat(4000));
    let e = structure_error("4000 blocks of 100 values", &blocks);
    assert_eq!(
        e,
        StructureError::Function {
            function: 2,
            what: FunctionCount::CarriedValues,
            count: 10_200,
            limit: 10_000
        }
    );
    // `block (type 2)`, then `br_if 0` with `local.get 0; i32.wrap_i64` as its condition.
    let branches = multi_value_module(100, 1, |_| {
        let mut code = vec![0x02, 0x02];
        code.extend([0x20, 0x00, 0xa7, 0x0d, 0x00].repeat(16_000));
        code.push(END);
        code
    });
    let e = structure_error("16 000 br_ifs of 100 values", &branches);
    assert!(
        matches!(
            e,
            StructureError::Function {
                function: 2,
                what: FunctionCount::CarriedValues,
                ..
            }
        ),
        "{e}"
    );
    // Without any value, branches are counted on their own: 20 000 `br_if`s in one function
    // took 2.4 s, 100 000 over 20 functions 5.4 s.
    let bare = multi_value_module(0, 1, |_| {
        let mut code = vec![0x02, 0x40];
        code.extend([0x41, 0x00, 0x0d, 0x00].repeat(20_000));
        code.push(END);
        code
    });
    let e = structure_error("20 000 bare br_ifs", &bare);
    assert_eq!(
        e,
        StructureError::Function {
            function: 2,
            what: FunctionCount::Branches,
            count: 5_001,
            limit: 5_000
        }
    );
}

// ---------------------------------------------------------------------------------------------
// Normal modules are untouched, and the scan is linear.

#[test]
fn the_sample_controllers_are_far_inside_every_limit() {
    let wat = include_str!("../../../../sample-controllers/pid-wat/pid.wat");
    let module = load("pid.wat", wat.as_bytes()).expect("the PID loads");
    assert!(module.instantiate_controller().is_ok());
    let minimal = include_str!("../../../../controller-abi/examples/minimal.wat");
    load("minimal.wat", minimal.as_bytes()).expect("the minimal controller loads");
    // Every hostile module of tests/hostile that is not about structure keeps its verdict (the
    // other test binary checks each); a typical Rust controller's shape (the filtered PID built
    // to wasm32 has 19 functions, at most 38 locals, 93 blocks, 22 loops and a depth of 12) is
    // a few percent of each limit.
    let shape = module_shape(&wat::parse_str(wat).unwrap()).unwrap();
    assert_eq!((shape.functions, shape.max_function_locals), (3, 2));
}

/// An 8 MiB module (the size cap) of ordinary straight-line code within every limit: scanned
/// once, linearly. Prints the time (a fraction of a second; compiling it takes seconds).
#[test]
fn the_scan_of_a_module_at_the_size_cap_is_linear_and_fast() {
    // 8 functions of just under 1 MiB each: global.get 0, f64.const, f64.mul, global.set 0.
    let mut m = b"\0asm\x01\0\0\0".to_vec();
    section(&mut m, 1, &[1, 0x60, 0, 0]);
    section(&mut m, 3, &[8, 0, 0, 0, 0, 0, 0, 0, 0]);
    section(&mut m, 6, &[1, F64, 1, 0x44, 0, 0, 0, 0, 0, 0, 0, 0, END]);
    let mut body = vec![0];
    while body.len() < (1 << 20) - 20 {
        body.extend_from_slice(&[0x23, 0x00]);
        f64_const(&mut body, 1.5);
        body.extend_from_slice(&[0xa2, 0x24, 0x00]);
    }
    body.push(END);
    let mut code = vec![8];
    for _ in 0..8 {
        leb(&mut code, body.len() as u64);
        code.extend_from_slice(&body);
    }
    section(&mut m, 10, &code);
    assert!(m.len() > 8_000_000 && m.len() <= 8 << 20, "{}", m.len());
    let start = Instant::now();
    let shape = module_shape(&m).expect("well formed");
    eprintln!(
        "scan of an {} byte module of straight-line code: {:.1?} ({:?})",
        m.len(),
        start.elapsed(),
        shape
    );
    assert_eq!(shape.functions, 8);
    assert!(shape.max_function_bytes < 1 << 20);

    // The most operators 8 MiB can hold: one-byte `nop`s, eight million of them.
    let nops = {
        let mut m = b"\0asm\x01\0\0\0".to_vec();
        section(&mut m, 1, &[1, 0x60, 0, 0]);
        section(&mut m, 3, &[8, 0, 0, 0, 0, 0, 0, 0, 0]);
        let mut body = vec![0];
        body.resize((1 << 20) - 16, 0x01);
        body.push(END);
        let mut code = vec![8];
        for _ in 0..8 {
            leb(&mut code, body.len() as u64);
            code.extend_from_slice(&body);
        }
        section(&mut m, 10, &code);
        m
    };
    assert!(nops.len() <= 8 << 20, "{}", nops.len());
    let start = Instant::now();
    module_shape(&nops).expect("well formed");
    eprintln!(
        "scan of an {} byte module of nops (one operator a byte): {:.1?}",
        nops.len(),
        start.elapsed()
    );
}

// ---------------------------------------------------------------------------------------------
// Each limit, exactly: at the limit a module is accepted, one past it refused. Small limits on
// a test engine keep the modules small; the counting is the same.

fn tiny_limits() -> StructuralLimits {
    StructuralLimits {
        max_types: 5,
        max_imports: 2,
        max_functions: 4,
        max_tables: 2,
        max_globals: 3,
        max_tags: 1,
        max_exports: 4,
        max_element_segments: 2,
        max_element_entries: 5,
        max_data_segments: 2,
        max_code_bytes: 400,
        max_function_bytes: 200,
        max_function_locals: 6,
        max_function_blocks: 6,
        max_function_loops: 3,
        max_nesting_depth: 3,
        max_function_locals_times_loops: 12,
        max_blocks: 8,
        max_loops: 4,
        max_locals_times_loops: 16,
        max_function_call_values: 7,
        max_call_values: 12,
        max_function_carried_values: 6,
        max_function_branches: 5,
        max_branches: 8,
        max_function_carried_values_times_edges: 20,
        max_carried_values_times_edges: 30,
    }
}

static TINY: LazyLock<WasmEngine> = LazyLock::new(|| {
    WasmEngine::with_limits(SandboxLimits {
        structure: tiny_limits(),
        ..SandboxLimits::ABI_V1
    })
    .expect("engine")
});

/// The ABI's exports plus `extra` (module fields), with `step`'s body `body`.
fn abi_module(extra: &str, step_body: &str) -> Vec<u8> {
    // `extra` first: the text format wants imports before any definition.
    wat::parse_str(format!(
        r#"(module
            {extra}
            (func (export "armbench_abi_version") (result i32) (i32.const 1))
            (func (export "step") (param f64) (result f64) {step_body}))"#
    ))
    .expect("valid text")
}

fn tiny_verdict(bytes: &[u8]) -> Result<(), ModuleError> {
    WasmModule::from_bytes(&TINY, bytes).map(|_| ())
}

/// Asserts the module made with `n` items passes and with `n + 1` is refused with `what`.
fn at_and_past(n: u64, make: impl Fn(u64) -> Vec<u8>, expected: impl Fn(&StructureError) -> bool) {
    if let Err(e) = tiny_verdict(&make(n)) {
        panic!("at the limit ({n}) the module should be accepted, got: {e}");
    }
    match tiny_verdict(&make(n + 1)) {
        Err(ModuleError::Structure(e)) if expected(&e) => {}
        other => panic!(
            "past the limit ({}) expected a structural refusal, got {other:?}",
            n + 1
        ),
    }
}

fn module_count(what: ModuleCount) -> impl Fn(&StructureError) -> bool {
    move |e| matches!(e, StructureError::Module { what: w, .. } if *w == what)
}

fn function_count(what: FunctionCount) -> impl Fn(&StructureError) -> bool {
    move |e| matches!(e, StructureError::Function { what: w, function: 1, .. } if *w == what)
}

fn repeat(text: &str, n: u64) -> String {
    text.repeat(n as usize)
}

#[test]
fn every_module_count_is_refused_exactly_past_its_limit() {
    let l = tiny_limits();
    // The ABI module has 3 types' worth of functions at most: 2 functions, types () -> i32 and
    // (f64) -> f64.
    at_and_past(
        l.max_types - 2,
        |n| abi_module(&repeat("(type (func (param i64)))", n), "(local.get 0)"),
        module_count(ModuleCount::Types),
    );
    at_and_past(
        l.max_functions - 2,
        |n| abi_module(&repeat("(func)", n), "(local.get 0)"),
        module_count(ModuleCount::Functions),
    );
    at_and_past(
        l.max_tables,
        |n| abi_module(&repeat("(table 1 funcref)", n), "(local.get 0)"),
        module_count(ModuleCount::Tables),
    );
    at_and_past(
        l.max_globals,
        |n| abi_module(&repeat("(global f64 (f64.const 0))", n), "(local.get 0)"),
        module_count(ModuleCount::Globals),
    );
    at_and_past(
        l.max_exports - 2,
        |n| {
            let globals: String = (0..n)
                .map(|i| format!("(global (export \"g{i}\") f64 (f64.const 0))"))
                .collect();
            abi_module(&globals, "(local.get 0)")
        },
        module_count(ModuleCount::Exports),
    );
    at_and_past(
        l.max_element_segments,
        |n| {
            abi_module(
                &format!(
                    "(table 10 funcref) {}",
                    repeat("(elem (i32.const 0) func 0)", n)
                ),
                "(local.get 0)",
            )
        },
        module_count(ModuleCount::ElementSegments),
    );
    at_and_past(
        l.max_element_entries,
        |n| {
            abi_module(
                &format!(
                    "(table 10 funcref) (elem (i32.const 0) func {})",
                    repeat("0 ", n)
                ),
                "(local.get 0)",
            )
        },
        module_count(ModuleCount::ElementEntries),
    );
    at_and_past(
        l.max_data_segments,
        |n| {
            abi_module(
                &format!("(memory 1) {}", repeat("(data (i32.const 0) \"x\")", n)),
                "(local.get 0)",
            )
        },
        module_count(ModuleCount::DataSegments),
    );
    // Imports and tags: past the limit the structural refusal comes first; at the limit the
    // module is refused anyway (imports are not allowed; tags need the exceptions proposal), so
    // only the refusal past it is checked.
    let imports = |n| abi_module(&repeat("(import \"env\" \"f\" (func))", n), "(local.get 0)");
    assert!(!matches!(
        tiny_verdict(&imports(l.max_imports)),
        Err(ModuleError::Structure(_))
    ));
    assert!(matches!(
        tiny_verdict(&imports(l.max_imports + 1)),
        Err(ModuleError::Structure(StructureError::Module {
            what: ModuleCount::Imports,
            ..
        }))
    ));
    let tags = |n: u64| abi_module(&repeat("(tag)", n), "(local.get 0)");
    assert!(matches!(
        tiny_verdict(&tags(l.max_tags + 1)),
        Err(ModuleError::Structure(StructureError::Module {
            what: ModuleCount::Tags,
            ..
        }))
    ));
}

#[test]
fn every_function_count_is_refused_exactly_past_its_limit() {
    let l = tiny_limits();
    // Locals: the parameter counts.
    at_and_past(
        l.max_function_locals - 1,
        |n| abi_module("", &format!("{} (local.get 0)", repeat("(local f64)", n))),
        function_count(FunctionCount::Locals),
    );
    // Depth: nested blocks.
    at_and_past(
        l.max_nesting_depth,
        |n| {
            abi_module(
                "",
                &format!("{} (local.get 0)", repeat("block ", n) + &repeat("end ", n)),
            )
        },
        function_count(FunctionCount::NestingDepth),
    );
    // Blocks: in a row (block, if, loop all count).
    at_and_past(
        l.max_function_blocks,
        |n| {
            let kinds = ["(block)", "(if (i32.const 0) (then))", "(block)"];
            let code: String = (0..n).map(|i| kinds[i as usize % 3]).collect();
            abi_module("", &format!("{code} (local.get 0)"))
        },
        function_count(FunctionCount::Blocks),
    );
    // Loops: in a row, with the one parameter (loops x locals stays under 12 up to 3 loops).
    at_and_past(
        l.max_function_loops,
        |n| abi_module("", &format!("{} (local.get 0)", repeat("(loop)", n))),
        function_count(FunctionCount::Loops),
    );
    // Locals times loops: 2 loops, 6 locals = 12 (at the limit); 7 locals would be over the
    // locals limit, so 3 loops x 5 locals = 15.
    let product = |loops: u64, locals: u64| {
        abi_module(
            "",
            &format!(
                "{} {} (local.get 0)",
                repeat("(local f64)", locals - 1),
                repeat("(loop)", loops)
            ),
        )
    };
    assert!(tiny_verdict(&product(2, 6)).is_ok());
    assert!(matches!(
        tiny_verdict(&product(3, 5)),
        Err(ModuleError::Structure(StructureError::Function {
            what: FunctionCount::LocalsTimesLoops,
            count: 15,
            ..
        }))
    ));
    // Bytes of one body.
    let bytes = |n: u64| abi_module("", &format!("{} (local.get 0)", repeat("nop ", n)));
    let fits = (1..400)
        .rev()
        .find(|&n| tiny_verdict(&bytes(n)).is_ok())
        .unwrap();
    assert!(matches!(
        tiny_verdict(&bytes(fits + 1)),
        Err(ModuleError::Structure(StructureError::Function {
            what: FunctionCount::Bytes,
            count: 201,
            limit: 200,
            ..
        }))
    ));
}

/// The code section as a whole (every body within its own limit): 8 MiB of plain calls over
/// many functions compiled for 30–49 s, which no per-function count could stop.
#[test]
fn the_code_section_is_refused_past_its_size_before_any_body_is_read() {
    // Two functions of `nops` besides the ABI's two (the tiny limit is four functions).
    let section = |nops: u64| {
        abi_module(
            &repeat(&format!("(func {})", repeat("nop ", nops)), 2),
            "(local.get 0)",
        )
    };
    let fits = (1..200)
        .rev()
        .find(|&n| tiny_verdict(&section(n)).is_ok())
        .unwrap();
    let e = tiny_verdict(&section(fits + 1)).unwrap_err();
    assert!(
        matches!(
            e,
            ModuleError::Structure(StructureError::Module {
                what: ModuleCount::CodeBytes,
                limit: 400,
                ..
            })
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("bytes of code (all function bodies together), over the limit of 400"),
        "{e}"
    );
}

#[test]
fn the_module_totals_of_blocks_loops_and_their_product_are_refused_past_their_limits() {
    let l = tiny_limits();
    assert_eq!(
        (l.max_blocks, l.max_loops, l.max_locals_times_loops),
        (8, 4, 16)
    );
    // Spread over functions, each within its own limits.
    let spread = |per_function: &str, functions: u64| {
        abi_module(
            &repeat(&format!("(func {per_function})"), functions),
            "(local.get 0)",
        )
    };
    // Blocks: 4 functions would be over the function limit: 2 extra functions of 4 blocks = 8.
    assert!(tiny_verdict(&spread(&repeat("(block)", 4), 2)).is_ok());
    assert!(matches!(
        tiny_verdict(&spread(&(repeat("(block)", 4) + "(block)"), 2)),
        Err(ModuleError::Structure(StructureError::Module {
            what: ModuleCount::Blocks,
            ..
        }))
    ));
    // Loops: 2 x 2 = 4, then 2 x 3 = 6.
    assert!(tiny_verdict(&spread(&repeat("(loop)", 2), 2)).is_ok());
    assert!(matches!(
        tiny_verdict(&spread(&repeat("(loop)", 3), 2)),
        Err(ModuleError::Structure(StructureError::Module {
            what: ModuleCount::Loops,
            ..
        }))
    ));
    // Locals times loops, summed: 2 functions of 4 locals x 2 loops = 16, then 5 x 2 twice = 20.
    let product = |locals: u64| format!("{} (loop) (loop)", repeat("(local i32)", locals));
    assert!(tiny_verdict(&spread(&product(4), 2)).is_ok());
    assert!(matches!(
        tiny_verdict(&spread(&product(5), 2)),
        Err(ModuleError::Structure(StructureError::Module {
            what: ModuleCount::LocalsTimesLoops,
            count: 20,
            limit: 16
        }))
    ));
}

#[test]
fn call_values_and_carried_values_are_refused_exactly_past_their_limits() {
    let l = tiny_limits();
    // A callee `(f64 f64) -> f64` is three values plus one for the call: 4 per call.
    let callee = "(func $two (param f64 f64) (result f64) (local.get 0))";
    let calls = |n: u64| {
        abi_module(
            callee,
            &format!("(local.get 0) {} ", repeat("(local.get 0) (call $two) ", n)),
        )
    };
    assert_eq!(l.max_function_call_values, 7);
    assert!(tiny_verdict(&calls(1)).is_ok());
    assert!(matches!(
        tiny_verdict(&calls(2)),
        Err(ModuleError::Structure(StructureError::Function {
            what: FunctionCount::CallValues,
            count: 8,
            limit: 7,
            ..
        }))
    ));
    // A plain call of `() -> ()` counts one: seven of them are at the limit.
    let plain = |n: u64| {
        abi_module(
            "(func $f)",
            &format!("{} (local.get 0)", repeat("(call $f) ", n)),
        )
    };
    // (`step` is function #2 after `$f`.)
    at_and_past(7, plain, |e| {
        matches!(
            e,
            StructureError::Function {
                what: FunctionCount::CallValues,
                function: 2,
                ..
            }
        )
    });
    // Carried values: a block of n results carries n; a `br` to it n more.
    let results = |n: u64| {
        format!(
            "(block (result {}) {}) {}",
            repeat("f64 ", n),
            repeat("(local.get 0) ", n),
            repeat("drop ", n)
        )
    };
    at_and_past(
        6,
        |n| abi_module("", &format!("{} (local.get 0)", results(n))),
        function_count(FunctionCount::CarriedValues),
    );
    let branch = |n: u64| {
        abi_module(
            "",
            &format!(
                "(block (result {}) (br 0 {})) {} (local.get 0)",
                repeat("f64 ", n),
                repeat("(local.get 0) ", n),
                repeat("drop ", n)
            ),
        )
    };
    assert!(
        tiny_verdict(&branch(3)).is_ok(),
        "3 results and a br of 3 carry 6"
    );
    assert!(matches!(
        tiny_verdict(&branch(4)),
        Err(ModuleError::Structure(StructureError::Function {
            what: FunctionCount::CarriedValues,
            count: 8,
            ..
        }))
    ));
    // Branches: each label of a `br_table` counts, its last (the default) too.
    let table = |n: u64| {
        abi_module(
            "",
            &format!(
                "(block (br_table {} (i32.const 0))) (local.get 0)",
                repeat("0 ", n)
            ),
        )
    };
    at_and_past(5, table, function_count(FunctionCount::Branches));
    // Carried values times blocks and branches: a block of five results and three empty
    // blocks are 5 x 4 = 20, at the limit; a fourth empty block makes 25.
    let product = |empty: u64| {
        abi_module(
            "",
            &format!("{} {} (local.get 0)", results(5), repeat("(block) ", empty)),
        )
    };
    at_and_past(
        3,
        product,
        function_count(FunctionCount::CarriedValuesTimesEdges),
    );
}

#[test]
fn text_is_checked_as_the_binary_it_becomes() {
    // The same limit, reached from WebAssembly text.
    let wat = format!(
        r#"(module
            (func (export "armbench_abi_version") (result i32) (i32.const 1))
            (func (export "step") (param f64) (result f64) {} (local.get 0)))"#,
        repeat("(loop)", 1_001)
    );
    let e = structure_error("1001 loops as text", wat.as_bytes());
    assert!(
        matches!(
            e,
            StructureError::Function {
                what: FunctionCount::Loops,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn a_module_the_parser_cannot_read_is_invalid_not_over_a_limit() {
    // A code section cut in the middle of a body.
    let mut bytes = Builder::step(0, vec![0x44, 0, 0]).build();
    bytes.truncate(bytes.len() - 1);
    let err = WasmModule::from_bytes(&ENGINE, &bytes).unwrap_err();
    assert!(matches!(err, ModuleError::Invalid { .. }), "{err:?}");
}

// ---------------------------------------------------------------------------------------------
// The ABI states every number.

#[test]
fn the_abi_readme_states_every_structural_limit() {
    let readme = include_str!("../../../../controller-abi/README.md");
    let section = &readme[readme.find("## 5.").unwrap()..readme.find("## 6.").unwrap()];
    let l = StructuralLimits::ABI_V1;
    let thousands = |n: u64| {
        let digits = n.to_string();
        let mut out = String::new();
        for (i, c) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i).is_multiple_of(3) {
                out.push(' ');
            }
            out.push(c);
        }
        out
    };
    for (row, n) in [
        ("| types |", l.max_types),
        ("| imports |", l.max_imports),
        ("| functions, imported and defined |", l.max_functions),
        ("| tables |", l.max_tables),
        ("| globals |", l.max_globals),
        ("| exception tags |", l.max_tags),
        ("| exports |", l.max_exports),
        ("| element segments |", l.max_element_segments),
        (
            "| entries of all element segments together |",
            l.max_element_entries,
        ),
        ("| data segments |", l.max_data_segments),
        (
            "| locals of one function, parameters included |",
            l.max_function_locals,
        ),
        (
            "| `block`, `loop`, `if`, `try`, `try_table` in one function |",
            l.max_function_blocks,
        ),
        ("| `loop`s in one function |", l.max_function_loops),
        (
            "| nesting depth of blocks, loops, ifs and trys in one function |",
            l.max_nesting_depth,
        ),
        (
            "| locals × loops of one function |",
            l.max_function_locals_times_loops,
        ),
        (
            "| `block`, `loop`, `if`, `try`, `try_table` in the whole module |",
            l.max_blocks,
        ),
        ("| `loop`s in the whole module |", l.max_loops),
        (
            "| locals × loops, summed over the functions |",
            l.max_locals_times_loops,
        ),
        (
            "| call values of one function: each call one, plus its callee's parameters and results |",
            l.max_function_call_values,
        ),
        (
            "| call values, summed over the functions |",
            l.max_call_values,
        ),
        (
            "| values carried by the block types (parameters and results) and branches (the target's values) of one function |",
            l.max_function_carried_values,
        ),
        (
            "| branches of one function: `br`, `br_if`, `br_on_*`, each label of a `br_table` |",
            l.max_function_branches,
        ),
        ("| branches in the whole module |", l.max_branches),
        (
            "| carried values × (blocks and branches) of one function |",
            l.max_function_carried_values_times_edges,
        ),
        (
            "| carried values × (blocks and branches), summed over the functions |",
            l.max_carried_values_times_edges,
        ),
    ] {
        let line = section
            .lines()
            .find(|line| line.starts_with(row))
            .unwrap_or_else(|| panic!("README §5 has no row {row:?}"));
        assert!(
            line.contains(&format!("| {} |", thousands(n))),
            "README §5 row {row:?} should state {}: {line}",
            thousands(n)
        );
    }
    assert_eq!(l.max_function_bytes, 256 << 10);
    assert!(section.contains("| bytes of one function body | 256 KiB |"));
    assert_eq!(l.max_code_bytes, 1 << 20);
    assert!(
        section.contains("| bytes of all function bodies together (the code section) | 1 MiB |")
    );
}
