//! The one boundary between the kinematics' nalgebra `f64` math and rapier's glam `f32` math.
//!
//! Rapier 0.36 exposes `glamx` poses (`Pose` = rotation quaternion + translation, `f32`);
//! everything else in this crate and in `m2acd-kinematics` is nalgebra `Isometry3<f64>`.
//! Conversions are component-wise and deterministic (plain casts, no re-normalisation).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};

/// nalgebra `Isometry3<f64>` → rapier `Pose` (f32).
pub fn pose_from_iso(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    let t = iso.translation.vector;
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
    )
}

/// rapier `Pose` (f32) → nalgebra `Isometry3<f64>`.
pub fn iso_from_pose(pose: &Pose) -> Isometry3<f64> {
    let r = pose.rotation;
    let t = pose.translation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::new_unchecked(Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        )),
    )
}

/// `[f64; 3]` → rapier `Vector`.
pub fn vec_from_array(v: [f64; 3]) -> Vector {
    Vector::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

/// nalgebra vector → `[f64; 3]`.
pub fn array_from_vector3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_close() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let back = iso_from_pose(&pose_from_iso(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-5);
    }
}
