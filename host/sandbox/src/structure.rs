//! The structural limits of a module, checked by reading its binary before it is compiled.
//!
//! Compiling is the one thing the judge does with a module that fuel and the epoch deadline do
//! not bound, and Cranelift's time and memory are not linear in every dimension of a module:
//! the number of functions, the locals a loop nest keeps alive, the blocks of one function, the
//! entries of an element segment. A module of a few hundred kilobytes can keep the compiler busy
//! for minutes and take gigabytes. So before any compilation the bytes are read once with
//! `wasmparser` (the parser wasmtime itself uses), every count that drives the compiler's cost
//! is taken, and a module over any of [`StructuralLimits`] is refused with a
//! [`StructureError`] that names the count and the limit.
//!
//! The scan is one linear pass over the bytes that allocates nothing per operator and stops
//! at the first count over its limit, so it costs little more than reading the module
//! (`tests/it/structural_limits.rs` prints the time it takes for each bomb and for a large
//! module). It does not validate: a module that is malformed for the parser is refused
//! here as invalid, everything else wasmtime validates afterwards as before.
//!
//! Every limit is far above what a controller needs (the organisers' controllers and the
//! fixtures of the test suite use a few percent of each at most), and each is stated in the ABI
//! (`controller-abi/README.md` §5).

use std::fmt;

use wasmparser::{
    BlockType, CompositeInnerType, Encoding, FunctionBody, Operator, OperatorsReader, Parser,
    Payload, TypeRef,
};

/// The limits on the structure of a module. [`StructuralLimits::ABI_V1`] is what ABI version 1
/// states.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StructuralLimits {
    /// Types (function signatures) in the type section.
    pub max_types: u64,
    /// Imports (each import is refused anyway; this bounds the work of listing them).
    pub max_imports: u64,
    /// Functions, imported and defined.
    pub max_functions: u64,
    /// Tables, imported and defined.
    pub max_tables: u64,
    /// Globals, imported and defined.
    pub max_globals: u64,
    /// Exception tags, imported and defined.
    pub max_tags: u64,
    /// Exports.
    pub max_exports: u64,
    /// Element segments.
    pub max_element_segments: u64,
    /// Entries of all element segments together.
    pub max_element_entries: u64,
    /// Data segments (their bytes are part of the module, so the module's size caps those).
    pub max_data_segments: u64,
    /// Bytes of the code section: every function body together. The compiler's time grows
    /// with the code it is given (8 MiB of plain calls took 30–49 s), so no per-function count
    /// can bound it alone.
    pub max_code_bytes: u64,
    /// Bytes of one function body (its locals declaration and its code).
    pub max_function_bytes: u64,
    /// Locals of one function, its parameters included.
    pub max_function_locals: u64,
    /// `block`, `loop`, `if`, `try` and `try_table` instructions in one function.
    pub max_function_blocks: u64,
    /// `loop` instructions in one function.
    pub max_function_loops: u64,
    /// How deeply blocks, loops, ifs and trys nest in one function (the body itself is depth 0).
    pub max_nesting_depth: u64,
    /// Over one function: its locals (parameters included) times its loops. Each loop of a
    /// function makes the compiler carry every local around it, so this product, not either
    /// factor, is what a loop nest costs.
    pub max_function_locals_times_loops: u64,
    /// `block`, `loop`, `if`, `try` and `try_table` instructions in the whole module.
    pub max_blocks: u64,
    /// `loop` instructions in the whole module.
    pub max_loops: u64,
    /// The sum over the module's functions of each one's locals times loops.
    pub max_locals_times_loops: u64,
    /// Over one function: each call (`call`, `call_indirect`, `call_ref` and their `return_`
    /// forms) counts one plus its callee's parameters and results. The compiler's time and
    /// memory grow with every value a call passes (a chain of calls of 100 parameters and 100
    /// results, two bytes each, took 26 s and 540 MB in 33 kB), and with every call even of no
    /// values (960 kB of plain calls over four functions, 6.6 s).
    pub max_function_call_values: u64,
    /// The sum of every function's call values.
    pub max_call_values: u64,
    /// Over one function: the values that its block types (`block`, `loop`, `if`, `try`,
    /// `try_table`: parameters and results) and its branches (`br`, `br_if`, each target of a
    /// `br_table`, `br_on_*`: the target label's values) carry.
    pub max_function_carried_values: u64,
    /// `br`, `br_if`, `br_on_*` and the targets of every `br_table` (the default included) in
    /// one function: each is an edge of the compiler's control-flow graph, and `br_if` a block of
    /// its own, so that their number makes the compiler quadratic as blocks do (20 000 `br_if`s in
    /// one function took 2.4 s).
    pub max_function_branches: u64,
    /// Branches in the whole module: each costs the compiler about 50 µs (100 000 `br_if`s over
    /// 20 functions took 5.4 s).
    pub max_branches: u64,
    /// Over one function: its carried values times its blocks and branches together. The
    /// compiler keeps, for each value a block or branch carries, data of the size of the
    /// function's control-flow graph: 1000 blocks in a row each passing on 100 values took
    /// 400 MB in 3 kB.
    pub max_function_carried_values_times_edges: u64,
    /// The sum over the module's functions of each one's carried values times blocks and
    /// branches: the compiler's time is that sum's (126 functions at the function's limit took
    /// 5.7 s).
    pub max_carried_values_times_edges: u64,
}

