//! The crate's one error type.

use crate::ik::IkSolution;

/// Everything that can go wrong in this crate. Every public function returns it instead of
/// panicking or producing NaN.
#[derive(Debug, Clone, thiserror::Error)]
pub enum KinematicsError {
    /// No solution within tolerance was found inside the iteration and restart budget; `best` is
    /// the attempt with the smallest residual, with its errors.
    #[error(
        "target unreachable: best attempt has position error {} m and rotation error {} rad \
         after {} iterations and {} restarts",
        Sig(best.position_error_m), Sig(best.rotation_error_rad), best.iterations, best.restarts
    )]
    Unreachable {
        /// The best attempt.
        best: IkSolution,
    },
    /// A path point could not be solved (see [`crate::ik_path`]).
    #[error(
        "path point {index} unreachable: best attempt has position error {} m and rotation \
         error {} rad",
        Sig(best.position_error_m), Sig(best.rotation_error_rad)
    )]
    PathPointUnreachable {
        /// Index of the pose in the path.
        index: usize,
        /// The best attempt at that pose.
        best: IkSolution,
    },
    /// An input contained NaN or ±∞.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A joint vector, or an output buffer of per-link poses (`expected`: the number of
    /// links), had the wrong length.
    #[error("wrong number of joint values: expected {expected}, got {got}")]
    WrongDof {
        /// The chain's degrees of freedom.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// The URDF text could not be parsed or describes something this crate does not support.
    #[error("invalid URDF: {0}")]
    InvalidUrdf(String),
    /// A named base or tip link is not in the URDF.
    #[error("link `{0}` not found in the URDF")]
    MissingLink(String),
    /// A URDF file could not be read.
    #[error("cannot read `{path}`: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error text.
        message: String,
    },
    /// Along a path, the solution at `index` would move `joint` by `jump_rad` from the previous
    /// point, more than the allowed bound.
    #[error(
        "path point {index}: joint {joint} would jump {jump_rad:.6} rad from the previous point"
    )]
    PathJump {
        /// Index of the pose in the path.
        index: usize,
        /// Index of the joint (0-based).
        joint: usize,
        /// The absolute jump, rad (metres for a prismatic joint).
        jump_rad: f64,
    },
    /// [`crate::Scr3Decoupled`] was used on a chain without the SCR3 S-R-S structure.
    #[error("not an SCR3-like S-R-S chain: {0}")]
    NotScr3(String),
    /// A solver or path parameter is out of range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
}

/// A number for messages: 4 significant digits, plain between `10⁻³` and `10⁵`
/// (`4.28`, `0.01234`, `1234`), scientific outside (`1.234e-5`, `2.5e7`), `0` for zero, and
/// `NaN`/`inf` as Rust writes them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sig(pub f64);

impl std::fmt::Display for Sig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0 + 0.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let a = x.abs();
        if (1e-3..1e5).contains(&a) {
            let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
            let s = format!("{x:.decimals$}");
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.')
            } else {
                &s
            };
            f.write_str(s)
        } else {
            let s = format!("{x:.3e}");
            // `1.500e-5` → `1.5e-5`.
            let (m, e) = s
                .split_once('e')
                .expect("scientific notation has an exponent");
            let m = m.trim_end_matches('0').trim_end_matches('.');
            write!(f, "{m}e{e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Sig;

    #[test]
    fn sig_writes_four_significant_digits() {
        let cases = [
            (4.28, "4.28"),
            (4.2800001, "4.28"),
            (0.012344, "0.01234"),
            (9.99996, "10"),
            (-0.5, "-0.5"),
            (1234.4, "1234"),
            (99999.0, "99999"),
            (123456.0, "1.235e5"),
            (1.5e-5, "1.5e-5"),
            (0.000999, "9.99e-4"),
            (1e-3, "0.001"),
            (-0.0, "0"),
            (0.0, "0"),
            (f64::INFINITY, "inf"),
        ];
        for (x, want) in cases {
            assert_eq!(Sig(x).to_string(), want, "{x}");
        }
    }
}
