//! Our JSON scene format.
//!
//! ```json
//! {"obstacles": [
//!   {"type": "box", "size_m": [0.1, 0.2, 0.3], "position_m": [0.5, 0, 0.15],
//!    "quaternion_xyzw": [0, 0, 0, 1], "name": "crate", "support": false},
//!   {"type": "sphere", "radius_m": 0.05, "position_m": [0.4, 0.2, 0.3]},
//!   {"type": "cylinder", "radius_m": 0.03, "height_m": 0.4, "position_m": [0.3, -0.2, 0.2]},
//!   {"type": "capsule", "radius_m": 0.03, "height_m": 0.2, "position_m": [0.3, 0.2, 0.2]},
//!   {"type": "mesh", "path": "bin.stl", "scale": [1, 1, 1], "position_m": [0.5, 0, 0]}
//! ]}
//! ```
//! Cylinders and capsules lie along their local `z`; `height_m` is the cylinder's length and,
//! for a capsule, the distance between its cap centres. `quaternion_xyzw` is optional (identity),
//! `name` defaults to `obstacle_N`, `support` to `false`. A mesh is an OBJ or STL file (path
//! relative to the scene file) or inline `vertices_m` + `triangles`. Unknown fields are ignored.

use std::path::Path;
use std::sync::Arc;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde_json::{json, Value};

use crate::error::SceneError;
use crate::scene::{Obstacle, Scene};
use crate::shape::{Shape, TriangleMesh};

fn numbers(v: &Value, field: &str, n: usize) -> Result<Vec<f64>, SceneError> {
    let arr = v
        .as_array()
        .ok_or_else(|| SceneError::field(field, format!("expected a list of {n} numbers")))?;
    if arr.len() != n {
        return Err(SceneError::field(
            field,
            format!("expected {n} numbers, got {}", arr.len()),
        ));
    }
    arr.iter()
        .map(|x| {
            x.as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| SceneError::field(field, format!("`{x}` is not a finite number")))
        })
        .collect()
}

fn number(v: &Value, key: &str, field: &str) -> Result<f64, SceneError> {
    let f = format!("{field}.{key}");
    v.get(key)
        .ok_or_else(|| SceneError::field(&f, "missing"))?
        .as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| SceneError::field(&f, "not a finite number"))
}

/// A pose from `position_m` and an optional `quaternion_xyzw` (normalised; zero is an error).
pub(crate) fn pose_from(
    position: &[f64],
    quaternion_xyzw: Option<&[f64]>,
    field: &str,
) -> Result<Isometry3<f64>, SceneError> {
    let rotation = match quaternion_xyzw {
        None => UnitQuaternion::identity(),
        Some(q) => {
            let raw = Quaternion::new(q[3], q[0], q[1], q[2]);
            let n = raw.norm();
            if !(n.is_finite() && n > 1e-9) {
                return Err(SceneError::field(field, "quaternion is zero or not finite"));
            }
            UnitQuaternion::from_quaternion(raw)
        }
    };
    Ok(Isometry3::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        rotation,
    ))
}

