//! ROS 2 recordings: MCAP with the `ros2` profile (schema encoding `ros2msg`, message encoding
//! `cdr`, channel metadata `offered_qos_profiles`), which `ros2 bag`, `rosbags` and Foxglove
//! read.
//!
//! [`Ros2Recorder`] has a plain input API so that every front end (`m2acd plan`, `replay`, the
//! gymnasium env, later `motion-plan` and scenes) records the same way:
//! * [`RobotModel`]: joint names, the URDF text, the chain's links (base first) and which of
//!   them hang on fixed joints;
//! * joint samples (time s, q rad, q̇ rad/s) → `sensor_msgs/msg/JointState`;
//! * link poses `base → link` per sample → `/tf` (`tf2_msgs/msg/TFMessage`, one transform
//!   parent link → link per movable joint) and, once, `/tf_static` (the fixed joints);
//! * a whole timed trajectory → `trajectory_msgs/msg/JointTrajectory`;
//! * a [`MarkerScene`] (the scene's obstacles, [`m2acd_scene::Obstacle`], TCP paths, the
//!   target) → `visualization_msgs/msg/MarkerArray`.
//!
//! Every pose and point is in the robot's base frame, which is the URDF's base link
//! (`base_link` for the SCR3); markers name it as their `frame_id`. Times are the caller's
//! clock (simulation / trajectory time, from 0), so the same inputs give a byte-identical
//! file. The file is written to `<path>.tmp` and renamed onto `<path>` by
//! [`Ros2Recorder::finish`]; a recorder dropped unfinished removes its temporary file.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use m2acd_scene::{Obstacle, Shape};
use nalgebra::Isometry3;
use serde::Serialize;

use super::ros2_msgs::{
    self as msg, borrowed, schema_text, to_cdr_into, ColorRgba, Header, JointTrajectory,
    JointTrajectoryPoint, Marker, MarkerArray, MsgType, Pose, Quaternion, StringMsg, Time,
    Transform, Vector3,
};
use crate::SimError;

/// Topic of the URDF (`std_msgs/msg/String`, latched).
pub const TOPIC_ROBOT_DESCRIPTION: &str = "/robot_description";
/// Topic of the joint states of the final trajectory (`sensor_msgs/msg/JointState`).
pub const TOPIC_JOINT_STATES: &str = "/joint_states";
/// Topic of the joint states of the raw policy rollout.
pub const TOPIC_ROLLOUT_JOINT_STATES: &str = "/m2acd/rollout/joint_states";
/// Topic of the moving link transforms (`tf2_msgs/msg/TFMessage`).
pub const TOPIC_TF: &str = "/tf";
/// Topic of the fixed link transforms (`tf2_msgs/msg/TFMessage`, latched).
pub const TOPIC_TF_STATIC: &str = "/tf_static";
/// Topic of the whole timed trajectory (`trajectory_msgs/msg/JointTrajectory`).
pub const TOPIC_JOINT_TRAJECTORY: &str = "/m2acd/joint_trajectory";
/// Topic of the scene markers (`visualization_msgs/msg/MarkerArray`, latched).
pub const TOPIC_MARKERS: &str = "/m2acd/markers";

/// QoS of a latched topic (ROS 2 Humble's integer form, which later distributions read):
/// keep last 1, reliable, transient local.
const QOS_LATCHED: &str = "- history: 1\n  depth: 1\n  reliability: 1\n  durability: 1\n  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false";
/// QoS of a streamed topic: keep last 10, reliable, volatile.
const QOS_STREAM: &str = "- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false";

/// The robot as the recorder needs it.
#[derive(Debug, Clone, Copy)]
pub struct RobotModel<'a> {
    /// The URDF text (published on `/robot_description`).
    pub urdf_xml: &'a str,
    /// Movable joint names, parallel to every joint sample.
    pub joint_names: &'a [String],
    /// The chain's links, base link first (the frame of everything recorded); each link's
    /// parent is the one before it.
    pub link_names: &'a [String],
    /// Parallel to `link_names`: the link hangs on a fixed joint (recorded once on
    /// `/tf_static`, not on `/tf`).
    pub link_is_fixed: &'a [bool],
}

