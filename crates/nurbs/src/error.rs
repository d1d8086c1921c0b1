//! The crate's typed error.

use thiserror::Error;

/// Everything that can go wrong when building, fitting or re-timing a curve.
///
/// Every fallible public function returns `Result<_, NurbsError>`; no function of this crate
/// panics on bad input or returns a NaN.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NurbsError {
    /// The degree is 0 or above [`crate::MAX_DEGREE`].
    #[error("degree {degree} is not in 1..={max}")]
    InvalidDegree {
        /// Requested degree.
        degree: usize,
        /// Largest supported degree.
        max: usize,
    },
    /// Knot vector, control points and weights disagree in length, or there are too few control
    /// points for the degree.
    #[error("inconsistent curve definition: {0}")]
    InvalidDefinition(String),
    /// The knot vector is decreasing, not clamped, or has an empty domain.
    #[error("invalid knot vector: {0}")]
    InvalidKnots(String),
    /// A weight is not finite or not strictly positive.
    #[error("weight {index} is {value}; weights must be finite and > 0")]
    InvalidWeight {
        /// Index of the offending control point.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// An index past the last control point.
    #[error("control point index {index} out of range (curve has {len})")]
    IndexOutOfRange {
        /// Index given.
        index: usize,
        /// Number of control points.
        len: usize,
    },
    /// An input coordinate or parameter is NaN or infinite.
    #[error("non-finite value in {what} at index {index}")]
    NonFinite {
        /// Which input held the value.
        what: &'static str,
        /// Index of the offending item.
        index: usize,
    },
    /// Fewer distinct points than the operation needs (after dropping consecutive duplicates).
    #[error("need at least {needed} distinct points, got {got}")]
    TooFewPoints {
        /// Minimum count.
        needed: usize,
        /// Count available after de-duplication.
        got: usize,
    },
    /// A derivative order above 3 was requested.
    #[error("derivative order {0} is above 3")]
    DerivativeOrder(usize),
    /// An option value is out of its documented range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// The banded linear system had a (numerically) zero pivot.
    #[error("singular linear system at row {row}")]
    Singular {
        /// Row of the zero pivot.
        row: usize,
    },
    /// The requested approximation tolerance could not be met even by interpolation.
    #[error("tolerance {tolerance} unreachable; best max error {best}")]
    ToleranceUnreachable {
        /// Requested tolerance.
        tolerance: f64,
        /// Best max error achieved.
        best: f64,
    },
    /// The curve has (numerically) zero length or a vanishing tangent where one is needed.
    #[error("degenerate curve: {0}")]
    Degenerate(String),
}
