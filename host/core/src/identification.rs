//! The controller as a black box: is it linear and time-invariant near rest, and if so, which
//! discrete state space (from y to u, sample time 0.5 ms) is it?
//!
//! A contestant's controller is only `step(y) -> u`. The loop analysis of SPEC §9 needs its
//! transfer function, so [`identify`] measures it, on **fresh instances** made by the factory
//! (one per probe, never the instance of a run: probing must not change what a run sees).
//!
//! # The probes, and what each rules out
//!
//! All probes start from the state a run starts in. `a0` = [`PROBE_AMPLITUDE_RAD`] (1 mrad,
//! a few times the measurement noise of SPEC §3 and well inside the gear's least stiff segment).
//!
//! 1. **Rest** ([`REST_SAMPLES`] zeros): a linear controller at rest returns exactly 0. A
//!    constant offset, a dither or a start-up transient shows here.
//! 2. **Reference** (`a0` at sample 0, [`RESPONSE_SAMPLES`] samples): the impulse response
//!    `h = response / a0`, whose samples are the Markov parameters.
//! 3. **Proportionality** (impulses of 1e-5, 1e-4 and −1e-3 rad, [`SCALING_SAMPLES`] each): the
//!    response must be the reference scaled. Across three decades and a sign this catches dead
//!    zones, relays, saturation, quantisation and any even (sign-blind) behaviour.
//! 4. **Time invariance** (`a0` at sample [`SHIFT_SAMPLES`] alone): the response must be the
//!    reference shifted. A controller that counts samples and changes anything within the first
//!    3001 samples (1.5 s) fails here. Changes later than the probes' horizon (4 s) are not
//!    seen; the judge's simulation still judges what the controller does in a run.
//! 5. **Superposition** (`a0` at 0 and `−a0/2` at [`SHIFT_SAMPLES`]): the response must be the
//!    sum of the two single responses: a state-dependent behaviour (gain scheduling on the
//!    controller's own state) shows here even when each impulse alone looked linear.
//!
//! **Tolerance** ([`LINEARITY_TOLERANCE`] = 1e-6 of the expected response's peak). A linear
//! controller computed in f64 reproduces itself to rounding: the example PID's probes deviate
//! by at most 3e-16 of the peak, and a recursion that accumulates rounding over thousands of
//! steps stays around 1e-13 (a few ulps per step). 1e-6
//! leaves six orders of magnitude for long recursions and ill-conditioned filters, and a
//! nonlinearity smaller than that changes a margin by less than 1e-6 relative, which no figure
//! prints. A controller that computes in f32 (rounding 6e-8 per operation, accumulated) can
//! exceed it and is then reported as not linear, with the discrepancy named.
//!
//! # The model: Ho–Kalman / ERA
//!
//! The Markov parameters `h[1..]` fill a Hankel matrix `H0[i][j] = h[i + j + 1]` (m rows, up to
//! 256 columns: a wide matrix rests the realisation on a few hundred samples, which pins slow
//! poles down far better than a square one) and its shift `H1[i][j] = h[i + j + 2]`. Its rank is
//! the controller's minimal order; the order is the number of singular values above
//! [`RANK_TOLERANCE`] (1e-10) times the largest, far above the ~1e-15 floor that rounding of the
//! measured responses leaves, and far below any mode that could move a margin. With
//! `H0 = U Σ Vᵀ` truncated to that order, `A = Σ^-½ Uᵀ H1 V Σ^-½`, `B = Σ^½ Vᵀ e1`,
//! `C = e1ᵀ U Σ^½`, `D = h[0]` (a balanced realisation). Poles on the unit circle (integrators,
//! like the example PID's) are no special case: ERA needs only the finite rank, not decay; the
//! example PID's integrator comes out within ~1e-14 of z = 1. The number of rows grows (16, 32,
//! 64, 130) until the model reproduces the whole measured response of [`RESPONSE_SAMPLES`]
//! samples within [`FIT_TOLERANCE`] (1e-6 of its peak, the same reasoning as for linearity);
//! a controller of order above [`MAX_ORDER`] (64) or whose response the model cannot reproduce
//! (it never settles into a low-order pattern: a long FIR, a delay line) is
//! [`Identification::NotIdentified`], with the reason.
//!
//! # Cost
//!
//! The probes are 2048 + 8192 + 3 × 2048 + 8192 + 8192 = 32 768 calls of `step` (about 0.1 ms
//! for a native PID, about 1.5 ms of wasm at ~40 ns a call). ERA on a 16 × 128 Hankel matrix
//! and the validation over 8192 samples add some 0.2 ms for a low-order controller:
//! `identify(ExamplePid::new)` takes about 0.35 ms natively. A controller of order near 64
//! needs every size up to the 130 × 256 SVD and 8192 steps of a 64-state model, some tens of
//! ms; so does one that is not identified at all (a long FIR: ~25 ms).