impl<'a> RobotModel<'a> {
    /// The model of a kinematic [`m2acd_kinematics::Robot`].
    pub fn new(robot: &'a m2acd_kinematics::Robot, link_is_fixed: &'a [bool]) -> Self {
        Self {
            urdf_xml: robot.urdf_xml(),
            joint_names: robot.joint_names(),
            link_names: robot.link_names(),
            link_is_fixed,
        }
    }
}

/// A polyline to draw, in the base frame.
#[derive(Debug, Clone, Copy)]
pub struct PathMarker<'a> {
    /// Marker namespace, e.g. `"tcp_raw"`.
    pub ns: &'a str,
    /// Points, m.
    pub points_m: &'a [[f64; 3]],
    /// Colour `[r, g, b, a]` in `[0, 1]`.
    pub rgba: [f32; 4],
    /// Line width, m.
    pub width_m: f64,
}

/// Everything of the scene drawn on `/m2acd/markers`.
#[derive(Debug, Clone, Copy)]
pub struct MarkerScene<'a> {
    /// Obstacles of the scene, poses in the base frame (namespace `obstacles`; the marker of
    /// each shape: [`Ros2Recorder::markers`]).
    pub obstacles: &'a [Obstacle],
    /// TCP paths (one `LINE_STRIP` each).
    pub paths: &'a [PathMarker<'a>],
    /// Target position, m (namespace `target`, a sphere of `target_radius_m`).
    pub target_m: Option<[f64; 3]>,
    /// Radius of the target sphere, m (e.g. the success radius).
    pub target_radius_m: f64,
}

/// One timed sample of a joint trajectory.
#[derive(Debug, Clone, Copy)]
pub struct JointSampleRef<'a> {
    /// Time from the start, s.
    pub time_s: f64,
    /// Joint angles, rad.
    pub q_rad: &'a [f64],
    /// Joint velocities, rad/s.
    pub qd_rad_s: &'a [f64],
}

/// Time in seconds → nanoseconds, refusing negative, non-finite and too large times.
pub fn time_ns(time_s: f64) -> Result<u64, SimError> {
    // i32 seconds is ROS 2's limit (68 years).
    if time_s.is_finite() && (0.0..2.0e9).contains(&time_s) {
        Ok((time_s * 1e9).round() as u64)
    } else {
        Err(SimError::Record(format!(
            "invalid time {time_s} s (expected 0 ≤ t < 2e9)"
        )))
    }
}

fn transform(p: &Isometry3<f64>) -> Transform {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    Transform {
        translation: Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        rotation: Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

fn pose(p: &Isometry3<f64>) -> Pose {
    let t = transform(p);
    Pose {
        position: t.translation,
        orientation: t.rotation,
    }
}

fn cdr_err(e: cdr_encoding::Error) -> SimError {
    SimError::Record(e.to_string())
}

/// The transforms parent link → link `k` of `rel` whose link is (or is not) on a fixed joint.
fn stamped<'a>(
    rel: &[(usize, Transform)],
    ns: u64,
    names: &'a [String],
    fixed: &[bool],
    want_fixed: bool,
) -> Vec<borrowed::TransformStamped<'a>> {
    rel.iter()
        .filter(|(k, _)| fixed[*k] == want_fixed)
        .map(|&(k, transform)| borrowed::TransformStamped {
            header: borrowed::Header {
                stamp: Time::from_ns(ns),
                frame_id: &names[k - 1],
            },
            child_frame_id: &names[k],
            transform,
        })
        .collect()
}

fn rec_err(e: mcap::McapError) -> SimError {
    SimError::Record(e.to_string())
}

fn finite(what: &str, v: &[f64]) -> Result<(), SimError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SimError::Record(format!("{what} is not finite")))
    }
}

/// Writes a ROS 2 MCAP recording (see the module docs).
pub struct Ros2Recorder {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    tmp_path: PathBuf,
    final_path: PathBuf,
    joint_names: Vec<String>,
    link_names: Vec<String>,
    link_is_fixed: Vec<bool>,
    schemas: BTreeMap<&'static str, u16>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
    tf_static_written: bool,
    /// The CDR of the message being written (one buffer for all messages).
    buf: Vec<u8>,
}

