//! The task configuration: every option of the reach task with its documented default.
//!
//! All lengths are metres in the robot's `base` frame (z up, the table top at `z = 0`).

use serde::{Deserialize, Serialize};

use crate::reward::RewardConfig;
use crate::SimError;

/// How joint targets become motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ControlMode {
    /// Position motors drive the links and rapier integrates the multibody (default).
    #[default]
    Dynamic,
    /// Joints are set to their targets directly; collisions come from the collision model of
    /// `m2acd-scene` at the FK link poses (no rapier pipeline runs, see
    /// [`crate::world::collision_model`]).
    Kinematic,
}

/// An axis-aligned box in the `base` frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Minimum corner `[x, y, z]`, metres.
    pub min_m: [f64; 3],
    /// Maximum corner `[x, y, z]`, metres.
    pub max_m: [f64; 3],
}

/// `x ∈ [-0.2, 0.8], y ∈ [-0.5, 0.5], z ∈ [0, 0.6] m` (what messages print).
impl std::fmt::Display for Aabb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(
                f,
                "{axis} ∈ [{}, {}]",
                self.min_m[i] + 0.0,
                self.max_m[i] + 0.0
            )?;
        }
        f.write_str(" m")
    }
}

impl Aabb {
    /// True when `p` lies inside the box (boundary included).
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.min_m[i] && p[i] <= self.max_m[i])
    }

    fn validate(&self, what: &str) -> Result<(), SimError> {
        for i in 0..3 {
            if !self.min_m[i].is_finite()
                || !self.max_m[i].is_finite()
                || self.min_m[i] >= self.max_m[i]
            {
                return Err(SimError::InvalidConfig(format!(
                    "{what}: need finite min_m < max_m on every axis, got {self}"
                )));
            }
        }
        Ok(())
    }
}

/// A cylindrical sector about the `base` frame's z axis: points whose horizontal radius
/// `r = √(x² + y²)`, azimuth `a = atan2(y, x)` (from +x towards +y, rad) and height `z` lie in
/// the given closed ranges. The region "in front of the robot above the table" is
/// [`Sector::FRONT`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sector {
    /// Smallest horizontal distance from the z axis, m (≥ 0).
    pub min_radius_m: f64,
    /// Largest horizontal distance from the z axis, m.
    pub max_radius_m: f64,
    /// Smallest azimuth, rad (≥ −π).
    pub min_azimuth_rad: f64,
    /// Largest azimuth, rad (≤ π).
    pub max_azimuth_rad: f64,
    /// Lowest height, m.
    pub min_z_m: f64,
    /// Highest height, m.
    pub max_z_m: f64,
}

impl Sector {
    /// In front of the robot above the table: r ∈ [0.3, 0.65] m, a ∈ [−90°, 90°],
    /// z ∈ [0.05, 0.55] m (the region of issue 13's whole-workspace goal).
    pub const FRONT: Sector = Sector {
        min_radius_m: 0.3,
        max_radius_m: 0.65,
        min_azimuth_rad: -std::f64::consts::FRAC_PI_2,
        max_azimuth_rad: std::f64::consts::FRAC_PI_2,
        min_z_m: 0.05,
        max_z_m: 0.55,
    };

