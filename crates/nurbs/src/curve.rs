//! The rational B-spline curve type and its evaluation (NB Eq. 4.1, A4.1, A4.2).

use nalgebra::SVector;

use crate::basis::{
    basis_funs, basis_funs_d1, ders_basis_funs, find_span, MAX_DEGREE, MAX_DERIV, ORDER_BUF,
};
use crate::NurbsError;

/// A clamped NURBS curve `C(u) = Σ N_{i,p}(u) w_i P_i / Σ N_{i,p}(u) w_i` (NB Eq. 4.1) in `D`
/// dimensions (3 for tool paths in the `base` frame, 7 for joint paths).
///
/// Invariants checked by [`NurbsCurve::new`]: `1 <= degree <= MAX_DEGREE`, `n + 1 >= degree + 1`
/// control points, `n + degree + 2` non-decreasing finite knots, clamped (first and last
/// `degree + 1` equal), interior multiplicity at most `degree`, finite points, weights finite
/// and `> 0`. The homogeneous points `w_i P_i` are cached, so evaluation never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct NurbsCurve<const D: usize> {
    degree: usize,
    knots: Vec<f64>,
    control_points: Vec<SVector<f64, D>>,
    weights: Vec<f64>,
    /// `w_i P_i`, the projected homogeneous control points `P_i^w` (NB Eq. 4.2).
    weighted: Vec<SVector<f64, D>>,
}

/// Derivatives `C^(k)(u)` for `k = 0..=order` with respect to the curve parameter `u`
/// (`values[0]` is the point). Entries above `order` are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derivatives<const D: usize> {
    /// Highest order computed (0..=3).
    pub order: usize,
    /// `values[k] = d^k C / du^k`.
    pub values: [SVector<f64, D>; 4],
}

impl<const D: usize> NurbsCurve<D> {
    /// Builds and validates a curve (see the type's invariants).
    pub fn new(
        degree: usize,
        knots: Vec<f64>,
        control_points: Vec<SVector<f64, D>>,
        weights: Vec<f64>,
    ) -> Result<Self, NurbsError> {
        if degree == 0 || degree > MAX_DEGREE {
            return Err(NurbsError::InvalidDegree {
                degree,
                max: MAX_DEGREE,
            });
        }
        let n_ctrl = control_points.len();
        if n_ctrl < degree + 1 {
            return Err(NurbsError::InvalidDefinition(format!(
                "{n_ctrl} control points for degree {degree} (need >= {})",
                degree + 1
            )));
        }
        if weights.len() != n_ctrl {
            return Err(NurbsError::InvalidDefinition(format!(
                "{} weights for {n_ctrl} control points",
                weights.len()
            )));
        }
        if knots.len() != n_ctrl + degree + 1 {
            return Err(NurbsError::InvalidDefinition(format!(
                "{} knots; need control points + degree + 1 = {}",
                knots.len(),
                n_ctrl + degree + 1
            )));
        }
        for (i, k) in knots.iter().enumerate() {
            if !k.is_finite() {
                return Err(NurbsError::NonFinite {
                    what: "knots",
                    index: i,
                });
            }
        }
        if knots.windows(2).any(|w| w[1] < w[0]) {
            return Err(NurbsError::InvalidKnots("decreasing".into()));
        }
        let m = knots.len() - 1;
        if knots[..=degree].iter().any(|&k| k != knots[0])
            || knots[m - degree..].iter().any(|&k| k != knots[m])
        {
            return Err(NurbsError::InvalidKnots(
                "not clamped (end multiplicity must be degree + 1)".into(),
            ));
        }
        if knots[degree] >= knots[m - degree] {
            return Err(NurbsError::InvalidKnots("empty domain".into()));
        }
        let mut run = 1;
        for i in degree + 1..m - degree {
            run = if knots[i] == knots[i - 1] { run + 1 } else { 1 };
            if run > degree {
                return Err(NurbsError::InvalidKnots(format!(
                    "interior knot {} has multiplicity > degree",
                    knots[i]
                )));
            }
        }
        for (i, p) in control_points.iter().enumerate() {
            if p.iter().any(|c| !c.is_finite()) {
                return Err(NurbsError::NonFinite {
                    what: "control_points",
                    index: i,
                });
            }
        }
        for (i, &w) in weights.iter().enumerate() {
            if !(w.is_finite() && w > 0.0) {
                return Err(NurbsError::InvalidWeight { index: i, value: w });
            }
        }
        let weighted = control_points
            .iter()
            .zip(&weights)
            .map(|(p, &w)| p * w)
            .collect();
        Ok(Self {
            degree,
            knots,
            control_points,
            weights,
            weighted,
        })
    }

