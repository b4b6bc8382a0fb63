//! The real modal form of the plant within one gear-spring segment: a basis of the state space
//! in which the plant's matrix is block diagonal with four 2×2 blocks, so that the exact step
//! ([`crate::discretisation`]) multiplies its state by 16 numbers instead of 64.
//!
//! **Why pairs.** Within a segment the arm is four masses on linear springs with viscous
//! friction to the ground. Its eight eigenvalues are three lightly damped complex pairs (the
//! resonances) and two real ones: 0 (the axis turning as one body: the positions enter only as
//! differences) and −σ (that rotation slowing under friction, σ about 1/s). A conjugate pair
//! has a real invariant plane; so do the two real eigenvalues together. Taking the real ones as
//! one plane keeps the basis well conditioned: their eigenvectors are nearly parallel (the same
//! positions, rates 0 and −σ times them), but the plane they span is the clean "rigid body"
//! plane of positions and rates. The same construction works for a double eigenvalue (a model
//! without friction: a Jordan block) and for an overdamped mode (two real eigenvalues).
//!
//! **How.** For each pair with characteristic polynomial `q(s) = s² + p s + r`, the invariant
//! plane is the null space of `q(A)`, found by singular value decomposition. `A` is scaled
//! first (time in samples, rates in rad per sample), so every entry is below 1 and the
//! rounding is relative to the modes, not to the 1e5 rad/s² of the stiff springs; the plane's
//! two orthonormal vectors are the basis vectors. [`ModalBasis::new`] checks that the result
//! really block-diagonalises `A`, so a plant without such a basis (two equal resonances) is
//! refused, never stepped wrongly; every model of the benchmark has one (`tests`).

use nalgebra::{Complex, SMatrix};

use crate::linearisation::PlantMatrix;

/// Invariant planes of an 8-state plant.
pub const PLANES: usize = 4;

/// How far from block diagonal `T⁻¹ A T` may be, relative to `A`'s scaled size (rounding of the
/// SVD and the inverse is some 1e-15).
const BLOCK_TOLERANCE: f64 = 1e-11;

/// A basis of the state space in which the plant's matrix is block diagonal, two basis
/// vectors per invariant plane: columns `2i` and `2i + 1` of `to_physical` span plane `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalBasis {
    /// `T`: modal coordinates to the physical state, `x = T ξ`.
    pub to_physical: PlantMatrix,
    /// `T⁻¹`: the physical state to modal coordinates.
    pub from_physical: PlantMatrix,
}

/// Why a plant has no modal basis of four planes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalFormError {
    #[error("the plant's eigenvalues did not converge")]
    Eigenvalues,
    #[error("the plant's eigenvalues do not form four pairs ({complex} complex, {real} real)")]
    Pairing { complex: usize, real: usize },
    #[error("the invariant planes are not independent (two modes coincide)")]
    Singular,
    #[error("the basis leaves {residual:e} off the diagonal blocks (two modes too close to separate)")]
    NotBlockDiagonal { residual: f64 },
}

impl ModalBasis {
    /// The modal basis of `a` (a continuous-time plant matrix, 1/s) for a sampling time of
    /// `ts_s` (the time scale of the scaling).
    pub fn new(a: &PlantMatrix, ts_s: f64) -> Result<Self, ModalFormError> {
        // Scaled: x̃ = S x with S = diag(1, 1, 1, 1, Ts, Ts, Ts, Ts), time in samples.
        let scale: [f64; 8] = std::array::from_fn(|i| if i < 4 { 1.0 } else { ts_s });
        let scaled = PlantMatrix::from_fn(|i, j| a[(i, j)] * ts_s * scale[i] / scale[j]);
        let pairs = eigenvalue_pairs(&scaled)?;
        let mut basis = PlantMatrix::zeros();
        for (plane, (p, r)) in pairs.iter().enumerate() {
            let q = scaled * scaled + scaled * *p + PlantMatrix::identity() * *r;
            let svd = q.svd(false, true);
            let v_t = svd.v_t.ok_or(ModalFormError::Eigenvalues)?;
            // The two smallest singular values' right singular vectors span the null space.
            let mut order: [usize; 8] = std::array::from_fn(|i| i);
            order.sort_by(|&x, &y| svd.singular_values[x].total_cmp(&svd.singular_values[y]));
            for (k, &row) in order[..2].iter().enumerate() {
                for i in 0..8 {
                    basis[(i, 2 * plane + k)] = v_t[(row, i)];
                }
            }
        }
        let scaled_inverse = basis.try_inverse().ok_or(ModalFormError::Singular)?;
        let modal = scaled_inverse * scaled * basis;
        let residual = off_block_size(&modal) / scaled.abs().max();
        if !(residual <= BLOCK_TOLERANCE) {
            return Err(ModalFormError::NotBlockDiagonal { residual });
        }
        // Back to physical units: x = S⁻¹ x̃ = S⁻¹ B ξ.
        let to_physical = PlantMatrix::from_fn(|i, j| basis[(i, j)] / scale[i]);
        let from_physical = PlantMatrix::from_fn(|i, j| scaled_inverse[(i, j)] * scale[j]);
        Ok(ModalBasis { to_physical, from_physical })
    }

