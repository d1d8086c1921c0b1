//! B-spline basis functions on fixed-size stack buffers (no allocation).
//!
//! NB A2.1 (span search), A2.2 (non-zero basis functions) and A2.3 (their derivatives).

/// Largest supported degree; evaluation buffers are `[f64; MAX_DEGREE + 1]` on the stack.
pub const MAX_DEGREE: usize = 9;
/// Buffer length for the `p + 1` non-zero basis functions.
pub(crate) const ORDER_BUF: usize = MAX_DEGREE + 1;
/// Highest derivative order evaluated.
pub(crate) const MAX_DERIV: usize = 3;

/// Knot span index `i` with `knots[i] <= u < knots[i + 1]` (NB A2.1, binary search).
///
/// `n` is the index of the last control point (`knots.len() - degree - 2`). At the end of the
/// domain (`u >= knots[n + 1]`) the last non-empty span `n` is returned; below the domain, `degree`.
/// A NaN `u` is treated as the start of the domain.
#[inline]
pub fn find_span(degree: usize, knots: &[f64], u: f64) -> usize {
    let n = knots.len() - degree - 2;
    if u >= knots[n + 1] {
        return n;
    }
    if u.is_nan() || u <= knots[degree] {
        // The last span starting at knots[degree] (skips nothing: knots[degree] < knots[degree+1]
        // for a clamped vector with a non-empty first span; else search).
        let mut i = degree;
        while i < n && knots[i + 1] <= knots[degree] {
            i += 1;
        }
        return i;
    }
    let (mut low, mut high) = (degree, n + 1);
    let mut mid = (low + high) / 2;
    while u < knots[mid] || u >= knots[mid + 1] {
        if u < knots[mid] {
            high = mid;
        } else {
            low = mid;
        }
        mid = (low + high) / 2;
    }
    mid
}

/// The `degree + 1` non-zero basis functions `N_{span-p..=span, p}(u)` into `out[0..=p]`
/// (NB A2.2, Cox–de Boor triangle, Eq. 2.5).
#[inline]
pub fn basis_funs(span: usize, u: f64, degree: usize, knots: &[f64], out: &mut [f64; ORDER_BUF]) {
    // The cubic (the default everywhere) gets a copy with the degree known at compile time,
    // so the triangle is fully unrolled; results are bit-identical to the general loop.
    match degree {
        2 => basis_funs_fixed::<2>(span, u, knots, out),
        3 => basis_funs_fixed::<3>(span, u, knots, out),
        _ => basis_funs_general(span, u, degree, knots, out),
    }
}

