//! Reading and validating an `armbench-controller/v1` document: serde types of the document,
//! read through `serde_path_to_error` so that every error names the field's full path
//! (`state_space.a[2][0]`), and the checks serde cannot express (sizes, the sample time, the
//! transfer function's causality) on the typed document. The same types generate the JSON
//! Schema ([`json_schema`]), so schema and reader cannot disagree on a field.

use schemars::{JsonSchema, SchemaGenerator, generate::SchemaSettings};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

use crate::{Input, LinearController, MAX_ORDER, SAMPLE_TIME_TOLERANCE_S, SCHEMA, SpecError};
use armbench_controller_abi::SAMPLE_TIME_S;

type Result<T> = std::result::Result<T, SpecError>;

/// A linear single-input single-output controller at the benchmark's 0.5 ms sample time, for
/// `armbench build-controller`. Give exactly one of state_space and transfer_function. The
/// module computes, in f64 and per sample from x = 0: u = C·x + D·v, then x <- A·x + B·v, each
/// dot product summed left to right, with v = y or v = 0 - y; then the optional clamp (and, with
/// anti_windup_gain, the state told the clamped output). armbench checks more than this schema
/// can say (A square, B and C of A's size, den[0] non-zero, a causal transfer function) and
/// names the field it refuses.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(
    title = "armbench-controller/v1",
    extend(
        "oneOf" = [
            { "required": ["state_space"], "not": { "required": ["transfer_function"] } },
            { "required": ["transfer_function"], "not": { "required": ["state_space"] } }
        ],
        "dependentRequired" = { "anti_windup_gain": ["output_limits_nm"] }
    )
)]
// (`skip_serializing_if` only keeps schemars from giving the optional fields a `null` default,
// which the reader refuses.)
struct ControllerDocument {
    /// The format and its version.
    #[schemars(extend("const" = SCHEMA))]
    schema: String,
    /// The sample time the controller was discretised at, s: must be the benchmark's 0.5 ms
    /// (0.0005, within 1e-12).
    #[schemars(range(min = SAMPLE_TIME_S - SAMPLE_TIME_TOLERANCE_S, max = SAMPLE_TIME_S + SAMPLE_TIME_TOLERANCE_S))]
    sample_time_s: f64,
    /// What the controller's input v is: "y", the measured motor angle (rad) itself, or
    /// "error", e = 0 - y (the reference is 0), computed in the module.
    input: Input,
    /// x[k+1] = A x[k] + B v[k], u[k] = C x[k] + D v[k], from x = 0. n = the number of rows of
    /// A, 0 to 64.
    #[serde(default, deserialize_with = "present_state_space", skip_serializing_if = "Option::is_none")]
    #[schemars(with = "StateSpace")]
    state_space: Option<StateSpace>,
    /// H(z) = (num[0] + num[1] z^-1 + ...) / (den[0] + den[1] z^-1 + ...): coefficients of z^0,
    /// z^-1, z^-2, ... (MATLAB's filter(b, a, x), scipy.signal.lfilter). den[0] must be
    /// non-zero; trailing zeros are dropped; order = the longer list's length - 1, at most 64.
    #[serde(default, deserialize_with = "present_transfer_function", skip_serializing_if = "Option::is_none")]
    #[schemars(with = "TransferFunction")]
    transfer_function: Option<TransferFunction>,
    /// [lo, hi], Nm, lo < hi: the module returns lo below lo and hi above hi. A plain clamp on
    /// the output: the state is not told unless anti_windup_gain is given. The judge clamps to
    /// +-20 Nm in any case.
    #[serde(default, deserialize_with = "present_flat_list", skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<f64>", length(equal = 2))]
    output_limits_nm: Option<Vec<f64>>,
    /// Optional, with output_limits_nm only: L, one number per state (for a transfer function,
    /// per state of its realisation). The state is told the clamped output: u_raw = C·x + D·v,
    /// u = clamp(u_raw), d = u - u_raw (rounded once), x'_i = ((A_i·x + B_i·v) + L_i·d).
    /// L = B/D (L_i = B_i/D) is the conditioned form of Hanus et al. Without it the arithmetic
    /// has no such term.
    #[serde(default, deserialize_with = "present_flat_list", skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Vec<f64>", length(max = MAX_ORDER))]
    anti_windup_gain: Option<Vec<f64>>,
}

