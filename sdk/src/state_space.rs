//! A discrete state-space realisation on plain arrays.

use crate::frequency;
use crate::linalg::{dot, identity, mat_mul, mat_vec, solve};

/// A discrete SISO system with `N` states
///
/// ```text
/// y_k     = C x_k + D u_k
/// x_(k+1) = A x_k + B u_k
/// ```
///
/// on plain arrays (no heap): `A` is `[[f64; N]; N]` (row-major: `a[i][j]` is row `i`,
/// column `j`), `B` and `C` are `[f64; N]`, `D` a number. The output uses the state *before*
/// the update, with direct feed-through `D`, which is what the judge's timing allows (the
/// torque for `y_k` acts at once). Observers, Kalman filters and LQG controllers designed
/// offline drop in here; `step` costs about `N² + 3N` multiply-adds.
///
/// ```
/// use armbench_sdk::StateSpace;
/// // A discrete integrator with a one-sample delay: x_(k+1) = x_k + u_k, y_k = x_k.
/// let mut sum = StateSpace::new([[1.0]], [1.0], [1.0], 0.0);
/// assert_eq!([sum.step(1.0), sum.step(1.0), sum.step(1.0)], [0.0, 1.0, 2.0]);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace<const N: usize> {
    a: [[f64; N]; N],
    b: [f64; N],
    c: [f64; N],
    d: f64,
    x: [f64; N],
}

impl<const N: usize> StateSpace<N> {
    /// From the discrete matrices; the state starts at zero.
    pub const fn new(a: [[f64; N]; N], b: [f64; N], c: [f64; N], d: f64) -> Self {
        StateSpace { a, b, c, d, x: [0.0; N] }
    }

    /// The Tustin (bilinear) discretisation of the continuous `x' = A x + B u, y = C x + D u`
    /// with sample time `ts`. Its transfer function is exactly that of
    /// [`TransferFunction::tustin`](crate::TransferFunction::tustin) of the same system.
    /// `None` if `I - A ts/2` is singular (a continuous pole at `s = 2/ts`).
    pub fn tustin(a: [[f64; N]; N], b: [f64; N], c: [f64; N], d: f64, ts: f64) -> Option<Self> {
        Self::bilinear(a, b, c, d, frequency::tustin_constant(ts))
    }

    /// As [`tustin`](Self::tustin), pre-warped so that the discrete frequency response at
    /// `freq_hz` equals the continuous one exactly.
    pub fn tustin_prewarped(
        a: [[f64; N]; N],
        b: [f64; N],
        c: [f64; N],
        d: f64,
        ts: f64,
        freq_hz: f64,
    ) -> Option<Self> {
        Self::bilinear(a, b, c, d, frequency::prewarped_constant(ts, freq_hz))
    }

    /// The bilinear substitution `s = k (z - 1) / (z + 1)`. With `α = 1/k` and
    /// `M = (I - αA)^-1`: `Ad = M (I + αA)`, `Bd = 2α M B`, `Cd = C M`, `Dd = D + α C M B`
    /// (the trapezoidal rule, with the state shifted so the output needs no future input).
    pub fn bilinear(a: [[f64; N]; N], b: [f64; N], c: [f64; N], d: f64, k: f64) -> Option<Self> {
        let alpha = 1.0 / k;
        let i = identity::<N>();
        let minus: [[f64; N]; N] =
            core::array::from_fn(|r| core::array::from_fn(|s| i[r][s] - alpha * a[r][s]));
        let plus: [[f64; N]; N] =
            core::array::from_fn(|r| core::array::from_fn(|s| i[r][s] + alpha * a[r][s]));
        let m = solve(minus, i)?;
        let ad = mat_mul(&m, &plus);
        let mb = mat_vec(&m, &b);
        let bd = mb.map(|v| 2.0 * alpha * v);
        let cd: [f64; N] = core::array::from_fn(|s| (0..N).map(|r| c[r] * m[r][s]).sum());
        let dd = d + alpha * dot(&c, &mb);
        Some(Self::new(ad, bd, cd, dd))
    }