#[inline(always)]
fn basis_funs_fixed<const P: usize>(
    span: usize,
    u: f64,
    knots: &[f64],
    out: &mut [f64; ORDER_BUF],
) {
    let k = &knots[span + 1 - P..=span + P];
    let mut left = [0.0; ORDER_BUF];
    let mut right = [0.0; ORDER_BUF];
    out[0] = 1.0;
    for j in 1..=P {
        left[j] = u - k[P - j];
        right[j] = k[P - 1 + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            let denom = right[r + 1] + left[j - r];
            let temp = if denom != 0.0 { out[r] / denom } else { 0.0 };
            out[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        out[j] = saved;
    }
}

fn basis_funs_general(
    span: usize,
    u: f64,
    degree: usize,
    knots: &[f64],
    out: &mut [f64; ORDER_BUF],
) {
    let mut left = [0.0; ORDER_BUF];
    let mut right = [0.0; ORDER_BUF];
    out[0] = 1.0;
    for j in 1..=degree {
        left[j] = u - knots[span + 1 - j];
        right[j] = knots[span + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            let denom = right[r + 1] + left[j - r];
            let temp = if denom != 0.0 { out[r] / denom } else { 0.0 };
            out[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        out[j] = saved;
    }
}

/// The non-zero basis functions and their first derivatives in one Cox–de Boor pass:
/// `n[r] = N_{span-p+r,p}(u)`, `d[r] = N'_{span-p+r,p}(u)` via NB Eq. 2.7,
/// `N'_{i,p} = p N_{i,p-1}/(u_{i+p} − u_i) − p N_{i+1,p-1}/(u_{i+p+1} − u_{i+1})`, using the
/// degree-`p−1` values the triangle holds before its last row.
pub fn basis_funs_d1(
    span: usize,
    u: f64,
    degree: usize,
    knots: &[f64],
    n: &mut [f64; ORDER_BUF],
    d: &mut [f64; ORDER_BUF],
) {
    let mut left = [0.0; ORDER_BUF];
    let mut right = [0.0; ORDER_BUF];
    n[0] = 1.0;
    *d = [0.0; ORDER_BUF];
    for j in 1..=degree {
        left[j] = u - knots[span + 1 - j];
        right[j] = knots[span + j] - u;
        let mut saved = 0.0;
        let mut prev_temp = 0.0;
        for r in 0..j {
            let denom = right[r + 1] + left[j - r];
            let temp = if denom != 0.0 { n[r] / denom } else { 0.0 };
            if j == degree {
                d[r] = degree as f64 * (prev_temp - temp);
                prev_temp = temp;
            }
            n[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        if j == degree {
            d[j] = degree as f64 * prev_temp;
        }
        n[j] = saved;
    }
}

/// Basis functions and their derivatives up to `n_der <= 3`: `ders[k][j]` is the k-th derivative
/// of `N_{span-p+j, p}` at `u` (NB A2.3, Eq. 2.9–2.10). Rows above `min(n_der, p)` are zero.
pub fn ders_basis_funs(
    span: usize,
    u: f64,
    degree: usize,
    n_der: usize,
    knots: &[f64],
    ders: &mut [[f64; ORDER_BUF]; MAX_DERIV + 1],
) {
    let p = degree;
    let mut ndu = [[0.0; ORDER_BUF]; ORDER_BUF];
    let mut left = [0.0; ORDER_BUF];
    let mut right = [0.0; ORDER_BUF];
    ndu[0][0] = 1.0;
    for j in 1..=p {
        left[j] = u - knots[span + 1 - j];
        right[j] = knots[span + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[j][r] = right[r + 1] + left[j - r];
            let temp = if ndu[j][r] != 0.0 {
                ndu[r][j - 1] / ndu[j][r]
            } else {
                0.0
            };
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    for row in ders.iter_mut() {
        *row = [0.0; ORDER_BUF];
    }
    for j in 0..=p {
        ders[0][j] = ndu[j][p];
    }
    let n_der = n_der.min(p).min(MAX_DERIV);
    let mut a = [[0.0; ORDER_BUF]; 2];
    for r in 0..=p {
        let (mut s1, mut s2) = (0usize, 1usize);
        a[0] = [0.0; ORDER_BUF];
        a[1] = [0.0; ORDER_BUF];
        a[0][0] = 1.0;
        for k in 1..=n_der {
            let mut d = 0.0;
            let rk = r as isize - k as isize;
            let pk = p - k;
            if r >= k {
                let rk = rk as usize;
                a[s2][0] = if ndu[pk + 1][rk] != 0.0 {
                    a[s1][0] / ndu[pk + 1][rk]
                } else {
                    0.0
                };
                d = a[s2][0] * ndu[rk][pk];
            }
            let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
            let j2 = if (r as isize - 1) <= pk as isize {
                k - 1
            } else {
                p - r
            };
            for j in j1..=j2 {
                let idx = (rk + j as isize) as usize;
                let denom = ndu[pk + 1][idx];
                a[s2][j] = if denom != 0.0 {
                    (a[s1][j] - a[s1][j - 1]) / denom
                } else {
                    0.0
                };
                d += a[s2][j] * ndu[idx][pk];
            }
            if r <= pk {
                let denom = ndu[pk + 1][r];
                a[s2][k] = if denom != 0.0 {
                    -a[s1][k - 1] / denom
                } else {
                    0.0
                };
                d += a[s2][k] * ndu[r][pk];
            }
            ders[k][r] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    let mut f = p as f64;
    for (k, row) in ders.iter_mut().enumerate().take(n_der + 1).skip(1) {
        for v in row.iter_mut().take(p + 1) {
            *v *= f;
        }
        f *= (p - k) as f64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partition_of_unity_and_span() {
        let knots = [0.0, 0.0, 0.0, 0.0, 0.3, 0.5, 0.5, 0.8, 1.0, 1.0, 1.0, 1.0];
        let p = 3;
        for i in 0..=100 {
            let u = i as f64 / 100.0;
            let s = find_span(p, &knots, u);
            assert!(
                knots[s] <= u && (u < knots[s + 1] || (u == 1.0 && s == 7)),
                "u={u} s={s}"
            );
            let mut n = [0.0; ORDER_BUF];
            basis_funs(s, u, p, &knots, &mut n);
            let sum: f64 = n[..=p].iter().sum();
            assert!((sum - 1.0).abs() < 1e-14);
            let mut d = [[0.0; ORDER_BUF]; 4];
            ders_basis_funs(s, u, p, 3, &knots, &mut d);
            for j in 0..=p {
                assert!((d[0][j] - n[j]).abs() < 1e-14);
            }
            let (mut n1, mut d1) = ([0.0; ORDER_BUF], [0.0; ORDER_BUF]);
            basis_funs_d1(s, u, p, &knots, &mut n1, &mut d1);
            for j in 0..=p {
                assert!(
                    (n1[j] - n[j]).abs() < 1e-15 && (d1[j] - d[1][j]).abs() < 1e-12,
                    "u={u} j={j}"
                );
            }
            // Derivatives of a partition of unity sum to zero.
            for row in d.iter().skip(1) {
                assert!(row[..=p].iter().sum::<f64>().abs() < 1e-9);
            }
        }
    }

    #[test]
    fn fixed_degree_copy_matches_general() {
        let knots = [0.0, 0.0, 0.0, 0.0, 0.1, 0.4, 0.4, 0.7, 1.0, 1.0, 1.0, 1.0];
        for i in 0..=97 {
            let u = i as f64 / 97.0;
            let s = find_span(3, &knots, u);
            let (mut a, mut b) = ([0.0; ORDER_BUF], [0.0; ORDER_BUF]);
            basis_funs(s, u, 3, &knots, &mut a);
            basis_funs_general(s, u, 3, &knots, &mut b);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn ex2_3_values() {
        // NB Ex. 2.3: U = {0,0,0,1,2,3,4,4,5,5,5}, p = 2, u = 5/2 -> span 4,
        // N_{2,2} = 1/8, N_{3,2} = 6/8, N_{4,2} = 1/8.
        let knots = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 4.0, 5.0, 5.0, 5.0];
        let s = find_span(2, &knots, 2.5);
        assert_eq!(s, 4);
        let mut n = [0.0; ORDER_BUF];
        basis_funs(s, 2.5, 2, &knots, &mut n);
        assert!(
            (n[0] - 0.125).abs() < 1e-15
                && (n[1] - 0.75).abs() < 1e-15
                && (n[2] - 0.125).abs() < 1e-15
        );
        let mut d = [[0.0; ORDER_BUF]; 4];
        ders_basis_funs(s, 2.5, 2, 2, &knots, &mut d);
        // NB Ex. 2.4: N'_{2,2}(5/2) = -1/2, N'_{3,2} = 0, N'_{4,2} = 1/2.
        assert!(
            (d[1][0] + 0.5).abs() < 1e-14 && d[1][1].abs() < 1e-14 && (d[1][2] - 0.5).abs() < 1e-14
        );
    }
}