pub(crate) fn scene_from_json(text: &str, dir: &Path) -> Result<Scene, SceneError> {
    let root: Value = serde_json::from_str(text).map_err(|e| SceneError::Syntax {
        what: "scene JSON".into(),
        message: e.to_string(),
    })?;
    let list = root
        .get("obstacles")
        .ok_or_else(|| SceneError::field("obstacles", "missing"))?
        .as_array()
        .ok_or_else(|| SceneError::field("obstacles", "expected a list"))?;
    let mut obstacles = Vec::with_capacity(list.len());
    for (i, o) in list.iter().enumerate() {
        let field = format!("obstacles[{i}]");
        if !o.is_object() {
            return Err(SceneError::field(field, "expected an object"));
        }
        let kind = o
            .get("type")
            .and_then(Value::as_str)
            .ok_or_else(|| SceneError::field(format!("{field}.type"), "missing or not a string"))?;
        let shape = match kind {
            "box" => {
                let s = numbers(
                    o.get("size_m")
                        .ok_or_else(|| SceneError::field(format!("{field}.size_m"), "missing"))?,
                    &format!("{field}.size_m"),
                    3,
                )?;
                Shape::Box {
                    half_extents_m: [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0],
                }
            }
            "sphere" => Shape::Sphere {
                radius_m: number(o, "radius_m", &field)?,
            },
            "cylinder" => Shape::Cylinder {
                radius_m: number(o, "radius_m", &field)?,
                half_height_m: number(o, "height_m", &field)? / 2.0,
            },
            "capsule" => Shape::Capsule {
                radius_m: number(o, "radius_m", &field)?,
                half_height_m: number(o, "height_m", &field)? / 2.0,
            },
            "mesh" => {
                let scale = match o.get("scale") {
                    None => [1.0; 3],
                    Some(s) => {
                        let v = numbers(s, &format!("{field}.scale"), 3)?;
                        [v[0], v[1], v[2]]
                    }
                };
                let mesh = if let Some(p) = o.get("path") {
                    let p = p.as_str().ok_or_else(|| {
                        SceneError::field(format!("{field}.path"), "not a string")
                    })?;
                    crate::mesh::load(&dir.join(p), scale)?
                } else {
                    inline_mesh(o, &field, scale)?
                };
                Shape::Mesh(Arc::new(mesh))
            }
            other => {
                return Err(SceneError::field(
                    format!("{field}.type"),
                    format!(
                        "unknown obstacle type `{other}` (box, sphere, cylinder, capsule, mesh)"
                    ),
                ))
            }
        };
        let position = numbers(
            o.get("position_m")
                .ok_or_else(|| SceneError::field(format!("{field}.position_m"), "missing"))?,
            &format!("{field}.position_m"),
            3,
        )?;
        let quat = match o.get("quaternion_xyzw") {
            None | Some(Value::Null) => None,
            Some(q) => Some(numbers(q, &format!("{field}.quaternion_xyzw"), 4)?),
        };
        let pose = pose_from(
            &position,
            quat.as_deref(),
            &format!("{field}.quaternion_xyzw"),
        )?;
        let name = match o.get("name") {
            None | Some(Value::Null) => format!("obstacle_{i}"),
            Some(n) => n
                .as_str()
                .ok_or_else(|| SceneError::field(format!("{field}.name"), "not a string"))?
                .to_string(),
        };
        let support = match o.get("support") {
            None | Some(Value::Null) => false,
            Some(s) => s
                .as_bool()
                .ok_or_else(|| SceneError::field(format!("{field}.support"), "not a boolean"))?,
        };
        shape
            .validate()
            .map_err(|m| SceneError::field(field.clone(), m))?;
        crate::scene::check_position(&field, &pose)?;
        obstacles.push(Obstacle {
            name,
            shape,
            pose,
            support,
        });
    }
    Ok(Scene { obstacles })
}

fn inline_mesh(o: &Value, field: &str, scale: [f64; 3]) -> Result<TriangleMesh, SceneError> {
    let vf = format!("{field}.vertices_m");
    let tf = format!("{field}.triangles");
    let verts = o
        .get("vertices_m")
        .and_then(Value::as_array)
        .ok_or_else(|| {
            SceneError::field(
                &vf,
                "missing (a mesh needs `path` or `vertices_m` + `triangles`)",
            )
        })?;
    let tris = o
        .get("triangles")
        .and_then(Value::as_array)
        .ok_or_else(|| SceneError::field(&tf, "missing"))?;
    let mut vertices_m = Vec::with_capacity(verts.len());
    for (k, v) in verts.iter().enumerate() {
        let p = numbers(v, &format!("{vf}[{k}]"), 3)?;
        vertices_m.push([p[0] * scale[0], p[1] * scale[1], p[2] * scale[2]]);
    }
    let mut triangles = Vec::with_capacity(tris.len());
    for (k, t) in tris.iter().enumerate() {
        let f = format!("{tf}[{k}]");
        let idx = numbers(t, &f, 3)?;
        let mut tri = [0u32; 3];
        for (d, s) in tri.iter_mut().zip(&idx) {
            if *s < 0.0 || s.fract() != 0.0 || *s as usize >= vertices_m.len() {
                return Err(SceneError::field(
                    &f,
                    format!("`{s}` is not a vertex index"),
                ));
            }
            *d = *s as u32;
        }
        triangles.push(tri);
    }
    Ok(TriangleMesh {
        vertices_m,
        triangles,
    })
}

pub(crate) fn scene_to_json(scene: &Scene) -> Value {
    let obstacles: Vec<Value> = scene
        .obstacles
        .iter()
        .map(|o| {
            let t = o.pose.translation.vector;
            let q = o.pose.rotation.coords;
            let mut v = match &o.shape {
                Shape::Box { half_extents_m: h } => {
                    json!({"type": "box", "size_m": [2.0 * h[0], 2.0 * h[1], 2.0 * h[2]]})
                }
                Shape::Sphere { radius_m } => json!({"type": "sphere", "radius_m": radius_m}),
                Shape::Cylinder {
                    radius_m,
                    half_height_m,
                } => json!({"type": "cylinder", "radius_m": radius_m, "height_m": 2.0 * half_height_m}),
                Shape::Capsule {
                    radius_m,
                    half_height_m,
                } => json!({"type": "capsule", "radius_m": radius_m, "height_m": 2.0 * half_height_m}),
                Shape::Mesh(m) => {
                    json!({"type": "mesh", "vertices_m": m.vertices_m, "triangles": m.triangles})
                }
            };
            v["name"] = json!(o.name);
            v["position_m"] = json!([t.x, t.y, t.z]);
            v["quaternion_xyzw"] = json!([q.x, q.y, q.z, q.w]);
            if o.support {
                v["support"] = json!(true);
            }
            v
        })
        .collect();
    json!({ "obstacles": obstacles })
}
