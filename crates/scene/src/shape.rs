//! Collision shapes: the primitives of URDF, MoveIt and our JSON, and triangle meshes.
//!
//! Local frames follow URDF and MoveIt (`shape_msgs/SolidPrimitive`): a box is centred on its
//! frame, a sphere too, and a cylinder or capsule is centred with its axis along local `z`.
//! parry's cylinders and capsules lie along `y`; [`Shape::to_parry`] returns the fixed rotation
//! that maps one onto the other.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d::shape::SharedShape;

/// The largest dimension, vertex coordinate or position a scene may hold, m (10 km). Larger
/// values are no robot cell, and the collision library computes in `f32`, whose range and
/// precision they exceed (a vertex at 1e39 m is infinite there).
pub const MAX_EXTENT_M: f64 = 1e4;

/// A triangle mesh: vertices in its own frame (metres, scale applied) and triangles as vertex
/// indices.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleMesh {
    /// Vertices, m.
    pub vertices_m: Vec<[f64; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// One collision primitive in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// An axis-aligned box of the given half extents, m.
    Box {
        /// Half the size along x, y, z, m (all > 0).
        half_extents_m: [f64; 3],
    },
    /// A ball.
    Sphere {
        /// Radius, m (> 0).
        radius_m: f64,
    },
    /// A solid cylinder along local `z` from `-half_height_m` to `+half_height_m`.
    Cylinder {
        /// Radius, m (> 0).
        radius_m: f64,
        /// Half the length, m (> 0).
        half_height_m: f64,
    },
    /// The points within `radius_m` of the segment `z ∈ [-half_height_m, half_height_m]`.
    Capsule {
        /// Radius, m (> 0).
        radius_m: f64,
        /// Half the length of the segment between the cap centres, m (≥ 0).
        half_height_m: f64,
    },
    /// A triangle mesh, queried as a surface (see [`crate::model`]: a robot shape entirely
    /// inside a closed obstacle mesh without touching its triangles is not a contact; robot
    /// link meshes are replaced by their convex hull, which is solid).
    Mesh(Arc<TriangleMesh>),
}

