//! [`Scene`]: the static obstacles around a robot, each a [`Shape`] with a pose in the robot's
//! `base` frame.

use std::path::Path;

use nalgebra::Isometry3;

use crate::error::SceneError;
use crate::shape::Shape;

/// One static obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// A name for messages ("the hand touches `Cube1`"); MoveIt's object id; without one,
    /// `obstacle_N` (JSON) or `object_N` (MoveIt).
    pub name: String,
    /// The geometry, in its own frame.
    pub shape: Shape,
    /// Pose of the shape's frame in the `base` frame.
    pub pose: Isometry3<f64>,
    /// A support surface (a table the robot stands on): the links listed in
    /// [`crate::CollisionOptions::support_exempt_links`] may touch it, and contacts with it are
    /// reported as [`crate::ContactSummary::table`].
    pub support: bool,
}

/// A pose's position must lie within [`crate::shape::MAX_EXTENT_M`] of the origin on every
/// axis; `field` names the obstacle in the error.
pub(crate) fn check_position(field: &str, pose: &Isometry3<f64>) -> Result<(), SceneError> {
    let t = pose.translation.vector;
    if t.iter().all(|v| v.abs() <= crate::shape::MAX_EXTENT_M) {
        Ok(())
    } else {
        Err(SceneError::field(
            field,
            format!(
                "position {:?} m is not finite or beyond {} m of the origin",
                [t.x, t.y, t.z],
                crate::shape::MAX_EXTENT_M
            ),
        ))
    }
}

impl Obstacle {
    /// An obstacle; fails when the shape's dimensions or the pose are invalid.
    pub fn new(
        name: impl Into<String>,
        shape: Shape,
        pose: Isometry3<f64>,
    ) -> Result<Self, SceneError> {
        let name = name.into();
        shape
            .validate()
            .map_err(|m| SceneError::field(name.clone(), m))?;
        let t = pose.translation.vector;
        let q = pose.rotation.coords;
        if !t.iter().chain(q.iter()).all(|v| v.is_finite()) {
            return Err(SceneError::field(name, "pose is not finite"));
        }
        check_position(&name, &pose)?;
        Ok(Self {
            name,
            shape,
            pose,
            support: false,
        })
    }

    /// Marks the obstacle as a support surface.
    pub fn as_support(mut self) -> Self {
        self.support = true;
        self
    }
}

/// The static obstacles of a planning problem, in the robot's `base` frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// The obstacles, in file order.
    pub obstacles: Vec<Obstacle>,
}

impl Scene {
    /// An empty scene (free space).
    pub fn new() -> Self {
        Self::default()
    }

    /// A scene of these obstacles.
    pub fn from_obstacles(obstacles: Vec<Obstacle>) -> Self {
        Self { obstacles }
    }

    /// Adds an obstacle.
    pub fn with(mut self, obstacle: Obstacle) -> Self {
        self.obstacles.push(obstacle);
        self
    }

    /// Reads a scene file: our JSON (`.json`) or a MoveIt `PlanningScene` (`.yaml`/`.yml`,
    /// e.g. MotionBenchMaker's `sceneNNNN.yaml`). Mesh paths are relative to the file's folder.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, SceneError> {
        let path = path.as_ref();
        let text = SceneError::read_text(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let parsed = match ext.as_str() {
            "json" => crate::json::scene_from_json(&text, dir),
            "yaml" | "yml" => crate::moveit::scene_from_yaml(&text, dir),
            _ => {
                // Sniff: JSON starts with `{`.
                if text.trim_start().starts_with('{') {
                    crate::json::scene_from_json(&text, dir)
                } else {
                    crate::moveit::scene_from_yaml(&text, dir)
                }
            }
        };
        parsed.map_err(|e| e.in_file(path))
    }

    /// Parses our JSON scene format (see [`crate::json`]); mesh paths relative to `dir`.
    pub fn from_json_str(text: &str, dir: impl AsRef<Path>) -> Result<Self, SceneError> {
        crate::json::scene_from_json(text, dir.as_ref())
    }

    /// Parses a MoveIt `PlanningScene` YAML document (see [`crate::moveit`]).
    pub fn from_moveit_yaml_str(text: &str, dir: impl AsRef<Path>) -> Result<Self, SceneError> {
        crate::moveit::scene_from_yaml(text, dir.as_ref())
    }

    /// The scene in our JSON format (meshes inline as `vertices_m`/`triangles`).
    pub fn to_json(&self) -> serde_json::Value {
        crate::json::scene_to_json(self)
    }

    /// The obstacle called `name`.
    pub fn get(&self, name: &str) -> Option<&Obstacle> {
        self.obstacles.iter().find(|o| o.name == name)
    }
}