    /// True when `p` lies in the sector (boundary included).
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let r = p[0].hypot(p[1]);
        let a = p[1].atan2(p[0]);
        (self.min_radius_m..=self.max_radius_m).contains(&r)
            && (self.min_azimuth_rad..=self.max_azimuth_rad).contains(&a)
            && (self.min_z_m..=self.max_z_m).contains(&p[2])
    }

    /// The point at radius `r_m`, azimuth `a_rad` and height `z_m`:
    /// `(r cos a, r sin a, z)`.
    pub fn point(r_m: f64, a_rad: f64, z_m: f64) -> [f64; 3] {
        [r_m * a_rad.cos(), r_m * a_rad.sin(), z_m]
    }

    /// The smallest box around the sector (its corners and, where the azimuth range holds
    /// them, the axis directions at the largest radius).
    pub fn bounding_box(&self) -> Aabb {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let mut add = |r: f64, a: f64| {
            let p = Self::point(r, a, 0.0);
            for i in 0..2 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        };
        for r in [self.min_radius_m, self.max_radius_m] {
            add(r, self.min_azimuth_rad);
            add(r, self.max_azimuth_rad);
        }
        let pi = std::f64::consts::PI;
        for k in -2..=2 {
            let a = k as f64 * pi / 2.0;
            if a >= self.min_azimuth_rad && a <= self.max_azimuth_rad {
                add(self.max_radius_m, a);
            }
        }
        Aabb {
            min_m: [lo[0], lo[1], self.min_z_m],
            max_m: [hi[0], hi[1], self.max_z_m],
        }
    }

    fn validate(&self, what: &str) -> Result<(), SimError> {
        let pi = std::f64::consts::PI;
        let ok = [
            self.min_radius_m,
            self.max_radius_m,
            self.min_azimuth_rad,
            self.max_azimuth_rad,
            self.min_z_m,
            self.max_z_m,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.min_radius_m >= 0.0
            && self.min_radius_m < self.max_radius_m
            && self.min_azimuth_rad >= -pi
            && self.min_azimuth_rad < self.max_azimuth_rad
            && self.max_azimuth_rad <= pi
            && self.min_z_m < self.max_z_m;
        if ok {
            Ok(())
        } else {
            Err(SimError::InvalidConfig(format!(
                "{what}: need finite 0 <= min_radius_m < max_radius_m, \
                 -pi <= min_azimuth_rad < max_azimuth_rad <= pi and min_z_m < max_z_m, got {self:?}"
            )))
        }
    }
}

/// A fixed box obstacle (a rapier cuboid collider) in the `base` frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxObstacle {
    /// Centre `[x, y, z]`, metres.
    pub center_m: [f64; 3],
    /// Half extents `[x, y, z]`, metres (all > 0).
    pub half_extents_m: [f64; 3],
}

/// Position-motor gains of the `Dynamic` mode (rapier's acceleration-based motor model, so the
/// gains are independent of link inertia: commanded joint acceleration
/// `q̈ = stiffness·(q_target − q) + damping·(q̇_target − q̇)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MotorGains {
    /// Stiffness, 1/s² (default 1.0e6: ω_n = 1000 rad/s).
    ///
    /// Tuned with a gain sweep (4 ms substeps, the SCR3 at its home pose, every joint on a
    /// 90°/s ramp with velocity feed-forward): 2e4 left 11 mm of TCP error at steady state,
    /// 1e5 2.8 mm, 1e6 ≤ 0.4 mm (`tests/physics.rs` pins < 1 mm).
    pub stiffness: f64,
    /// Damping, 1/s (default 2.0e3: ζ = 1, critically damped).
    pub damping: f64,
    /// Maximal motor effort (rapier units of the acceleration model; default 1.0e7).
    pub max_force: f64,
}

impl Default for MotorGains {
    fn default() -> Self {
        Self {
            stiffness: 1.0e6,
            damping: 2.0e3,
            max_force: 1.0e7,
        }
    }
}

/// Which seeds of the scene families an env draws its problems from (see
/// [`crate::families`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SceneSplit {
    /// Seeds below [`crate::families::TEST_SEED_OFFSET`] (training; the default).
    #[default]
    Train,
    /// The held-out seeds from [`crate::families::TEST_SEED_OFFSET`] on (evaluation only).
    Test,
}

