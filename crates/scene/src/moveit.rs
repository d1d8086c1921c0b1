//! MoveIt's YAML: a `moveit_msgs/PlanningScene` (the obstacles) and a
//! `moveit_msgs/MotionPlanRequest` (start state and joint goal) — the files MoveIt users and
//! MotionBenchMaker have.
//!
//! From a `PlanningScene`, `world.collision_objects[*]` is read: `id`, the optional object
//! `pose` (newer MoveIt; the sub-poses are relative to it), `primitives[*]` with
//! `primitive_poses[*]` (`shape_msgs/SolidPrimitive`: `box` `[x, y, z]` sizes, `sphere`
//! `[radius]`, `cylinder` `[height, radius]`, all metres) and `meshes[*]` with `mesh_poses[*]`
//! (inline `vertices` + `triangles[*].vertex_indices`, or a file named by `resource`/`path`/
//! `filename`, relative to the scene file). Positions are `[x, y, z]` or `{x, y, z}`,
//! orientations `[x, y, z, w]` or `{x, y, z, w}`. Frames are taken as the robot's `base` (the
//! header is not interpreted). Other fields are ignored. An object with several primitives
//! becomes one obstacle per primitive, named `id`, `id/1`, `id/2`, ...

use std::path::Path;
use std::sync::Arc;

use nalgebra::Isometry3;
use yaml_rust2::parser::{Event, EventReceiver, Parser};
use yaml_rust2::{Yaml, YamlLoader};

use crate::error::SceneError;
use crate::json::pose_from;
use crate::scene::{Obstacle, Scene};
use crate::shape::{Shape, TriangleMesh};

/// The most nodes a YAML text may expand to, an alias counting as a copy of its anchor's
/// nodes. A planning scene has thousands; an alias bomb ("billion laughs") of a few hundred
/// bytes has billions, which the loader would build (minutes, gigabytes).
const MAX_YAML_NODES: u64 = 1_000_000;

/// The number of nodes of a YAML text with its aliases expanded, from the parser's events
/// (which do not expand them).
#[derive(Debug, Default)]
struct ExpandedSize {
    /// Expanded size of each anchor's node.
    anchors: std::collections::HashMap<usize, u64>,
    /// Open collections: anchor id (0: none) and nodes so far.
    open: Vec<(usize, u64)>,
    total: u64,
}

impl ExpandedSize {
    fn node(&mut self, anchor: usize, n: u64) {
        if anchor != 0 {
            self.anchors.insert(anchor, n);
        }
        match self.open.last_mut() {
            Some((_, count)) => *count = count.saturating_add(n),
            None => self.total = self.total.saturating_add(n),
        }
    }
}

impl EventReceiver for ExpandedSize {
    fn on_event(&mut self, ev: Event) {
        match ev {
            Event::Scalar(_, _, anchor, _) => self.node(anchor, 1),
            Event::Alias(id) => {
                let n = self.anchors.get(&id).copied().unwrap_or(1);
                self.node(0, n);
            }
            Event::SequenceStart(anchor, _) | Event::MappingStart(anchor, _) => {
                self.open.push((anchor, 1));
            }
            Event::SequenceEnd | Event::MappingEnd => {
                if let Some((anchor, n)) = self.open.pop() {
                    self.node(anchor, n);
                }
            }
            _ => {}
        }
    }
}

fn load(text: &str, what: &str) -> Result<Yaml, SceneError> {
    // A syntax error is left to the loader below, which reports it the same way.
    let mut size = ExpandedSize::default();
    if Parser::new_from_str(text).load(&mut size, true).is_ok() && size.total > MAX_YAML_NODES {
        return Err(SceneError::Syntax {
            what: what.into(),
            message: format!(
                "the text expands to more than {MAX_YAML_NODES} nodes through its aliases \
                 (`&anchor` … `*anchor`)"
            ),
        });
    }
    let docs = YamlLoader::load_from_str(text).map_err(|e| SceneError::Syntax {
        what: what.into(),
        message: e.to_string(),
    })?;
    docs.into_iter().next().ok_or_else(|| SceneError::Syntax {
        what: what.into(),
        message: "empty document".into(),
    })
}

fn num(y: &Yaml) -> Option<f64> {
    match y {
        Yaml::Real(_) => y.as_f64(),
        Yaml::Integer(i) => Some(*i as f64),
        _ => None,
    }
    .filter(|v| v.is_finite())
}