impl Ros2Recorder {
    /// Opens `<path>.tmp`, checks the model and records the URDF on `/robot_description` at
    /// time 0.
    pub fn create(path: impl AsRef<Path>, robot: &RobotModel<'_>) -> Result<Self, SimError> {
        if robot.link_names.is_empty() || robot.link_names.len() != robot.link_is_fixed.len() {
            return Err(SimError::Record(format!(
                "robot model: {} link names but {} fixed flags",
                robot.link_names.len(),
                robot.link_is_fixed.len()
            )));
        }
        let final_path = path.as_ref().to_path_buf();
        let mut tmp = final_path.clone().into_os_string();
        tmp.push(".tmp");
        let tmp_path = PathBuf::from(tmp);
        let file = File::create(&tmp_path)?;
        // Chunks are not compressed: compression was most of the recording's cost. On the
        // README example zstd (the crate's default level 3 with one worker thread per core)
        // took 6.8 M of the recording's 10.5 M instructions and level 1 still 4.4 M, and on
        // the loaded 2-core box the CPU time of `plan --mcap` rose 14 % with level 1 against
        // 8 % uncompressed (BENCHMARKS.md). The file is 200 KiB instead of 73 KiB; every
        // reader (ros2 bag, rosbags, Foxglove, mcap) reads uncompressed chunks, and
        // `mcap compress` shrinks a file that is kept.
        let writer = mcap::WriteOptions::new()
            .compression(None)
            .profile("ros2")
            .library("m2acd-sim")
            .create(BufWriter::new(file));
        let writer = match writer {
            Ok(w) => w,
            Err(e) => {
                let _ = std::fs::remove_file(&tmp_path);
                return Err(rec_err(e));
            }
        };
        let mut rec = Self {
            writer: Some(writer),
            tmp_path,
            final_path,
            joint_names: robot.joint_names.to_vec(),
            link_names: robot.link_names.to_vec(),
            link_is_fixed: robot.link_is_fixed.to_vec(),
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            sequence: 0,
            tf_static_written: false,
            buf: Vec::new(),
        };
        rec.write(
            TOPIC_ROBOT_DESCRIPTION,
            MsgType::String,
            true,
            0,
            &StringMsg {
                data: robot.urdf_xml.to_string(),
            },
        )?;
        Ok(rec)
    }