/// Every option of the reach task. `Default` gives the paper-like setting; `validate()` is run
/// by [`crate::ReachTask::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TaskConfig {
    /// Control mode (default `Dynamic`).
    pub mode: ControlMode,
    /// Reward function and its coefficients (default TSR, see [`RewardConfig`]).
    pub reward: RewardConfig,
    /// Largest Cartesian TCP displacement per step, per axis, for an action of ±1
    /// (default 0.02 m).
    pub max_step_m: f64,
    /// Simulated time per env step (default 0.016 s, the paper's 16 ms).
    pub control_period_s: f64,
    /// Largest physics substep (default 0.004 s); the control period is split into
    /// `ceil(control_period_s / max_substep_s)` equal substeps.
    pub max_substep_s: f64,
    /// Joint speed limit applied to the IK targets, rad/s (default 90°/s = π/2, the SCR3's
    /// maximal speed).
    pub max_joint_speed_rad_s: f64,
    /// Success when the TCP is this close to the target (default 0.01 m).
    pub success_radius_m: f64,
    /// Truncation after this many steps (default 100).
    pub max_steps: u32,
    /// Sampled targets lie at least this far from the start TCP (default 0.05 m).
    pub min_target_distance_m: f64,
    /// Sampled targets lie at most this far from the start TCP (default 0.4 m).
    pub max_target_distance_m: f64,
    /// The TCP must stay inside this box; leaving it ends the episode with the workspace
    /// penalty (default x, y ∈ [−0.9, 0.9] m, z ∈ [0.01, 1.2] m).
    pub workspace: Aabb,
    /// Start TCP positions and targets are drawn inside this box (default x ∈ [0.3, 0.7] m,
    /// y ∈ [−0.35, 0.35] m, z ∈ [0.04, 0.55] m: in front of the robot, above the table; it
    /// contains the paper's Fig. 10 start and target).
    pub sampling_region: Aabb,
    /// Draw start TCP positions and targets in this sector instead of `sampling_region`
    /// (default none). Each is drawn uniformly in radius, azimuth and height — not in volume:
    /// the inner radius is drawn as often as the outer, as the planner's whole-workspace check
    /// draws its pairs — the start first, then the target independently of it, redrawn until
    /// its distance from the start lies in `[min, max]_target_distance_m` (set
    /// `max_target_distance_m` to the sector's diameter or more for "any distance").
    pub sampling_sector: Option<Sector>,
    /// Fixed box obstacles (default none).
    pub obstacles: Vec<BoxObstacle>,
    /// Radius of the target marker sphere (a sensor collider), metres (default 0.01 m).
    pub target_marker_radius_m: f64,
    /// Gravity along −z, m/s² (default 9.81).
    pub gravity_m_s2: f64,
    /// Motor gains of the `Dynamic` mode.
    pub motor: MotorGains,
    /// End the episode on a collision (default false: penalty only).
    pub terminate_on_collision: bool,
    /// Candidate episodes tried per reset before giving up (default 200).
    pub max_sampling_attempts: u32,
    /// Scene families episodes are drawn from (issue 13; names of
    /// [`crate::families::Family`]: `table_pick`, `wall`, `shelf`, `bin`, `cage`, `clutter`).
    /// Empty (the default): free space, episodes from `sampling_region`. Otherwise each reset
    /// draws a family uniformly and a problem seed of the training split, and the episode is
    /// that problem (its obstacles, start and target; `sampling_region` and the target
    /// distances are not used).
    pub scene_families: Vec<String>,
    /// The split of the scene-family seeds episodes are drawn from (default `train`;
    /// evaluation envs use `test`, the held-out problems).
    pub scene_split: SceneSplit,
    /// Append the obstacle encoding to the observation (see [`crate::observation`]; default
    /// false: the 26 values of free space).
    pub obstacle_observation: bool,
    /// Range of the obstacle encoding, m: vectors to obstacles farther away are shortened to
    /// this length, clearances capped at it (default 0.3 m).
    pub obstacle_range_m: f64,
    /// Check the joint motion of every step for contact at the collision model's motion
    /// resolution, not only its end (default false; the obstacle envs set it): a step that
    /// passes through an obstacle counts as a collision (`info.swept_collision`).
    pub check_motion: bool,
    /// The safety filter on the TCP displacement (default none: the action is applied as it
    /// is; see [`crate::safety`]): near an obstacle or the table, the part of the step that
    /// would close the clearance too fast is taken out, so the arm slides along the surface.
    /// When it changes a step, the observation's `prev_action_*` is the displacement applied
    /// (over `max_step_m`), not the one asked.
    pub safety_filter: Option<crate::safety::SafetyFilter>,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            mode: ControlMode::Dynamic,
            reward: RewardConfig::default(),
            max_step_m: 0.02,
            control_period_s: 0.016,
            max_substep_s: 0.004,
            max_joint_speed_rad_s: std::f64::consts::FRAC_PI_2,
            success_radius_m: 0.01,
            max_steps: 100,
            min_target_distance_m: 0.05,
            max_target_distance_m: 0.4,
            workspace: Aabb {
                min_m: [-0.9, -0.9, 0.01],
                max_m: [0.9, 0.9, 1.2],
            },
            sampling_region: Aabb {
                min_m: [0.3, -0.35, 0.04],
                max_m: [0.7, 0.35, 0.55],
            },
            sampling_sector: None,
            obstacles: Vec::new(),
            target_marker_radius_m: 0.01,
            gravity_m_s2: 9.81,
            motor: MotorGains::default(),
            terminate_on_collision: false,
            max_sampling_attempts: 200,
            scene_families: Vec::new(),
            scene_split: SceneSplit::Train,
            obstacle_observation: false,
            obstacle_range_m: 0.3,
            check_motion: false,
            safety_filter: None,
        }
    }
}

