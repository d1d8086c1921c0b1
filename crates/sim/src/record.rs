//! Episode recordings in MCAP that open in Foxglove, and a reader for tests.
//!
//! Per recorded step (log time = publish time = simulation time in ns, so repeating an
//! episode gives a byte-identical file):
//! * `/tf` — `foxglove.FrameTransforms`: one transform `base → <link>` per robot link;
//! * `/tcp`, `/target` — `foxglove.PoseInFrame` in frame `base`;
//! * `/joint_states` — `m2acd.JointStates` (names, positions rad, velocities rad/s);
//! * `/step` — `m2acd.StepInfo` (reward, action, distance_m, success, collided).
//!
//! All messages are JSON (`message_encoding = "json"`, schema encoding `jsonschema`).
//! The file is written to `<path>.tmp` and renamed onto `<path>` by [`McapRecorder::finish`].
//!
//! This is the `json` profile (`--mcap-profile json`); the default recording is the ROS 2
//! one of [`ros2`], which `ros2 bag`, `rosbags` and Foxglove all read.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use serde_json::{json, Value};

use crate::SimError;

pub mod ros2;
pub mod ros2_episode;
pub mod ros2_msgs;

const TIME_SCHEMA: &str = r#"{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#;

fn pose_schema() -> String {
    r#"{"type":"object","properties":{"position":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"orientation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}"#.to_string()
}

fn frame_transforms_schema() -> String {
    format!(
        r#"{{"title":"foxglove.FrameTransforms","type":"object","properties":{{"transforms":{{"type":"array","items":{{"title":"foxglove.FrameTransform","type":"object","properties":{{"timestamp":{TIME_SCHEMA},"parent_frame_id":{{"type":"string"}},"child_frame_id":{{"type":"string"}},"translation":{{"type":"object","properties":{{"x":{{"type":"number"}},"y":{{"type":"number"}},"z":{{"type":"number"}}}}}},"rotation":{{"type":"object","properties":{{"x":{{"type":"number"}},"y":{{"type":"number"}},"z":{{"type":"number"}},"w":{{"type":"number"}}}}}}}}}}}}}}}}"#
    )
}

fn poses_in_frame_schema() -> String {
    format!(
        r#"{{"title":"foxglove.PosesInFrame","type":"object","properties":{{"timestamp":{TIME_SCHEMA},"frame_id":{{"type":"string"}},"poses":{{"type":"array","items":{}}}}}}}"#,
        pose_schema()
    )
}

fn pose_in_frame_schema() -> String {
    format!(
        r#"{{"title":"foxglove.PoseInFrame","type":"object","properties":{{"timestamp":{TIME_SCHEMA},"frame_id":{{"type":"string"}},"pose":{}}}}}"#,
        pose_schema()
    )
}

const JOINT_STATES_SCHEMA: &str = r#"{"title":"m2acd.JointStates","type":"object","properties":{"timestamp":{"type":"object"},"name":{"type":"array","items":{"type":"string"}},"position_rad":{"type":"array","items":{"type":"number"}},"velocity_rad_s":{"type":"array","items":{"type":"number"}}}}"#;

const STEP_INFO_SCHEMA: &str = r#"{"title":"m2acd.StepInfo","type":"object","properties":{"timestamp":{"type":"object"},"step":{"type":"integer"},"reward":{"type":"number"},"action":{"type":"array","items":{"type":"number"}},"distance_m":{"type":"number"},"success":{"type":"boolean"},"collided":{"type":"boolean"}}}"#;

/// Everything recorded for one step. Poses are in the `base` frame.
#[derive(Debug, Clone)]
pub struct StepFrame<'a> {
    /// Simulation time of this frame, seconds (≥ 0, non-decreasing).
    pub time_s: f64,
    /// Env step index within the episode.
    pub step: u32,
    /// Link names, parallel to `link_poses`.
    pub link_names: &'a [String],
    /// Link poses `base → link`.
    pub link_poses: &'a [Isometry3<f64>],
    /// TCP pose.
    pub tcp: Isometry3<f64>,
    /// Target position, metres.
    pub target_m: [f64; 3],
    /// Joint names, parallel to `q_rad` / `qd_rad_s`.
    pub joint_names: &'a [String],
    /// Joint angles, rad.
    pub q_rad: &'a [f64],
    /// Joint velocities, rad/s.
    pub qd_rad_s: &'a [f64],
    /// Reward of the step that led here (0 for the reset frame).
    pub reward: f64,
    /// Clipped action of that step (zeros for the reset frame).
    pub action: [f32; 3],
    /// TCP–target distance, metres.
    pub distance_m: f64,
    /// Success flag.
    pub success: bool,
    /// Collision flag.
    pub collided: bool,
}