    /// The base frame (the first link), the `frame_id` of markers and trajectories.
    pub fn base_frame(&self) -> &str {
        &self.link_names[0]
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<BufWriter<File>>, SimError> {
        self.writer
            .as_mut()
            .ok_or_else(|| SimError::Record("recorder already finished".into()))
    }

    fn channel(&mut self, topic: &str, ty: MsgType, latched: bool) -> Result<u16, SimError> {
        if let Some(&c) = self.channels.get(topic) {
            return Ok(c);
        }
        let schema = match self.schemas.get(ty.name()) {
            Some(&s) => s,
            None => {
                let s = self
                    .writer()?
                    .add_schema(ty.name(), "ros2msg", schema_text(ty).as_bytes())
                    .map_err(rec_err)?;
                self.schemas.insert(ty.name(), s);
                s
            }
        };
        let qos = if latched { QOS_LATCHED } else { QOS_STREAM };
        let meta = BTreeMap::from([("offered_qos_profiles".to_string(), qos.to_string())]);
        let c = self
            .writer()?
            .add_channel(schema, topic, "cdr", &meta)
            .map_err(rec_err)?;
        self.channels.insert(topic.to_string(), c);
        Ok(c)
    }

    fn write<T: Serialize>(
        &mut self,
        topic: &str,
        ty: MsgType,
        latched: bool,
        time_ns: u64,
        message: &T,
    ) -> Result<(), SimError> {
        to_cdr_into(&mut self.buf, message).map_err(cdr_err)?;
        self.write_buf(topic, ty, latched, time_ns)
    }

    /// Writes the CDR in `self.buf` as the next message on `topic`.
    fn write_buf(
        &mut self,
        topic: &str,
        ty: MsgType,
        latched: bool,
        time_ns: u64,
    ) -> Result<(), SimError> {
        let channel_id = self.channel(topic, ty, latched)?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.sequence += 1;
        self.writer
            .as_mut()
            .ok_or_else(|| SimError::Record("recorder already finished".into()))?
            .write_to_known_channel(&header, &self.buf)
            .map_err(rec_err)
    }

    fn header(&self, ns: u64, frame_id: &str) -> Header {
        Header {
            stamp: Time::from_ns(ns),
            frame_id: frame_id.to_string(),
        }
    }

    /// Records one `sensor_msgs/msg/JointState` on `topic` (e.g. [`TOPIC_JOINT_STATES`]).
    pub fn joint_state(&mut self, topic: &str, s: &JointSampleRef<'_>) -> Result<(), SimError> {
        let ns = time_ns(s.time_s)?;
        let n = self.joint_names.len();
        if s.q_rad.len() != n || s.qd_rad_s.len() != n {
            return Err(SimError::Record(format!(
                "joint sample at {} s has {} angles and {} velocities for {n} joints",
                s.time_s,
                s.q_rad.len(),
                s.qd_rad_s.len()
            )));
        }
        finite("joint sample", s.q_rad)?;
        finite("joint sample", s.qd_rad_s)?;
        let m = borrowed::JointState {
            header: borrowed::Header {
                stamp: Time::from_ns(ns),
                frame_id: "",
            },
            name: &self.joint_names,
            position: s.q_rad,
            velocity: s.qd_rad_s,
            effort: &[],
        };
        to_cdr_into(&mut self.buf, &m).map_err(cdr_err)?;
        self.write_buf(topic, MsgType::JointState, false, ns)
    }

    /// Records the link poses `base → link` (parallel to the model's links) at `time_s`:
    /// `/tf` with parent link → link for every movable joint and, the first time, `/tf_static`
    /// with the fixed joints.
    pub fn link_poses(&mut self, time_s: f64, poses: &[Isometry3<f64>]) -> Result<(), SimError> {
        let ns = time_ns(time_s)?;
        if poses.len() != self.link_names.len() {
            return Err(SimError::Record(format!(
                "{} link poses for {} links",
                poses.len(),
                self.link_names.len()
            )));
        }
        let mut rel = Vec::with_capacity(poses.len());
        for k in 1..poses.len() {
            let t = transform(&poses[k - 1].inv_mul(&poses[k]));
            finite(
                "link pose",
                &[
                    t.translation.x,
                    t.translation.y,
                    t.translation.z,
                    t.rotation.x,
                    t.rotation.y,
                    t.rotation.z,
                    t.rotation.w,
                ],
            )?;
            rel.push((k, t));
        }
        // parent link → link k, borrowing the names (serialised, then dropped before writing).
        if !self.tf_static_written {
            self.tf_static_written = true;
            let fixed = stamped(&rel, ns, &self.link_names, &self.link_is_fixed, true);
            to_cdr_into(&mut self.buf, &borrowed::TfMessage { transforms: &fixed })
                .map_err(cdr_err)?;
            drop(fixed);
            self.write_buf(TOPIC_TF_STATIC, MsgType::TfMessage, true, ns)?;
        }
        let moving = stamped(&rel, ns, &self.link_names, &self.link_is_fixed, false);
        to_cdr_into(
            &mut self.buf,
            &borrowed::TfMessage {
                transforms: &moving,
            },
        )
        .map_err(cdr_err)?;
        drop(moving);
        self.write_buf(TOPIC_TF, MsgType::TfMessage, false, ns)
    }

    /// Records a whole timed trajectory as one `trajectory_msgs/msg/JointTrajectory` on
    /// `topic` at `time_s` (header stamp zero: "start when received"; `time_from_start` of
    /// each point is its sample time).
    pub fn joint_trajectory(
        &mut self,
        topic: &str,
        time_s: f64,
        samples: &[JointSampleRef<'_>],
    ) -> Result<(), SimError> {
        let ns = time_ns(time_s)?;
        let points = samples
            .iter()
            .map(|s| {
                let n = self.joint_names.len();
                if s.q_rad.len() != n || s.qd_rad_s.len() != n {
                    return Err(SimError::Record(format!(
                        "trajectory point at {} s: wrong number of joints",
                        s.time_s
                    )));
                }
                finite("trajectory point", s.q_rad)?;
                finite("trajectory point", s.qd_rad_s)?;
                Ok(JointTrajectoryPoint {
                    positions: s.q_rad.to_vec(),
                    velocities: s.qd_rad_s.to_vec(),
                    accelerations: Vec::new(),
                    effort: Vec::new(),
                    time_from_start: Time::from_ns(time_ns(s.time_s)?),
                })
            })
            .collect::<Result<Vec<_>, SimError>>()?;
        let m = JointTrajectory {
            header: self.header(0, self.base_frame()),
            joint_names: self.joint_names.clone(),
            points,
        };
        self.write(topic, MsgType::JointTrajectory, false, ns, &m)
    }

    /// Records the scene on [`TOPIC_MARKERS`] at `time_s` (latched, so a late subscriber and
    /// Foxglove's seek see it): one `visualization_msgs/msg/MarkerArray`, all in the base frame, of
    /// * obstacles, namespace `obstacles`, ids 0, 1, … in order, each at the obstacle's pose
    ///   (the shape's local frame is the marker's, both with cylinders along local z):
    ///   box of half extents `h` → `CUBE`, scale `2h` (the box's size); sphere of radius `r` →
    ///   `SPHERE`, scale `(2r, 2r, 2r)`; cylinder of radius `r`, half height `h` → `CYLINDER`,
    ///   scale `(2r, 2r, 2h)` (diameter, diameter, height); capsule → a `CYLINDER` of scale
    ///   `(2r, 2r, 2h)` (none when `h = 0`) and two `SPHERE`s of scale `2r` at `pose · (0, 0, ∓h)`;
    ///   mesh → `TRIANGLE_LIST`, scale 1, three points per triangle (its vertices in the mesh's
    ///   frame, in index order);
    /// * one `LINE_STRIP` per path (scale.x = line width);
    /// * the target sphere (namespace `target`).
    pub fn markers(&mut self, time_s: f64, scene: &MarkerScene<'_>) -> Result<(), SimError> {
        let ns = time_ns(time_s)?;
        let m = MarkerArray {
            markers: scene_markers(&self.header(ns, self.base_frame()), scene)?,
        };
        self.write(TOPIC_MARKERS, MsgType::MarkerArray, true, ns, &m)
    }

    /// Finishes the file (summary, footer) and renames it onto the requested path.
    pub fn finish(mut self) -> Result<PathBuf, SimError> {
        let mut w = self
            .writer
            .take()
            .ok_or_else(|| SimError::Record("recorder already finished".into()))?;
        let done = w.finish().map_err(rec_err);
        drop(w);
        if let Err(e) = done {
            let _ = std::fs::remove_file(&self.tmp_path);
            return Err(e);
        }
        if let Err(e) = std::fs::rename(&self.tmp_path, &self.final_path) {
            let _ = std::fs::remove_file(&self.tmp_path);
            return Err(e.into());
        }
        Ok(self.final_path.clone())
    }
}

impl Drop for Ros2Recorder {
    fn drop(&mut self) {
        // An unfinished recording leaves no file behind.
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp_path);
        }
    }
}