impl StructuralLimits {
    /// The structural limits of ABI version 1.
    pub const ABI_V1: StructuralLimits = StructuralLimits {
        max_types: 10_000,
        max_imports: 1_000,
        max_functions: 10_000,
        max_tables: 16,
        max_globals: 10_000,
        max_tags: 1_000,
        max_exports: 10_000,
        max_element_segments: 10_000,
        max_element_entries: 100_000,
        max_data_segments: 10_000,
        max_code_bytes: 1 << 20,
        max_function_bytes: 256 << 10,
        max_function_locals: 5_000,
        max_function_blocks: 5_000,
        max_function_loops: 1_000,
        max_nesting_depth: 1_000,
        max_function_locals_times_loops: 50_000,
        max_blocks: 100_000,
        max_loops: 10_000,
        max_locals_times_loops: 250_000,
        max_function_call_values: 20_000,
        max_call_values: 100_000,
        max_function_carried_values: 10_000,
        max_function_branches: 5_000,
        max_branches: 20_000,
        max_function_carried_values_times_edges: 2_000_000,
        max_carried_values_times_edges: 20_000_000,
    };

    /// No limit at all (for measuring a module's shape).
    pub const UNLIMITED: StructuralLimits = StructuralLimits {
        max_types: u64::MAX,
        max_imports: u64::MAX,
        max_functions: u64::MAX,
        max_tables: u64::MAX,
        max_globals: u64::MAX,
        max_tags: u64::MAX,
        max_exports: u64::MAX,
        max_element_segments: u64::MAX,
        max_element_entries: u64::MAX,
        max_data_segments: u64::MAX,
        max_code_bytes: u64::MAX,
        max_function_bytes: u64::MAX,
        max_function_locals: u64::MAX,
        max_function_blocks: u64::MAX,
        max_function_loops: u64::MAX,
        max_nesting_depth: u64::MAX,
        max_function_locals_times_loops: u64::MAX,
        max_blocks: u64::MAX,
        max_loops: u64::MAX,
        max_locals_times_loops: u64::MAX,
        max_function_call_values: u64::MAX,
        max_call_values: u64::MAX,
        max_function_carried_values: u64::MAX,
        max_function_branches: u64::MAX,
        max_branches: u64::MAX,
        max_function_carried_values_times_edges: u64::MAX,
        max_carried_values_times_edges: u64::MAX,
    };
}

impl Default for StructuralLimits {
    fn default() -> Self {
        Self::ABI_V1
    }
}

/// A count of the whole module that has a limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModuleCount {
    Types,
    Imports,
    Functions,
    Tables,
    Globals,
    Tags,
    Exports,
    ElementSegments,
    ElementEntries,
    DataSegments,
    /// Bytes of the code section.
    CodeBytes,
    /// `block`, `loop`, `if`, `try`, `try_table` over all functions.
    Blocks,
    /// `loop` over all functions.
    Loops,
    /// Locals times loops, summed over the functions.
    LocalsTimesLoops,
    /// Call values, summed over the functions.
    CallValues,
    /// Branches over all functions.
    Branches,
    /// Carried values times blocks and branches, summed over the functions.
    CarriedValuesTimesEdges,
    /// Blocks open at once in a module's text, read before the text is parsed.
    TextNesting,
}

