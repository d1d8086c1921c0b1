//! Banded LU solve without pivoting, O(n (kl + ku) ku) time and O(n (kl + ku)) memory.
//!
//! B-spline collocation matrices are totally positive and least-squares normal matrices are
//! symmetric positive definite, so Gaussian elimination without pivoting is stable for both
//! (de Boor, *A Practical Guide to Splines*, Ch. XIII; NB §9.2.1), and needs no fill-in outside
//! the band.

use nalgebra::SVector;

use crate::NurbsError;

/// An `n × n` matrix with `kl` sub- and `ku` super-diagonals, stored row-wise.
#[derive(Debug, Clone)]
pub(crate) struct BandMatrix {
    n: usize,
    kl: usize,
    ku: usize,
    data: Vec<f64>,
}

impl BandMatrix {
    pub(crate) fn zeros(n: usize, kl: usize, ku: usize) -> Self {
        Self {
            n,
            kl,
            ku,
            data: vec![0.0; n * (kl + ku + 1)],
        }
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        debug_assert!(
            j + self.kl >= i && j <= i + self.ku,
            "({i},{j}) outside band"
        );
        i * (self.kl + self.ku + 1) + (j + self.kl - i)
    }

    #[inline]
    pub(crate) fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self.idx(i, j);
        self.data[k] += v;
    }

    #[inline]
    pub(crate) fn set(&mut self, i: usize, j: usize, v: f64) {
        let k = self.idx(i, j);
        self.data[k] = v;
    }

    /// Solves `A x = b` in place (`b` becomes `x`); `A` is overwritten by its LU factors.
    /// Rows are processed as contiguous slices: row `i` holds `(i, j)` at `j − i + kl`.
    pub(crate) fn solve_in_place<const D: usize>(
        &mut self,
        b: &mut [SVector<f64, D>],
    ) -> Result<(), NurbsError> {
        let n = self.n;
        let (kl, ku) = (self.kl, self.ku);
        let w = kl + ku + 1;
        let scale = self.data.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let tiny = scale * 1e-14;
        for k in 0..n {
            let (head, tail) = self.data.split_at_mut((k + 1) * w);
            let rowk = &head[k * w..];
            let piv = rowk[kl];
            if !(piv.abs() > tiny) || !piv.is_finite() {
                return Err(NurbsError::Singular { row: k });
            }
            let i_end = (k + kl).min(n - 1);
            let span = (k + ku).min(n - 1) - k; // columns k+1..=k+span
            let urow = &rowk[kl + 1..=kl + span];
            let bk = b[k];
            for i in k + 1..=i_end {
                let off = i - k;
                let rowi = &mut tail[(off - 1) * w..off * w];
                let l = rowi[kl - off] / piv;
                if l == 0.0 {
                    continue;
                }
                rowi[kl - off] = l;
                for (x, &y) in rowi[kl + 1 - off..=kl + span - off].iter_mut().zip(urow) {
                    *x -= l * y;
                }
                b[i] -= bk * l;
            }
        }
        for k in (0..n).rev() {
            let span = (k + ku).min(n - 1) - k;
            let rowk = &self.data[k * w..(k + 1) * w];
            let mut v = b[k];
            for t in 1..=span {
                v -= b[k + t] * rowk[kl + t];
            }
            b[k] = v / rowk[kl];
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    #[test]
    fn solves_tridiagonal() {
        // [2 1 0; 1 3 1; 0 1 2] x = [3 5 3] -> x = [1 1 1]
        let mut a = BandMatrix::zeros(3, 1, 1);
        for (i, j, v) in [
            (0, 0, 2.0),
            (0, 1, 1.0),
            (1, 0, 1.0),
            (1, 1, 3.0),
            (1, 2, 1.0),
            (2, 1, 1.0),
            (2, 2, 2.0),
        ] {
            a.set(i, j, v);
        }
        let mut b = vec![Vector1::new(3.0), Vector1::new(5.0), Vector1::new(3.0)];
        a.solve_in_place(&mut b).unwrap();
        for x in b {
            assert!((x[0] - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn zero_pivot_is_error() {
        let mut a = BandMatrix::zeros(2, 1, 1);
        a.set(0, 1, 1.0);
        a.set(1, 0, 1.0);
        let mut b = vec![Vector1::new(1.0), Vector1::new(1.0)];
        assert_eq!(
            a.solve_in_place(&mut b),
            Err(NurbsError::Singular { row: 0 })
        );
    }
}