use nalgebra::{Complex, DMatrix, DVector, RowDVector};

use crate::controller::{ControllerFactory, ControllerFault};
use crate::linearisation::{HessenbergForm, unit_circle};
use crate::scenario::SAMPLE_TIME_S;

/// The reference impulse, rad.
pub const PROBE_AMPLITUDE_RAD: f64 = 1e-3;
/// The other impulse amplitudes of the proportionality probe, rad.
pub const SCALED_AMPLITUDES_RAD: [f64; 3] = [1e-5, 1e-4, -1e-3];
/// Length of the rest probe.
pub const REST_SAMPLES: usize = 2048;
/// Length of the reference, time-invariance and superposition probes.
pub const RESPONSE_SAMPLES: usize = 8192;
/// Length of each proportionality probe.
pub const SCALING_SAMPLES: usize = 2048;
/// Where the time-invariance and superposition probes put their (second) impulse: 1.5 s, a
/// prime, so that no controller with a period dividing a round number can hide.
pub const SHIFT_SAMPLES: usize = 3001;
/// Largest deviation from linear behaviour accepted, relative to the expected response's peak.
pub const LINEARITY_TOLERANCE: f64 = 1e-6;
/// Largest deviation of the model's impulse response from the measured one, relative to the
/// measured one's peak.
pub const FIT_TOLERANCE: f64 = 1e-6;
/// Hankel singular values below this times the largest one are rounding, not modes.
pub const RANK_TOLERANCE: f64 = 1e-10;
/// The largest controller order identified.
pub const MAX_ORDER: usize = 64;
/// The Hankel sizes tried, smallest first.
const HANKEL_SIZES: [usize; 4] = [16, 32, 64, 130];

/// A discrete linear controller from y (rad) to u (Nm) at the benchmark's sample time:
/// `x[k+1] = a x[k] + b y[k]`, `u[k] = c x[k] + d y[k]`, from `x = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteStateSpace {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub c: RowDVector<f64>,
    pub d: f64,
}

