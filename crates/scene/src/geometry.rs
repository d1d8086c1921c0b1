//! The robot's collision geometry, read from its URDF's `<collision>` elements (every element
//! of every link, with its origin), and the SRDF's `disable_collisions` pairs.
//!
//! Which links: the links of the kinematic chain (`base` → `tip`) and every link hanging below
//! a chain link (hand, fingers, tool, sensors). A link hanging off the chain by a joint that is
//! not part of the chain (a gripper's finger slide, say) is placed with that joint at 0 (the
//! planner does not move it). Links that are not below the base are ignored.
//!
//! Rigid bodies: links joined by fixed joints form one body; two links of one body, or of two
//! bodies joined by a movable joint (adjacent links), are never tested against each other, and
//! neither is any pair the SRDF disables.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::error::{CollisionError, SceneError};
use crate::shape::Shape;

/// One collision element of a link.
#[derive(Debug, Clone)]
pub struct LinkShape {
    /// The shape, in its own frame.
    pub shape: Shape,
    /// Pose of the shape in its link's frame (the URDF `<collision><origin>`).
    pub origin: Isometry3<f64>,
}

/// A link with collision geometry.
#[derive(Debug, Clone)]
pub struct GeometryLink {
    /// The URDF link name.
    pub name: String,
    /// Index into the chain's link list (`m2acd_kinematics::Robot::link_names`) of the chain
    /// link this link is rigidly attached to.
    pub chain_link: usize,
    /// Pose of this link in the frame of `chain_link`.
    pub offset: Isometry3<f64>,
    /// Rigid body id: links with equal ids never move relative to each other.
    pub body: usize,
    /// The collision elements.
    pub shapes: Vec<LinkShape>,
}

/// The collision geometry of a robot: links below the base, their shapes, their rigid bodies
/// and which body pairs are adjacent.
#[derive(Debug, Clone)]
pub struct RobotGeometry {
    /// Links with at least one collision element.
    pub links: Vec<GeometryLink>,
    /// Every URDF link name below the base (with or without geometry).
    pub all_links: Vec<String>,
    /// Pairs of bodies joined by a joint (never tested).
    pub adjacent_bodies: Vec<(usize, usize)>,
}

fn pose_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, yaw] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, yaw),
    )
}

fn shape_of(
    g: &urdf_rs::Geometry,
    link: &str,
    urdf_dir: Option<&Path>,
) -> Result<Shape, SceneError> {
    let field = format!("link `{link}` collision");
    let s = match g {
        urdf_rs::Geometry::Box { size } => Shape::Box {
            half_extents_m: [size.0[0] / 2.0, size.0[1] / 2.0, size.0[2] / 2.0],
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius_m: *radius },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius_m: *radius,
            half_height_m: length / 2.0,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius_m: *radius,
            half_height_m: length / 2.0,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let Some(dir) = urdf_dir else {
                return Err(SceneError::field(
                    field,
                    format!("mesh `{filename}`: a URDF given as text cannot name mesh files; load it from a file"),
                ));
            };
            if filename.starts_with("package://") {
                return Err(SceneError::field(
                    field,
                    format!("mesh `{filename}`: ROS package paths cannot be resolved here; use a path relative to the URDF"),
                ));
            }
            let path = filename.strip_prefix("file://").unwrap_or(filename);
            let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
            Shape::Mesh(std::sync::Arc::new(crate::mesh::load(
                &dir.join(path),
                scale,
            )?))
        }
    };
    s.validate().map_err(|m| SceneError::field(field, m))?;
    Ok(s)
}