/// The state space form.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct StateSpace {
    /// A, n x n, as a list of rows ([] for a static gain).
    #[schemars(length(max = MAX_ORDER), inner(length(max = MAX_ORDER)))]
    a: Vec<Vec<f64>>,
    /// B, n entries (a flat list: the column).
    #[serde(deserialize_with = "flat_list")]
    #[schemars(length(max = MAX_ORDER))]
    b: Vec<f64>,
    /// C, n entries (a flat list: the row).
    #[serde(deserialize_with = "flat_list")]
    #[schemars(length(max = MAX_ORDER))]
    c: Vec<f64>,
    /// D, a number.
    #[serde(deserialize_with = "scalar_gain")]
    d: f64,
}

/// The transfer function form.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct TransferFunction {
    /// Numerator coefficients of z^0, z^-1, ...
    #[serde(deserialize_with = "flat_list")]
    #[schemars(length(min = 1))]
    num: Vec<f64>,
    /// Denominator coefficients of z^0, z^-1, ...; den[0] non-zero.
    #[serde(deserialize_with = "flat_list")]
    #[schemars(length(min = 1))]
    den: Vec<f64>,
}

/// The JSON Schema (draft 2020-12) of the documents [`parse`] reads, generated from the types it
/// reads them into (what the reader accepts: the deserialisation contract).
pub fn json_schema() -> serde_json::Value {
    let settings = SchemaSettings::draft2020_12().for_deserialize().with(|s| s.inline_subschemas = true);
    let mut schema = SchemaGenerator::new(settings).into_root_schema_for::<ControllerDocument>();
    schema.insert("$id".into(), "https://example.invalid/armbench/controller-v1.schema.json".into());
    schema.to_value()
}

/// A number where a number belongs; an array there gets `hint`, which says what the designer
/// most likely wrote (a matrix where the format wants a flat list or a scalar). Read with
/// `deserialize_any`, so that an array reaches `visit_seq` (JSON numbers are parsed as for a
/// plain `f64`, bit for bit).
struct Number {
    array_hint: &'static str,
}

impl<'de> Visitor<'de> for Number {
    type Value = f64;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("f64")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<f64, E> {
        Ok(v)
    }
    // JSON integers: converted as serde's own f64 does.
    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> std::result::Result<f64, A::Error> {
        Err(de::Error::custom(format_args!("invalid type: sequence, expected f64 ({})", self.array_hint)))
    }
}

/// An entry of a flat list.
struct FlatEntry(f64);

impl<'de> Deserialize<'de> for FlatEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        const HINT: &str = "this is a flat list: flatten a column or row matrix, e.g. B.flatten().tolist()";
        d.deserialize_any(Number { array_hint: HINT }).map(FlatEntry)
    }
}

fn flat_list<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Vec<f64>, D::Error> {
    Ok(Vec::<FlatEntry>::deserialize(d)?.into_iter().map(|FlatEntry(v)| v).collect())
}

/// An optional list that, when given, is a list (`null` refused, as the schema does).
fn present_flat_list<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<Vec<f64>>, D::Error> {
    flat_list(d).map(Some)
}

fn scalar_gain<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    const HINT: &str = "the controller is single-input single-output: write D[0][0] as a number";
    d.deserialize_any(Number { array_hint: HINT })
}

/// `T` from a JSON object and only from one: serde's derived structs also read an array, field
/// by field in order, which the format (and its schema) does not allow. `what` names the object
/// in the error.
fn object<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D, what: &'static str) -> std::result::Result<T, D::Error> {
    struct OnlyMap<T> {
        what: &'static str,
        value: std::marker::PhantomData<T>,
    }
    impl<'de, T: Deserialize<'de>> Visitor<'de> for OnlyMap<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(self.what)
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> std::result::Result<T, A::Error> {
            T::deserialize(de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_map(OnlyMap { what, value: std::marker::PhantomData })
}

/// The whole document.
struct Document(ControllerDocument);

impl<'de> Deserialize<'de> for Document {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        object(d, "an armbench-controller/v1 document (a JSON object)").map(Document)
    }
}

// An optional section that, when given, holds its value: `null` is refused like any other
// wrong type, not read as absent (the schema, which says the value's type, refuses it too).

fn present_state_space<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<StateSpace>, D::Error> {
    object(d, "an object {a, b, c, d}").map(Some)
}

fn present_transfer_function<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<TransferFunction>, D::Error> {
    object(d, "an object {num, den}").map(Some)
}