fn color(rgba: [f32; 4]) -> ColorRgba {
    ColorRgba {
        r: rgba[0],
        g: rgba[1],
        b: rgba[2],
        a: rgba[3],
    }
}

const OBSTACLE_RGBA: [f32; 4] = [0.55, 0.55, 0.6, 0.8];
const TARGET_RGBA: [f32; 4] = [0.1, 0.8, 0.2, 0.9];

fn positive(what: &str, v: f64) -> Result<f64, SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SimError::Record(format!("{what} = {v} m must be > 0")))
    }
}

/// The markers of a scene (see [`Ros2Recorder::markers`]).
fn scene_markers(header: &Header, scene: &MarkerScene<'_>) -> Result<Vec<Marker>, SimError> {
    let mut out = Vec::new();
    let base = |ns: &str, id: usize, kind: i32, pose: Pose, scale: Vector3, rgba| Marker {
        header: header.clone(),
        ns: ns.to_string(),
        id: id as i32,
        kind,
        action: Marker::ADD,
        pose,
        scale,
        color: color(rgba),
        ..Marker::default()
    };
    let v = |x, y, z| Vector3 { x, y, z };
    let mut id = 0;
    for o in scene.obstacles {
        let p = pose(&o.pose);
        finite(
            "obstacle pose",
            &[
                p.position.x,
                p.position.y,
                p.position.z,
                p.orientation.x,
                p.orientation.y,
                p.orientation.z,
                p.orientation.w,
            ],
        )?;
        let mut push = |kind: i32, pose: Pose, scale: Vector3| {
            out.push(base("obstacles", id, kind, pose, scale, OBSTACLE_RGBA));
            id += 1;
        };
        o.shape
            .validate()
            .map_err(|e| SimError::Record(format!("obstacle `{}`: {e}", o.name)))?;
        match &o.shape {
            Shape::Box { half_extents_m: h } => {
                push(Marker::CUBE, p, v(2.0 * h[0], 2.0 * h[1], 2.0 * h[2]));
            }
            Shape::Sphere { radius_m } => {
                let d = 2.0 * radius_m;
                push(Marker::SPHERE, p, v(d, d, d));
            }
            Shape::Cylinder {
                radius_m,
                half_height_m,
            } => {
                let d = 2.0 * radius_m;
                push(Marker::CYLINDER, p, v(d, d, 2.0 * half_height_m));
            }
            Shape::Capsule {
                radius_m,
                half_height_m,
            } => {
                let d = 2.0 * radius_m;
                let h = *half_height_m;
                if h > 0.0 {
                    push(Marker::CYLINDER, p, v(d, d, 2.0 * h));
                }
                for end in [-h, h] {
                    let cap = o.pose * Isometry3::translation(0.0, 0.0, end);
                    push(Marker::SPHERE, pose(&cap), v(d, d, d));
                }
            }
            Shape::Mesh(mesh) => {
                // `validate` checked the indices and that the vertices are finite.
                out.push(Marker {
                    points: mesh
                        .triangles
                        .iter()
                        .flatten()
                        .map(|&i| {
                            let q = mesh.vertices_m[i as usize];
                            msg::Point {
                                x: q[0],
                                y: q[1],
                                z: q[2],
                            }
                        })
                        .collect(),
                    ..base(
                        "obstacles",
                        id,
                        Marker::TRIANGLE_LIST,
                        p,
                        v(1.0, 1.0, 1.0),
                        OBSTACLE_RGBA,
                    )
                });
                id += 1;
            }
        }
    }
    for (k, path) in scene.paths.iter().enumerate() {
        finite("path", path.points_m.as_flattened())?;
        let mut m = base(
            path.ns,
            k,
            Marker::LINE_STRIP,
            Pose::default(),
            v(positive("line width", path.width_m)?, 0.0, 0.0),
            path.rgba,
        );
        m.points = path
            .points_m
            .iter()
            .map(|p| msg::Point {
                x: p[0],
                y: p[1],
                z: p[2],
            })
            .collect();
        out.push(m);
    }
    if let Some(t) = scene.target_m {
        finite("target", &t)?;
        let d = 2.0 * positive("target radius", scene.target_radius_m)?;
        out.push(base(
            "target",
            0,
            Marker::SPHERE,
            Pose {
                position: v(t[0], t[1], t[2]),
                orientation: Quaternion::default(),
            },
            v(d, d, d),
            TARGET_RGBA,
        ));
    }
    Ok(out)
}