impl DiscreteStateSpace {
    /// # Panics
    /// If the dimensions disagree.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>, c: RowDVector<f64>, d: f64) -> Self {
        let n = a.nrows();
        assert!(a.is_square() && b.len() == n && c.len() == n, "inconsistent state-space dimensions");
        DiscreteStateSpace { a, b, c, d }
    }

    /// A static gain `u = d y` (order 0).
    pub fn gain(d: f64) -> Self {
        DiscreteStateSpace::new(DMatrix::zeros(0, 0), DVector::zeros(0), RowDVector::zeros(0), d)
    }

    /// The organisers' example PID of SPEC §7 (`armbench_sdk::ExamplePid`), exactly: states
    /// `[Σ_{j<k} e_j, D_{k-1}, e_{k-1}]` with `e = −y`. Order 3, not minimal (its transfer
    /// function has order 2: poles at 1 and FF).
    pub fn example_pid() -> Self {
        use armbench_sdk::ExamplePid as P;
        let cd = (1.0 - P::FF) * P::KD / P::TS;
        let ki_ts = P::KI * P::TS;
        // From e: x' = A x + Be e, u = C x + De e; from y = -e the input columns change sign.
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, P::FF, -cd, 0.0, 0.0, 0.0]);
        let b = -DVector::from_column_slice(&[1.0, cd, 1.0]);
        let c = RowDVector::from_row_slice(&[ki_ts, P::FF, -cd]);
        let d = -(P::KP + ki_ts + cd);
        DiscreteStateSpace::new(a, b, c, d)
    }

    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// `C(z)` at `z = e^{j 2π f Ts}`, Nm/rad (from y to u).
    pub fn frequency_response(&self, f_hz: f64) -> Complex<f64> {
        self.hessenberg().at(unit_circle(f_hz, SAMPLE_TIME_S))
    }

    /// The transfer function prepared for evaluation at many frequencies.
    pub fn hessenberg(&self) -> HessenbergForm {
        HessenbergForm::new(&self.a, &self.b, &self.c, self.d)
    }

    /// The response to a unit impulse in y at sample 0: `d, c b, c a b, …` (`n` samples).
    pub fn impulse_response(&self, n: usize) -> Vec<f64> {
        let mut input = vec![0.0; n];
        if n > 0 {
            input[0] = 1.0;
        }
        self.response(&input)
    }

    /// The output for the input sequence `y`, from rest.
    pub fn response(&self, y: &[f64]) -> Vec<f64> {
        let n = self.order();
        let a = self.a.as_slice(); // column-major
        let (b, c) = (self.b.as_slice(), self.c.as_slice());
        let mut x = vec![0.0; n];
        let mut next = vec![0.0; n];
        let mut out = Vec::with_capacity(y.len());
        for &yk in y {
            out.push(c.iter().zip(&x).map(|(c, x)| c * x).sum::<f64>() + self.d * yk);
            for (nx, bi) in next.iter_mut().zip(b) {
                *nx = bi * yk;
            }
            for (column, xj) in a.chunks_exact(n.max(1)).zip(&x) {
                for (nx, aij) in next.iter_mut().zip(column) {
                    *nx += aij * xj;
                }
            }
            std::mem::swap(&mut x, &mut next);
        }
        out
    }
}

/// A controller found linear and identified.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifiedController {
    /// The minimal state space from y to u.
    pub model: DiscreteStateSpace,
    /// The reference impulse the model was measured with, rad.
    pub probe_amplitude_rad: f64,
    /// Max abs error of the model's impulse response over [`RESPONSE_SAMPLES`] samples, over
    /// the max abs of the measured one (0 when both are zero).
    pub fit_error: f64,
}

/// What probing a controller found.
#[derive(Debug, Clone, PartialEq)]
pub enum Identification {
    Linear(IdentifiedController),
    /// A probe showed behaviour no linear time-invariant controller has; the reason names the
    /// probe, the sample and the size of the discrepancy.
    NotLinear { reason: String },
    /// Linear as far as the probes see, but no state space of order up to [`MAX_ORDER`]
    /// reproduces its response.
    NotIdentified { reason: String },
    /// The controller could not be instantiated, trapped, or returned a non-finite torque.
    Failed(ControllerFault),
}

impl Identification {
    /// The identified model, if the controller is linear and identified.
    pub fn model(&self) -> Option<&DiscreteStateSpace> {
        match self {
            Identification::Linear(c) => Some(&c.model),
            _ => None,
        }
    }
}

/// Probes fresh instances of `factory`'s controller (see the module documentation) and
/// identifies it.
pub fn identify(factory: &dyn ControllerFactory) -> Identification {
    match probe_and_identify(factory) {
        Ok(identification) => identification,
        Err(fault) => Identification::Failed(fault),
    }
}

/// One probe on a fresh instance: impulses `(sample, amplitude)`, `n` samples.
fn probe(factory: &dyn ControllerFactory, impulses: &[(usize, f64)], n: usize) -> Result<Vec<f64>, ControllerFault> {
    let mut controller = factory.instantiate()?;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let y = impulses.iter().filter(|(at, _)| *at == k).map(|(_, a)| a).sum::<f64>();
        let u = controller.try_step(y)?;
        if !u.is_finite() {
            return Err(ControllerFault::NonFiniteOutput { value: u });
        }
        out.push(u);
    }
    Ok(out)
}