fn get<'a>(y: &'a Yaml, key: &str) -> Option<&'a Yaml> {
    match &y[key] {
        Yaml::BadValue | Yaml::Null => None,
        v => Some(v),
    }
}

fn list<'a>(y: &'a Yaml, field: &str) -> Result<&'a [Yaml], SceneError> {
    y.as_vec()
        .map(Vec::as_slice)
        .ok_or_else(|| SceneError::field(field, "expected a list"))
}

fn numbers(y: &Yaml, field: &str) -> Result<Vec<f64>, SceneError> {
    list(y, field)?
        .iter()
        .map(|v| num(v).ok_or_else(|| SceneError::field(field, "expected finite numbers")))
        .collect()
}

/// `[a, b, c]` or `{keys[0]: a, ...}`.
fn vector(y: &Yaml, keys: &[&str], field: &str) -> Result<Vec<f64>, SceneError> {
    if y.as_vec().is_some() {
        let v = numbers(y, field)?;
        if v.len() != keys.len() {
            return Err(SceneError::field(
                field,
                format!("expected {} numbers, got {}", keys.len(), v.len()),
            ));
        }
        return Ok(v);
    }
    if y.as_hash().is_some() {
        return keys
            .iter()
            .map(|k| {
                get(y, k).and_then(num).ok_or_else(|| {
                    SceneError::field(format!("{field}.{k}"), "missing or not a number")
                })
            })
            .collect();
    }
    Err(SceneError::field(
        field,
        format!("expected a list or a map of {}", keys.join(", ")),
    ))
}

fn pose(y: &Yaml, field: &str) -> Result<Isometry3<f64>, SceneError> {
    let position = match get(y, "position") {
        Some(p) => vector(p, &["x", "y", "z"], &format!("{field}.position"))?,
        None => return Err(SceneError::field(format!("{field}.position"), "missing")),
    };
    let orientation = match get(y, "orientation") {
        Some(o) => Some(vector(
            o,
            &["x", "y", "z", "w"],
            &format!("{field}.orientation"),
        )?),
        None => None,
    };
    pose_from(
        &position,
        orientation.as_deref(),
        &format!("{field}.orientation"),
    )
}

fn primitive(y: &Yaml, field: &str) -> Result<Shape, SceneError> {
    let kind =
        get(y, "type").ok_or_else(|| SceneError::field(format!("{field}.type"), "missing"))?;
    // `type` is a name (`box`) or shape_msgs' constant (1 box, 2 sphere, 3 cylinder, 4 cone).
    let kind = match kind {
        Yaml::String(s) => s.to_ascii_lowercase(),
        Yaml::Integer(1) => "box".into(),
        Yaml::Integer(2) => "sphere".into(),
        Yaml::Integer(3) => "cylinder".into(),
        Yaml::Integer(4) => "cone".into(),
        _ => {
            return Err(SceneError::field(
                format!("{field}.type"),
                "not a primitive type",
            ))
        }
    };
    let df = format!("{field}.dimensions");
    let d = numbers(
        get(y, "dimensions").ok_or_else(|| SceneError::field(&df, "missing"))?,
        &df,
    )?;
    let need = |n: usize| {
        if d.len() == n {
            Ok(())
        } else {
            Err(SceneError::field(
                &df,
                format!("a {kind} needs {n} dimensions, got {}", d.len()),
            ))
        }
    };
    let shape = match kind.as_str() {
        "box" => {
            need(3)?;
            Shape::Box {
                half_extents_m: [d[0] / 2.0, d[1] / 2.0, d[2] / 2.0],
            }
        }
        "sphere" => {
            need(1)?;
            Shape::Sphere { radius_m: d[0] }
        }
        "cylinder" => {
            need(2)?;
            Shape::Cylinder {
                radius_m: d[1],
                half_height_m: d[0] / 2.0,
            }
        }
        other => {
            return Err(SceneError::field(
                format!("{field}.type"),
                format!("primitive `{other}` is not supported (box, sphere, cylinder)"),
            ))
        }
    };
    shape.validate().map_err(|m| SceneError::field(&df, m))?;
    Ok(shape)
}