/// Reads an `armbench-controller/v1` document: the first problem found, as one line naming the
/// field, or the validated controller.
pub fn parse(json: &str) -> Result<LinearController> {
    // Syntax first, over the whole text: a NaN (not JSON) or a number beyond f64 is named as
    // such wherever it stands, not hidden behind a field error that comes before it. (A
    // `Value`, not `IgnoredAny`: skipping a number does not check its range.)
    let value: serde_json::Value = serde_json::from_str(json).map_err(|e| syntax_error(json, &e))?;
    // A document of another version is named as such, before its fields are read as this
    // version's fields.
    if let Some(other) = value.get("schema").and_then(serde_json::Value::as_str)
        && other != SCHEMA
    {
        return Err(SpecError::new("schema", format!("unsupported \"{other}\" (this armbench reads \"{SCHEMA}\")")));
    }
    let mut reader = serde_json::Deserializer::from_str(json);
    let Document(doc) = serde_path_to_error::deserialize(&mut reader).map_err(|e| document_error(json, e))?;
    debug_assert_eq!(doc.schema, SCHEMA, "checked on the value above");

    let ts = doc.sample_time_s;
    if (ts - SAMPLE_TIME_S).abs() > SAMPLE_TIME_TOLERANCE_S {
        return Err(SpecError::new(
            "sample_time_s",
            format!("must be 0.0005 (the benchmark samples every 0.5 ms), found {ts}: discretise the controller at 0.5 ms"),
        ));
    }
    let output_limits_nm = doc.output_limits_nm.as_deref().map(limits).transpose()?;
    let controller = match (doc.state_space, doc.transfer_function) {
        (Some(_), Some(_)) => Err(SpecError::new(
            "state_space",
            "give either state_space or transfer_function, not both",
        )),
        (None, None) => Err(SpecError::new(
            "(document)",
            "missing the controller: give state_space {a, b, c, d} or transfer_function {num, den}",
        )),
        (Some(ss), None) => state_space(ss, doc.input, output_limits_nm),
        (None, Some(tf)) => transfer_function(tf, doc.input, output_limits_nm),
    }?;
    match doc.anti_windup_gain {
        None => Ok(controller),
        Some(gain) => {
            let gain = anti_windup_gain(gain, &controller)?;
            Ok(LinearController { anti_windup_gain: Some(gain), ..controller })
        }
    }
}

/// `L`: one number per state, and only with a clamp to tell the state about.
fn anti_windup_gain(gain: Vec<f64>, controller: &LinearController) -> Result<Vec<f64>> {
    let field = "anti_windup_gain";
    if controller.output_limits_nm.is_none() {
        return Err(SpecError::new(
            field,
            "needs output_limits_nm: the anti-windup tells the state the clamped output, and there is no clamp",
        ));
    }
    let n = controller.order();
    if gain.len() != n {
        let states = match controller.form {
            crate::Form::StateSpace => "",
            crate::Form::TransferFunction => " (of the transfer function's realisation, one per order)",
        };
        return Err(SpecError::new(
            field,
            format!(
                "{}, but the controller has {}{states}: one gain per state",
                plural(gain.len(), "entry", "entries"),
                plural(n, "state", "states")
            ),
        ));
    }
    Ok(gain)
}

fn state_space(ss: StateSpace, input: Input, output_limits_nm: Option<(f64, f64)>) -> Result<LinearController> {
    let n = ss.a.len();
    if n > MAX_ORDER {
        return Err(SpecError::new(
            "state_space.a",
            format!("{n} states, more than the {MAX_ORDER} this armbench builds (reduce the order, e.g. by balanced truncation)"),
        ));
    }
    if let Some((i, row)) = ss.a.iter().enumerate().find(|(_, row)| row.len() != n) {
        return Err(SpecError::new(
            "state_space.a",
            format!("not square: {n} rows, but row {i} has {}", plural(row.len(), "entry", "entries")),
        ));
    }
    for (name, list) in [("b", &ss.b), ("c", &ss.c)] {
        if list.len() != n {
            return Err(SpecError::new(
                format!("state_space.{name}"),
                format!("{}, but a is {n}×{n}: {name} needs one entry per state", plural(list.len(), "entry", "entries")),
            ));
        }
    }
    let a = ss.a.into_iter().flatten().collect();
    let StateSpace { b, c, d, .. } = ss;
    Ok(LinearController { input, form: crate::Form::StateSpace, a, b, c, d, output_limits_nm, anti_windup_gain: None })
}

