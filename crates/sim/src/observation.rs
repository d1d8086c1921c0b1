//! The observation vector: its layout as names, shared with Python and the CLI.
//!
//! `q1..q7` joint angles (rad), `qd1..qd7` joint velocities (rad/s), `tcp_x/y/z` TCP position
//! (m, `base` frame), `target_x/y/z` (m, `base`), `delta_x/y/z = target − tcp` (m, `base`),
//! `prev_action_x/y/z` the last clipped action in [−1, 1] (zero after a reset). 26 `f32`.
//!
//! With `TaskConfig::obstacle_observation` the **obstacle encoding** follows (issue 13), 16
//! more `f32` ([`OBSTACLE_NAMES`]): for each control point `c` of [`OBSTACLE_POINTS`] — the
//! TCP, the wrist centre (origin of the link moved by joint 6), the forearm's midpoint
//! (between wrist and elbow), the elbow (origin of the link moved by joint 4) — the vector
//! `near_c_x/y/z = s − p` (m, `base` frame) from the point `p` to the nearest obstacle surface
//! point `s` ([`m2acd_scene::CollisionModel::nearest_obstacle`]; the table is left out, the
//! heights are in the observation already), shortened to `obstacle_range_m` when longer, and
//! `clear_c`, the signed distance (m, negative inside) clipped to `±obstacle_range_m`. Without
//! obstacles every vector is zero and every clearance `obstacle_range_m`.

/// Names of the observation components, in order.
pub const OBSERVATION_NAMES: &[&str] = &[
    "q1",
    "q2",
    "q3",
    "q4",
    "q5",
    "q6",
    "q7",
    "qd1",
    "qd2",
    "qd3",
    "qd4",
    "qd5",
    "qd6",
    "qd7",
    "tcp_x",
    "tcp_y",
    "tcp_z",
    "target_x",
    "target_y",
    "target_z",
    "delta_x",
    "delta_y",
    "delta_z",
    "prev_action_x",
    "prev_action_y",
    "prev_action_z",
];

/// Control points of the obstacle encoding, in observation order.
pub const OBSTACLE_POINTS: [&str; 4] = ["tcp", "wrist", "forearm", "elbow"];

/// Names of the obstacle encoding, in order (after [`OBSERVATION_NAMES`]).
pub const OBSTACLE_NAMES: [&str; OBSTACLE_DIM] = [
    "near_tcp_x",
    "near_tcp_y",
    "near_tcp_z",
    "clear_tcp",
    "near_wrist_x",
    "near_wrist_y",
    "near_wrist_z",
    "clear_wrist",
    "near_forearm_x",
    "near_forearm_y",
    "near_forearm_z",
    "clear_forearm",
    "near_elbow_x",
    "near_elbow_y",
    "near_elbow_z",
    "clear_elbow",
];

/// Length of the obstacle encoding.
pub const OBSTACLE_DIM: usize = 16;
/// Offset of the obstacle encoding (`near_tcp_x`) when present.
pub const OBSTACLE_OFFSET: usize = OBS_DIM;
/// Length of the longest observation (with the obstacle encoding).
pub const OBS_MAX_DIM: usize = OBS_DIM + OBSTACLE_DIM;

/// The observation names of a task with (`true`) or without the obstacle encoding.
pub fn observation_names(obstacle_observation: bool) -> Vec<&'static str> {
    let mut v = OBSERVATION_NAMES.to_vec();
    if obstacle_observation {
        v.extend_from_slice(&OBSTACLE_NAMES);
    }
    v
}

/// Writes the obstacle encoding of the control points `points_m` (base frame, in
/// [`OBSTACLE_POINTS`] order) into `out` (length [`OBSTACLE_DIM`]); see the module docs.
pub fn fill_obstacles(
    out: &mut [f32],
    model: &m2acd_scene::CollisionModel,
    points_m: &[[f64; 3]; 4],
    range_m: f64,
) {
    debug_assert_eq!(out.len(), OBSTACLE_DIM);
    for (k, p) in points_m.iter().enumerate() {
        let (v, clear) = match model.nearest_obstacle(*p) {
            None => ([0.0; 3], range_m),
            Some(n) => {
                let mut v = [
                    n.point_m[0] - p[0],
                    n.point_m[1] - p[1],
                    n.point_m[2] - p[2],
                ];
                let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if len > range_m {
                    v = v.map(|x| x * range_m / len);
                }
                (v, n.signed_distance_m.clamp(-range_m, range_m))
            }
        };
        for i in 0..3 {
            out[4 * k + i] = v[i] as f32;
        }
        out[4 * k + 3] = clear as f32;
    }
}

/// Length of the observation vector.
pub const OBS_DIM: usize = 26;
/// Number of joints the observation layout is built for.
pub const OBS_JOINTS: usize = 7;
/// Length of the action vector (Cartesian TCP displacement, normalised).
pub const ACTION_DIM: usize = 3;

/// Offset of `q1`.
pub const Q_OFFSET: usize = 0;
/// Offset of `qd1`.
pub const QD_OFFSET: usize = 7;
/// Offset of `tcp_x`.
pub const TCP_OFFSET: usize = 14;
/// Offset of `target_x`.
pub const TARGET_OFFSET: usize = 17;
/// Offset of `delta_x`.
pub const DELTA_OFFSET: usize = 20;
/// Offset of `prev_action_x`.
pub const PREV_ACTION_OFFSET: usize = 23;

/// Writes the observation into `out` (length [`OBS_DIM`]).
pub fn fill(
    out: &mut [f32],
    q_rad: &[f64],
    qd_rad_s: &[f64],
    tcp_m: [f64; 3],
    target_m: [f64; 3],
    prev_action: [f32; 3],
) {
    debug_assert_eq!(out.len(), OBS_DIM);
    for i in 0..OBS_JOINTS {
        out[Q_OFFSET + i] = q_rad.get(i).copied().unwrap_or(0.0) as f32;
        out[QD_OFFSET + i] = qd_rad_s.get(i).copied().unwrap_or(0.0) as f32;
    }
    for i in 0..3 {
        out[TCP_OFFSET + i] = tcp_m[i] as f32;
        out[TARGET_OFFSET + i] = target_m[i] as f32;
        out[DELTA_OFFSET + i] = (target_m[i] - tcp_m[i]) as f32;
        out[PREV_ACTION_OFFSET + i] = prev_action[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_is_consistent() {
        assert_eq!(OBSERVATION_NAMES.len(), OBS_DIM);
        assert_eq!(OBSERVATION_NAMES[Q_OFFSET], "q1");
        assert_eq!(OBSERVATION_NAMES[QD_OFFSET], "qd1");
        assert_eq!(OBSERVATION_NAMES[TCP_OFFSET], "tcp_x");
        assert_eq!(OBSERVATION_NAMES[TARGET_OFFSET], "target_x");
        assert_eq!(OBSERVATION_NAMES[DELTA_OFFSET], "delta_x");
        assert_eq!(OBSERVATION_NAMES[PREV_ACTION_OFFSET + 2], "prev_action_z");
        let mut o = [0f32; OBS_DIM];
        fill(
            &mut o,
            &[1.0; 7],
            &[2.0; 7],
            [0.1, 0.2, 0.3],
            [0.5, 0.5, 0.5],
            [0.5, -0.5, 1.0],
        );
        assert_eq!(o[DELTA_OFFSET + 1], 0.3);
        assert_eq!(o[PREV_ACTION_OFFSET + 1], -0.5);
    }
}
