//! Small dense linear algebra on stack arrays for the IK hot loop (no allocation).

/// Solves `(A + λ²I) y = b` for a symmetric positive (semi-)definite `m×m` matrix `A`
/// (row-major in `a`, `m ≤ 6`) by Cholesky factorisation `A = L Lᵀ`.
///
/// First tries `λ = 0`; if a pivot `L_ii²` falls below `rel_threshold · max_i A_ii` (the matrix
/// is numerically rank deficient, i.e. `J` loses row rank) it retries with the given damping.
/// The damped solve gives the damped-least-squares step `Jᵀ(JJᵀ + λ²I)⁻¹ e`, which equals the
/// damped SVD pseudo-inverse `Σ σᵢ/(σᵢ² + λ²) vᵢ uᵢᵀ e`. Returns `(y, damped)` or `None` if even
/// the damped matrix is not positive definite (only for non-finite input).
pub(crate) fn solve_spd(
    a: &[f64; 36],
    m: usize,
    b: &[f64; 6],
    rel_threshold: f64,
    damping: f64,
) -> Option<([f64; 6], bool)> {
    let max_diag = (0..m).map(|i| a[i * 6 + i]).fold(0.0_f64, f64::max);
    if let Some(y) = cholesky_solve(a, m, b, rel_threshold * max_diag, 0.0) {
        return Some((y, false));
    }
    cholesky_solve(a, m, b, 0.0, damping * damping).map(|y| (y, true))
}

fn cholesky_solve(
    a: &[f64; 36],
    m: usize,
    b: &[f64; 6],
    min_pivot: f64,
    lambda2: f64,
) -> Option<[f64; 6]> {
    let mut l = [0.0_f64; 36];
    for i in 0..m {
        for j in 0..=i {
            let mut s = a[i * 6 + j];
            if i == j {
                s += lambda2;
            }
            for k in 0..j {
                s -= l[i * 6 + k] * l[j * 6 + k];
            }
            if i == j {
                if s.is_nan() || s <= min_pivot || s <= 0.0 {
                    return None;
                }
                l[i * 6 + i] = s.sqrt();
            } else {
                l[i * 6 + j] = s / l[j * 6 + j];
            }
        }
    }
    // Forward: L z = b, backward: Lᵀ y = z.
    let mut y = [0.0_f64; 6];
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * 6 + k] * y[k];
        }
        y[i] = s / l[i * 6 + i];
    }
    for i in (0..m).rev() {
        let mut s = y[i];
        for k in i + 1..m {
            s -= l[k * 6 + i] * y[k];
        }
        y[i] = s / l[i * 6 + i];
    }
    Some(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_spd_system() {
        // A = [[4, 2], [2, 3]], b = [2, 1] → y = [0.5, 0].
        let mut a = [0.0; 36];
        a[0] = 4.0;
        a[1] = 2.0;
        a[6] = 2.0;
        a[7] = 3.0;
        let b = [2.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let (y, damped) = solve_spd(&a, 2, &b, 1e-12, 1e-3).unwrap();
        assert!(!damped);
        assert!((y[0] - 0.5).abs() < 1e-15 && y[1].abs() < 1e-15);
    }

    #[test]
    fn singular_matrix_is_damped() {
        let mut a = [0.0; 36];
        a[0] = 1.0;
        a[1] = 1.0;
        a[6] = 1.0;
        a[7] = 1.0;
        let b = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let (y, damped) = solve_spd(&a, 2, &b, 1e-12, 1e-3).unwrap();
        assert!(damped);
        assert!(y[0].is_finite() && (y[0] - y[1]).abs() < 1e-9);
    }
}