impl ModuleCount {
    fn words(self) -> &'static str {
        match self {
            ModuleCount::Types => "types",
            ModuleCount::Imports => "imports",
            ModuleCount::Functions => "functions",
            ModuleCount::Tables => "tables",
            ModuleCount::Globals => "globals",
            ModuleCount::Tags => "tags",
            ModuleCount::Exports => "exports",
            ModuleCount::ElementSegments => "element segments",
            ModuleCount::ElementEntries => "element-segment entries",
            ModuleCount::DataSegments => "data segments",
            ModuleCount::CodeBytes => "bytes of code (all function bodies together)",
            ModuleCount::Blocks => "block, loop, if and try instructions",
            ModuleCount::Loops => "loops",
            ModuleCount::LocalsTimesLoops => "locals times loops (summed over the functions)",
            ModuleCount::Branches => "branches (br, br_if, br_on_* and br_table targets)",
            ModuleCount::CarriedValuesTimesEdges => {
                "carried values times blocks and branches (summed over the functions)"
            }
            ModuleCount::TextNesting => {
                "blocks open at once in the text (block, loop, if, try; folded or not)"
            }
            ModuleCount::CallValues => {
                "call values (each call one, plus its callee's parameters and results; summed over the functions)"
            }
        }
    }
}

impl fmt::Display for ModuleCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.words())
    }
}

/// A count of one function that has a limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FunctionCount {
    /// Bytes of the body.
    Bytes,
    /// Locals, parameters included.
    Locals,
    /// `block`, `loop`, `if`, `try`, `try_table`.
    Blocks,
    Loops,
    /// Nesting depth of blocks, loops, ifs and trys.
    NestingDepth,
    /// Locals (parameters included) times loops.
    LocalsTimesLoops,
    /// Each call one, plus its callee's parameters and results.
    CallValues,
    /// Values carried by block types and branches.
    CarriedValues,
    /// `br`, `br_if`, `br_on_*`, `br_table` targets.
    Branches,
    /// Carried values times blocks and branches.
    CarriedValuesTimesEdges,
}

impl FunctionCount {
    fn words(self) -> &'static str {
        match self {
            FunctionCount::Bytes => "bytes of code",
            FunctionCount::Locals => "locals (parameters included)",
            FunctionCount::Blocks => "block, loop, if and try instructions",
            FunctionCount::Loops => "loops",
            FunctionCount::NestingDepth => "levels of nested blocks, loops, ifs and trys",
            FunctionCount::LocalsTimesLoops => "locals times loops",
            FunctionCount::CallValues => {
                "call values (each call one, plus its callee's parameters and results)"
            }
            FunctionCount::CarriedValues => "values carried by block types and branches",
            FunctionCount::Branches => "branches (br, br_if, br_on_* and br_table targets)",
            FunctionCount::CarriedValuesTimesEdges => "carried values times blocks and branches",
        }
    }
}

impl fmt::Display for FunctionCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.words())
    }
}

/// A module over one of the [`StructuralLimits`]. `count` is what was counted when the scan
/// stopped: the scan stops at the first count over its limit, so it may be a lower bound
/// (at least that many).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StructureError {
    #[error("{count} {what}, over the limit of {limit}")]
    Module {
        what: ModuleCount,
        count: u64,
        limit: u64,
    },
    /// `function` is the index in the function index space (imported functions first).
    #[error("function #{function} has {count} {what}, over the limit of {limit}")]
    Function {
        function: u32,
        what: FunctionCount,
        count: u64,
        limit: u64,
    },
}

/// What a scan found: the largest value of each count (all of them, when the module is within
/// its limits). For tests and for measuring real modules.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ModuleShape {
    pub types: u64,
    pub imports: u64,
    pub functions: u64,
    pub tables: u64,
    pub globals: u64,
    pub tags: u64,
    pub exports: u64,
    pub element_segments: u64,
    pub element_entries: u64,
    pub data_segments: u64,
    pub code_bytes: u64,
    /// The largest value of each count over the module's functions.
    pub max_function_bytes: u64,
    pub max_function_locals: u64,
    pub max_function_blocks: u64,
    pub max_function_loops: u64,
    pub max_nesting_depth: u64,
    pub max_function_locals_times_loops: u64,
    pub max_function_call_values: u64,
    pub max_function_carried_values: u64,
    pub max_function_branches: u64,
    pub max_function_carried_values_times_edges: u64,
    /// Module totals of the counts of functions.
    pub blocks: u64,
    pub loops: u64,
    pub locals_times_loops: u64,
    pub call_values: u64,
    pub branches: u64,
    pub carried_values_times_edges: u64,
}