    /// A non-rational B-spline (all weights 1).
    pub fn non_rational(
        degree: usize,
        knots: Vec<f64>,
        control_points: Vec<SVector<f64, D>>,
    ) -> Result<Self, NurbsError> {
        let w = vec![1.0; control_points.len()];
        Self::new(degree, knots, control_points, w)
    }

    /// Degree `p`.
    pub fn degree(&self) -> usize {
        self.degree
    }
    /// Knot vector `U` (length `n + p + 2`).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }
    /// Control points `P_i` (in the curve's own frame and units).
    pub fn control_points(&self) -> &[SVector<f64, D>] {
        &self.control_points
    }
    /// Weights `w_i`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    /// Parameter domain `(u_p, u_{n+1})`.
    pub fn domain(&self) -> (f64, f64) {
        (
            self.knots[self.degree],
            self.knots[self.knots.len() - 1 - self.degree],
        )
    }

    /// Sets weight `w_i` (the paper's "fine-tuning by adjusting the weight factor"): raising it
    /// pulls the curve towards `P_i`, only on `[u_i, u_{i+p+1})` (local support, NB §4.3).
    pub fn set_weight(&mut self, i: usize, w: f64) -> Result<(), NurbsError> {
        if i >= self.weights.len() {
            return Err(NurbsError::IndexOutOfRange {
                index: i,
                len: self.weights.len(),
            });
        }
        if !(w.is_finite() && w > 0.0) {
            return Err(NurbsError::InvalidWeight { index: i, value: w });
        }
        self.weights[i] = w;
        self.weighted[i] = self.control_points[i] * w;
        Ok(())
    }

    /// Clamps `u` into the domain; NaN maps to the start.
    #[inline]
    pub fn clamp_param(&self, u: f64) -> f64 {
        let (a, b) = self.domain();
        if u.is_nan() {
            a
        } else {
            u.clamp(a, b)
        }
    }

    #[inline]
    pub(crate) fn span(&self, u: f64) -> usize {
        find_span(self.degree, &self.knots, u)
    }

    /// `C(u)` with the span already known (NB A4.1).
    #[inline]
    pub(crate) fn point_in_span(&self, span: usize, u: f64) -> SVector<f64, D> {
        let p = self.degree;
        let mut n = [0.0; ORDER_BUF];
        basis_funs(span, u, p, &self.knots, &mut n);
        let mut a = SVector::<f64, D>::zeros();
        let mut w = 0.0;
        for (j, nj) in n.iter().enumerate().take(p + 1) {
            let idx = span - p + j;
            a += self.weighted[idx] * *nj;
            w += self.weights[idx] * nj;
        }
        a / w
    }

    /// The point `C(u)` (NB A4.1). `u` is clamped into [`domain`](Self::domain); a NaN `u`
    /// evaluates at the start. Use [`try_point`](Self::try_point) to reject such input.
    pub fn point(&self, u: f64) -> SVector<f64, D> {
        let u = self.clamp_param(u);
        self.point_in_span(self.span(u), u)
    }

    /// Like [`point`](Self::point) but errors on a non-finite `u` or one outside the domain.
    pub fn try_point(&self, u: f64) -> Result<SVector<f64, D>, NurbsError> {
        let (a, b) = self.domain();
        if !u.is_finite() {
            return Err(NurbsError::NonFinite {
                what: "parameter",
                index: 0,
            });
        }
        if u < a || u > b {
            return Err(NurbsError::InvalidOption(format!(
                "parameter {u} outside domain [{a}, {b}]"
            )));
        }
        Ok(self.point(u))
    }

    /// Derivatives with the span known (NB A4.2 on A3.2-style homogeneous derivatives).
    pub(crate) fn derivatives_in_span(&self, span: usize, u: f64, order: usize) -> Derivatives<D> {
        let p = self.degree;
        if order == 1 {
            // Fast path (no derivative triangle): C' = (A' − w' C) / w, NB Eq. 4.8 with k = 1.
            let (mut nb, mut db) = ([0.0; ORDER_BUF], [0.0; ORDER_BUF]);
            basis_funs_d1(span, u, p, &self.knots, &mut nb, &mut db);
            let (mut a0, mut a1) = (SVector::<f64, D>::zeros(), SVector::<f64, D>::zeros());
            let (mut w0, mut w1) = (0.0, 0.0);
            for j in 0..=p {
                let idx = span - p + j;
                a0 += self.weighted[idx] * nb[j];
                a1 += self.weighted[idx] * db[j];
                w0 += self.weights[idx] * nb[j];
                w1 += self.weights[idx] * db[j];
            }
            let c0 = a0 / w0;
            let c1 = (a1 - c0 * w1) / w0;
            let z = SVector::<f64, D>::zeros();
            return Derivatives {
                order,
                values: [c0, c1, z, z],
            };
        }
        let mut nd = [[0.0; ORDER_BUF]; MAX_DERIV + 1];
        ders_basis_funs(span, u, p, order, &self.knots, &mut nd);
        let mut aders = [SVector::<f64, D>::zeros(); 4];
        let mut wders = [0.0; 4];
        for k in 0..=order.min(p) {
            for j in 0..=p {
                let idx = span - p + j;
                aders[k] += self.weighted[idx] * nd[k][j];
                wders[k] += self.weights[idx] * nd[k][j];
            }
        }
        // NB Eq. 4.8: C^(k) = (A^(k) - Σ_{i=1..k} C(k,i) w^(i) C^(k-i)) / w.
        const BIN: [[f64; 4]; 4] = [
            [1.0, 0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0, 0.0],
            [1.0, 2.0, 1.0, 0.0],
            [1.0, 3.0, 3.0, 1.0],
        ];
        let mut ck = [SVector::<f64, D>::zeros(); 4];
        for k in 0..=order {
            let mut v = aders[k];
            for i in 1..=k {
                v -= ck[k - i] * (BIN[k][i] * wders[i]);
            }
            ck[k] = v / wders[0];
        }
        Derivatives { order, values: ck }
    }

