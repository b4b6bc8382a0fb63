//! The gear's nonlinear spring (SPEC §1): odd, piecewise linear in the deflection
//! `delta = qm - qa1`, soft around zero and stiffening in four equal steps up to `k_high`.

use crate::model::{PlantParameters, gear_deflection_scale_rad};

/// Number of linear segments on each side of zero; the last one extends to infinity.
const SEGMENTS: usize = 5;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearSpring {
    /// Width of each of the four inner segments, rad.
    breakpoint_spacing_rad: f64,
    inverse_spacing_per_rad: f64,
    /// Slope of each segment, Nm/rad.
    slopes_nm_per_rad: [f64; SEGMENTS],
    /// Torque at the start of each segment, Nm (continuity makes these the running sums).
    segment_start_torque_nm: [f64; SEGMENTS],
}

impl GearSpring {
    pub fn new(p: &PlantParameters) -> Self {
        let spacing = p.gear_breakpoint_scale * gear_deflection_scale_rad(p.gear_ratio) / 4.0;
        let k_low = p.gear_stiffness_low_nm_per_rad;
        let k_high = p.gear_stiffness_high_nm_per_rad;
        let dk = (k_high - k_low) / 4.0;
        let slopes = [k_low, k_low + dk, k_low + 2.0 * dk, k_low + 3.0 * dk, k_high];
        let mut starts = [0.0; SEGMENTS];
        for i in 1..SEGMENTS {
            starts[i] = starts[i - 1] + slopes[i - 1] * spacing;
        }
        GearSpring {
            breakpoint_spacing_rad: spacing,
            inverse_spacing_per_rad: 1.0 / spacing,
            slopes_nm_per_rad: slopes,
            segment_start_torque_nm: starts,
        }
    }

    /// Which segment a deflection of magnitude `magnitude_rad` falls in.
    #[inline(always)]
    fn segment(&self, magnitude_rad: f64) -> usize {
        // `as usize` saturates, so huge deflections land in the last segment.
        ((magnitude_rad * self.inverse_spacing_per_rad) as usize).min(SEGMENTS - 1)
    }

    /// The spring torque `tau1(delta)`, Nm.
    #[inline(always)]
    pub fn torque_nm(&self, deflection_rad: f64) -> f64 {
        let a = deflection_rad.abs();
        let i = self.segment(a);
        let t = self.segment_start_torque_nm[i]
            + self.slopes_nm_per_rad[i] * (a - i as f64 * self.breakpoint_spacing_rad);
        t.copysign(deflection_rad)
    }

    /// The local stiffness `d tau1 / d delta`, Nm/rad (for linearisation).
    pub fn stiffness_nm_per_rad(&self, deflection_rad: f64) -> f64 {
        self.slopes_nm_per_rad[self.segment(deflection_rad.abs())]
    }

    /// The slope of each segment, Nm/rad, from the one around zero deflection outwards
    /// (`k_low`, `k_low + dk`, …, `k_high`): the plant is linear within each one, which is what
    /// `linearisation::LinearPlant::at_every_slope` freezes it at.
    pub fn slopes_nm_per_rad(&self) -> [f64; SEGMENTS] {
        self.slopes_nm_per_rad
    }

    /// Where the stiffest segment starts, rad (`4 dx = k1_pos * 0.064 rad` nominally).
    pub fn last_breakpoint_rad(&self) -> f64 {
        4.0 * self.breakpoint_spacing_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nominal() -> GearSpring {
        GearSpring::new(&PlantParameters::nominal())
    }

    #[test]
    fn breakpoints_are_where_spec_section_1_puts_them() {
        let s = nominal();
        // s = 220 / 60 / 180 * pi = 0.0640 rad; the stiff segment starts at 4 dx = s.
        assert!((s.last_breakpoint_rad() - 0.063_995_4).abs() < 1e-6);
        assert!((s.breakpoint_spacing_rad - 0.016).abs() < 1e-4);
    }

    #[test]
    fn slopes_step_from_k_low_to_k_high() {
        let s = nominal();
        let dx = s.breakpoint_spacing_rad;
        let k_low = 100.0 / 6.0;
        let dk = (100.0 - k_low) / 4.0;
        for (i, expected) in [k_low, k_low + dk, k_low + 2.0 * dk, k_low + 3.0 * dk, 100.0]
            .into_iter()
            .enumerate()
        {
            let mid = (i as f64 + 0.5) * dx;
            assert!((s.stiffness_nm_per_rad(mid) - expected).abs() < 1e-12, "segment {i}");
            let numeric = (s.torque_nm(mid + 1e-7) - s.torque_nm(mid - 1e-7)) / 2e-7;
            assert!((numeric - expected).abs() < 1e-5, "segment {i}: {numeric}");
        }
    }

    #[test]
    fn torque_is_odd_continuous_and_zero_at_zero() {
        let s = nominal();
        assert_eq!(s.torque_nm(0.0), 0.0);
        for k in 1..=5 {
            let b = k as f64 * s.breakpoint_spacing_rad;
            assert!((s.torque_nm(b - 1e-12) - s.torque_nm(b + 1e-12)).abs() < 1e-9);
            assert_eq!(s.torque_nm(-b), -s.torque_nm(b));
        }
        // At 4 dx the torque is dx * (sum of the four inner slopes) = dx * (4 k_low + 6 dk).
        let dx = s.breakpoint_spacing_rad;
        let k_low = 100.0 / 6.0;
        let dk = (100.0 - k_low) / 4.0;
        let expected = dx * (4.0 * k_low + 6.0 * dk);
        assert!((s.torque_nm(4.0 * dx) - expected).abs() < 1e-12);
        // Linear extrapolation past the last breakpoint.
        assert!((s.torque_nm(4.0 * dx + 0.1) - (expected + 10.0)).abs() < 1e-9);
    }

    #[test]
    fn k_low_follows_its_own_factor_not_k1() {
        let mut f = crate::model_sets::M1_FACTORS[0];
        f.k1 = 2.0;
        f.k1_low = 1.0;
        f.k1_pos = 1.0;
        let s = GearSpring::new(&PlantParameters::perturbed(&f));
        assert!((s.stiffness_nm_per_rad(1e-4) - 100.0 / 6.0).abs() < 1e-12);
        assert!((s.stiffness_nm_per_rad(1.0) - 200.0).abs() < 1e-12);
    }
}