fn mesh(y: &Yaml, field: &str, dir: &Path) -> Result<TriangleMesh, SceneError> {
    for key in ["resource", "path", "filename"] {
        if let Some(p) = get(y, key) {
            let p = p
                .as_str()
                .ok_or_else(|| SceneError::field(format!("{field}.{key}"), "not a string"))?;
            let p = p.strip_prefix("file://").unwrap_or(p);
            let scale = match get(y, "scale") {
                Some(s) => {
                    let v = vector(s, &["x", "y", "z"], &format!("{field}.scale"))?;
                    [v[0], v[1], v[2]]
                }
                None => [1.0; 3],
            };
            return crate::mesh::load(&dir.join(p), scale);
        }
    }
    let vf = format!("{field}.vertices");
    let vertices = list(
        get(y, "vertices").ok_or_else(|| {
            SceneError::field(
                &vf,
                "missing (a mesh needs `vertices` + `triangles` or a `resource` file)",
            )
        })?,
        &vf,
    )?;
    let mut vertices_m = Vec::with_capacity(vertices.len());
    for (k, v) in vertices.iter().enumerate() {
        let p = vector(v, &["x", "y", "z"], &format!("{vf}[{k}]"))?;
        vertices_m.push([p[0], p[1], p[2]]);
    }
    let tf = format!("{field}.triangles");
    let tris = list(
        get(y, "triangles").ok_or_else(|| SceneError::field(&tf, "missing"))?,
        &tf,
    )?;
    let mut triangles = Vec::with_capacity(tris.len());
    for (k, t) in tris.iter().enumerate() {
        let f = format!("{tf}[{k}].vertex_indices");
        let idx = match get(t, "vertex_indices") {
            Some(i) => numbers(i, &f)?,
            None => numbers(t, &f)?,
        };
        if idx.len() != 3
            || idx
                .iter()
                .any(|&i| i < 0.0 || i.fract() != 0.0 || i as usize >= vertices_m.len())
        {
            return Err(SceneError::field(f, "expected 3 vertex indices"));
        }
        triangles.push([idx[0] as u32, idx[1] as u32, idx[2] as u32]);
    }
    Ok(TriangleMesh {
        vertices_m,
        triangles,
    })
}

pub(crate) fn scene_from_yaml(text: &str, dir: &Path) -> Result<Scene, SceneError> {
    let root = load(text, "PlanningScene YAML")?;
    let world = get(&root, "world").ok_or_else(|| SceneError::field("world", "missing"))?;
    let Some(objects) = get(world, "collision_objects") else {
        return Ok(Scene::new());
    };
    let objects = list(objects, "world.collision_objects")?;
    let mut obstacles = Vec::new();
    for (i, o) in objects.iter().enumerate() {
        let field = format!("world.collision_objects[{i}]");
        let id = match get(o, "id") {
            Some(Yaml::String(s)) => s.clone(),
            Some(_) => return Err(SceneError::field(format!("{field}.id"), "not a string")),
            None => format!("object_{i}"),
        };
        // MoveIt's CollisionObject.operation: REMOVE (1) objects are not in the scene.
        if let Some(op) = get(o, "operation") {
            if matches!(op, Yaml::Integer(1)) || op.as_str() == Some("remove") {
                continue;
            }
        }
        let object_pose = match get(o, "pose") {
            Some(p) => pose(p, &format!("{field}.pose"))?,
            None => Isometry3::identity(),
        };
        let mut count = 0usize;
        let mut push = |shape: Shape, local: Isometry3<f64>| {
            let name = if count == 0 {
                id.clone()
            } else {
                format!("{id}/{count}")
            };
            count += 1;
            obstacles.push(Obstacle {
                name,
                shape,
                pose: object_pose * local,
                support: false,
            });
        };
        for (kind, poses_key) in [("primitives", "primitive_poses"), ("meshes", "mesh_poses")] {
            let Some(items) = get(o, kind) else { continue };
            let items = list(items, &format!("{field}.{kind}"))?;
            let poses = match get(o, poses_key) {
                Some(p) => list(p, &format!("{field}.{poses_key}"))?,
                None => &[],
            };
            if poses.len() != items.len() {
                return Err(SceneError::field(
                    format!("{field}.{poses_key}"),
                    format!("{} poses for {} {kind}", poses.len(), items.len()),
                ));
            }
            for (k, (item, p)) in items.iter().zip(poses).enumerate() {
                let local = pose(p, &format!("{field}.{poses_key}[{k}]"))?;
                let shape = if kind == "primitives" {
                    primitive(item, &format!("{field}.{kind}[{k}]"))?
                } else {
                    let m = mesh(item, &format!("{field}.{kind}[{k}]"), dir)?;
                    let s = Shape::Mesh(Arc::new(m));
                    s.validate()
                        .map_err(|e| SceneError::field(format!("{field}.{kind}[{k}]"), e))?;
                    s
                };
                push(shape, local);
            }
        }
    }
    Ok(Scene { obstacles })
}

