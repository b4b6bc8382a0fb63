//! The little dense linear algebra the design-time constructors need, on plain arrays.

// Index loops read like the textbook algorithm here.
#![allow(clippy::needless_range_loop)]

/// Solves `a x = b` for `x` (`M` right-hand sides) by Gaussian elimination with partial
/// pivoting. `None` if `a` is singular to working precision.
pub(crate) fn solve<const N: usize, const M: usize>(
    mut a: [[f64; N]; N],
    mut b: [[f64; M]; N],
) -> Option<[[f64; M]; N]> {
    let scale = a.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !scale.is_finite() {
        return None;
    }
    let tiny = scale * f64::EPSILON * N as f64;
    for col in 0..N {
        let pivot_row = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot_row][col].abs() <= tiny {
            return None;
        }
        a.swap(col, pivot_row);
        b.swap(col, pivot_row);
        for row in col + 1..N {
            let factor = a[row][col] / a[col][col];
            if factor == 0.0 {
                continue;
            }
            for k in col..N {
                a[row][k] -= factor * a[col][k];
            }
            for k in 0..M {
                b[row][k] -= factor * b[col][k];
            }
        }
    }
    for col in (0..N).rev() {
        for k in 0..M {
            let mut sum = b[col][k];
            for j in col + 1..N {
                sum -= a[col][j] * b[j][k];
            }
            b[col][k] = sum / a[col][col];
        }
    }
    Some(b)
}

pub(crate) fn identity<const N: usize>() -> [[f64; N]; N] {
    core::array::from_fn(|i| core::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }))
}

pub(crate) fn mat_mul<const N: usize>(a: &[[f64; N]; N], b: &[[f64; N]; N]) -> [[f64; N]; N] {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..N).map(|k| a[i][k] * b[k][j]).sum()))
}

pub(crate) fn mat_vec<const N: usize>(a: &[[f64; N]; N], x: &[f64; N]) -> [f64; N] {
    core::array::from_fn(|i| dot(&a[i], x))
}

pub(crate) fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_system_that_needs_pivoting() {
        // [0 2; 3 1] x = [4; 5] -> x = [1, 2]
        let x = solve([[0.0, 2.0], [3.0, 1.0]], [[4.0], [5.0]]).unwrap();
        assert!((x[0][0] - 1.0).abs() < 1e-15 && (x[1][0] - 2.0).abs() < 1e-15);
    }

    #[test]
    fn inverts_a_3x3_matrix() {
        let a = [[4.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 4.0]];
        let inv = solve(a, identity()).unwrap();
        let product = mat_mul(&a, &inv);
        for (i, row) in product.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!((v - expected).abs() < 1e-14, "({i},{j}) = {v}");
            }
        }
    }

    #[test]
    fn reports_a_singular_matrix() {
        assert!(solve([[1.0, 2.0], [2.0, 4.0]], [[1.0], [1.0]]).is_none());
        assert!(solve([[0.0]], [[1.0]]).is_none());
    }
}