/// Why a scan stopped.
#[derive(Debug)]
pub(crate) enum ScanError {
    /// Over a limit.
    Limit(StructureError),
    /// The bytes are not a well-formed module (wasmparser's message, one line).
    Malformed(String),
}

impl From<wasmparser::BinaryReaderError> for ScanError {
    fn from(e: wasmparser::BinaryReaderError) -> Self {
        ScanError::Malformed(e.to_string())
    }
}

impl From<StructureError> for ScanError {
    fn from(e: StructureError) -> Self {
        ScanError::Limit(e)
    }
}

/// The shape of a module binary (every count the limits are about), or why it cannot be read.
/// For tools and tests: measuring how far a real module is from each limit.
/// How many blocks a WebAssembly text holds open at once: `block`, `loop`, `if`, `try` and `try_table`, folded (`(block …)`, closed
/// by its parenthesis) or flat (closed by `end`), outside comments and strings.
///
/// Why before parsing: the text parser resolves a label by searching the labels open around it,
/// so a text of many nested named blocks and many branches to the outermost costs the product
/// of the two (80 000 of each: 1.8 MB and 6 s to parse), all of it before the binary's limits
/// are read. The binary's own nesting limit then caps that search: a text over it would be
/// refused on its binary anyway, so refusing it here changes no verdict but the time it takes.
pub fn text_nesting_depth(text: &[u8]) -> u64 {
    const BLOCKS: [&[u8]; 5] = [b"block", b"loop", b"if", b"try", b"try_table"];
    // One entry per open parenthesis: whether it opened a folded block.
    let mut parens: Vec<bool> = Vec::new();
    let (mut depth, mut deepest) = (0u64, 0u64);
    let mut after_paren = false;
    let mut i = 0;
    while i < text.len() {
        match text[i] {
            b';' if text.get(i + 1) == Some(&b';') => {
                while i < text.len() && text[i] != b'\n' {
                    i += 1;
                }
            }
            b'(' if text.get(i + 1) == Some(&b';') => {
                // Block comments nest.
                let mut open = 1;
                i += 2;
                while i < text.len() && open > 0 {
                    if text[i..].starts_with(b"(;") {
                        open += 1;
                        i += 2;
                    } else if text[i..].starts_with(b";)") {
                        open -= 1;
                        i += 2;
                    } else {
                        i += 1;
                    }
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < text.len() && text[i] != b'"' {
                    i += if text[i] == b'\\' { 2 } else { 1 };
                }
                after_paren = false;
            }
            b'(' => {
                parens.push(false);
                after_paren = true;
            }
            b')' => {
                if parens.pop() == Some(true) {
                    depth = depth.saturating_sub(1);
                }
                after_paren = false;
            }
            c if c.is_ascii_whitespace() => {}
            _ => {
                let start = i;
                while i < text.len() && !b"()\" ;".contains(&text[i]) && !text[i].is_ascii_whitespace() {
                    i += 1;
                }
                if i == start {
                    // A lone `;` (not a comment): a character of no token.
                    i += 1;
                    after_paren = false;
                    continue;
                }
                let token = &text[start..i];
                if BLOCKS.contains(&token) {
                    depth += 1;
                    deepest = deepest.max(depth);
                    if after_paren {
                        if let Some(folded) = parens.last_mut() {
                            *folded = true;
                        }
                    }
                } else if token == b"end" || token == b"delegate" {
                    depth = depth.saturating_sub(1);
                }
                after_paren = false;
                continue;
            }
        }
        i += 1;
    }
    deepest
}

pub fn module_shape(bytes: &[u8]) -> Result<ModuleShape, String> {
    match scan(bytes, &StructuralLimits::UNLIMITED) {
        Ok(shape) => Ok(shape),
        Err(ScanError::Malformed(reason)) => Err(reason),
        Err(ScanError::Limit(e)) => Err(e.to_string()),
    }
}

/// Checks a module binary against `limits` and returns its shape. A component (not a core
/// module) is left to wasmtime, which refuses it with its own message; so are things the parser
/// reads but wasmtime does not accept (validation is wasmtime's).
pub(crate) fn scan(bytes: &[u8], limits: &StructuralLimits) -> Result<ModuleShape, ScanError> {
    let mut scanner = Scanner {
        limits,
        shape: ModuleShape::default(),
        arity_of_type: Vec::new(),
        type_of_function: Vec::new(),
        labels: Vec::new(),
        imported_functions: 0,
        next_body: 0,
    };
    for payload in Parser::new(0).parse_all(bytes) {
        if scanner.payload(payload?)? == Flow::Stop {
            break;
        }
    }
    Ok(scanner.shape)
}

#[derive(PartialEq, Eq)]
enum Flow {
    Continue,
    Stop,
}

struct Scanner<'l> {
    limits: &'l StructuralLimits,
    shape: ModuleShape,
    /// Parameters and results of each type (none for a type that is not a function type).
    arity_of_type: Vec<Arity>,
    /// The type index of each function, imported ones first.
    type_of_function: Vec<u32>,
    /// Scratch space for [`scan_body`], reused from body to body.
    labels: Vec<u32>,
    imported_functions: u32,
    /// Index (among the defined functions) of the next code-section entry.
    next_body: u32,
}

