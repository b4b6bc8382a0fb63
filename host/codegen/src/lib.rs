//! `armbench build-controller`: a linear controller designed elsewhere (a discrete state space
//! `A, B, C, D` or a transfer function in `z⁻¹`, at the benchmark's 0.5 ms) written as a JSON
//! document (`armbench-controller/v1`; its JSON Schema, [`json_schema`], is committed as
//! `controller-v1.schema.json` beside this crate's manifest) and turned into a WebAssembly
//! module that meets the controller ABI, with no toolchain on the user's side.
//!
//! - [`parse`] reads and validates the document: every problem is one [`SpecError`], a line
//!   naming the field and the reason.
//! - [`LinearController`] is the validated controller; [`LinearController::to_wasm`] writes the
//!   module and [`LinearController::reference`] is the same arithmetic in Rust, bit for bit.
//!
//! # The arithmetic (the contract between the module and [`Reference`])
//!
//! All `f64`, no fused multiply-add. With `v = y` (`"input": "y"`) or `v = 0 − y`
//! (`"input": "error"`), per sample, from `x = 0`:
//!
//! 1. `u = ((c₀·x₀ + c₁·x₁) + … + c_{n−1}·x_{n−1}) + d·v` (for `n = 0`: `u = d·v`);
//! 2. `x'ᵢ = ((aᵢ₀·x₀ + aᵢ₁·x₁) + … + aᵢ,ₙ₋₁·xₙ₋₁) + bᵢ·v` for every `i`, from the old `x`;
//!    then `x ← x'`;
//! 3. with `output_limits_nm = [lo, hi]`: the result is `lo` if `u < lo`, `hi` if `u > hi`,
//!    else `u` (the state never sees the clamp).
//!
//! With `anti_windup_gain = L` (n numbers; it requires `output_limits_nm`) the state is told
//! the clamped output instead: `u_raw` is step 1's `u`, `u = clamp(u_raw)` as in step 3, the
//! difference `δ = u − u_raw` is rounded once, and step 2 becomes
//! `x'ᵢ = (((aᵢ₀·x₀ + …) + aᵢ,ₙ₋₁·xₙ₋₁) + bᵢ·v) + Lᵢ·δ`. `L = B/D` (`Lᵢ = bᵢ/d`) is the
//! conditioned form of Hanus et al.: the state evolves as if its input had been the one that
//! gives the clamped output. Without the field the arithmetic is the one above, with no
//! `Lᵢ·δ` term at all.
//!
//! Every product is rounded, then added to the running sum, left to right; no term is skipped,
//! zeros included. A transfer function is first made a state space ([`LinearController`]
//! documents the realisation), then follows the same steps.

mod spec;
mod wasm;

pub use spec::{json_schema, parse};

/// The `schema` value of the documents this crate reads.
pub const SCHEMA: &str = "armbench-controller/v1";
/// The largest number of states (the order of a transfer function) accepted. At this order a
/// `step` costs about 17 000 fuel units of the 100 000 allowed.
pub const MAX_ORDER: usize = 64;
/// How far `sample_time_s` may be from 0.5 ms and still be read as 0.5 ms (float noise of a
/// computed value), s.
pub const SAMPLE_TIME_TOLERANCE_S: f64 = 1e-12;
/// One problem with an input document: the field (`state_space.a[1]`, `transfer_function.den`,
/// `(document)`) and why. `Display` is one line: `field: reason`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct SpecError {
    pub field: String,
    pub reason: String,
}

impl SpecError {
    /// The most characters of a field's path kept (a path can quote a key of the document).
    pub const MAX_FIELD_CHARS: usize = 200;
    /// The most characters of a reason kept (a reason can quote a value of the document).
    pub const MAX_REASON_CHARS: usize = 400;

    pub(crate) fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        SpecError {
            field: bounded(field.into(), Self::MAX_FIELD_CHARS),
            reason: bounded(reason.into(), Self::MAX_REASON_CHARS),
        }
    }
}

/// `text` cut to `max` characters, the cut marked with `…`.
fn bounded(mut text: String, max: usize) -> String {
    if let Some((cut, _)) = text.char_indices().nth(max) {
        text.truncate(cut);
        text.push('…');
    }
    text
}

/// What the controller's input is (the document's `input`, spelt as [`Input::key`] says).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Input {
    /// The measured motor angle `y` itself.
    Y,
    /// The control error `e = 0 − y` (the reference is 0), computed in the module.
    Error,
}

impl Input {
    pub fn key(self) -> &'static str {
        match self {
            Input::Y => "y",
            Input::Error => "error",
        }
    }
}

/// Which form the document gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    StateSpace,
    TransferFunction,
}

