//! The nearest obstacle surface to a point: what the obstacle-aware observation encodes.
//!
//! For a point `p` (base frame) and every non-support obstacle `o` with pose `T_o`, the point
//! is taken to the obstacle's frame, `p_o = T_o⁻¹ p`, its nearest surface point `s_o` found in
//! closed form ([`Shape::closest_surface_point`]; parry's projection for meshes) and brought
//! back, `s = T_o s_o`. The obstacle of least signed distance wins (negative inside a
//! primitive; a mesh is a surface, so its distance is never negative, as in the rest of the
//! model). Support obstacles (the table) are left out: the observation already holds the
//! heights above it.

use nalgebra::Point3;

use super::CollisionModel;
use crate::shape::Shape;

/// The answer of [`CollisionModel::nearest_obstacle`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearestObstacle {
    /// Index of the obstacle in the model's scene order ([`CollisionModel::obstacle_names`]).
    pub obstacle: usize,
    /// The nearest surface point, m, `base` frame.
    pub point_m: [f64; 3],
    /// Signed distance from the query point to that surface, m (negative inside a primitive).
    pub signed_distance_m: f64,
}

impl CollisionModel {
    /// The nearest surface point of the non-support obstacles to `p_m` (base frame, m), or
    /// `None` when the scene has none. See the module docs for the math.
    pub fn nearest_obstacle(&self, p_m: [f64; 3]) -> Option<NearestObstacle> {
        let p = Point3::from(p_m);
        let mut best: Option<NearestObstacle> = None;
        for (i, o) in self.obstacles.iter().enumerate() {
            if o.support {
                continue;
            }
            let local = Point3::from(o.inv_rot * p.coords + o.inv_trans);
            let (surface, signed) = match &o.shape {
                Shape::Mesh(_) => {
                    let pt = parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32);
                    let proj = o.parry.project_point(&o.parry_pose, pt, false);
                    let s = Point3::new(
                        proj.point.x as f64,
                        proj.point.y as f64,
                        proj.point.z as f64,
                    );
                    (s, (s - p).norm())
                }
                shape => {
                    let Some(s_local) = shape.closest_surface_point(&local) else {
                        continue;
                    };
                    let d = shape.signed_distance(&local).unwrap_or(f64::INFINITY);
                    (
                        Point3::from(o.rot * s_local.coords) + o.pose.translation.vector,
                        d,
                    )
                }
            };
            if best.is_none_or(|b| signed < b.signed_distance_m) {
                best = Some(NearestObstacle {
                    obstacle: i,
                    point_m: [surface.x, surface.y, surface.z],
                    signed_distance_m: signed,
                });
            }
        }
        best
    }
}