/// Adds `n` to a module count and checks it against its limit.
fn add(count: &mut u64, n: u64, limit: u64, what: ModuleCount) -> Result<(), StructureError> {
    *count = count.saturating_add(n);
    if *count > limit {
        return Err(StructureError::Module {
            what,
            count: *count,
            limit,
        });
    }
    Ok(())
}

/// Refuses a section whose header alone claims more items than the limit.
fn check_header(count: u32, limit: u64, what: ModuleCount) -> Result<(), StructureError> {
    if u64::from(count) > limit {
        return Err(StructureError::Module {
            what,
            count: u64::from(count),
            limit,
        });
    }
    Ok(())
}

impl Scanner<'_> {
    fn payload(&mut self, payload: Payload<'_>) -> Result<Flow, ScanError> {
        let l = self.limits;
        let s = &mut self.shape;
        match payload {
            // A component is left to wasmtime, which refuses it with its own message.
            Payload::Version { encoding, .. } if encoding != Encoding::Module => {
                return Ok(Flow::Stop);
            }
            Payload::TypeSection(reader) => {
                // The header's count first, so a huge count costs nothing; then each type, as
                // a recursion group may hold several.
                check_header(reader.count(), l.max_types, ModuleCount::Types)?;
                for group in reader {
                    for sub in group?.into_types() {
                        add(&mut s.types, 1, l.max_types, ModuleCount::Types)?;
                        let arity = match &sub.composite_type.inner {
                            CompositeInnerType::Func(f) => Arity {
                                params: f.params().len() as u32,
                                results: f.results().len() as u32,
                            },
                            _ => Arity::default(),
                        };
                        self.arity_of_type.push(arity);
                    }
                }
            }
            Payload::ImportSection(reader) => {
                // Groups of compact imports hold several each: counted again one by one.
                check_header(reader.count(), l.max_imports, ModuleCount::Imports)?;
                for import in reader.into_imports() {
                    add(&mut s.imports, 1, l.max_imports, ModuleCount::Imports)?;
                    match import?.ty {
                        TypeRef::Func(ty) | TypeRef::FuncExact(ty) => {
                            self.type_of_function.push(ty);
                            self.imported_functions = self.imported_functions.saturating_add(1);
                            add(&mut s.functions, 1, l.max_functions, ModuleCount::Functions)?;
                        }
                        TypeRef::Table(_) => {
                            add(&mut s.tables, 1, l.max_tables, ModuleCount::Tables)?
                        }
                        TypeRef::Global(_) => {
                            add(&mut s.globals, 1, l.max_globals, ModuleCount::Globals)?
                        }
                        TypeRef::Tag(_) => add(&mut s.tags, 1, l.max_tags, ModuleCount::Tags)?,
                        TypeRef::Memory(_) => {}
                    }
                }
            }
            Payload::FunctionSection(reader) => {
                add(
                    &mut s.functions,
                    u64::from(reader.count()),
                    l.max_functions,
                    ModuleCount::Functions,
                )?;
                for ty in reader {
                    self.type_of_function.push(ty?);
                }
            }
            Payload::TableSection(reader) => {
                add(
                    &mut s.tables,
                    u64::from(reader.count()),
                    l.max_tables,
                    ModuleCount::Tables,
                )?;
            }
            Payload::GlobalSection(reader) => {
                add(
                    &mut s.globals,
                    u64::from(reader.count()),
                    l.max_globals,
                    ModuleCount::Globals,
                )?;
            }
            Payload::TagSection(reader) => {
                add(
                    &mut s.tags,
                    u64::from(reader.count()),
                    l.max_tags,
                    ModuleCount::Tags,
                )?;
            }
            Payload::ExportSection(reader) => {
                add(
                    &mut s.exports,
                    u64::from(reader.count()),
                    l.max_exports,
                    ModuleCount::Exports,
                )?;
            }
            Payload::ElementSection(reader) => {
                add(
                    &mut s.element_segments,
                    u64::from(reader.count()),
                    l.max_element_segments,
                    ModuleCount::ElementSegments,
                )?;
                // Reading a segment's header skips its entries (a linear walk over bytes that
                // are in the module anyway); the count is checked before the next one.
                for segment in reader {
                    let entries = match segment?.items {
                        wasmparser::ElementItems::Functions(items) => items.count(),
                        wasmparser::ElementItems::Expressions(_, items) => items.count(),
                    };
                    add(
                        &mut s.element_entries,
                        u64::from(entries),
                        l.max_element_entries,
                        ModuleCount::ElementEntries,
                    )?;
                }
            }
            Payload::DataSection(reader) => {
                add(
                    &mut s.data_segments,
                    u64::from(reader.count()),
                    l.max_data_segments,
                    ModuleCount::DataSegments,
                )?;
            }
            Payload::CodeSectionStart { count, size, .. } => {
                // Checked before any body is read.
                add(
                    &mut s.code_bytes,
                    u64::from(size),
                    l.max_code_bytes,
                    ModuleCount::CodeBytes,
                )?;
                // Normally equal to the function section's count; a module whose code section
                // claims more is invalid, but it must not be read body by body first.
                let defined = u64::from(count);
                let total = u64::from(self.imported_functions).saturating_add(defined);
                if total > l.max_functions {
                    return Err(StructureError::Module {
                        what: ModuleCount::Functions,
                        count: total,
                        limit: l.max_functions,
                    }
                    .into());
                }
            }
            Payload::CodeSectionEntry(body) => {
                let defined = self.next_body;
                self.next_body = self.next_body.saturating_add(1);
                let index = self.imported_functions.saturating_add(defined);
                let signatures = Signatures {
                    arity_of_type: &self.arity_of_type,
                    type_of_function: &self.type_of_function,
                };
                scan_body(&body, index, &signatures, &mut self.labels, l, s)?;
            }
            _ => {}
        }
        Ok(Flow::Continue)
    }
}