    /// `T⁻¹ M T`: a matrix of the physical state (`e^{A Ts}`, say) in modal coordinates.
    pub fn to_modal(&self, m: &PlantMatrix) -> PlantMatrix {
        self.from_physical * m * self.to_physical
    }
}

/// The largest entry of `m` outside its four 2×2 diagonal blocks.
pub fn off_block_size(m: &PlantMatrix) -> f64 {
    let mut largest = 0.0f64;
    for i in 0..8 {
        for j in 0..8 {
            if i / 2 != j / 2 {
                largest = largest.max(m[(i, j)].abs());
            }
        }
    }
    largest
}

/// The eigenvalues of `a` as four pairs, each as the coefficients `(p, r)` of its
/// characteristic polynomial `s² + p s + r`: every complex pair with its conjugate, and the
/// real eigenvalues two by two in order (so the rigid body's 0 and −σ form one pair).
fn eigenvalue_pairs(a: &PlantMatrix) -> Result<[(f64, f64); PLANES], ModalFormError> {
    let schur = nalgebra::Schur::try_new(*a, f64::EPSILON, 10_000).ok_or(ModalFormError::Eigenvalues)?;
    let eigenvalues: SMatrix<Complex<f64>, 8, 1> = schur.complex_eigenvalues();
    let size = eigenvalues.iter().fold(0.0f64, |m, e| m.max(e.norm()));
    let is_real = |e: &Complex<f64>| e.im.abs() <= 1e-12 * size.max(f64::MIN_POSITIVE);
    let complex: Vec<Complex<f64>> = eigenvalues.iter().copied().filter(|e| !is_real(e) && e.im > 0.0).collect();
    let mut real: Vec<f64> = eigenvalues.iter().filter(|e| is_real(e)).map(|e| e.re).collect();
    if 2 * complex.len() + real.len() != 8 || real.len() % 2 != 0 {
        return Err(ModalFormError::Pairing { complex: complex.len(), real: real.len() });
    }
    real.sort_by(f64::total_cmp);
    let conjugate = complex.iter().map(|e| (-2.0 * e.re, e.norm_sqr()));
    let consecutive = real.chunks(2).map(|two| (-(two[0] + two[1]), two[0] * two[1]));
    let all: Vec<(f64, f64)> = conjugate.chain(consecutive).collect();
    all.try_into().map_err(|all: Vec<_>| ModalFormError::Pairing { complex: all.len(), real: 0 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linearisation::LinearPlant;
    use crate::model::{ModelId, PlantParameters};
    use crate::scenario::SAMPLE_TIME_S;

    #[test]
    fn every_segment_of_every_model_has_a_well_conditioned_modal_basis() {
        for model in ModelId::all() {
            for plant in LinearPlant::at_every_slope(&model.parameters()) {
                let basis = ModalBasis::new(&plant.a, SAMPLE_TIME_S).unwrap_or_else(|e| panic!("{model}: {e}"));
                let modal = basis.to_modal(&plant.a);
                let block = off_block_size(&modal) / plant.a.abs().max();
                assert!(block < 1e-12, "{model} slope {}: {block:e} off the blocks", plant.spring_slope_nm_per_rad);
                // Conditioned like the modes themselves (at most some 50 over the models, with
                // time in samples): the step's rounding is not amplified.
                let per_sample: [f64; 8] = std::array::from_fn(|i| if i < 4 { 1.0 } else { SAMPLE_TIME_S });
                let scaled = PlantMatrix::from_fn(|i, j| basis.to_physical[(i, j)] * per_sample[i]);
                let singular = scaled.svd(false, false).singular_values;
                let condition = singular.max() / singular.min();
                assert!(condition < 1e3, "{model}: condition number {condition:.1}");
                let identity = basis.from_physical * basis.to_physical;
                assert!((identity - PlantMatrix::identity()).abs().max() < 1e-12, "{model}");
            }
        }
    }

    #[test]
    fn a_plant_without_friction_has_its_rigid_body_jordan_block_as_one_plane() {
        let p = PlantParameters {
            motor_friction_nm_s_per_rad: 0.0,
            arm_friction_nm_s_per_rad: [0.0; 3],
            ..PlantParameters::nominal()
        };
        let plant = LinearPlant::new(&p, p.arm_stiffness_nm_per_rad[0]);
        let basis = ModalBasis::new(&plant.a, SAMPLE_TIME_S).expect("a double eigenvalue at 0 still spans a plane");
        assert!(off_block_size(&basis.to_modal(&plant.a)) / plant.a.abs().max() < 1e-12);
    }

    #[test]
    fn two_equal_resonances_are_refused() {
        // Two uncoupled identical oscillators: one plane cannot be told from the other.
        let mut a = PlantMatrix::zeros();
        for i in 0..4 {
            a[(i, i + 4)] = 1.0;
            a[(i + 4, i)] = -1.0e5;
            a[(i + 4, i + 4)] = -1.0;
        }
        assert!(ModalBasis::new(&a, SAMPLE_TIME_S).is_err());
    }
}
