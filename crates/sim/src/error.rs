//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong while building or stepping a simulation.
#[derive(Debug, Error)]
pub enum SimError {
    /// A [`crate::TaskConfig`] field is out of its documented range.
    #[error("invalid task config: {0}")]
    InvalidConfig(String),
    /// The URDF could not be parsed or does not describe a fixed-base serial chain.
    #[error("invalid robot description: {0}")]
    InvalidRobot(String),
    /// An action contained NaN or an infinite component; nothing was stepped.
    #[error("non-finite action component {index}: {value}")]
    NonFiniteAction {
        /// Index of the offending component (flat index for a [`crate::VecEnv`]).
        index: usize,
        /// The offending value.
        value: f32,
    },
    /// A start configuration or target given to `reset_to` is unusable.
    #[error("invalid episode: {0}")]
    InvalidEpisode(String),
    /// No start/target pair satisfying the workspace and reachability constraints was found.
    #[error("episode sampling failed after {attempts} attempts: {reason}")]
    SamplingFailed {
        /// How many candidate episodes were tried.
        attempts: u32,
        /// The last rejection reason.
        reason: String,
    },
    /// A caller-provided buffer has the wrong length.
    #[error("buffer `{name}` has length {actual}, expected {expected}")]
    BufferLength {
        /// The argument name.
        name: &'static str,
        /// The required length.
        expected: usize,
        /// The length that was passed.
        actual: usize,
    },
    /// The kinematics crate reported an error.
    #[error("kinematics: {0}")]
    Kinematics(#[from] m2acd_kinematics::KinematicsError),
    /// The physics state became non-finite (a diverged multibody).
    #[error("physics diverged: {0}")]
    PhysicsDiverged(String),
    /// Writing or reading a recording failed.
    #[error("recording: {0}")]
    Record(String),
    /// I/O error while writing a recording.
    #[error("io: {0}")]
    Io(#[from] std::io::Error),
}
