//! The geometric path: a natural cubic spline through the knots over the cumulative chord length.

/// A natural cubic spline `q(s)` through knots `q_0 … q_n` at parameters `s_0 = 0 < … < s_n`,
/// all joints sharing the parameter.
///
/// On piece `i` (`s_i ≤ s ≤ s_{i+1}`, `h_i = s_{i+1} − s_i`, `t = s − s_i`) every joint is
///
/// ```text
/// q(s) = q_i + c1_i t + M_i/2 t² + (M_{i+1} − M_i)/(6 h_i) t³,
/// c1_i = (q_{i+1} − q_i)/h_i − h_i (2 M_i + M_{i+1})/6,
/// ```
///
/// where the second derivatives `M_i = q''(s_i)` solve the usual tridiagonal system
/// `h_{i−1} M_{i−1} + 2 (h_{i−1} + h_i) M_i + h_i M_{i+1} = 6 (Δ_i − Δ_{i−1})`
/// (`Δ_i = (q_{i+1} − q_i)/h_i`) with the natural end conditions `M_0 = M_n = 0`. This is
/// exactly `scipy.interpolate.CubicSpline(s, q, bc_type="natural")`, which is how the
/// comparison script rebuilds the same path for `toppra`.
#[derive(Debug, Clone)]
pub(crate) struct CubicSpline {
    /// Knot parameters `s_i`, strictly increasing, `s_0 = 0`.
    pub s: Vec<f64>,
    /// Knots, `q[i][j]`: knot `i`, joint `j`.
    pub q: Vec<Vec<f64>>,
    /// Polynomial coefficients `[q_i, c1_i, M_i/2, (M_{i+1} − M_i)/(6 h_i)]` of piece `i`,
    /// joint `j`, at `i · dof + j`.
    coef: Vec<[f64; 4]>,
}

impl CubicSpline {
    /// Natural cubic spline through `q` at the strictly increasing parameters `s` (at least
    /// two knots; two knots give the straight segment).
    pub fn natural(s: Vec<f64>, q: Vec<Vec<f64>>) -> CubicSpline {
        let n = s.len() - 1;
        let dof = q[0].len();
        let mut m = vec![vec![0.0; dof]; n + 1];
        if n >= 2 {
            // Thomas algorithm on the n − 1 interior unknowns; the matrix is strictly
            // diagonally dominant, so no pivoting is needed.
            let h: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
            let k = n - 1;
            let mut c_prime = vec![0.0; k];
            let mut d_prime = vec![vec![0.0; dof]; k];
            for r in 0..k {
                let i = r + 1;
                let a = h[i - 1];
                let b = 2.0 * (h[i - 1] + h[i]);
                let c = h[i];
                let denom = if r == 0 { b } else { b - a * c_prime[r - 1] };
                c_prime[r] = c / denom;
                for j in 0..dof {
                    let rhs =
                        6.0 * ((q[i + 1][j] - q[i][j]) / h[i] - (q[i][j] - q[i - 1][j]) / h[i - 1]);
                    let prev = if r == 0 { 0.0 } else { d_prime[r - 1][j] };
                    d_prime[r][j] = (rhs - a * prev) / denom;
                }
            }
            for r in (0..k).rev() {
                for j in 0..dof {
                    let next = if r + 1 < k { m[r + 2][j] } else { 0.0 };
                    m[r + 1][j] = d_prime[r][j] - c_prime[r] * next;
                }
            }
        }
        let mut coef = Vec::with_capacity(n * dof);
        for i in 0..n {
            let h = s[i + 1] - s[i];
            for j in 0..dof {
                let (y0, y1) = (q[i][j], q[i + 1][j]);
                let (m0, m1) = (m[i][j], m[i + 1][j]);
                coef.push([
                    y0,
                    (y1 - y0) / h - h * (2.0 * m0 + m1) / 6.0,
                    0.5 * m0,
                    (m1 - m0) / (6.0 * h),
                ]);
            }
        }
        CubicSpline { s, q, coef }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q[0].len()
    }

    /// Parameter length `s_n`.
    pub fn length(&self) -> f64 {
        *self.s.last().expect("at least two knots")
    }

    /// Number of pieces `n`.
    pub fn pieces(&self) -> usize {
        self.s.len() - 1
    }

    /// `q(s)`, `q'(s)`, `q''(s)` of every joint on piece `i` (any `s`; meant for
    /// `s_i ≤ s ≤ s_{i+1}`), written into the three slices.
    pub fn eval_on_piece(&self, i: usize, s: f64, q: &mut [f64], d1: &mut [f64], d2: &mut [f64]) {
        let t = s - self.s[i];
        let dof = self.dof();
        for (j, c) in self.coef[i * dof..(i + 1) * dof].iter().enumerate() {
            q[j] = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
            d1[j] = c[1] + t * (2.0 * c[2] + 3.0 * c[3] * t);
            d2[j] = 2.0 * c[2] + 6.0 * c[3] * t;
        }
    }

    /// `q(s)` only, on piece `i`.
    pub fn position_on_piece(&self, i: usize, s: f64, q: &mut [f64]) {
        let t = s - self.s[i];
        let dof = self.dof();
        for (qj, c) in q.iter_mut().zip(&self.coef[i * dof..(i + 1) * dof]) {
            *qj = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
        }
    }

    /// `q'''_j` of one joint on piece `i` (constant on a piece; it jumps at the knots).
    pub fn third_on_piece(&self, i: usize, j: usize) -> f64 {
        6.0 * self.coef[i * self.dof() + j][3]
    }

    /// `q'_j(s)` of one joint on piece `i`.
    pub fn slope_on_piece(&self, i: usize, j: usize, s: f64) -> f64 {
        let t = s - self.s[i];
        let c = &self.coef[i * self.dof() + j];
        c[1] + t * (2.0 * c[2] + 3.0 * c[3] * t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_knots_and_is_c2() {
        let s = vec![0.0, 0.7, 1.5, 3.0, 3.2];
        let q: Vec<Vec<f64>> = s
            .iter()
            .map(|&x: &f64| vec![x.sin(), (2.0 * x).cos()])
            .collect();
        let sp = CubicSpline::natural(s.clone(), q.clone());
        let (mut a, mut b, mut c) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        let (mut a2, mut b2, mut c2) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        for i in 0..sp.pieces() {
            sp.eval_on_piece(i, s[i], &mut a, &mut b, &mut c);
            for j in 0..2 {
                assert!((a[j] - q[i][j]).abs() < 1e-14);
            }
            if i > 0 {
                sp.eval_on_piece(i - 1, s[i], &mut a2, &mut b2, &mut c2);
                for j in 0..2 {
                    assert!((a[j] - a2[j]).abs() < 1e-12);
                    assert!((b[j] - b2[j]).abs() < 1e-12);
                    assert!((c[j] - c2[j]).abs() < 1e-12);
                }
            } else {
                assert_eq!(c, vec![0.0, 0.0]);
            }
        }
        sp.eval_on_piece(sp.pieces() - 1, 3.2, &mut a, &mut b, &mut c);
        assert!(c.iter().all(|x| x.abs() < 1e-12));
    }

    #[test]
    fn two_knots_are_a_straight_segment() {
        let sp = CubicSpline::natural(vec![0.0, 2.0], vec![vec![1.0, 0.0], vec![2.0, -2.0]]);
        let (mut a, mut b, mut c) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        sp.eval_on_piece(0, 0.5, &mut a, &mut b, &mut c);
        assert_eq!(a, vec![1.25, -0.5]);
        assert_eq!(b, vec![0.5, -1.0]);
        assert_eq!(c, vec![0.0, 0.0]);
    }
}