/// The values a function type takes and gives, for counting what calls, blocks and branches
/// carry.
#[derive(Debug, Clone, Copy, Default)]
struct Arity {
    params: u32,
    results: u32,
}

/// What a body's operators are counted against: the module's types and its functions' types.
struct Signatures<'a> {
    /// By type index (zero for a type that is not a function type).
    arity_of_type: &'a [Arity],
    /// By function index (imported functions first).
    type_of_function: &'a [u32],
}

impl Signatures<'_> {
    fn of_type(&self, ty: u32) -> Arity {
        self.arity_of_type
            .get(ty as usize)
            .copied()
            .unwrap_or_default()
    }

    fn of_function(&self, function: u32) -> Arity {
        self.type_of_function
            .get(function as usize)
            .map_or_else(Arity::default, |&ty| self.of_type(ty))
    }

    fn of_block(&self, ty: BlockType) -> Arity {
        match ty {
            BlockType::Empty => Arity::default(),
            BlockType::Type(_) => Arity {
                params: 0,
                results: 1,
            },
            BlockType::FuncType(ty) => self.of_type(ty),
        }
    }
}

/// One function body: its size, its locals, then its operators once, counting blocks, loops,
/// branches and the values calls, blocks and branches carry, and tracking the nesting depth.
/// Stops at the first count over its limit. `labels` is scratch space for the values a branch
/// to each open label carries (its length is the nesting depth, bounded by its limit).
fn scan_body(
    body: &FunctionBody<'_>,
    function: u32,
    signatures: &Signatures<'_>,
    labels: &mut Vec<u32>,
    l: &StructuralLimits,
    s: &mut ModuleShape,
) -> Result<(), ScanError> {
    let over = |what, count, limit| StructureError::Function {
        function,
        what,
        count,
        limit,
    };
    let bytes = body.range().len() as u64;
    s.max_function_bytes = s.max_function_bytes.max(bytes);
    if bytes > l.max_function_bytes {
        return Err(over(FunctionCount::Bytes, bytes, l.max_function_bytes).into());
    }
    let signature = signatures.of_function(function);
    let mut locals_reader = body.get_locals_reader()?;
    let mut locals = u64::from(signature.params);
    for _ in 0..locals_reader.get_count() {
        let (n, _) = locals_reader.read()?;
        locals = locals.saturating_add(u64::from(n));
        if locals > l.max_function_locals {
            s.max_function_locals = s.max_function_locals.max(locals);
            return Err(over(FunctionCount::Locals, locals, l.max_function_locals).into());
        }
    }
    s.max_function_locals = s.max_function_locals.max(locals);

    // A branch to the body's own label carries the function's results.
    labels.clear();
    labels.push(signature.results);
    let label = |labels: &[u32], depth: u32| -> u64 {
        labels
            .len()
            .checked_sub(1 + depth as usize)
            .and_then(|i| labels.get(i))
            .map_or(0, |&n| u64::from(n))
    };
    let mut operators = OperatorsReader::new(locals_reader.get_binary_reader());
    let mut c = BodyCounts::default();
    let mut result = Ok(());
    while !operators.eof() {
        let (mut opens, mut branched, mut called) = (None, None, None);
        match operators.read()? {
            Operator::Loop { blockty } => {
                c.loops += 1;
                let arity = signatures.of_block(blockty);
                // A branch to a loop goes back to its start, with its parameters.
                opens = Some((arity, arity.params));
            }
            Operator::Block { blockty } | Operator::If { blockty } | Operator::Try { blockty } => {
                let arity = signatures.of_block(blockty);
                opens = Some((arity, arity.results));
            }
            Operator::TryTable { try_table } => {
                let arity = signatures.of_block(try_table.ty);
                opens = Some((arity, arity.results));
            }
            Operator::End | Operator::Delegate { .. } => {
                c.depth = c.depth.saturating_sub(1);
                // The body's own `end` pops the function's label.
                labels.pop();
            }
            Operator::Br { relative_depth }
            | Operator::BrIf { relative_depth }
            | Operator::BrOnNull { relative_depth }
            | Operator::BrOnNonNull { relative_depth }
            | Operator::BrOnCast { relative_depth, .. }
            | Operator::BrOnCastFail { relative_depth, .. } => {
                branched = Some(label(labels, relative_depth));
            }
            Operator::BrTable { targets } => {
                // Each target is an edge of its own (the default too); read one by one, so a
                // table of millions of targets stops at the limit.
                let mut carried = 0u64;
                let mut edges = 0u64;
                for target in targets
                    .targets()
                    .chain(std::iter::once(Ok(targets.default())))
                {
                    edges += 1;
                    carried = carried.saturating_add(label(labels, target?));
                    if c.branches.saturating_add(edges) > l.max_function_branches {
                        break;
                    }
                }
                c.branches = c.branches.saturating_add(edges - 1);
                branched = Some(carried);
            }
            Operator::Call { function_index } | Operator::ReturnCall { function_index } => {
                called = Some(signatures.of_function(function_index));
            }
            Operator::CallIndirect { type_index, .. }
            | Operator::ReturnCallIndirect { type_index, .. }
            | Operator::CallRef { type_index }
            | Operator::ReturnCallRef { type_index } => {
                called = Some(signatures.of_type(type_index));
            }
            _ => {}
        }
        let counted = opens.is_some() || branched.is_some() || called.is_some();
        if let Some(values) = branched {
            c.branches += 1;
            c.carried = c.carried.saturating_add(values);
        }
        if let Some(callee) = called {
            let values = 1 + u64::from(callee.params) + u64::from(callee.results);
            c.call_values = c.call_values.saturating_add(values);
        }
        if let Some((arity, label_values)) = opens {
            c.depth += 1;
            c.blocks += 1;
            c.carried = c
                .carried
                .saturating_add(u64::from(arity.params) + u64::from(arity.results));
            s.max_nesting_depth = s.max_nesting_depth.max(c.depth);
            if c.depth <= l.max_nesting_depth {
                labels.push(label_values);
            }
        }
        if let Some((what, count, limit)) = counted.then(|| c.over(locals, l)).flatten() {
            result = Err(over(what, count, limit));
            break;
        }
    }
    s.max_function_blocks = s.max_function_blocks.max(c.blocks);
    s.max_function_loops = s.max_function_loops.max(c.loops);
    s.max_function_locals_times_loops = s
        .max_function_locals_times_loops
        .max(locals.saturating_mul(c.loops));
    s.max_function_call_values = s.max_function_call_values.max(c.call_values);
    s.max_function_carried_values = s.max_function_carried_values.max(c.carried);
    s.max_function_branches = s.max_function_branches.max(c.branches);
    s.max_function_carried_values_times_edges = s
        .max_function_carried_values_times_edges
        .max(c.carried_times_edges());
    result?;
    add(&mut s.blocks, c.blocks, l.max_blocks, ModuleCount::Blocks)?;
    add(&mut s.loops, c.loops, l.max_loops, ModuleCount::Loops)?;
    add(
        &mut s.locals_times_loops,
        locals.saturating_mul(c.loops),
        l.max_locals_times_loops,
        ModuleCount::LocalsTimesLoops,
    )?;
    add(
        &mut s.call_values,
        c.call_values,
        l.max_call_values,
        ModuleCount::CallValues,
    )?;
    add(
        &mut s.branches,
        c.branches,
        l.max_branches,
        ModuleCount::Branches,
    )?;
    add(
        &mut s.carried_values_times_edges,
        c.carried_times_edges(),
        l.max_carried_values_times_edges,
        ModuleCount::CarriedValuesTimesEdges,
    )?;
    Ok(())
}

