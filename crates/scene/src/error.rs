//! Errors of the scene crate: reading a scene (bad input, named by its field) and using the
//! collision model (bad query input). They are separate types because they happen at different
//! times: a file is read once, a query is asked in a loop.

/// A scene, request, URDF or SRDF that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not valid JSON / YAML / XML at all.
    #[error("{what}: {message}")]
    Syntax {
        /// Which document (a file name or `"scene"`).
        what: String,
        /// The parser's message.
        message: String,
    },
    /// A field is missing, has the wrong type or an invalid value. `field` is a path such as
    /// `world.collision_objects[2].primitives[0].dimensions`.
    #[error("{field}: {message}")]
    Field {
        /// Where, as a path of keys and indices.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A mesh file could not be loaded.
    #[error("mesh {path}: {message}")]
    Mesh {
        /// The mesh file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

impl SceneError {
    /// Reads a text file, an unreadable one being [`SceneError::Io`].
    pub(crate) fn read_text(path: &std::path::Path) -> Result<String, Self> {
        std::fs::read_to_string(path).map_err(|e| Self::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Text of `path` that is not JSON / YAML at all names the file (a field error names its
    /// field).
    pub(crate) fn in_file(self, path: &std::path::Path) -> Self {
        match self {
            Self::Syntax { what, message } => Self::Syntax {
                what: format!("{} ({what})", path.display()),
                message,
            },
            e => e,
        }
    }

    pub(crate) fn field(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Field {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// A collision model that cannot be built, or a query with bad input.
#[derive(Debug, Clone, thiserror::Error)]
pub enum CollisionError {
    /// The robot description (URDF / SRDF) is unusable.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The kinematic chain could not be built.
    #[error(transparent)]
    Kinematics(#[from] m2acd_kinematics::KinematicsError),
    /// A link named in the SRDF or the options is not in the URDF.
    #[error("link `{0}` is not in the robot")]
    MissingLink(String),
    /// A joint vector of the wrong length.
    #[error("expected {expected} joint values, got {got}")]
    WrongDof {
        /// The robot's number of joints.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A NaN or infinite joint value.
    #[error("joint value {index} is not finite ({value})")]
    NonFinite {
        /// Which joint.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A batch whose length is not a multiple of the robot's dof.
    #[error("a batch of {len} values is not a whole number of {dof}-joint configurations")]
    RaggedBatch {
        /// Values given.
        len: usize,
        /// Joints per configuration.
        dof: usize,
    },
    /// An option value out of range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
}
