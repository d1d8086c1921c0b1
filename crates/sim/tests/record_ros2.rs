//! ROS 2 recordings: CDR bytes against the spec, round trip of an env episode through the
//! reader and `from_cdr`, byte-identical repeats, /tf + /tf_static reproduce the link poses,
//! bad paths fail cleanly. (The Python tests decode the same files with `rosbags` and
//! `mcap-ros2-support`, and compare the schema texts with `rosbags`' definitions.)

use m2acd_sim::record::ros2_msgs::{
    from_cdr, schema_text, JointState, MarkerArray, MsgType, StringMsg, TfMessage, Time,
};
use m2acd_sim::{read_ros2_recording, ReachTask, Ros2EpisodeRecorder, TaskConfig};
use m2acd_sim::{BoxObstacle, Ros2Recorder};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::collections::HashMap;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("m2acd-sim-ros2-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Records seed `seed` for 10 steps; returns the link poses and joint angles of every frame.
fn record_episode(path: &std::path::Path, seed: u64) -> Vec<(Vec<Isometry3<f64>>, Vec<f64>)> {
    let config = TaskConfig {
        obstacles: vec![BoxObstacle {
            center_m: [-0.4, 0.4, 0.1],
            half_extents_m: [0.05, 0.04, 0.1],
        }],
        ..TaskConfig::default()
    };
    let mut task = ReachTask::new(config).unwrap();
    task.reset(seed).unwrap();
    let mut rec = Ros2EpisodeRecorder::create(path, &task).unwrap();
    let mut frames = Vec::new();
    rec.record(&task).unwrap();
    frames.push((task.link_poses(), task.joint_positions_rad().to_vec()));
    for _ in 0..10 {
        task.step([0.5, -0.25, 0.1]).unwrap();
        rec.record(&task).unwrap();
        frames.push((task.link_poses(), task.joint_positions_rad().to_vec()));
    }
    assert_eq!(rec.finish().unwrap(), path);
    frames
}

#[test]
fn cdr_payload_matches_the_spec_by_hand() {
    // CDR_LE header, then a string: u32 length with the NUL, the bytes, the NUL.
    let bytes = m2acd_sim::record::ros2_msgs::to_cdr(&StringMsg { data: "ab".into() }).unwrap();
    assert_eq!(bytes, [0, 1, 0, 0, 3, 0, 0, 0, b'a', b'b', 0]);
    // A header (i32 sec, u32 nanosec, string) then a sequence of f64 aligned to 8 after the
    // encapsulation header.
    let js = JointState {
        header: m2acd_sim::record::ros2_msgs::Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: String::new(),
        },
        name: vec![],
        position: vec![0.5],
        velocity: vec![],
        effort: vec![],
    };
    let b = m2acd_sim::record::ros2_msgs::to_cdr(&js).unwrap();
    let mut want = vec![0u8, 1, 0, 0];
    want.extend([1, 0, 0, 0, 2, 0, 0, 0]); // stamp
    want.extend([1, 0, 0, 0, 0]); // "" (length 1: the NUL)
    want.extend([0, 0, 0]); // pad to 4
    want.extend([0, 0, 0, 0]); // name: []
    want.extend([1, 0, 0, 0]); // position: length 1
    want.extend(0.5f64.to_le_bytes()); // at offset 24, aligned to 8
    want.extend([0, 0, 0, 0, 0, 0, 0, 0]); // velocity, effort: []
    assert_eq!(b, want);
    assert_eq!(from_cdr::<JointState>(&b).unwrap(), js);
}

#[test]
fn schema_texts_have_the_registry_layout() {
    let s = schema_text(MsgType::JointState);
    let sep = format!("\n{}\nMSG: ", "=".repeat(80));
    assert!(s.starts_with("std_msgs/Header header\nstring[] name\n"));
    assert_eq!(s.matches(&sep).count(), 2, "Header and Time: {s}");
    assert!(s.contains(&format!("{sep}std_msgs/Header\n")));
    assert!(s.ends_with("MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"));
    // each dependency once, even when used twice (Marker uses Header directly and in
    // CompressedImage)
    let m = schema_text(MsgType::MarkerArray);
    assert_eq!(m.matches("MSG: std_msgs/Header\n").count(), 1);
    assert_eq!(m.matches("MSG: ").count(), 12);
}

