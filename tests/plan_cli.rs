//! `m2acd plan` / `m2acd replay` end to end, through the binary: the paper's Fig. 10 task,
//! byte-identical repeats, 200 random tasks with the embedded policy, and every bad input
//! the issue lists (one-line message, exit code 2, no partial files).
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use m2acd::plan::{start_episode, PlanError, PlanRequest, Smoothing, TrajectoryLimits};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const BIN: &str = env!("CARGO_BIN_EXE_m2acd");
const PAPER_START: [&str; 3] = ["0.544768059", "0.022876087", "0.47057345"];
const PAPER_TARGET: [&str; 3] = ["0.646975827", "0.026603052", "0.04075532"];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("m2acd-plan-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("binary runs")
}

fn plan_args<'a>(start: &[&'a str], target: &[&'a str], out: &'a str) -> Vec<&'a str> {
    let mut v = vec!["plan", "--start"];
    v.extend(start);
    v.push("--target");
    v.extend(target);
    v.extend(["--out", out, "--json"]);
    v
}

fn json_of(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "m2acd failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn paper_fig10_task_succeeds_and_writes_every_file() {
    let dir = scratch("fig10");
    let out = dir.join("out");
    let mcap = dir.join("episode.mcap");
    let mut args = plan_args(&PAPER_START, &PAPER_TARGET, out.to_str().unwrap());
    args.extend(["--mcap", mcap.to_str().unwrap()]);
    let v = json_of(&run(&args));
    assert_eq!(v["success"], true, "{v}");
    for key in [
        "steps",
        "final_error_m",
        "path_length_m",
        "g1_raw",
        "g1_smoothed",
        "max_joint_speed_rad_s",
        "planning_time_s",
    ] {
        assert!(v[key].is_number(), "{key} missing in {v}");
    }
    assert!(v["final_error_m"].as_f64().unwrap() <= 0.01);
    // The smoothing is real: the smoothed path turns less than the raw one.
    assert!(v["g1_smoothed"].as_f64().unwrap() < v["g1_raw"].as_f64().unwrap());
    assert_eq!(
        files_in(&out),
        ["joint_trajectory.csv", "tcp_raw.csv", "tcp_smoothed.csv"]
    );
    assert!(mcap.exists());
    let traj = std::fs::read_to_string(out.join("joint_trajectory.csv")).unwrap();
    let header = traj.lines().next().unwrap();
    assert!(header.starts_with("time_s,q1_rad,") && header.ends_with(",qd7_rad_s"));
    // The joint trajectory respects the SCR3's 90°/s, measured by finite differences of the
    // written joint angles (not the planner's own `max_joint_speed_rad_s`, which it clamps).
    let rows: Vec<Vec<f64>> = traj
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|s| s.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 10);
    let mut fd_max = 0.0_f64;
    for w in rows.windows(2) {
        let dt = w[1][0] - w[0][0];
        assert!(dt > 0.0, "time does not increase");
        for (a, b) in w[0][1..8].iter().zip(&w[1][1..8]) {
            fd_max = fd_max.max((b - a).abs() / dt);
        }
    }
    assert!(
        fd_max <= std::f64::consts::FRAC_PI_2 * (1.0 + 1e-6),
        "joint speed {fd_max} rad/s"
    );
    let reported = v["max_joint_speed_rad_s"].as_f64().unwrap();
    assert!(
        fd_max <= reported * (1.0 + 1e-3) + 1e-9,
        "report {reported} under the measured {fd_max}"
    );
    // The trajectory ends at the target: FK of the last row.
    let last: Vec<f64> = traj
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    let tcp = m2acd_kinematics::Robot::scr3()
        .fk(&last[1..8])
        .unwrap()
        .translation
        .vector;
    let target: Vec<f64> = PAPER_TARGET.iter().map(|s| s.parse().unwrap()).collect();
    assert!((tcp - nalgebra::Vector3::from_column_slice(&target)).norm() < 1e-6);
}

