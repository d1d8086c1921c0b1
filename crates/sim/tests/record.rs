//! MCAP recordings: round trip through the reader, byte-identical repeats, Foxglove schemas.

use m2acd_sim::{read_recording, McapRecorder, ReachTask, StepFrame, TaskConfig};

fn record_episode(path: &std::path::Path, seed: u64) -> usize {
    let mut task = ReachTask::new(TaskConfig::default()).unwrap();
    task.reset(seed).unwrap();
    let mut rec = McapRecorder::create(path).unwrap();
    let links: Vec<String> = task.robot().link_names().to_vec();
    let joints: Vec<String> = task.robot().joint_names().to_vec();
    let mut frames = 0;
    let mut write = |task: &ReachTask, reward: f64, action: [f32; 3], step: u32| {
        let poses = task.link_poses();
        rec.record(&StepFrame {
            time_s: task.time_s(),
            step,
            link_names: &links,
            link_poses: &poses,
            tcp: task.tcp_pose(),
            target_m: task.target_m(),
            joint_names: &joints,
            q_rad: task.joint_positions_rad(),
            qd_rad_s: task.joint_velocities_rad_s(),
            reward,
            action,
            distance_m: task.distance_m(),
            success: task.last_info().success,
            collided: task.last_info().collided,
        })
        .unwrap();
    };
    write(&task, 0.0, [0.0; 3], 0);
    frames += 1;
    for k in 1..=10u32 {
        let a = [0.5, -0.25, 0.1];
        let out = task.step(a).unwrap();
        write(&task, out.reward as f64, a, k);
        frames += 1;
    }

    let p = rec.finish().unwrap();
    assert_eq!(p, path);
    frames
}

#[test]
fn recording_round_trips_and_repeats_byte_identically() {
    let dir = std::env::temp_dir().join(format!("m2acd-sim-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = dir.join("a.mcap");
    let b = dir.join("b.mcap");
    let frames = record_episode(&a, 5);
    record_episode(&b, 5);
    assert!(!dir.join("a.mcap.tmp").exists(), "temp file renamed away");
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "byte-identical"
    );

    let msgs = read_recording(&a).unwrap();
    assert_eq!(msgs.len(), frames * 5);
    let tf: Vec<_> = msgs.iter().filter(|m| m.topic == "/tf").collect();
    assert_eq!(tf.len(), frames);
    assert_eq!(tf[0].schema, "foxglove.FrameTransforms");
    let transforms = tf[3].payload["transforms"].as_array().unwrap();
    assert_eq!(transforms.len(), 10, "base_link, link1..7, flange, tcp");
    assert_eq!(transforms[9]["child_frame_id"], "tcp");
    assert_eq!(transforms[9]["parent_frame_id"], "base");
    // log time = simulation time (16 ms per step)
    assert_eq!(tf[3].log_time_ns, 48_000_000);
    let tcp: Vec<_> = msgs.iter().filter(|m| m.topic == "/tcp").collect();
    assert_eq!(tcp[0].schema, "foxglove.PoseInFrame");
    assert_eq!(tcp[0].payload["frame_id"], "base");
    let step: Vec<_> = msgs.iter().filter(|m| m.topic == "/step").collect();
    assert_eq!(step[2].payload["action"][0].as_f64().unwrap(), 0.5);
    let js: Vec<_> = msgs.iter().filter(|m| m.topic == "/joint_states").collect();
    assert_eq!(js[1].payload["position_rad"].as_array().unwrap().len(), 7);
    // the tcp pose in the tf message agrees with /tcp
    let x_tf = transforms[9]["translation"]["x"].as_f64().unwrap();
    let x_tcp = tcp[3].payload["pose"]["position"]["x"].as_f64().unwrap();
    assert!((x_tf - x_tcp).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unfinished_recording_leaves_no_file() {
    let dir = std::env::temp_dir().join(format!("m2acd-sim-rec2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("x.mcap");
    let rec = McapRecorder::create(&p).unwrap();
    drop(rec);
    assert!(!p.exists());
    assert!(!dir.join("x.mcap.tmp").exists());
    assert!(read_recording(&p).is_err());
    std::fs::remove_dir_all(&dir).ok();
}