    /// One sample: input `u_k`, output `y_k = C x_k + D u_k`; then the state advances.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        let y = dot(&self.c, &self.x) + self.d * u;
        let mut next = [0.0; N];
        for (i, n) in next.iter_mut().enumerate() {
            *n = dot(&self.a[i], &self.x) + self.b[i] * u;
        }
        self.x = next;
        y
    }

    /// Zeroes the state, as at the start.
    pub fn reset(&mut self) {
        self.x = [0.0; N];
    }

    /// The current state `x_k` (the one the next `step` reads).
    pub fn state(&self) -> &[f64; N] {
        &self.x
    }

    /// Sets the state, e.g. to start from a steady state.
    pub fn set_state(&mut self, x: [f64; N]) {
        self.x = x;
    }

    /// The matrices `(A, B, C, D)`.
    pub fn matrices(&self) -> (&[[f64; N]; N], &[f64; N], &[f64; N], f64) {
        (&self.a, &self.b, &self.c, self.d)
    }

    /// The gain for a constant input, `C (I - A)^-1 B + D`; `None` if `I - A` is singular
    /// (a pole at `z = 1`, an integrator).
    pub fn dc_gain(&self) -> Option<f64> {
        let i = identity::<N>();
        let i_minus_a = core::array::from_fn(|r| core::array::from_fn(|s| i[r][s] - self.a[r][s]));
        let x = solve(i_minus_a, self.b.map(|v| [v]))?;
        Some(dot(&self.c, &x.map(|[v]| v)) + self.d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TransferFunction;

    const TS: f64 = 0.5e-3;

    #[test]
    fn runs_the_recursion_with_feedthrough() {
        // x_(k+1) = 0.5 x_k + u_k, y_k = 2 x_k + 3 u_k
        let mut ss = StateSpace::new([[0.5]], [1.0], [2.0], 3.0);
        let ys: [f64; 4] = core::array::from_fn(|_| ss.step(1.0));
        // x: 0, 1, 1.5, 1.75 -> y = 2x + 3
        assert_eq!(ys, [3.0, 5.0, 6.0, 6.5]);
        assert_eq!(ss.state(), &[1.875]);
        // DC: x = 2, y = 4 + 3
        assert!((ss.dc_gain().unwrap() - 7.0).abs() < 1e-15);
        ss.reset();
        assert_eq!(ss.step(0.0), 0.0);
    }

    #[test]
    fn two_states_by_hand() {
        // A rotation by 90 degrees, scaled by 0.5; input into x0, output x1.
        let mut ss = StateSpace::new([[0.0, -0.5], [0.5, 0.0]], [1.0, 0.0], [0.0, 1.0], 0.0);
        let ys: [f64; 5] = core::array::from_fn(|k| ss.step(if k == 0 { 1.0 } else { 0.0 }));
        // x after the impulse: (1,0), (0,0.5), (-0.25,0), (0,-0.125)
        assert_eq!(ys, [0.0, 0.0, 0.5, 0.0, -0.125]);
    }

    #[test]
    fn dc_gain_of_an_integrator_is_none() {
        assert!(StateSpace::new([[1.0]], [1.0], [1.0], 0.0).dc_gain().is_none());
    }

    /// A mass-spring-damper, m x'' + c x' + k x = u, output x: 1/(m s^2 + c s + k).
    fn oscillator() -> ([[f64; 2]; 2], [f64; 2], [f64; 2], f64) {
        let (m, c, k) = (0.01, 0.2, 100.0);
        ([[0.0, 1.0], [-k / m, -c / m]], [0.0, 1.0 / m], [1.0, 0.0], 0.0)
    }

    #[test]
    fn tustin_matches_the_transfer_function_tustin() {
        let (a, b, c, d) = oscillator();
        let mut ss = StateSpace::tustin(a, b, c, d, TS).unwrap();
        let mut tf = TransferFunction::tustin([0.0, 0.0, 1.0], [0.01, 0.2, 100.0], TS);
        for k in 0..2000 {
            let u = if k < 1000 { 1.0 } else { libm::sin(k as f64 * 0.01) };
            let (ys, yt) = (ss.step(u), tf.step(u));
            assert!((ys - yt).abs() < 1e-12 * (1.0 + yt.abs()), "sample {k}: {ys} vs {yt}");
        }
        // The static deflection of the spring, 1/k.
        assert!((ss.dc_gain().unwrap() - 0.01).abs() < 1e-12);
    }

    #[test]
    fn prewarped_tustin_matches_the_prewarped_transfer_function() {
        let (a, b, c, d) = oscillator();
        let f = 15.9; // near the resonance, sqrt(k/m) / 2π
        let mut ss = StateSpace::tustin_prewarped(a, b, c, d, TS, f).unwrap();
        let mut tf = TransferFunction::tustin_prewarped([0.0, 0.0, 1.0], [0.01, 0.2, 100.0], TS, f);
        for k in 0..3000 {
            let u = libm::sin(2.0 * core::f64::consts::PI * f * k as f64 * TS);
            let (ys, yt) = (ss.step(u), tf.step(u));
            assert!((ys - yt).abs() < 1e-12, "sample {k}: {ys} vs {yt}");
        }
    }

    #[test]
    fn tustin_with_feedthrough() {
        // H(s) = (s + 3) / (s + 1) = 1 + 2/(s+1): A = -1, B = 1, C = 2, D = 1.
        let mut ss = StateSpace::tustin([[-1.0]], [1.0], [2.0], 1.0, TS).unwrap();
        let mut tf = TransferFunction::tustin([1.0, 3.0], [1.0, 1.0], TS);
        for k in 0..100 {
            let u = if k % 10 < 5 { 1.0 } else { -2.0 };
            assert!((ss.step(u) - tf.step(u)).abs() < 1e-12);
        }
        assert!((ss.dc_gain().unwrap() - 3.0).abs() < 1e-12);
    }
}
