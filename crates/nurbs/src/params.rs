//! Data-point parameters (NB §9.2.1, Eq. 9.4–9.6; paper Eq. 24) and input cleaning.

use nalgebra::SVector;

use crate::NurbsError;

/// How data points are assigned parameters `ū_k ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parametrization {
    /// `ū_k - ū_{k-1} ∝ |Q_k - Q_{k-1}|` (NB Eq. 9.5, the paper's cumulative chord length,
    /// Eq. 24). The default.
    #[default]
    ChordLength,
    /// `ū_k - ū_{k-1} ∝ |Q_k - Q_{k-1}|^{1/2}` (NB Eq. 9.6), better for sharp turns.
    Centripetal,
    /// `ū_k = k / n` (NB Eq. 9.4).
    Uniform,
}

/// Checks every coordinate is finite and drops *consecutive* duplicates: a point closer than
/// `1e-12 × max(1, bounding-box diagonal)` to the last kept point is removed (the first of a run
/// is kept). Returns the kept points and their indices in the input.
pub fn dedup_points<const D: usize>(
    points: &[SVector<f64, D>],
) -> Result<(Vec<SVector<f64, D>>, Vec<usize>), NurbsError> {
    for (i, p) in points.iter().enumerate() {
        if p.iter().any(|c| !c.is_finite()) {
            return Err(NurbsError::NonFinite {
                what: "points",
                index: i,
            });
        }
    }
    if points.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let mut lo = points[0];
    let mut hi = points[0];
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let tol = 1e-12 * (hi - lo).norm().max(1.0);
    let mut kept = vec![points[0]];
    let mut idx = vec![0];
    for (i, p) in points.iter().enumerate().skip(1) {
        if (p - kept[kept.len() - 1]).norm() > tol {
            kept.push(*p);
            idx.push(i);
        }
    }
    Ok((kept, idx))
}

/// Parameters `ū_0 = 0 < … < ū_n = 1` for distinct consecutive points (NB Eq. 9.4–9.6).
/// Errors on fewer than 2 points or zero total length.
pub fn parameters<const D: usize>(
    points: &[SVector<f64, D>],
    kind: Parametrization,
) -> Result<Vec<f64>, NurbsError> {
    let n = points.len();
    if n < 2 {
        return Err(NurbsError::TooFewPoints { needed: 2, got: n });
    }
    let steps: Vec<f64> = points
        .windows(2)
        .map(|w| {
            let d = (w[1] - w[0]).norm();
            match kind {
                Parametrization::ChordLength => d,
                Parametrization::Centripetal => d.sqrt(),
                Parametrization::Uniform => 1.0,
            }
        })
        .collect();
    let total: f64 = steps.iter().sum();
    if !(total > 0.0) || !total.is_finite() {
        return Err(NurbsError::Degenerate("zero total chord length".into()));
    }
    let mut u = Vec::with_capacity(n);
    u.push(0.0);
    let mut acc = 0.0;
    for s in &steps[..n - 2] {
        acc += s;
        u.push(acc / total);
    }
    u.push(1.0);
    Ok(u)
}