/// A `moveit_msgs/MotionPlanRequest`: the start state's joint positions and the first goal
/// constraint's joint positions (rad), by joint name.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionPlanRequest {
    /// `start_state.joint_state`: `(name, position)` in file order (may include joints the arm
    /// does not plan for, e.g. finger joints).
    pub start: Vec<(String, f64)>,
    /// `goal_constraints[0].joint_constraints[*]`: `(joint_name, position)`; empty when the
    /// request has no joint goal.
    pub goal: Vec<(String, f64)>,
}

impl MotionPlanRequest {
    /// Reads a request file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, SceneError> {
        let path = path.as_ref();
        let text = SceneError::read_text(path)?;
        Self::from_yaml_str(&text).map_err(|e| e.in_file(path))
    }

    /// Parses a request document.
    pub fn from_yaml_str(text: &str) -> Result<Self, SceneError> {
        let root = load(text, "MotionPlanRequest YAML")?;
        let js = get(&root, "start_state")
            .and_then(|s| get(s, "joint_state"))
            .ok_or_else(|| SceneError::field("start_state.joint_state", "missing"))?;
        let names = list(
            get(js, "name")
                .ok_or_else(|| SceneError::field("start_state.joint_state.name", "missing"))?,
            "start_state.joint_state.name",
        )?;
        let positions = numbers(
            get(js, "position")
                .ok_or_else(|| SceneError::field("start_state.joint_state.position", "missing"))?,
            "start_state.joint_state.position",
        )?;
        if names.len() != positions.len() {
            return Err(SceneError::field(
                "start_state.joint_state.position",
                format!("{} positions for {} names", positions.len(), names.len()),
            ));
        }
        let mut start = Vec::with_capacity(names.len());
        for (k, (n, p)) in names.iter().zip(positions).enumerate() {
            let n = n.as_str().ok_or_else(|| {
                SceneError::field(format!("start_state.joint_state.name[{k}]"), "not a string")
            })?;
            start.push((n.to_string(), p));
        }
        let mut goal = Vec::new();
        if let Some(gc) = get(&root, "goal_constraints") {
            let gc = list(gc, "goal_constraints")?;
            if let Some(first) = gc.first() {
                if let Some(jc) = get(first, "joint_constraints") {
                    for (k, c) in list(jc, "goal_constraints[0].joint_constraints")?
                        .iter()
                        .enumerate()
                    {
                        let f = format!("goal_constraints[0].joint_constraints[{k}]");
                        let name =
                            get(c, "joint_name").and_then(Yaml::as_str).ok_or_else(|| {
                                SceneError::field(
                                    format!("{f}.joint_name"),
                                    "missing or not a string",
                                )
                            })?;
                        let pos = get(c, "position").and_then(num).ok_or_else(|| {
                            SceneError::field(format!("{f}.position"), "missing or not a number")
                        })?;
                        goal.push((name.to_string(), pos));
                    }
                }
            }
        }
        Ok(Self { start, goal })
    }

    /// The start positions of `joints` (e.g. the robot's arm joints), in that order.
    pub fn start_for(&self, joints: &[String]) -> Result<Vec<f64>, SceneError> {
        pick(&self.start, joints, "start_state.joint_state")
    }

    /// The goal positions of `joints`, in that order.
    pub fn goal_for(&self, joints: &[String]) -> Result<Vec<f64>, SceneError> {
        pick(&self.goal, joints, "goal_constraints[0].joint_constraints")
    }
}

fn pick(values: &[(String, f64)], joints: &[String], field: &str) -> Result<Vec<f64>, SceneError> {
    joints
        .iter()
        .map(|j| {
            values
                .iter()
                .find(|(n, _)| n == j)
                .map(|(_, v)| *v)
                .ok_or_else(|| SceneError::field(field, format!("no value for joint `{j}`")))
        })
        .collect()
}