impl Shape {
    /// Checks the dimensions (positive, finite); the message names the bad dimension.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |v: f64, name: &str| {
            if v.is_finite() && v > 0.0 && v <= MAX_EXTENT_M {
                Ok(())
            } else {
                Err(format!(
                    "{name} must be finite, > 0 and <= {MAX_EXTENT_M} m, got {v}"
                ))
            }
        };
        // Sizes and heights are checked on the halves stored here and named in the scene
        // files' terms: the full edge or length (`size_m`, `height_m`, MoveIt's dimensions).
        let full = |half: f64, name: &str| {
            if half.is_finite() && half > 0.0 && half <= MAX_EXTENT_M {
                Ok(())
            } else {
                Err(format!(
                    "{name} must be finite, > 0 and <= {} m, got {}",
                    2.0 * MAX_EXTENT_M,
                    2.0 * half
                ))
            }
        };
        match self {
            Shape::Box { half_extents_m } => {
                for v in half_extents_m {
                    full(*v, "box size")?;
                }
                Ok(())
            }
            Shape::Sphere { radius_m } => positive(*radius_m, "radius"),
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => {
                positive(*radius_m, "radius")?;
                full(*half_height_m, "height")
            }
            Shape::Capsule {
                radius_m,
                half_height_m,
            } => {
                positive(*radius_m, "radius")?;
                if half_height_m.is_finite() && (0.0..=MAX_EXTENT_M).contains(half_height_m) {
                    Ok(())
                } else {
                    Err(format!(
                        "capsule height must be finite, >= 0 and <= {} m, got {}",
                        2.0 * MAX_EXTENT_M,
                        2.0 * half_height_m
                    ))
                }
            }
            Shape::Mesh(m) => {
                if m.triangles.is_empty() {
                    return Err("mesh has no triangles".into());
                }
                if m.vertices_m.iter().flatten().any(|v| !v.is_finite()) {
                    return Err("mesh has a non-finite vertex".into());
                }
                if m.vertices_m
                    .iter()
                    .flatten()
                    .any(|v| v.abs() > MAX_EXTENT_M)
                {
                    return Err(format!(
                        "mesh has a vertex coordinate beyond {MAX_EXTENT_M} m"
                    ));
                }
                let n = m.vertices_m.len() as u32;
                if m.triangles.iter().flatten().any(|&i| i >= n) {
                    return Err("mesh triangle refers to a missing vertex".into());
                }
                Ok(())
            }
        }
    }

    /// The radius of a ball centred on the shape's frame that contains the shape, m.
    pub fn bounding_radius_m(&self) -> f64 {
        match self {
            Shape::Box { half_extents_m: h } => (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt(),
            Shape::Sphere { radius_m } => *radius_m,
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => (radius_m * radius_m + half_height_m * half_height_m).sqrt(),
            Shape::Capsule {
                radius_m,
                half_height_m,
            } => radius_m + half_height_m,
            Shape::Mesh(m) => m
                .vertices_m
                .iter()
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .fold(0.0, f64::max),
        }
    }

    /// The parry shape and the rotation `R` from the shape's frame to parry's (cylinders and
    /// capsules: parry's `y` axis is our `z`, `R = Rx(π/2)`). A shape placed at pose `P` is the
    /// parry shape at `P · R`. `convex` replaces a mesh by its convex hull (robot links).
    pub fn to_parry(&self, convex: bool) -> Result<(SharedShape, Isometry3<f64>), String> {
        self.validate()?;
        let z_to_y = Isometry3::from_parts(
            nalgebra::Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        );
        let id = Isometry3::identity();
        Ok(match self {
            Shape::Box { half_extents_m: h } => (
                SharedShape::cuboid(h[0] as f32, h[1] as f32, h[2] as f32),
                id,
            ),
            Shape::Sphere { radius_m } => (SharedShape::ball(*radius_m as f32), id),
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => (
                SharedShape::cylinder(*half_height_m as f32, *radius_m as f32),
                z_to_y,
            ),
            Shape::Capsule {
                radius_m,
                half_height_m,
            } => (
                SharedShape::capsule_y(*half_height_m as f32, *radius_m as f32),
                z_to_y,
            ),
            Shape::Mesh(m) => {
                let vertices: Vec<parry3d::math::Vector> = m
                    .vertices_m
                    .iter()
                    .map(|v| parry3d::math::Vector::new(v[0] as f32, v[1] as f32, v[2] as f32))
                    .collect();
                if convex {
                    let hull = SharedShape::convex_hull(&vertices)
                        .ok_or("the mesh's convex hull is degenerate (flat or a single point)")?;
                    (hull, id)
                } else {
                    let s = SharedShape::trimesh(vertices, m.triangles.clone())
                        .map_err(|e| format!("invalid triangle mesh: {e}"))?;
                    (s, id)
                }
            }
        })
    }

    /// Signed distance from `p` (in the shape's frame, m) to the surface: negative inside.
    /// Closed forms for the primitives; `None` for meshes.
    ///
    /// - box with half extents `h`: `q = |p| − h`, `d = ‖max(q, 0)‖ + min(max(q_x, q_y, q_z), 0)`;
    /// - sphere: `‖p‖ − r`;
    /// - cylinder: `u = (‖p_xy‖ − r, |p_z| − h)`, `d = ‖max(u, 0)‖ + min(max(u_0, u_1), 0)`;
    /// - capsule: `‖p − (0, 0, clamp(p_z, −h, h))‖ − r`.
    ///
    /// A point with a NaN coordinate gives NaN.
    #[inline]
    pub fn signed_distance(&self, p: &Point3<f64>) -> Option<f64> {
        if p.coords.iter().any(|v| v.is_nan()) {
            return (!matches!(self, Shape::Mesh(_))).then_some(f64::NAN);
        }
        Some(match self {
            Shape::Box { half_extents_m: h } => sdf_box(h, p.x, p.y, p.z),
            Shape::Sphere { radius_m } => sdf_sphere(*radius_m, p.x, p.y, p.z),
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => sdf_cylinder(*radius_m, *half_height_m, p.x, p.y, p.z),
            Shape::Capsule {
                radius_m,
                half_height_m,
            } => sdf_capsule(*radius_m, *half_height_m, p.x, p.y, p.z),
            Shape::Mesh(_) => return None,
        })
    }

    /// The point of the shape's surface nearest to `p` (both in the shape's frame, m), inside
    /// or outside. Closed forms for the primitives; `None` for meshes.
    ///
    /// - sphere: `r · p / ‖p‖`;
    /// - box: outside, `clamp(p, −h, h)`; inside, `p` pushed onto the face of least
    ///   `h_i − |p_i|`;
    /// - cylinder: outside, the radial part clamped to `r` and `z` to `[−h, h]`; inside, onto
    ///   the side (`r − ‖p_xy‖`) or the nearer cap (`h − |p_z|`), whichever is nearer;
    /// - capsule: `s + r · (p − s) / ‖p − s‖` with `s = (0, 0, clamp(p_z, −h, h))`.
    ///
    /// Where the nearest point is not unique (the centre of a sphere, the axis of a cylinder)
    /// one of them is returned (the `+x` side, the lowest axis index).
    pub fn closest_surface_point(&self, p: &Point3<f64>) -> Option<Point3<f64>> {
        Some(match self {
            Shape::Sphere { radius_m } => {
                let n = p.coords.norm();
                if n > 0.0 {
                    Point3::from(p.coords * (*radius_m / n))
                } else {
                    Point3::new(*radius_m, 0.0, 0.0)
                }
            }
            Shape::Box { half_extents_m: h } => {
                let inside = (0..3).all(|i| p[i].abs() <= h[i]);
                let mut q = *p;
                if inside {
                    let mut axis = 0;
                    for i in 1..3 {
                        if h[i] - p[i].abs() < h[axis] - p[axis].abs() {
                            axis = i;
                        }
                    }
                    q[axis] = if p[axis] < 0.0 { -h[axis] } else { h[axis] };
                } else {
                    for i in 0..3 {
                        q[i] = p[i].clamp(-h[i], h[i]);
                    }
                }
                q
            }
            Shape::Cylinder {
                radius_m: r,
                half_height_m: h,
            } => {
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                let radial = |scale_to: f64| {
                    if rho > 0.0 {
                        (p.x * scale_to / rho, p.y * scale_to / rho)
                    } else {
                        (scale_to, 0.0)
                    }
                };
                if rho <= *r && p.z.abs() <= *h {
                    if r - rho <= h - p.z.abs() {
                        let (x, y) = radial(*r);
                        Point3::new(x, y, p.z)
                    } else {
                        Point3::new(p.x, p.y, if p.z < 0.0 { -h } else { *h })
                    }
                } else {
                    let (x, y) = if rho > *r { radial(*r) } else { (p.x, p.y) };
                    Point3::new(x, y, p.z.clamp(-h, *h))
                }
            }
            Shape::Capsule {
                radius_m: r,
                half_height_m: h,
            } => {
                let s = Point3::new(0.0, 0.0, p.z.clamp(-h, *h));
                let d = p - s;
                let n = d.norm();
                if n > 0.0 {
                    s + d * (*r / n)
                } else {
                    s + Vector3::new(*r, 0.0, 0.0)
                }
            }
            Shape::Mesh(_) => return None,
        })
    }

    /// A short name: `box`, `sphere`, `cylinder`, `capsule`, `mesh`.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Sphere { .. } => "sphere",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Capsule { .. } => "capsule",
            Shape::Mesh(_) => "mesh",
        }
    }
}