/// One message of a ROS 2 recording, as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Ros2Message {
    /// Channel topic.
    pub topic: String,
    /// Schema name (`pkg/msg/Type`).
    pub schema_name: String,
    /// Schema encoding (`ros2msg`).
    pub schema_encoding: String,
    /// Message encoding (`cdr`).
    pub message_encoding: String,
    /// Channel metadata (`offered_qos_profiles`).
    pub metadata: BTreeMap<String, String>,
    /// Log time, ns.
    pub log_time_ns: u64,
    /// The CDR payload (decode with [`super::ros2_msgs::from_cdr`]).
    pub data: Vec<u8>,
}

/// Reads every message of an MCAP file, in file order, with its channel and schema.
pub fn read_ros2_recording(path: impl AsRef<Path>) -> Result<Vec<Ros2Message>, SimError> {
    let bytes = std::fs::read(path)?;
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).map_err(rec_err)? {
        let m = m.map_err(rec_err)?;
        let (schema_name, schema_encoding) = m
            .channel
            .schema
            .as_ref()
            .map(|s| (s.name.clone(), s.encoding.clone()))
            .unwrap_or_default();
        out.push(Ros2Message {
            topic: m.channel.topic.clone(),
            schema_name,
            schema_encoding,
            message_encoding: m.channel.message_encoding.clone(),
            metadata: m.channel.metadata.clone(),
            log_time_ns: m.log_time,
            data: m.data.into_owned(),
        });
    }
    Ok(out)
}