#[test]
fn same_command_twice_gives_byte_identical_files() {
    let dir = scratch("determinism");
    let mut listing = Vec::new();
    for run_id in ["a", "b"] {
        let out = dir.join(run_id);
        let mcap = dir.join(format!("{run_id}.mcap"));
        let mut args = plan_args(&PAPER_START, &PAPER_TARGET, out.to_str().unwrap());
        args.extend(["--mcap", mcap.to_str().unwrap(), "--format", "json"]);
        json_of(&run(&args));
        listing.push(files_in(&out));
    }
    assert_eq!(listing[0], listing[1]);
    for name in &listing[0] {
        let a = std::fs::read(dir.join("a").join(name)).unwrap();
        let b = std::fs::read(dir.join("b").join(name)).unwrap();
        assert!(a == b, "{name} differs between two identical runs");
    }
    assert_eq!(
        std::fs::read(dir.join("a.mcap")).unwrap(),
        std::fs::read(dir.join("b.mcap")).unwrap()
    );
}

#[test]
fn replay_writes_the_same_output_set() {
    let dir = scratch("replay");
    let out = dir.join("out");
    let v = json_of(&run(&[
        "replay",
        "--seed",
        "7",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert!(v["steps"].as_u64().unwrap() >= 1);
    assert_eq!(
        files_in(&out),
        ["joint_trajectory.csv", "tcp_raw.csv", "tcp_smoothed.csv"]
    );
}

/// 200 random start/target pairs inside the training region, 5–40 cm apart, both reachable
/// with the suction cup pointing down (pairs the planner refuses as unreachable are redrawn;
/// the refusals are counted and reported).
#[test]
fn embedded_policy_succeeds_on_random_tasks() {
    let dir = scratch("random");
    let policy = m2acd::default_policy().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let (lo, hi) = ([0.3, -0.35, 0.04], [0.7, 0.35, 0.55]);
    let (mut successes, mut refused) = (0, 0);
    let mut failures = Vec::new();
    let n = 200;
    let draw = |rng: &mut ChaCha8Rng| -> [f64; 3] {
        std::array::from_fn(|k| rng.random_range(lo[k]..hi[k]))
    };
    for i in 0..n {
        let (start, target) = loop {
            let (s, t) = (draw(&mut rng), draw(&mut rng));
            let d = ((s[0] - t[0]).powi(2) + (s[1] - t[1]).powi(2) + (s[2] - t[2]).powi(2)).sqrt();
            if !(0.05..=0.4).contains(&d) {
                continue;
            }
            let request = PlanRequest {
                start_m: s,
                start_rpy_rad: None,
                target_m: t,
                smoothing: Smoothing::default(),
                limits: TrajectoryLimits::default(),
            };
            match start_episode(&policy, &request) {
                Ok(_) => break (s, t),
                Err(PlanError::StartUnreachable { .. } | PlanError::TargetUnreachable { .. }) => {
                    refused += 1
                }
                Err(e) => panic!("unexpected refusal of {s:?} -> {t:?}: {e}"),
            }
        };
        let s: Vec<String> = start.iter().map(|v| v.to_string()).collect();
        let t: Vec<String> = target.iter().map(|v| v.to_string()).collect();
        let out = dir.join(format!("run{i}"));
        let mut args = plan_args(
            &s.iter().map(String::as_str).collect::<Vec<_>>(),
            &t.iter().map(String::as_str).collect::<Vec<_>>(),
            out.to_str().unwrap(),
        );
        // The policy alone (no fallback), its plan checked against the table.
        args.extend(["--planner", "policy"]);
        let o = run(&args);
        if o.status.success() && json_of(&o)["success"] == true {
            successes += 1;
        } else {
            failures.push((
                start,
                target,
                String::from_utf8_lossy(&o.stderr).into_owned(),
            ));
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    let rate = successes as f64 / n as f64;
    println!(
        "embedded policy: {successes}/{n} random tasks reached ({:.1}%); {refused} drawn pairs refused as unreachable",
        rate * 100.0
    );
    assert!(rate >= 0.95, "success rate {rate}; failures: {failures:?}");
}

fn assert_clean_failure(args: &[&str], out_dir: &Path, needle: &str) -> String {
    let o = run(args);
    assert_eq!(o.status.code(), Some(2), "args {args:?}: {o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.contains(needle), "{needle:?} not in {err:?}");
    assert!(
        files_in(out_dir).is_empty(),
        "partial output left: {:?}",
        files_in(out_dir)
    );
    err.into_owned()
}

#[test]
fn bad_input_is_one_line_exit_2_and_no_files() {
    let dir = scratch("bad");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    // Outside the policy's workspace and out of reach: `auto` tries RRT-Connect, whose IK
    // finds no goal configuration; the policy alone refuses the workspace.
    let err = assert_clean_failure(
        &plan_args(&PAPER_START, &["3.0", "0.0", "0.3"], o),
        &out,
        "goal pose is unreachable: best IK attempt has position error ",
    );
    // Metres as people write them ("2.286 m"), not "2.286e0 m".
    assert!(!err.contains("e0 m"), "{err}");
    let mut policy_only = plan_args(&PAPER_START, &["3.0", "0.0", "0.3"], o);
    policy_only.extend(["--planner", "policy"]);
    assert_clean_failure(&policy_only, &out, "outside the workspace");
    let mut bad_planner = plan_args(&PAPER_START, &PAPER_TARGET, o);
    bad_planner.extend(["--planner", "astar"]);
    assert_clean_failure(&bad_planner, &out, "expected \"auto\"");
    let mut bad_timing = plan_args(&PAPER_START, &PAPER_TARGET, o);
    bad_timing.extend(["--policy-timing", "fast"]);
    assert_clean_failure(
        &bad_timing,
        &out,
        "expected \"tcp\", \"joint\" or \"simplified\"",
    );
    let mut no_attempt = plan_args(&PAPER_START, &PAPER_TARGET, o);
    no_attempt.extend(["--policy-attempts", "0"]);
    assert_clean_failure(&no_attempt, &out, "--policy-attempts: at least 1");
    let mut too_many = plan_args(&PAPER_START, &PAPER_TARGET, o);
    too_many.extend(["--policy-attempts", "100000"]);
    assert_clean_failure(&too_many, &out, "--policy-attempts: at most 64, got 100000");
    let mut no_scene = plan_args(&PAPER_START, &PAPER_TARGET, o);
    no_scene.extend(["--scene", "/no/such/scene.json"]);
    assert_clean_failure(&no_scene, &out, "/no/such/scene.json");
    // Start and target the same point: nothing to plan, with either planner.
    for planner in ["auto", "policy", "rrt-connect"] {
        let mut same = plan_args(&PAPER_START, &PAPER_START, o);
        same.extend(["--planner", planner]);
        assert_clean_failure(&same, &out, "the same point");
    }
    // Inside the workspace box but out of the arm's reach.
    assert_clean_failure(
        &plan_args(&PAPER_START, &["0.85", "0.85", "0.05"], o),
        &out,
        "unreachable",
    );
    assert_clean_failure(
        &plan_args(&["0.85", "-0.85", "0.05"], &PAPER_TARGET, o),
        &out,
        "start pose is unreachable",
    );
    // Usage errors are one line too (clap's first, without its usage block): not a number,
    // too few values, a flag taken for a value, a negative count.
    let (paper_start, paper_target) = (PAPER_START.to_vec(), PAPER_TARGET.to_vec());
    for (args, needle) in [
        (
            vec![
                "--start", "0.5", "abc", "0.4", "--target", "0.6", "0", "0.1",
            ],
            "invalid value 'abc'",
        ),
        (
            vec!["--start", "0.5", "0.1", "--target", "0.6", "0", "0.1"],
            "3 values required for '--start",
        ),
        (
            vec!["--max-speed", "--json"],
            "a value is required for '--max-speed",
        ),
        (
            vec!["--keypoints", "-3"],
            "invalid value '-3' for '--keypoints",
        ),
        (vec!["--frobnicate"], "unexpected argument '--frobnicate'"),
    ] {
        let mut full = vec!["plan", "--out", o];
        if !args.contains(&"--start") {
            full.push("--start");
            full.extend(&paper_start);
            full.push("--target");
            full.extend(&paper_target);
        }
        full.extend(args);
        assert_clean_failure(&full, &out, needle);
    }
    // Missing and corrupt policies.
    let mut args = plan_args(&PAPER_START, &PAPER_TARGET, o);
    let missing = dir.join("no-such-policy");
    args.extend(["--policy", missing.to_str().unwrap()]);
    assert_clean_failure(&args, &out, "cannot read policy file");
    let corrupt = dir.join("corrupt");
    std::fs::create_dir_all(&corrupt).unwrap();
    std::fs::write(
        corrupt.join("policy.json"),
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/default/policy.json"))
            .unwrap(),
    )
    .unwrap();
    std::fs::write(
        corrupt.join("policy.safetensors"),
        b"\x08\0\0\0\0\0\0\0{garbage",
    )
    .unwrap();
    let mut args = plan_args(&PAPER_START, &PAPER_TARGET, o);
    args.extend(["--policy", corrupt.to_str().unwrap()]);
    assert_clean_failure(&args, &out, "policy.safetensors is invalid");
    // A policy for another robot.
    let other = dir.join("other-robot");
    std::fs::create_dir_all(&other).unwrap();
    let json = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/default/policy.json"),
    )
    .unwrap()
    .replacen("\"robot\": \"scr3\"", "\"robot\": \"panda\"", 1)
    .replacen("\"robot\":\"scr3\"", "\"robot\":\"panda\"", 1);
    std::fs::write(other.join("policy.json"), json).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/default/policy.safetensors"),
        other.join("policy.safetensors"),
    )
    .unwrap();
    let mut args = plan_args(&PAPER_START, &PAPER_TARGET, o);
    args.extend(["--policy", other.to_str().unwrap()]);
    assert_clean_failure(&args, &out, "trained for robot");
    // Action bounds the wrong way round (a clamp panicked on them).
    let swapped = dir.join("swapped-bounds");
    std::fs::create_dir_all(&swapped).unwrap();
    let mut meta: serde_json::Value = serde_json::from_slice(
        &std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/default/policy.json"))
            .unwrap(),
    )
    .unwrap();
    meta["action"]["low"] = 1.0.into();
    meta["action"]["high"] = (-1.0).into();
    std::fs::write(swapped.join("policy.json"), meta.to_string()).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/default/policy.safetensors"),
        swapped.join("policy.safetensors"),
    )
    .unwrap();
    for planner in ["auto", "policy"] {
        let mut args = plan_args(&PAPER_START, &PAPER_TARGET, o);
        args.extend(["--policy", swapped.to_str().unwrap(), "--planner", planner]);
        assert_clean_failure(&args, &out, "low < high");
    }
    // A time limit that cannot work, though the policy alone would not use it.
    for limit in ["--time-limit=-5", "--time-limit=0", "--time-limit=nan"] {
        let mut args = plan_args(&PAPER_START, &PAPER_TARGET, o);
        args.push(limit);
        assert_clean_failure(&args, &out, "--time-limit must be");
    }
}

/// `--format ros2-yaml` writes the joint trajectory as a FollowJointTrajectory goal whose
/// numbers are the CSV's, bit for bit (the Python tests parse it with PyYAML and rosbags).
#[test]
fn ros2_yaml_goal_has_the_csv_numbers() {
    let dir = scratch("ros2yaml");
    let (csv_dir, yaml_dir) = (dir.join("csv"), dir.join("yaml"));
    json_of(&run(&plan_args(
        &PAPER_START,
        &PAPER_TARGET,
        csv_dir.to_str().unwrap(),
    )));
    let mut args = plan_args(&PAPER_START, &PAPER_TARGET, yaml_dir.to_str().unwrap());
    args.extend(["--format", "ros2-yaml"]);
    json_of(&run(&args));
    assert_eq!(
        files_in(&yaml_dir),
        ["joint_trajectory.yaml", "tcp_raw.csv", "tcp_smoothed.csv"]
    );
    let yaml = std::fs::read_to_string(yaml_dir.join("joint_trajectory.yaml")).unwrap();
    assert!(yaml.contains(
        "joint_names: ['joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6', 'joint7']"
    ));
    let csv = std::fs::read_to_string(csv_dir.join("joint_trajectory.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let positions: Vec<Vec<f64>> = yaml
        .lines()
        .filter_map(|l| l.strip_prefix("  - positions: ["))
        .map(|l| {
            l.trim_end_matches(']')
                .split(", ")
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(positions.len(), rows.len());
    for (p, r) in positions.iter().zip(&rows) {
        assert_eq!(p.as_slice(), &r[1..8]);
    }
}

/// An `--mcap` path that cannot be written (a missing directory, a directory, a name ending
/// in `/`) is one line, exit 2, and neither the recording nor the trajectory files are left.
#[test]
fn unwritable_mcap_path_is_a_clean_error() {
    let dir = scratch("badmcap");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let missing = dir.join("no-such-dir").join("x.mcap");
    let trailing = format!("{}/", dir.join("plan.mcap").display());
    let existing_dir = dir.join("a-dir");
    std::fs::create_dir_all(&existing_dir).unwrap();
    for (mcap, needle) in [
        (missing.to_str().unwrap(), "cannot record"),
        (trailing.as_str(), "not a file name"),
        (existing_dir.to_str().unwrap(), "is a directory"),
    ] {
        for profile in ["ros2", "json"] {
            let mut args = plan_args(&PAPER_START, &PAPER_TARGET, o);
            args.extend(["--mcap", mcap, "--mcap-profile", profile]);
            assert_clean_failure(&args, &out, needle);
        }
    }
    // The output folder the command created is removed again: nothing is left of it.
    assert_eq!(files_in(&dir), ["a-dir"]);
    assert!(files_in(&existing_dir).is_empty());
}

/// An output that cannot be renamed into place is refused before any file is: one of the
/// output names taken by a directory left the other files behind, an `--mcap` naming one of
/// the CSV files wrote MCAP bytes into it, and a symbolic link (or, as root, a device such
/// as `/dev/null`) was replaced by a regular file.
#[test]
fn outputs_that_cannot_be_renamed_into_place_leave_nothing() {
    let dir = scratch("refused");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    std::fs::create_dir_all(out.join("tcp_smoothed.csv").join("x")).unwrap();
    let args = plan_args(&PAPER_START, &PAPER_TARGET, o);
    let r = run(&args);
    assert_eq!(r.status.code(), Some(2), "{r:?}");
    assert!(String::from_utf8_lossy(&r.stderr).contains("is not a regular file"));
    assert_eq!(files_in(&out), ["tcp_smoothed.csv"]);
    std::fs::remove_dir_all(&out).unwrap();

    let csv = out.join("joint_trajectory.csv");
    let mut args = plan_args(&PAPER_START, &PAPER_TARGET, o);
    args.extend(["--mcap", csv.to_str().unwrap()]);
    assert_clean_failure(&args, &out, "also another output");

    let target = dir.join("target.txt");
    std::fs::write(&target, "keep").unwrap();
    let link = dir.join("link.mcap");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let mut args = plan_args(&PAPER_START, &PAPER_TARGET, o);
    args.extend(["--mcap", link.to_str().unwrap()]);
    assert_clean_failure(&args, &out, "is not a regular file");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
}

/// The JSON channels stay available behind `--mcap-profile json`, deterministic as well.
#[test]
fn json_profile_still_records_the_foxglove_channels() {
    let dir = scratch("jsonprofile");
    for run_id in ["a", "b"] {
        let mcap = dir.join(format!("{run_id}.mcap"));
        let out = dir.join(run_id);
        let mut args = plan_args(&PAPER_START, &PAPER_TARGET, out.to_str().unwrap());
        args.extend(["--mcap", mcap.to_str().unwrap(), "--mcap-profile", "json"]);
        json_of(&run(&args));
    }
    let a = std::fs::read(dir.join("a.mcap")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("b.mcap")).unwrap());
    let msgs = m2acd_sim::read_recording(dir.join("a.mcap")).unwrap();
    assert!(msgs.iter().any(|m| m.schema == "foxglove.FrameTransforms"));
    assert!(msgs.iter().any(|m| m.topic == "/smoothed_path"));
}

/// The default recording is a ROS 2 bag with every topic of the issue.
#[test]
fn default_recording_is_a_ros2_bag() {
    let dir = scratch("ros2bag");
    let mcap = dir.join("plan.mcap");
    let out = dir.join("out");
    let mut args = plan_args(&PAPER_START, &PAPER_TARGET, out.to_str().unwrap());
    args.extend(["--mcap", mcap.to_str().unwrap()]);
    json_of(&run(&args));
    let msgs = m2acd_sim::read_ros2_recording(&mcap).unwrap();
    let mut topics: Vec<(&str, &str)> = msgs
        .iter()
        .map(|m| (m.topic.as_str(), m.schema_name.as_str()))
        .collect();
    topics.sort();
    topics.dedup();
    assert_eq!(
        topics,
        [
            ("/joint_states", "sensor_msgs/msg/JointState"),
            (
                "/m2acd/joint_trajectory",
                "trajectory_msgs/msg/JointTrajectory"
            ),
            ("/m2acd/markers", "visualization_msgs/msg/MarkerArray"),
            ("/m2acd/rollout/joint_states", "sensor_msgs/msg/JointState"),
            ("/robot_description", "std_msgs/msg/String"),
            ("/tf", "tf2_msgs/msg/TFMessage"),
            ("/tf_static", "tf2_msgs/msg/TFMessage"),
        ]
    );
    assert!(msgs
        .iter()
        .all(|m| m.message_encoding == "cdr" && m.schema_encoding == "ros2msg"));
    // written in time order
    assert!(msgs
        .windows(2)
        .all(|w| w[0].log_time_ns <= w[1].log_time_ns));
}