impl TaskConfig {
    /// A `Kinematic`-mode copy of the defaults (fast training).
    pub fn kinematic() -> Self {
        Self {
            mode: ControlMode::Kinematic,
            ..Self::default()
        }
    }

    /// The obstacle-aware reach task of issue 13 in `mode`: episodes from every scene family,
    /// the obstacle encoding in the observation, every step's motion checked, a collision
    /// ends the episode (with the reward's collision penalty), up to 200 steps.
    pub fn obstacles(mode: ControlMode) -> Self {
        Self {
            mode,
            scene_families: crate::families::Family::ALL
                .iter()
                .map(|f| f.name().to_string())
                .collect(),
            obstacle_observation: true,
            check_motion: true,
            terminate_on_collision: true,
            max_steps: 200,
            ..Self::default()
        }
    }

    /// The families of [`Self::scene_families`] (validated names).
    pub fn families(&self) -> Result<Vec<crate::families::Family>, SimError> {
        self.scene_families
            .iter()
            .map(|n| crate::families::Family::from_name(n))
            .collect()
    }

    /// Length of the observation vector of this config: [`crate::OBS_DIM`], plus
    /// [`crate::observation::OBSTACLE_DIM`] with `obstacle_observation`.
    pub fn observation_dim(&self) -> usize {
        crate::observation::OBS_DIM
            + if self.obstacle_observation {
                crate::observation::OBSTACLE_DIM
            } else {
                0
            }
    }

    /// Number of physics substeps per env step.
    pub fn substeps(&self) -> u32 {
        (self.control_period_s / self.max_substep_s - 1e-9)
            .ceil()
            .max(1.0) as u32
    }

    /// Checks every field's range; called at construction.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |m: String| Err(SimError::InvalidConfig(m));
        self.reward.validate()?;
        let pos = [
            ("max_step_m", self.max_step_m),
            ("control_period_s", self.control_period_s),
            ("max_substep_s", self.max_substep_s),
            ("max_joint_speed_rad_s", self.max_joint_speed_rad_s),
            ("success_radius_m", self.success_radius_m),
            ("max_target_distance_m", self.max_target_distance_m),
            ("target_marker_radius_m", self.target_marker_radius_m),
            ("obstacle_range_m", self.obstacle_range_m),
            ("motor.stiffness", self.motor.stiffness),
            ("motor.max_force", self.motor.max_force),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be finite and > 0, got {v}"));
            }
        }
        let nonneg = [
            ("min_target_distance_m", self.min_target_distance_m),
            ("gravity_m_s2", self.gravity_m_s2),
            ("motor.damping", self.motor.damping),
        ];
        for (name, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} must be finite and >= 0, got {v}"));
            }
        }
        if self.min_target_distance_m > self.max_target_distance_m {
            return bad("min_target_distance_m must be <= max_target_distance_m".into());
        }
        if self.min_target_distance_m < self.success_radius_m {
            return bad(
                "min_target_distance_m must be >= success_radius_m (else episodes start solved)"
                    .into(),
            );
        }
        if self.max_substep_s > self.control_period_s {
            return bad("max_substep_s must be <= control_period_s".into());
        }
        if self.substeps() > 1000 {
            return bad("control_period_s / max_substep_s must be <= 1000".into());
        }
        if self.max_steps == 0 {
            return bad("max_steps must be >= 1".into());
        }
        if self.max_sampling_attempts == 0 {
            return bad("max_sampling_attempts must be >= 1".into());
        }
        for name in &self.scene_families {
            crate::families::Family::from_name(name)?;
        }
        self.workspace.validate("workspace")?;
        self.sampling_region.validate("sampling_region")?;
        for i in 0..3 {
            if self.sampling_region.min_m[i] < self.workspace.min_m[i]
                || self.sampling_region.max_m[i] > self.workspace.max_m[i]
            {
                return bad("sampling_region must lie inside workspace".into());
            }
        }
        if let Some(sector) = &self.sampling_sector {
            sector.validate("sampling_sector")?;
            let b = sector.bounding_box();
            for i in 0..3 {
                if b.min_m[i] < self.workspace.min_m[i] || b.max_m[i] > self.workspace.max_m[i] {
                    return bad(format!(
                        "sampling_sector must lie inside workspace (its bounding box is {b:?})"
                    ));
                }
            }
        }
        if let Some(f) = &self.safety_filter {
            f.validate()?;
        }
        for (k, o) in self.obstacles.iter().enumerate() {
            if o.center_m.iter().any(|v| !v.is_finite())
                || o.half_extents_m
                    .iter()
                    .any(|v| !(v.is_finite() && *v > 0.0))
            {
                return bad(format!(
                    "obstacle {k}: finite centre and positive half extents needed"
                ));
            }
        }
        Ok(())
    }

    /// Parses a JSON config (missing fields take their defaults) and validates it.
    pub fn from_json(json: &str) -> Result<Self, SimError> {
        let c: Self = serde_json::from_str(json).map_err(|e| {
            // serde's message places a bad value by line and column only: name its field, the
            // last key before that place.
            match field_before(json, e.line(), e.column()) {
                Some(field) => SimError::InvalidConfig(format!("{field}: {e}")),
                None => SimError::InvalidConfig(format!("json: {e}")),
            }
        })?;
        c.validate()?;
        Ok(c)
    }

    /// The config as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("TaskConfig serialises")
    }
}

