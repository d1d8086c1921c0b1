//! The observation vector: its layout as names, shared with Python and the CLI.
//!
//! `q1..q7` joint angles (rad), `qd1..qd7` joint velocities (rad/s), `tcp_x/y/z` TCP position
//! (m, `base` frame), `target_x/y/z` (m, `base`), `delta_x/y/z = target − tcp` (m, `base`),
//! `prev_action_x/y/z` the last clipped action in [−1, 1] (zero after a reset). 26 `f32`.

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