/// The largest deviation of `measured` from `expected`: `(sample, error, peak of expected)`.
fn deviation(measured: &[f64], expected: impl Iterator<Item = f64>) -> (usize, f64, f64) {
    let mut worst = (0, 0.0, 0.0);
    for (k, (m, e)) in measured.iter().zip(expected).enumerate() {
        let err = (m - e).abs();
        if err > worst.1 {
            worst.0 = k;
            worst.1 = err;
        }
        worst.2 = f64::max(worst.2, e.abs());
    }
    worst
}

/// `Some(description)` when the deviation is above tolerance.
fn excessive((k, err, peak): (usize, f64, f64)) -> Option<String> {
    if err > LINEARITY_TOLERANCE * peak {
        let relative = if peak > 0.0 {
            format!("{:.2e} of the expected response's peak {peak:.3e} Nm", err / peak)
        } else {
            "where the expected response is 0 throughout".into()
        };
        Some(format!("by {err:.3e} Nm at sample {k}, {relative} (tolerated: {LINEARITY_TOLERANCE:e})"))
    } else {
        None
    }
}

fn probe_and_identify(factory: &dyn ControllerFactory) -> Result<Identification, ControllerFault> {
    let not_linear = |reason: String| Ok(Identification::NotLinear { reason });

    let rest = probe(factory, &[], REST_SAMPLES)?;
    if let Some((k, u)) = rest.iter().enumerate().find(|(_, u)| **u != 0.0) {
        return not_linear(format!("not linear near rest: it returns {u:e} Nm with y = 0 at sample {k}"));
    }

    let a0 = PROBE_AMPLITUDE_RAD;
    let reference = probe(factory, &[(0, a0)], RESPONSE_SAMPLES)?;

    for a in SCALED_AMPLITUDES_RAD {
        let measured = probe(factory, &[(0, a)], SCALING_SAMPLES)?;
        let scale = a / a0;
        if let Some(how) = excessive(deviation(&measured, reference.iter().map(|h| scale * h))) {
            return not_linear(format!(
                "not proportional to its input: the response to an impulse of {a:e} rad differs from \
                 {scale:e} times the response to {a0:e} rad {how}"
            ));
        }
    }

    let s = SHIFT_SAMPLES;
    let shifted_ref = |k: usize| if k >= s { reference[k - s] } else { 0.0 };
    let shifted = probe(factory, &[(s, a0)], RESPONSE_SAMPLES)?;
    if let Some(how) = excessive(deviation(&shifted, (0..RESPONSE_SAMPLES).map(shifted_ref))) {
        return not_linear(format!(
            "time-varying: an impulse of {a0:e} rad at sample {s} gives a response that differs from \
             the response to the same impulse at sample 0, shifted by {s} samples, {how}"
        ));
    }

    let b = -0.5 * a0;
    let pair = probe(factory, &[(0, a0), (s, b)], RESPONSE_SAMPLES)?;
    let expected = (0..RESPONSE_SAMPLES).map(|k| reference[k] + (b / a0) * shifted[k]);
    if let Some(how) = excessive(deviation(&pair, expected)) {
        return not_linear(format!(
            "does not superpose: impulses of {a0:e} rad at sample 0 and {b:e} rad at sample {s} give a \
             response that differs from the sum of the two single-impulse responses {how}"
        ));
    }

    let markov: Vec<f64> = reference.iter().map(|u| u / a0).collect();
    Ok(realise(&markov))
}