/// The last object key (`"name":`) of `json` before line `line`, column `column` (1-based,
/// as serde_json counts them), if any.
fn field_before(json: &str, line: usize, column: usize) -> Option<String> {
    let start_of_line: usize = json
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let end = (start_of_line + column).min(json.len());
    let before = json.get(..end)?;
    let colon = before.rfind("\":")?;
    let open = before[..colon].rfind('"')?;
    Some(before[open + 1..colon].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value of the wrong type names its field (serde placed it by column only), on one line
    /// and across lines.
    #[test]
    fn a_bad_value_names_its_field() {
        let mut v = serde_json::to_value(TaskConfig::default()).unwrap();
        v["max_steps"] = (-1).into();
        for text in [v.to_string(), serde_json::to_string_pretty(&v).unwrap()] {
            let e = TaskConfig::from_json(&text).unwrap_err().to_string();
            assert!(e.contains("max_steps: invalid value"), "{e}");
        }
        let e = TaskConfig::from_json("[1, 2]").unwrap_err().to_string();
        assert!(e.contains("json: "), "no field to name: {e}");
    }

    #[test]
    fn defaults_validate_and_contain_fig10() {
        let c = TaskConfig::default();
        c.validate().unwrap();
        assert_eq!(c.substeps(), 4);
        let start = [0.544768059, 0.022876087, 0.47057345];
        let target = [0.646975827, 0.026603052, 0.04075532];
        assert!(c.workspace.contains(start) && c.workspace.contains(target));
        assert!(c.sampling_region.contains(start) && c.sampling_region.contains(target));
    }

    #[test]
    fn json_round_trip_and_partial() {
        let c = TaskConfig::kinematic();
        let back = TaskConfig::from_json(&c.to_json()).unwrap();
        assert_eq!(c, back);
        let p =
            TaskConfig::from_json(r#"{"mode":"kinematic","reward":{"kind":"sparse"}}"#).unwrap();
        assert_eq!(p.mode, ControlMode::Kinematic);
        assert_eq!(p.reward.kind, crate::RewardKind::Sparse);
        assert_eq!(p.max_steps, 100);
        assert!(TaskConfig::from_json(r#"{"max_step_m": -1}"#).is_err());
        assert!(TaskConfig::from_json("{nope").is_err());
    }

    #[test]
    fn invalid_values_are_rejected() {
        let ok = TaskConfig::default();
        let cases = [
            TaskConfig {
                max_step_m: f64::NAN,
                ..ok.clone()
            },
            TaskConfig {
                max_steps: 0,
                ..ok.clone()
            },
            TaskConfig {
                min_target_distance_m: 0.5,
                ..ok.clone()
            },
            TaskConfig {
                max_substep_s: 0.1,
                ..ok.clone()
            },
            TaskConfig {
                workspace: Aabb {
                    min_m: [0.0; 3],
                    max_m: [0.0; 3],
                },
                ..ok.clone()
            },
            TaskConfig {
                obstacles: vec![BoxObstacle {
                    center_m: [0.5, 0.0, 0.2],
                    half_extents_m: [0.0, 0.1, 0.1],
                }],
                ..ok.clone()
            },
        ];
        for c in cases {
            assert!(c.validate().is_err(), "{c:?}");
        }
    }
}