/// The counts of one body, as its operators are read.
#[derive(Default)]
struct BodyCounts {
    depth: u64,
    blocks: u64,
    loops: u64,
    branches: u64,
    call_values: u64,
    carried: u64,
}

impl BodyCounts {
    fn carried_times_edges(&self) -> u64 {
        self.carried
            .saturating_mul(self.blocks.saturating_add(self.branches))
    }

    /// The first count over its limit: what, how many, the limit.
    fn over(&self, locals: u64, l: &StructuralLimits) -> Option<(FunctionCount, u64, u64)> {
        let checks = [
            (FunctionCount::NestingDepth, self.depth, l.max_nesting_depth),
            (FunctionCount::Blocks, self.blocks, l.max_function_blocks),
            (FunctionCount::Loops, self.loops, l.max_function_loops),
            (
                FunctionCount::LocalsTimesLoops,
                locals.saturating_mul(self.loops),
                l.max_function_locals_times_loops,
            ),
            (
                FunctionCount::Branches,
                self.branches,
                l.max_function_branches,
            ),
            (
                FunctionCount::CallValues,
                self.call_values,
                l.max_function_call_values,
            ),
            (
                FunctionCount::CarriedValues,
                self.carried,
                l.max_function_carried_values,
            ),
            (
                FunctionCount::CarriedValuesTimesEdges,
                self.carried_times_edges(),
                l.max_function_carried_values_times_edges,
            ),
        ];
        checks.into_iter().find(|&(_, count, limit)| count > limit)
    }
}