fn transfer_function(tf: TransferFunction, input: Input, output_limits_nm: Option<(f64, f64)>) -> Result<LinearController> {
    let TransferFunction { mut num, mut den } = tf;
    if num.is_empty() {
        return Err(SpecError::new("transfer_function.num", "empty (give at least one coefficient; [0] is the zero controller)"));
    }
    if den.is_empty() {
        return Err(SpecError::new("transfer_function.den", "empty (give at least den[0], the coefficient of z^0)"));
    }
    let leading_zeros = |list: &[f64]| list.iter().take_while(|v| **v == 0.0).count();
    let (num_zeros, den_zeros) = (leading_zeros(&num), leading_zeros(&den));
    if den_zeros == den.len() {
        return Err(SpecError::new("transfer_function.den", "every coefficient is zero"));
    }
    if den_zeros > 0 {
        if num_zeros < den_zeros {
            return Err(SpecError::new(
                "transfer_function",
                format!(
                    "improper (not causal): num starts at z^-{num_zeros} but den at z^-{den_zeros}, so the output would need future inputs"
                ),
            ));
        }
        return Err(SpecError::new(
            "transfer_function.den[0]",
            format!(
                "must be non-zero (it normalises the system); num and den share the factor z^-{den_zeros}: drop their first {den_zeros} coefficients"
            ),
        ));
    }
    // Trailing zeros are coefficients of higher powers of z^-1 that are not there.
    for list in [&mut num, &mut den] {
        while list.len() > 1 && list.last() == Some(&0.0) {
            list.pop();
        }
    }
    let order = num.len().max(den.len()) - 1;
    if order > MAX_ORDER {
        return Err(SpecError::new(
            "transfer_function",
            format!("order {order}, more than the {MAX_ORDER} this armbench builds"),
        ));
    }
    Ok(LinearController::from_transfer_function(input, &num, &den, output_limits_nm))
}

fn limits(list: &[f64]) -> Result<(f64, f64)> {
    let field = "output_limits_nm";
    let [lo, hi] = list[..] else {
        return Err(SpecError::new(field, format!("expected [lo, hi], found {}", plural(list.len(), "number", "numbers"))));
    };
    if lo >= hi {
        return Err(SpecError::new(field, format!("lo must be below hi, found [{lo}, {hi}]")));
    }
    Ok((lo, hi))
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// A document serde refused: its syntax, or a field of the wrong type, missing or unknown, named
/// by its path (`state_space.a[1][0]`; `(document)` for the top level).
fn document_error(json: &str, e: serde_path_to_error::Error<serde_json::Error>) -> SpecError {
    use serde_json::error::Category;
    let path = e.path().to_string();
    let inner = e.into_inner();
    if matches!(inner.classify(), Category::Syntax | Category::Eof) {
        return syntax_error(json, &inner);
    }
    // serde_json's message ends with " at line L column C": the path says where.
    let message = inner.to_string();
    let message = message.split(" at line ").next().unwrap_or(&message);
    let within = |name: &str| if path == "." { name.to_string() } else { format!("{path}.{name}") };
    // A missing field is named by its own path, as every other field is.
    if let Some(name) = message.strip_prefix("missing field `").and_then(|m| m.strip_suffix('`')) {
        return SpecError::new(within(name), "missing");
    }
    let field = if path == "." { "(document)".to_string() } else { path };
    SpecError::new(field, message)
}

/// A document that is not JSON, in one line with its position; NaN and Infinity (which
/// Python's `json.dump` writes by default) and numbers beyond the f64 range get their own words.
fn syntax_error(json: &str, e: &serde_json::Error) -> SpecError {
    let at = format!("line {}, column {}", e.line(), e.column());
    let rest = json
        .lines()
        .nth(e.line().saturating_sub(1))
        .map(|line| {
            let start = line.char_indices().nth(e.column().saturating_sub(1)).map_or(line.len(), |(i, _)| i);
            &line[start..]
        })
        .unwrap_or("");
    let message = e.to_string();
    let non_finite_word = ["NaN", "Infinity", "-Infinity", "nan", "inf", "-inf"].iter().any(|w| rest.starts_with(w));
    let reason = if non_finite_word {
        "not a finite number: NaN and Infinity are not JSON, and every coefficient must be finite (Python: json.dump(..., allow_nan=False) catches them)".to_string()
    } else if message.starts_with("number out of range") {
        "not a finite number: beyond the range of f64".to_string()
    } else {
        // serde_json's message ends with " at line L column C", which `at` already says.
        let message = message.split(" at line ").next().unwrap_or(&message).to_string();
        format!("not valid JSON: {message}")
    };
    SpecError::new(format!("(document) {at}"), reason)
}