    /// Derivatives `C^(k)(u)`, `k = 0..=order`, `order <= 3` (NB A4.2, Eq. 4.8). `u` is clamped
    /// like in [`point`](Self::point); at an interior knot the right-hand limit is returned.
    pub fn derivatives(&self, u: f64, order: usize) -> Result<Derivatives<D>, NurbsError> {
        if order > MAX_DERIV {
            return Err(NurbsError::DerivativeOrder(order));
        }
        let u = self.clamp_param(u);
        Ok(self.derivatives_in_span(self.span(u), u, order))
    }

    /// Left-hand limits of the derivatives at `u` (differs from [`derivatives`](Self::derivatives)
    /// only at interior knots, where it uses the polynomial piece ending at `u`). Used to check
    /// G0/C1/C2 continuity across knots (paper Eq. 29, step (6) of the fitting process).
    pub fn derivatives_left(&self, u: f64, order: usize) -> Result<Derivatives<D>, NurbsError> {
        if order > MAX_DERIV {
            return Err(NurbsError::DerivativeOrder(order));
        }
        let u = self.clamp_param(u);
        let mut s = self.span(u);
        while s > self.degree && self.knots[s] >= u {
            s -= 1;
        }
        Ok(self.derivatives_in_span(s, u, order))
    }

    /// A span-caching evaluator for many (ideally sorted) parameters.
    pub fn evaluator(&self) -> Evaluator<'_, D> {
        Evaluator {
            curve: self,
            span: self.degree,
        }
    }

    /// Evaluates `C(u)` for every `u` in `params` into `out` (cleared first; reuses its
    /// allocation). Sorted parameters find their span in O(1) amortised.
    pub fn points_into(&self, params: &[f64], out: &mut Vec<SVector<f64, D>>) {
        out.clear();
        let mut ev = self.evaluator();
        out.extend(params.iter().map(|&u| ev.point(u)));
    }
}

/// Evaluates a curve at many parameters, remembering the last knot span so that a monotone
/// sweep costs O(1) per parameter for the span search (instead of O(log n) of NB A2.1).
#[derive(Debug, Clone)]
pub struct Evaluator<'a, const D: usize> {
    curve: &'a NurbsCurve<D>,
    span: usize,
}

impl<const D: usize> Evaluator<'_, D> {
    #[inline]
    fn locate(&mut self, u: f64) -> usize {
        let k = &self.curve.knots;
        let s = self.span;
        let n = k.len() - self.curve.degree - 2;
        if k[s] <= u && (u < k[s + 1] || (s == n && u <= k[s + 1])) {
            return s;
        }
        if s < n && k[s + 1] <= u && (u < k[s + 2] || (s + 1 == n && u <= k[s + 2])) {
            self.span = s + 1;
            return s + 1;
        }
        self.span = self.curve.span(u);
        self.span
    }

    /// `C(u)`, clamped like [`NurbsCurve::point`].
    #[inline]
    pub fn point(&mut self, u: f64) -> SVector<f64, D> {
        let u = self.curve.clamp_param(u);
        let s = self.locate(u);
        self.curve.point_in_span(s, u)
    }

    /// `C(u)` and `C'(u)`.
    #[inline]
    pub fn point_and_tangent(&mut self, u: f64) -> (SVector<f64, D>, SVector<f64, D>) {
        let d = self.derivatives(u, 1);
        (d.values[0], d.values[1])
    }

    /// Derivatives up to `order` (values above 3 are treated as 3).
    #[inline]
    pub fn derivatives(&mut self, u: f64, order: usize) -> Derivatives<D> {
        let u = self.curve.clamp_param(u);
        let s = self.locate(u);
        self.curve.derivatives_in_span(s, u, order.min(MAX_DERIV))
    }
}