#[test]
fn episode_round_trips_and_repeats_byte_identically() {
    let dir = scratch("episode");
    let a = dir.join("a.mcap");
    let b = dir.join("b.mcap");
    let frames = record_episode(&a, 5);
    record_episode(&b, 5);
    assert!(!dir.join("a.mcap.tmp").exists());
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());

    let msgs = read_ros2_recording(&a).unwrap();
    let mut by_topic: HashMap<&str, Vec<_>> = HashMap::new();
    for m in &msgs {
        assert_eq!(m.schema_encoding, "ros2msg");
        assert_eq!(m.message_encoding, "cdr");
        assert!(m.metadata["offered_qos_profiles"].contains("durability"));
        by_topic.entry(m.topic.as_str()).or_default().push(m);
    }
    let urdf = &by_topic["/robot_description"];
    assert_eq!(urdf.len(), 1);
    assert_eq!(urdf[0].schema_name, "std_msgs/msg/String");
    assert!(urdf[0].metadata["offered_qos_profiles"].contains("durability: 1"));
    let s: StringMsg = from_cdr(&urdf[0].data).unwrap();
    assert!(s.data.contains("<robot name=\"scr3\""));

    let js = &by_topic["/joint_states"];
    assert_eq!(js.len(), frames.len());
    for (m, (_, q)) in js.iter().zip(&frames) {
        let j: JointState = from_cdr(&m.data).unwrap();
        assert_eq!(&j.position, q, "bit-exact joint angles");
        assert_eq!(j.name.len(), 7);
    }
    assert_eq!(js[3].log_time_ns, 48_000_000, "16 ms per step");

    // /tf_static (once) + /tf compose back to base → tcp of every frame
    let st = &by_topic["/tf_static"];
    assert_eq!(st.len(), 1);
    let fixed: TfMessage = from_cdr(&st[0].data).unwrap();
    let names: Vec<_> = fixed.transforms.iter().map(|t| &t.child_frame_id).collect();
    assert_eq!(names, ["flange", "tcp"]);
    let tf = &by_topic["/tf"];
    assert_eq!(tf.len(), frames.len());
    for (m, (poses, _)) in tf.iter().zip(&frames) {
        let moving: TfMessage = from_cdr(&m.data).unwrap();
        assert_eq!(moving.transforms.len(), 7);
        assert_eq!(moving.transforms[0].header.frame_id, "base_link");
        let mut chain: HashMap<String, (String, Isometry3<f64>)> = HashMap::new();
        for t in moving.transforms.iter().chain(&fixed.transforms) {
            let tr = &t.transform;
            let iso = Isometry3::from_parts(
                Translation3::new(tr.translation.x, tr.translation.y, tr.translation.z),
                UnitQuaternion::from_quaternion(Quaternion::new(
                    tr.rotation.w,
                    tr.rotation.x,
                    tr.rotation.y,
                    tr.rotation.z,
                )),
            );
            chain.insert(t.child_frame_id.clone(), (t.header.frame_id.clone(), iso));
        }
        let mut frame = "tcp".to_string();
        let mut pose = Isometry3::identity();
        while let Some((parent, iso)) = chain.get(&frame) {
            pose = iso * pose;
            frame = parent.clone();
        }
        assert_eq!(frame, "base_link");
        let want = poses.last().unwrap();
        assert!((pose.translation.vector - want.translation.vector).norm() < 1e-12);
        assert!(pose.rotation.angle_to(&want.rotation) < 1e-9);
    }

    // markers: first obstacle + target, at the end the TCP path as well
    let mk = &by_topic["/m2acd/markers"];
    assert_eq!(mk.len(), 2);
    let first: MarkerArray = from_cdr(&mk[0].data).unwrap();
    let last: MarkerArray = from_cdr(&mk[1].data).unwrap();
    let ns: Vec<_> = first.markers.iter().map(|m| m.ns.as_str()).collect();
    assert_eq!(ns, ["obstacles", "target"]);
    assert_eq!(first.markers[0].scale.x, 0.1);
    assert_eq!(first.markers[0].pose.position.z, 0.1);
    assert_eq!(first.markers[0].header.frame_id, "base_link");
    let path = last.markers.iter().find(|m| m.ns == "tcp").unwrap();
    assert_eq!(path.points.len(), frames.len());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_paths_fail_and_leave_no_file() {
    let dir = scratch("bad");
    let task = ReachTask::new(TaskConfig::default()).unwrap();
    let missing = dir.join("no-such-dir").join("x.mcap");
    assert!(Ros2EpisodeRecorder::create(&missing, &task).is_err());
    assert!(!dir.join("no-such-dir").exists());
    // an unfinished recording removes its temporary file
    let p = dir.join("x.mcap");
    let robot = task.robot();
    let fixed = robot.link_is_fixed();
    let rec = Ros2Recorder::create(&p, &m2acd_sim::RobotModel::new(robot, &fixed)).unwrap();
    assert!(dir.join("x.mcap.tmp").exists());
    drop(rec);
    assert!(!p.exists() && !dir.join("x.mcap.tmp").exists());
    // bad samples are errors, not panics
    let mut rec = Ros2Recorder::create(&p, &m2acd_sim::RobotModel::new(robot, &fixed)).unwrap();
    let q = [0.0; 7];
    let bad = m2acd_sim::JointSampleRef {
        time_s: -1.0,
        q_rad: &q,
        qd_rad_s: &q,
    };
    assert!(rec.joint_state("/joint_states", &bad).is_err());
    let short = m2acd_sim::JointSampleRef {
        time_s: 0.0,
        q_rad: &q[..3],
        qd_rad_s: &q,
    };
    assert!(rec.joint_state("/joint_states", &short).is_err());
    assert!(rec.link_poses(0.0, &[Isometry3::identity()]).is_err());
    drop(rec);
    assert!(!p.exists());
    std::fs::remove_dir_all(&dir).ok();
}
