//! The crate's one error type.

use crate::ik::IkSolution;

/// Everything that can go wrong in this crate. Every public function returns it instead of
/// panicking or producing NaN.
#[derive(Debug, Clone, thiserror::Error)]
pub enum KinematicsError {
    /// No solution within tolerance was found inside the iteration and restart budget; `best` is
    /// the attempt with the smallest residual, with its errors.
    #[error(
        "target unreachable: best attempt has position error {:.3e} m and rotation error {:.3e} rad \
         after {} iterations and {} restarts",
        best.position_error_m, best.rotation_error_rad, best.iterations, best.restarts
    )]
    Unreachable {
        /// The best attempt.
        best: IkSolution,
    },
    /// A path point could not be solved (see [`crate::ik_path`]).
    #[error(
        "path point {index} unreachable: best attempt has position error {:.3e} m and rotation \
         error {:.3e} rad",
        best.position_error_m, best.rotation_error_rad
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
    /// A joint vector had the wrong length.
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