/// A validated linear controller: `u = C·x + D·v`, `x ← A·x + B·v` with `v` the [`Input`],
/// every number finite, at most [`MAX_ORDER`] states.
///
/// A transfer function `H(z) = (n₀ + n₁z⁻¹ + … ) / (m₀ + m₁z⁻¹ + …)` (coefficients of `z⁰,
/// z⁻¹, …`; trailing zeros dropped; order `N` = the longer list's length − 1) becomes the
/// observable canonical form, the state space of direct form II transposed: with `bᵢ = nᵢ/m₀`
/// and `aᵢ = mᵢ/m₀` (a list padded with zeros to `N + 1`), `A` has `−a₁ … −a_N` in its first
/// column and ones on its superdiagonal, `Bᵢ = b_{i+1} − a_{i+1}·b₀` (the product rounded, then
/// the difference), `C = [1, 0, …, 0]`, `D = b₀`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearController {
    pub input: Input,
    pub form: Form,
    /// `A`, row-major, `n × n`.
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    pub d: f64,
    /// `[lo, hi]`, Nm, `lo < hi`.
    pub output_limits_nm: Option<(f64, f64)>,
    /// `L`, one gain per state, present only with `output_limits_nm`: the state is told the
    /// clamped output (see the crate documentation).
    pub anti_windup_gain: Option<Vec<f64>>,
}

impl LinearController {
    /// The number of states `n`.
    pub fn order(&self) -> usize {
        self.b.len()
    }

    /// `A[i][j]`.
    pub fn a(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.order() + j]
    }

    /// The WebAssembly module (binary format): exports `armbench_abi_version` and `step`, the
    /// state in `n` mutable globals starting at 0, no imports, no memory.
    pub fn to_wasm(&self) -> Vec<u8> {
        wasm::encode(self)
    }

    /// The arithmetic of the module, in Rust, from `x = 0` (a copy of the controller: it is
    /// an `armbench_sdk::Controller`, so `judge_native(|| k.reference())` judges it natively).
    pub fn reference(&self) -> Reference {
        let n = self.order();
        Reference { controller: self.clone(), x: vec![0.0; n], next: vec![0.0; n] }
    }

    /// The transfer function's realisation (see the type's documentation); `num`, `den` already
    /// checked: finite, `den[0] ≠ 0`, order at most [`MAX_ORDER`].
    pub(crate) fn from_transfer_function(
        input: Input,
        num: &[f64],
        den: &[f64],
        output_limits_nm: Option<(f64, f64)>,
    ) -> Self {
        let n = num.len().max(den.len()) - 1;
        let m0 = den[0];
        let coefficient = |list: &[f64], i: usize| list.get(i).map_or(0.0, |v| v / m0);
        let b0 = coefficient(num, 0);
        let mut a = vec![0.0; n * n];
        let mut b = vec![0.0; n];
        for i in 0..n {
            let ai = coefficient(den, i + 1);
            a[i * n] = -ai;
            if i + 1 < n {
                a[i * n + i + 1] = 1.0;
            }
            b[i] = coefficient(num, i + 1) - ai * b0;
        }
        let mut c = vec![0.0; n];
        if n > 0 {
            c[0] = 1.0;
        }
        LinearController { input, form: Form::TransferFunction, a, b, c, d: b0, output_limits_nm, anti_windup_gain: None }
    }
}

/// The module's arithmetic in Rust (see the crate documentation), bit for bit.
#[derive(Debug, Clone)]
pub struct Reference {
    controller: LinearController,
    x: Vec<f64>,
    next: Vec<f64>,
}

impl Reference {
    /// One sample: the torque for the measured `y`.
    pub fn step(&mut self, y: f64) -> f64 {
        let k = &self.controller;
        let n = k.order();
        let v = match k.input {
            Input::Y => y,
            Input::Error => 0.0 - y,
        };
        let u_raw = dot(&k.c, &self.x, k.d, v);
        let u = match k.output_limits_nm {
            Some((lo, _)) if u_raw < lo => lo,
            Some((_, hi)) if u_raw > hi => hi,
            _ => u_raw,
        };
        match &k.anti_windup_gain {
            None => {
                for i in 0..n {
                    self.next[i] = dot(&k.a[i * n..(i + 1) * n], &self.x, k.b[i], v);
                }
            }
            Some(l) => {
                let difference = u - u_raw;
                for i in 0..n {
                    self.next[i] = dot(&k.a[i * n..(i + 1) * n], &self.x, k.b[i], v) + l[i] * difference;
                }
            }
        }
        std::mem::swap(&mut self.x, &mut self.next);
        u
    }

    /// The state `x`.
    pub fn state(&self) -> &[f64] {
        &self.x
    }
}

impl armbench_sdk::Controller for Reference {
    fn step(&mut self, y: f64) -> f64 {
        Reference::step(self, y)
    }
}

/// `((row₀·x₀ + row₁·x₁) + …) + g·v`, left to right; `g·v` alone for an empty row.
fn dot(row: &[f64], x: &[f64], g: f64, v: f64) -> f64 {
    let mut terms = row.iter().zip(x).map(|(r, x)| r * x);
    match terms.next() {
        Some(first) => terms.fold(first, |s, t| s + t) + g * v,
        None => g * v,
    }
}

/// Reads and validates a document and writes its module: [`parse`] then
/// [`LinearController::to_wasm`].
pub fn build(json: &str) -> Result<Vec<u8>, SpecError> {
    Ok(parse(json)?.to_wasm())
}