#[cfg(test)]
mod tests {
    use super::text_nesting_depth;

    #[test]
    fn the_text_s_nesting_counts_blocks_folded_and_flat_and_nothing_in_comments_or_strings() {
        let depth = |wat: &str| text_nesting_depth(wat.as_bytes());
        assert_eq!(depth("(module (func (param f64) (result f64) local.get 0))"), 0);
        // Folded blocks close with their parenthesis, flat ones with `end`; `if`'s arms are
        // parentheses of the `if`.
        assert_eq!(depth("(func (block $a (loop $b (br $a))))"), 2);
        assert_eq!(depth("(func block $a loop $b br $a end end)"), 2);
        assert_eq!(depth("(func (block (block)) (block))"), 2);
        assert_eq!(depth("(func (if (i32.const 1) (then (block)) (else nop)))"), 2);
        assert_eq!(depth("(func i32.const 1 if block end else end block end)"), 2);
        // Operand nesting is not block nesting.
        assert_eq!(depth("(func (f64.add (f64.add (f64.add (f64.const 1) (f64.const 2)))))"), 0);
        // Names, comments, strings.
        assert_eq!(depth("(func $block (local $loop f64) (export \"block (block\"))"), 0);
        assert_eq!(depth("(func ;; block block\n (; block (; nested ;) block ;) nop)"), 0);
        assert_eq!(depth(r#"(data "\" block \\" ) (func block end)"#), 1);
        // Malformed text ends the count, never the scan: the parser names what is wrong.
        assert_eq!(depth("(func ; block ;"), 1);
        assert_eq!(depth("(func \"block"), 0);
        assert_eq!(depth("(; block"), 0);
    }
}