impl RobotGeometry {
    /// Reads the geometry of the links below `chain[0]`, given the chain's link names (base
    /// first, as `m2acd_kinematics::Robot::link_names`). `urdf_dir` resolves mesh paths.
    pub fn from_urdf(
        urdf_xml: &str,
        chain: &[String],
        urdf_dir: Option<&Path>,
    ) -> Result<Self, CollisionError> {
        let urdf = m2acd_kinematics::urdf::parse(urdf_xml).map_err(|e| SceneError::Syntax {
            what: "URDF".into(),
            message: match e {
                m2acd_kinematics::KinematicsError::InvalidUrdf(m) => m,
                e => e.to_string(),
            },
        })?;
        let chain_index: HashMap<&str, usize> = chain
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        let parent: HashMap<&str, &urdf_rs::Joint> = urdf
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect();
        // Body ids along the chain: a new body after every movable chain joint.
        let mut chain_body = vec![0usize; chain.len()];
        let mut body = 0usize;
        let mut adjacent = Vec::new();
        for k in 1..chain.len() {
            let j = parent
                .get(chain[k].as_str())
                .ok_or_else(|| CollisionError::MissingLink(chain[k].clone()))?;
            if j.joint_type != urdf_rs::JointType::Fixed {
                adjacent.push((body, body + 1));
                body += 1;
            }
            chain_body[k] = body;
        }
        let mut next_body = body + 1;
        let mut links = Vec::new();
        let mut all_links = Vec::new();
        // Off-chain bodies created for links hung by non-chain movable joints, by link name.
        let mut extra_body: HashMap<String, usize> = HashMap::new();
        for l in &urdf.links {
            // Walk up to the chain, composing origins (non-chain joints at 0).
            let mut offset = Isometry3::identity();
            let mut name = l.name.as_str();
            let mut path: Vec<&urdf_rs::Joint> = Vec::new();
            let chain_link = loop {
                if let Some(&k) = chain_index.get(name) {
                    break Some(k);
                }
                match parent.get(name) {
                    Some(j) if path.len() <= urdf.joints.len() => {
                        offset = pose_of(&j.origin) * offset;
                        path.push(j);
                        name = j.parent.link.as_str();
                    }
                    _ => break None,
                }
            };
            let Some(chain_link) = chain_link else {
                continue;
            };
            all_links.push(l.name.clone());
            // The body: the chain link's, unless a movable joint lies on the way.
            let mut b = chain_body[chain_link];
            for j in path.iter().rev() {
                if j.joint_type != urdf_rs::JointType::Fixed {
                    let child = j.child.link.clone();
                    let nb = *extra_body.entry(child).or_insert_with(|| {
                        let id = next_body;
                        next_body += 1;
                        adjacent.push((b, id));
                        id
                    });
                    b = nb;
                }
            }
            if l.collision.is_empty() {
                continue;
            }
            let dir = urdf_dir;
            let shapes = l
                .collision
                .iter()
                .map(|c| {
                    Ok(LinkShape {
                        shape: shape_of(&c.geometry, &l.name, dir)?,
                        origin: pose_of(&c.origin),
                    })
                })
                .collect::<Result<Vec<_>, SceneError>>()?;
            links.push(GeometryLink {
                name: l.name.clone(),
                chain_link,
                offset,
                body: b,
                shapes,
            });
        }
        adjacent.sort_unstable();
        adjacent.dedup();
        Ok(Self {
            links,
            all_links,
            adjacent_bodies: adjacent,
        })
    }
}

/// The `<disable_collisions link1=".." link2=".."/>` pairs of an SRDF document.
pub fn srdf_disabled_pairs(srdf_xml: &str) -> Result<Vec<(String, String)>, SceneError> {
    let doc = roxmltree::Document::parse(srdf_xml).map_err(|e| SceneError::Syntax {
        what: "SRDF".into(),
        message: e.to_string(),
    })?;
    let mut out = Vec::new();
    for (k, n) in doc
        .descendants()
        .filter(|n| n.has_tag_name("disable_collisions"))
        .enumerate()
    {
        let get = |a: &str| {
            n.attribute(a)
                .map(str::to_string)
                .ok_or_else(|| SceneError::field(format!("disable_collisions[{k}].{a}"), "missing"))
        };
        out.push((get("link1")?, get("link2")?));
    }
    Ok(out)
}