/// Writes one episode to an MCAP file.
pub struct McapRecorder {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    tmp_path: PathBuf,
    final_path: PathBuf,
    ch_tf: u16,
    ch_tcp: u16,
    ch_target: u16,
    ch_joints: u16,
    ch_step: u16,
    sequence: u32,
    last_time_ns: u64,
    /// `foxglove.PosesInFrame` channels opened by [`McapRecorder::record_path`], by topic.
    path_channels: Vec<(String, u16)>,
}

fn rec_err(e: mcap::McapError) -> SimError {
    SimError::Record(e.to_string())
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn pose_json(p: &Isometry3<f64>) -> Value {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    json!({"position": {"x": t.x, "y": t.y, "z": t.z},
           "orientation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w}})
}

impl McapRecorder {
    /// Opens `<path>.tmp` for writing and declares the schemas and channels.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, SimError> {
        let final_path = path.as_ref().to_path_buf();
        let mut tmp = final_path.clone().into_os_string();
        tmp.push(".tmp");
        let tmp_path = PathBuf::from(tmp);
        let file = File::create(&tmp_path)?;
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library("m2acd-sim")
            .create(BufWriter::new(file))
            .map_err(rec_err)?;
        let meta = BTreeMap::new();
        let channel = |w: &mut mcap::Writer<BufWriter<File>>,
                       schema: &str,
                       data: &str,
                       topic: &str|
         -> Result<u16, SimError> {
            let sid = w
                .add_schema(schema, "jsonschema", data.as_bytes())
                .map_err(rec_err)?;
            w.add_channel(sid, topic, "json", &meta).map_err(rec_err)
        };
        let ch_tf = channel(
            &mut w,
            "foxglove.FrameTransforms",
            &frame_transforms_schema(),
            "/tf",
        )?;
        let pif = pose_in_frame_schema();
        let ch_tcp = channel(&mut w, "foxglove.PoseInFrame", &pif, "/tcp")?;
        let ch_target = channel(&mut w, "foxglove.PoseInFrame", &pif, "/target")?;
        let ch_joints = channel(
            &mut w,
            "m2acd.JointStates",
            JOINT_STATES_SCHEMA,
            "/joint_states",
        )?;
        let ch_step = channel(&mut w, "m2acd.StepInfo", STEP_INFO_SCHEMA, "/step")?;
        Ok(Self {
            writer: Some(w),
            tmp_path,
            final_path,
            ch_tf,
            ch_tcp,
            ch_target,
            ch_joints,
            ch_step,
            sequence: 0,
            last_time_ns: 0,
            path_channels: Vec::new(),
        })
    }

    fn write(&mut self, channel_id: u16, time_ns: u64, msg: &Value) -> Result<(), SimError> {
        let bytes = serde_json::to_vec(msg).map_err(|e| SimError::Record(e.to_string()))?;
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
            .write_to_known_channel(&header, &bytes)
            .map_err(rec_err)
    }

    /// Records one step.
    pub fn record(&mut self, f: &StepFrame<'_>) -> Result<(), SimError> {
        if !(f.time_s.is_finite() && f.time_s >= 0.0) {
            return Err(SimError::Record(format!("invalid time {}", f.time_s)));
        }
        if f.link_names.len() != f.link_poses.len() || f.joint_names.len() != f.q_rad.len() {
            return Err(SimError::Record("names and values differ in length".into()));
        }
        let ns = (f.time_s * 1e9).round() as u64;
        if ns < self.last_time_ns {
            return Err(SimError::Record("time went backwards".into()));
        }
        self.last_time_ns = ns;
        let ts = stamp(ns);
        let transforms: Vec<Value> = f
            .link_names
            .iter()
            .zip(f.link_poses)
            .map(|(n, p)| {
                let t = p.translation.vector;
                let q = p.rotation.quaternion();
                json!({"timestamp": ts, "parent_frame_id": "base", "child_frame_id": n,
                       "translation": {"x": t.x, "y": t.y, "z": t.z},
                       "rotation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w}})
            })
            .collect();
        self.write(self.ch_tf, ns, &json!({ "transforms": transforms }))?;
        self.write(
            self.ch_tcp,
            ns,
            &json!({"timestamp": ts, "frame_id": "base", "pose": pose_json(&f.tcp)}),
        )?;
        let target = Isometry3::translation(f.target_m[0], f.target_m[1], f.target_m[2]);
        self.write(
            self.ch_target,
            ns,
            &json!({"timestamp": ts, "frame_id": "base", "pose": pose_json(&target)}),
        )?;
        self.write(
            self.ch_joints,
            ns,
            &json!({"timestamp": ts, "name": f.joint_names, "position_rad": f.q_rad,
                    "velocity_rad_s": f.qd_rad_s}),
        )?;
        self.write(
            self.ch_step,
            ns,
            &json!({"timestamp": ts, "step": f.step, "reward": f.reward, "action": f.action,
                    "distance_m": f.distance_m, "success": f.success, "collided": f.collided}),
        )
    }

    /// Records a whole path (e.g. a planned TCP path) as one `foxglove.PosesInFrame` message
    /// on `topic` at `time_s` (not before the last recorded step), positions in metres in the
    /// `base` frame, identity orientations. The channel is opened on first use.
    pub fn record_path(
        &mut self,
        topic: &str,
        time_s: f64,
        points_m: &[[f64; 3]],
    ) -> Result<(), SimError> {
        if !(time_s.is_finite() && time_s >= 0.0)
            || points_m.iter().flatten().any(|v| !v.is_finite())
        {
            return Err(SimError::Record(format!("invalid path at time {time_s}")));
        }
        let ns = (time_s * 1e9).round() as u64;
        if ns < self.last_time_ns {
            return Err(SimError::Record("time went backwards".into()));
        }
        let channel = match self.path_channels.iter().find(|(t, _)| t == topic) {
            Some((_, c)) => *c,
            None => {
                let w = self
                    .writer
                    .as_mut()
                    .ok_or_else(|| SimError::Record("recorder already finished".into()))?;
                let sid = w
                    .add_schema(
                        "foxglove.PosesInFrame",
                        "jsonschema",
                        poses_in_frame_schema().as_bytes(),
                    )
                    .map_err(rec_err)?;
                let c = w
                    .add_channel(sid, topic, "json", &BTreeMap::new())
                    .map_err(rec_err)?;
                self.path_channels.push((topic.to_string(), c));
                c
            }
        };
        self.last_time_ns = ns;
        let poses: Vec<Value> = points_m
            .iter()
            .map(|p| pose_json(&Isometry3::translation(p[0], p[1], p[2])))
            .collect();
        self.write(
            channel,
            ns,
            &json!({"timestamp": stamp(ns), "frame_id": "base", "poses": poses}),
        )
    }

    /// Finishes the file (summary, footer) and renames it onto the requested path.
    pub fn finish(mut self) -> Result<PathBuf, SimError> {
        let mut w = self
            .writer
            .take()
            .ok_or_else(|| SimError::Record("recorder already finished".into()))?;
        w.finish().map_err(rec_err)?;
        drop(w);
        std::fs::rename(&self.tmp_path, &self.final_path)?;
        Ok(self.final_path.clone())
    }
}

impl Drop for McapRecorder {
    fn drop(&mut self) {
        // An unfinished recording leaves no partial file behind under the final name.
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp_path);
        }
    }
}

/// One message read back from a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedMessage {
    /// Channel topic.
    pub topic: String,
    /// Schema name (e.g. `foxglove.FrameTransforms`).
    pub schema: String,
    /// Log time, ns.
    pub log_time_ns: u64,
    /// The JSON payload.
    pub payload: Value,
}

/// Reads every message of an MCAP recording, in file order.
pub fn read_recording(path: impl AsRef<Path>) -> Result<Vec<RecordedMessage>, SimError> {
    let bytes = std::fs::read(path)?;
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).map_err(rec_err)? {
        let m = m.map_err(rec_err)?;
        let payload: Value =
            serde_json::from_slice(&m.data).map_err(|e| SimError::Record(e.to_string()))?;
        out.push(RecordedMessage {
            topic: m.channel.topic.clone(),
            schema: m
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            log_time_ns: m.log_time,
            payload,
        });
    }
    Ok(out)
}