/// Ho–Kalman / ERA on the impulse response `h` (h[0] = D), validated against all of `h`.
fn realise(h: &[f64]) -> Identification {
    let peak = h.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut last_failure = String::new();
    for m in HANKEL_SIZES {
        if m + hankel_columns(m) + 2 > h.len() {
            break;
        }
        let (model, order, saturated) = era(h, m);
        let larger = HANKEL_SIZES.iter().any(|&n| n > m && n + hankel_columns(n) + 2 <= h.len());
        if saturated && larger {
            // Full numerical rank: the order is at least m, so look at a larger matrix first.
            last_failure = format!("the {m}-row Hankel matrix had full numerical rank");
            continue;
        }
        if order > MAX_ORDER {
            return Identification::NotIdentified {
                reason: format!("its impulse response has more than {MAX_ORDER} significant Hankel singular values: order above {MAX_ORDER}"),
            };
        }
        let reproduced = model.impulse_response(h.len());
        let (k, err, _) = deviation(&reproduced, h.iter().copied());
        let fit_error = if peak > 0.0 { err / peak } else if err == 0.0 { 0.0 } else { f64::INFINITY };
        if fit_error <= FIT_TOLERANCE {
            return Identification::Linear(IdentifiedController {
                model,
                probe_amplitude_rad: PROBE_AMPLITUDE_RAD,
                fit_error,
            });
        }
        last_failure = format!(
            "the best state space (order {order}, from a {m} × {} Hankel matrix) misses its measured \
             impulse response by {fit_error:.3e} of the peak at sample {k} (tolerance {FIT_TOLERANCE:e}){}",
            hankel_columns(m),
            if saturated { "; the Hankel matrix had full numerical rank" } else { "" }
        );
    }
    Identification::NotIdentified {
        reason: format!("{last_failure}: no state space of order up to {MAX_ORDER} reproduces its response over {} samples", h.len()),
    }
}

/// The Hankel matrix is wide: `m` rows (enough for the order sought) and up to 256 columns, so
/// that the realisation rests on a few hundred samples of the response instead of `2m`. That
/// costs little (the SVD is O(m² · columns)) and pins slow poles down far better: the example
/// PID's integrator comes out within 4e-15 of z = 1 instead of 3e-14 with a square 16 × 16
/// matrix, and an order-6 filtered PID's within 1e-13 instead of 8e-12.
fn hankel_columns(m: usize) -> usize {
    (8 * m).clamp(m, 256)
}

/// ERA with an `m × hankel_columns(m)` Hankel matrix: `(model, order, the Hankel matrix had full numerical rank)`.
fn era(h: &[f64], m: usize) -> (DiscreteStateSpace, usize, bool) {
    let cols = hankel_columns(m);
    let h0 = DMatrix::from_fn(m, cols, |i, j| h[i + j + 1]);
    let h1 = DMatrix::from_fn(m, cols, |i, j| h[i + j + 2]);
    let svd = h0.svd(true, true);
    let sigma = &svd.singular_values;
    let largest = sigma.iter().fold(0.0_f64, |a, &s| a.max(s));
    // nalgebra sorts the singular values in decreasing order.
    let order = if largest > 0.0 { sigma.iter().filter(|&&s| s > RANK_TOLERANCE * largest).count() } else { 0 };
    let saturated = order == m;
    let order = order.min(m - 1);
    if order == 0 {
        return (DiscreteStateSpace::gain(h[0]), 0, saturated);
    }
    let u = svd.u.as_ref().expect("U was requested").columns(0, order).into_owned();
    let vt = svd.v_t.as_ref().expect("Vᵀ was requested").rows(0, order).into_owned();
    let root: Vec<f64> = sigma.iter().take(order).map(|s| s.sqrt()).collect();
    // A = Σ^-½ Uᵀ H1 V Σ^-½
    let mut a = u.transpose() * h1 * vt.transpose();
    for i in 0..order {
        for j in 0..order {
            a[(i, j)] /= root[i] * root[j];
        }
    }
    let b = DVector::from_fn(order, |i, _| root[i] * vt[(i, 0)]);
    let c = RowDVector::from_fn(order, |_, j| u[(0, j)] * root[j]);
    (DiscreteStateSpace::new(a, b, c, h[0]), order, saturated)
}
