//! Frequency responses and the bilinear (Tustin) transform shared by the design constructors.

use core::f64::consts::PI;

/// The value of a discrete transfer function on the unit circle, `H(e^{jωT})`, as a complex
/// number. Returned by the blocks' `frequency_response` methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyResponse {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl FrequencyResponse {
    /// `|H|`.
    pub fn magnitude(self) -> f64 {
        libm::hypot(self.re, self.im)
    }

    /// `20 log10 |H|`, dB.
    pub fn magnitude_db(self) -> f64 {
        20.0 * libm::log10(self.magnitude())
    }

    /// `arg H` in rad, in `(-π, π]`.
    pub fn phase(self) -> f64 {
        libm::atan2(self.im, self.re)
    }
}

/// `Σ c_i e^{-jiθ}` for `θ = 2π f ts`, as (re, im).
pub(crate) fn polynomial_on_unit_circle(coefficients: &[f64], freq_hz: f64, ts: f64) -> (f64, f64) {
    let theta = 2.0 * PI * freq_hz * ts;
    let mut re = 0.0;
    let mut im = 0.0;
    for (i, c) in coefficients.iter().enumerate() {
        let angle = theta * i as f64;
        re += c * libm::cos(angle);
        im -= c * libm::sin(angle);
    }
    (re, im)
}

/// `num(e^{jθ}) / den(e^{jθ})` for polynomials in `z^-1`.
pub(crate) fn ratio_on_unit_circle(
    num: &[f64],
    den: &[f64],
    freq_hz: f64,
    ts: f64,
) -> FrequencyResponse {
    let (nr, ni) = polynomial_on_unit_circle(num, freq_hz, ts);
    let (dr, di) = polynomial_on_unit_circle(den, freq_hz, ts);
    let d2 = dr * dr + di * di;
    FrequencyResponse { re: (nr * dr + ni * di) / d2, im: (ni * dr - nr * di) / d2 }
}

/// The constant `K` of the bilinear substitution `s = K (1 - z^-1) / (1 + z^-1)` without
/// pre-warping: `2 / ts`.
pub(crate) fn tustin_constant(ts: f64) -> f64 {
    assert!(ts > 0.0, "the sample time must be positive");
    2.0 / ts
}

/// The constant `K` of the bilinear substitution pre-warped at `freq_hz`: `ω / tan(ω ts / 2)`
/// with `ω = 2π freq_hz`, so that the discrete response at `freq_hz` equals the continuous
/// one at `freq_hz` exactly. `freq_hz` must lie strictly between 0 and the Nyquist frequency
/// `1 / (2 ts)`.
pub(crate) fn prewarped_constant(ts: f64, freq_hz: f64) -> f64 {
    assert!(ts > 0.0, "the sample time must be positive");
    assert!(
        freq_hz > 0.0 && freq_hz < 0.5 / ts,
        "the pre-warping frequency must lie strictly between 0 and the Nyquist frequency 1/(2 ts)"
    );
    let w = 2.0 * PI * freq_hz;
    w / libm::tan(w * ts / 2.0)
}

/// Checks a design frequency: strictly between 0 and the Nyquist frequency.
pub(crate) fn assert_design_frequency(freq_hz: f64, ts: f64, what: &str) {
    assert!(ts > 0.0, "the sample time must be positive");
    if !(freq_hz > 0.0 && freq_hz < 0.5 / ts) {
        panic!("{what} must lie strictly between 0 and the Nyquist frequency 1/(2 ts)");
    }
}

/// The bilinear transform of `num_s(s) / den_s(s)`, both in descending powers of `s` and of
/// equal length `N` (pad with leading zeros), with `s = K (1 - q) / (1 + q)`, `q = z^-1`.
/// Returns numerator and denominator in ascending powers of `z^-1`, not yet normalised.
///
/// Multiplying through by `(1 + q)^n`, `n = N - 1`, the term `c_k s^(n-k)` becomes
/// `c_k K^(n-k) (1 - q)^(n-k) (1 + q)^k`.
pub(crate) fn bilinear<const N: usize>(
    num_s: [f64; N],
    den_s: [f64; N],
    k: f64,
) -> ([f64; N], [f64; N]) {
    assert!(N > 0, "a transfer function needs at least one coefficient");
    let n = N - 1;
    let mut num = [0.0; N];
    let mut den = [0.0; N];
    for j in 0..N {
        // (1 - q)^(n-j) (1 + q)^j, coefficients in ascending powers of q.
        let mut poly = [0.0; N];
        poly[0] = 1.0;
        for factor in 0..n {
            let sign = if factor < n - j { -1.0 } else { 1.0 };
            for i in (1..N).rev() {
                poly[i] += sign * poly[i - 1];
            }
        }
        let mut scale = 1.0;
        for _ in 0..n - j {
            scale *= k;
        }
        for i in 0..N {
            num[i] += num_s[j] * scale * poly[i];
            den[i] += den_s[j] * scale * poly[i];
        }
    }
    (num, den)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_of_an_integrator_is_the_trapezoidal_rule() {
        // 1/s -> (ts/2) (1 + q) / (1 - q)
        let ts = 0.5e-3;
        let (num, den) = bilinear([0.0, 1.0], [1.0, 0.0], tustin_constant(ts));
        let k = 2.0 / ts;
        assert_eq!(num, [1.0, 1.0]);
        assert_eq!(den, [k, -k]);
    }

    #[test]
    fn bilinear_of_a_second_order_polynomial_by_hand() {
        // s^2 + 3 s + 2 with K = 10, times (1+q)^2:
        // 100 (1-q)^2 + 30 (1-q)(1+q) + 2 (1+q)^2 = (100+30+2) + (-200+4) q + (100-30+2) q^2
        let (num, den) = bilinear([1.0, 3.0, 2.0], [0.0, 0.0, 1.0], 10.0);
        assert_eq!(num, [132.0, -196.0, 72.0]);
        assert_eq!(den, [1.0, 2.0, 1.0]);
    }

    #[test]
    fn prewarping_maps_the_chosen_frequency_exactly() {
        // With s = K (z-1)/(z+1) and z = e^{jθ}, s = j K tan(θ/2); K tan(θ/2) must be ω.
        let ts = 0.5e-3;
        let f = 123.0;
        let k = prewarped_constant(ts, f);
        let theta = 2.0 * PI * f * ts;
        assert!((k * libm::tan(theta / 2.0) - 2.0 * PI * f).abs() < 1e-9);
        // Without pre-warping the map is off by the tangent's curvature.
        assert!((tustin_constant(ts) * libm::tan(theta / 2.0) - 2.0 * PI * f).abs() > 1.0);
    }

    #[test]
    fn response_of_a_pure_delay() {
        let r = ratio_on_unit_circle(&[0.0, 1.0], &[1.0, 0.0], 250.0, 1e-3); // θ = π/2
        assert!((r.magnitude() - 1.0).abs() < 1e-15);
        assert!((r.phase() + PI / 2.0).abs() < 1e-15);
    }
}