// The closed forms of [`Shape::signed_distance`], one function per primitive, so that the
// collision model's loops can call them without matching on the shape every time.

/// `max(a, b)` as one comparison (`f64::max` also orders NaNs, which costs instructions in
/// these loops; the closed forms see finite values).
#[inline(always)]
pub(crate) fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// `min(a, b)` as one comparison (see [`fmax`]).
#[inline(always)]
pub(crate) fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// Signed distance from `(x, y, z)` to the box of half extents `h` (see
/// [`Shape::signed_distance`]).
#[inline(always)]
pub(crate) fn sdf_box(h: &[f64; 3], x: f64, y: f64, z: f64) -> f64 {
    let q = [x.abs() - h[0], y.abs() - h[1], z.abs() - h[2]];
    let (o0, o1, o2) = (fmax(q[0], 0.0), fmax(q[1], 0.0), fmax(q[2], 0.0));
    let outside = (o0 * o0 + o1 * o1 + o2 * o2).sqrt();
    outside + fmin(fmax(fmax(q[0], q[1]), q[2]), 0.0)
}

/// Signed distance from `(x, y, z)` to the ball of radius `r`.
#[inline(always)]
pub(crate) fn sdf_sphere(r: f64, x: f64, y: f64, z: f64) -> f64 {
    (x * x + y * y + z * z).sqrt() - r
}

/// Signed distance from `(x, y, z)` to the cylinder of radius `r` along `z ∈ [−h, h]`.
#[inline(always)]
pub(crate) fn sdf_cylinder(r: f64, h: f64, x: f64, y: f64, z: f64) -> f64 {
    let u0 = (x * x + y * y).sqrt() - r;
    let u1 = z.abs() - h;
    let (o0, o1) = (fmax(u0, 0.0), fmax(u1, 0.0));
    (o0 * o0 + o1 * o1).sqrt() + fmin(fmax(u0, u1), 0.0)
}

/// Signed distance from `(x, y, z)` to the capsule of radius `r` around `z ∈ [−h, h]`.
#[inline(always)]
pub(crate) fn sdf_capsule(r: f64, h: f64, x: f64, y: f64, z: f64) -> f64 {
    let dz = z - z.clamp(-h, h);
    (x * x + y * y + dz * dz).sqrt() - r
}
