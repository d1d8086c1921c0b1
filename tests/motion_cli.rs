//! `m2acd motion-plan`, `m2acd bench-mbm` and `m2acd plan --scene` through the binary: the
//! files and JSON fields, every bad input of the issue (exit 2, one line naming the problem,
//! no files), a search out of time (exit 3), and the fallback of `plan --scene`.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{largest_jerk, trajectory_rows};

const BIN: &str = env!("CARGO_BIN_EXE_m2acd");

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mbm")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("m2acd-motion-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("binary runs")
}

fn files_in(dir: &Path) -> Vec<String> {
    match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    }
}

/// `motion-plan` for the spherized Panda on MBM problem `family` `k`, plus `extra`.
fn panda_args(family: &str, k: usize, out: &Path, extra: &[&str]) -> Vec<String> {
    let d = data();
    let dir = d.join("problems").join(format!("{family}_panda"));
    let mut v: Vec<String> = [
        "motion-plan",
        "--robot",
        d.join("robot/panda_spherized.urdf").to_str().unwrap(),
        "--tip",
        "panda_link8",
        "--srdf",
        d.join("robot/panda.srdf").to_str().unwrap(),
        "--scene",
        dir.join(format!("scene{k:04}.yaml")).to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if !extra.contains(&"--start") {
        v.push("--request".into());
        v.push(
            dir.join(format!("request{k:04}.yaml"))
                .display()
                .to_string(),
        );
    }
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn run_s(args: &[String]) -> Output {
    run(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

fn assert_fails(args: &[String], code: i32, needle: &str, out: &Path) {
    let o = run_s(args);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.contains(needle), "{needle:?} not in {err:?}");
    assert!(files_in(out).is_empty(), "files left: {:?}", files_in(out));
}

#[test]
fn motion_plan_writes_the_path_and_the_trajectory() {
    let dir = scratch("ok");
    let out = dir.join("out");
    let o = run_s(&panda_args(
        "bookshelf_small",
        1,
        &out,
        &["--json", "--seed", "3"],
    ));
    assert!(o.status.success(), "{o:?}");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "success",
        "planning_time_s",
        "simplify_time_s",
        "timing_time_s",
        "waypoints",
        "path_length_rad",
        "duration_s",
        "min_clearance_m",
        "files",
        "planner",
        "attempts",
    ] {
        assert!(j.get(key).is_some(), "{key} missing in {j}");
    }
    assert_eq!(j["success"], true);
    assert_eq!(j["attempts"], 1);
    assert!(j["min_clearance_m"].as_f64().unwrap() > 0.0);
    let path = std::fs::read_to_string(out.join("joint_path.csv")).unwrap();
    let header = path.lines().next().unwrap();
    assert!(header.starts_with("panda_joint1,panda_joint2"), "{header}");
    assert_eq!(
        path.lines().count() - 1,
        j["waypoints"].as_u64().unwrap() as usize
    );
    let traj = std::fs::read_to_string(out.join("joint_trajectory.csv")).unwrap();
    let rows: Vec<Vec<f64>> = traj
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows[0].len(), 15);
    // 16 ms samples from rest to rest, ending at the duration.
    assert_eq!(rows[1][0], 0.016);
    let last = rows.last().unwrap();
    assert!((last[0] - j["duration_s"].as_f64().unwrap()).abs() < 1e-12);
    assert!(rows[0][8..].iter().chain(&last[8..]).all(|v| *v == 0.0));
    // The same seed: byte-identical files.
    let out2 = dir.join("out2");
    assert!(
        run_s(&panda_args("bookshelf_small", 1, &out2, &["--seed", "3"]))
            .status
            .success()
    );
    for f in ["joint_path.csv", "joint_trajectory.csv"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(out2.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn motion_plan_limits_the_jerk_when_asked() {
    let dir = scratch("jerk");
    let (free, limited) = (dir.join("free"), dir.join("limited"));
    let plan = |out: &Path, extra: &[&str]| -> serde_json::Value {
        let mut e = vec!["--json", "--seed", "3"];
        e.extend_from_slice(extra);
        let o = run_s(&panda_args("bookshelf_small", 1, out, &e));
        assert!(o.status.success(), "{o:?}");
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let j_free = plan(&free, &[]);
    let j_limited = plan(&limited, &["--max-jerk", "100"]);
    // The same path, timed more slowly, and the jerk of the written samples within the limit
    // where the unlimited timing's is far above it.
    assert_eq!(j_free["path_length_rad"], j_limited["path_length_rad"]);
    assert!(j_limited["duration_s"].as_f64().unwrap() > j_free["duration_s"].as_f64().unwrap());
    let (rows_free, rows_limited) = (
        trajectory_rows(&free.join("joint_trajectory.csv")),
        trajectory_rows(&limited.join("joint_trajectory.csv")),
    );
    assert!(
        largest_jerk(&rows_free, 7) > 300.0,
        "{}",
        largest_jerk(&rows_free, 7)
    );
    let peak = largest_jerk(&rows_limited, 7);
    assert!(peak <= 100.0 * (1.0 + 1e-6) && peak > 50.0, "{peak}");
    // One value per joint is accepted too; a bad list is exit 2 and no file.
    let per_joint = dir.join("per_joint");
    let j = plan(&per_joint, &["--max-jerk", "100,100,100,100,100,100,100"]);
    assert_eq!(j["duration_s"], j_limited["duration_s"]);
    let bad = dir.join("bad");
    for (value, needle) in [
        ("-1", "not a finite positive jerk limit"),
        ("100,100", "expected 1 value (every joint) or 7"),
        ("fast", "`fast` is not a number"),
    ] {
        let args = panda_args("bookshelf_small", 1, &bad, &["--max-jerk", value]);
        assert_fails(&args, 2, needle, &bad);
    }
}

/// `motion-plan --max-tcp-speed V [--max-tcp-accel A]`: the same path, and the tip's speed and
/// acceleration measured on the FK positions of the written samples (chords, second
/// differences) within the limits, which the joint-limited trajectory exceeds; bad values are
/// exit 2 and no file.
#[test]
fn motion_plan_limits_the_tcp_when_asked() {
    let dir = scratch("tcp");
    let robot = m2acd_kinematics::Robot::from_urdf_file(
        data().join("robot/panda_spherized.urdf"),
        "panda_link0",
        "panda_link8",
    )
    .unwrap();
    let plan = |out: &Path, extra: &[&str]| -> (serde_json::Value, f64, f64) {
        let mut e = vec!["--json", "--seed", "3"];
        e.extend_from_slice(extra);
        let o = run_s(&panda_args("bookshelf_small", 1, out, &e));
        assert!(o.status.success(), "{o:?}");
        let rows = trajectory_rows(&out.join("joint_trajectory.csv"));
        let p: Vec<_> = rows
            .iter()
            .map(|r| robot.fk(&r[1..8]).unwrap().translation.vector)
            .collect();
        let (mut speed, mut accel): (f64, f64) = (0.0, 0.0);
        for k in 1..rows.len() - 1 {
            let (h0, h1) = (rows[k][0] - rows[k - 1][0], rows[k + 1][0] - rows[k][0]);
            speed = speed.max((p[k] - p[k - 1]).norm() / h0);
            if (h1 - h0).abs() < 1e-9 {
                accel = accel.max((p[k + 1] - 2.0 * p[k] + p[k - 1]).norm() / (h0 * h0));
            }
        }
        (serde_json::from_slice(&o.stdout).unwrap(), speed, accel)
    };
    let (free, v_free, a_free) = plan(&dir.join("free"), &[]);
    assert!(v_free > 0.4 && a_free > 2.0, "{v_free} m/s, {a_free} m/s²");
    let (slow, v, a) = plan(
        &dir.join("slow"),
        &["--max-tcp-speed", "0.2", "--max-tcp-accel", "1.0"],
    );
    assert_eq!(free["path_length_rad"], slow["path_length_rad"]);
    assert!(slow["duration_s"].as_f64().unwrap() > free["duration_s"].as_f64().unwrap());
    assert!(v <= 0.2 * 1.001, "{v} m/s over 0.2");
    assert!(a <= 1.0 * 1.03, "{a} m/s² over 1.0");
    let bad = dir.join("bad");
    for (flag, value) in [
        ("--max-tcp-speed", "0"),
        ("--max-tcp-speed", "-1"),
        ("--max-tcp-accel", "nan"),
    ] {
        let args = panda_args("bookshelf_small", 1, &bad, &[flag, value]);
        assert_fails(&args, 2, "must be finite and > 0", &bad);
    }
    for flag in ["--max-tcp-speed", "--max-tcp-accel"] {
        let args = panda_args("bookshelf_small", 1, &bad, &[flag, "1e-9"]);
        assert_fails(&args, 2, "more than 1000000 samples", &bad);
    }
}

#[test]
fn motion_plan_bad_input_is_exit_2_and_no_plan_in_time_is_exit_3() {
    let dir = scratch("bad");
    let out = dir.join("out");
    // A malformed scene names the field.
    let bad_scene = dir.join("bad.yaml");
    std::fs::write(
        &bad_scene,
        "world:\n  collision_objects:\n    - id: a\n      primitives:\n        - type: box\n          dimensions: [0.1, 0.2]\n      primitive_poses:\n        - position: [0, 0, 0]\n          orientation: [0, 0, 0, 1]\n",
    )
    .unwrap();
    let mut args = panda_args("box", 1, &out, &[]);
    let i = args.iter().position(|a| a == "--scene").unwrap();
    args[i + 1] = bad_scene.display().to_string();
    assert_fails(&args, 2, "dimensions", &out);
    // Joint values out of limits, naming the joint (a first value that is negative is a
    // value, not a flag).
    let args = panda_args(
        "box",
        1,
        &out,
        &[
            "--start",
            "-5,0,0,-1.5,0,1.5,0",
            "--goal",
            "0,0,0,-1.5,0,1.5,0",
        ],
    );
    assert_fails(&args, 2, "panda_joint1", &out);
    // An infinite or huge value is named as such, before any estimate of the duration (it
    // said the trajectory would take inf s).
    for (start, needle) in [
        ("0,0,0,-1.5,0,1.5,inf", "`panda_joint7` is not finite"),
        (
            "1e300,0,0,-1.5,0,1.5,0",
            "`panda_joint1` = 1e300 rad is outside its limits",
        ),
    ] {
        let args = panda_args(
            "box",
            1,
            &out,
            &["--start", start, "--goal", "0,0,0,-1.5,0,1.5,0"],
        );
        assert_fails(&args, 2, needle, &out);
    }
    // Wrong number of joint values.
    let args = panda_args(
        "box",
        1,
        &out,
        &["--start", "0,0,0", "--goal", "-0.1,0,0,-1.5,0,1.5,0,0"],
    );
    assert_fails(&args, 2, "3 joint values", &out);
    // A start in collision names the link and the obstacle: a ball around the upper arm.
    let ball = dir.join("ball.json");
    std::fs::write(
        &ball,
        r#"{"obstacles": [{"type": "sphere", "name": "ball", "radius_m": 0.08, "position_m": [0.0, 0.0, 0.5]}]}"#,
    )
    .unwrap();
    let mut args = panda_args(
        "box",
        1,
        &out,
        &[
            "--start",
            "0,0,0,-1.5,0,1.5,0",
            "--goal",
            "0.5,0,0,-1.5,0,1.5,0",
        ],
    );
    let i = args.iter().position(|a| a == "--scene").unwrap();
    args[i + 1] = ball.display().to_string();
    assert_fails(
        &args,
        2,
        "the start is in collision: link `panda_link2` and obstacle `ball`",
        &out,
    );
    // An unreachable goal pose.
    let args = panda_args("box", 1, &out, &["--goal-pose", "3,0,0.5"]);
    assert_fails(&args, 2, "unreachable", &out);
    // Start and goal the same configuration: nothing to plan.
    let args = panda_args(
        "box",
        1,
        &out,
        &[
            "--start",
            "0,0,0,-1.5,0,1.5,0",
            "--goal",
            "0,0,0,-1.5,0,1.5,0",
        ],
    );
    assert_fails(&args, 2, "nothing to plan", &out);
    // A URDF joint whose velocity limit is 0 cannot be timed: named as the URDF's limit (it
    // said the trajectory would take inf s).
    let urdf = dir.join("zero-velocity.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="t"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="0" effort="1"/></joint></robot>"#,
    )
    .unwrap();
    let empty = dir.join("empty.json");
    std::fs::write(&empty, r#"{"obstacles": []}"#).unwrap();
    let args: Vec<String> = [
        "motion-plan",
        "--robot",
        urdf.to_str().unwrap(),
        "--scene",
        empty.to_str().unwrap(),
        "--start",
        "0",
        "--goal",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_fails(
        &args,
        2,
        "max_velocity_rad_s[0] = 0 is not a finite positive limit",
        &out,
    );
    // No plan within a very short time limit: exit 3.
    let args = panda_args("cage", 1, &out, &["--time-limit", "0.000001"]);
    assert_fails(&args, 3, "no plan found", &out);
}

#[test]
fn bench_mbm_reports_every_problem_and_a_summary_per_family() {
    let dir = scratch("bench");
    // Two problems of two families.
    for (family, k) in [("box", 1), ("box", 2), ("table_pick", 3)] {
        let src = data().join("problems").join(format!("{family}_panda"));
        let dst = dir.join("problems").join(format!("{family}_panda"));
        std::fs::create_dir_all(&dst).unwrap();
        for f in [format!("scene{k:04}.yaml"), format!("request{k:04}.yaml")] {
            std::fs::copy(src.join(&f), dst.join(&f)).unwrap();
        }
    }
    let d = data();
    let out = dir.join("out");
    let o = run(&[
        "bench-mbm",
        dir.join("problems").to_str().unwrap(),
        "--robot",
        d.join("robot/panda_spherized.urdf").to_str().unwrap(),
        "--srdf",
        d.join("robot/panda.srdf").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{o:?}");
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3 + 2);
    for l in &lines[..3] {
        assert_eq!(l["success"], true, "{l}");
        assert_eq!(l["recheck_free"], true, "{l}");
        let f = l["joint_path"].as_str().unwrap();
        assert!(Path::new(f).is_file(), "{f}");
    }
    assert_eq!(lines[0]["family"], "box");
    assert_eq!(lines[0]["index"], "0001");
    assert_eq!(lines[3]["summary"], true);
    assert_eq!(lines[3]["family"], "box");
    assert_eq!(lines[3]["solved"], 2);
    assert_eq!(lines[4]["family"], "table_pick");
    // A folder without problems is bad input.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = run(&["bench-mbm", empty.to_str().unwrap(), "--robot", "panda"]);
    assert_eq!(o.status.code(), Some(2));
    // Search parameters, a time limit and a re-check step that cannot work are refused
    // before any problem is planned (a 0 limit failed every problem, a 1e-12 rad step ran for
    // minutes).
    let bad_out = dir.join("bad-out");
    for (flag, needle) in [
        ("--domain-radius=-1", "dynamic domain"),
        ("--domain-radius=nan", "dynamic domain"),
        ("--domain-radius=inf", "dynamic domain"),
        ("--time-limit=0", "--time-limit"),
        ("--time-limit=nan", "--time-limit"),
        ("--recheck-step=1e-12", "--recheck-step"),
        ("--shortcut-min-gain=nan", "--shortcut-min-gain"),
    ] {
        let o = run(&[
            "bench-mbm",
            dir.join("problems").to_str().unwrap(),
            "--robot",
            d.join("robot/panda_spherized.urdf").to_str().unwrap(),
            "--out",
            bad_out.to_str().unwrap(),
            "--json",
            flag,
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{flag}: {err}");
        assert!(o.stdout.is_empty(), "{flag}: a line was printed");
        assert!(!bad_out.exists(), "{flag}: files were written");
    }
    // A malformed request among the problems is named by its file.
    let broken = dir.join("broken").join("box_panda");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::copy(
        data().join("problems/box_panda/scene0001.yaml"),
        broken.join("scene0001.yaml"),
    )
    .unwrap();
    std::fs::write(broken.join("request0001.yaml"), "start_state: [unclosed\n").unwrap();
    let o = run(&[
        "bench-mbm",
        dir.join("broken").to_str().unwrap(),
        "--robot",
        d.join("robot/panda_spherized.urdf").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("request0001.yaml (MotionPlanRequest YAML)"),
        "{err}"
    );
    // A family with nothing solved prints `-` for its times, not NaN.
    let o = run(&[
        "bench-mbm",
        dir.join("problems").to_str().unwrap(),
        "--robot",
        d.join("robot/panda_spherized.urdf").to_str().unwrap(),
        "--time-limit",
        "1e-9",
    ]);
    assert!(o.status.success(), "{o:?}");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains("NaN"), "{text}");
    let summary = text
        .lines()
        .find(|l| {
            let mut w = l.split_whitespace();
            w.next() == Some("box") && w.next().is_some_and(|n| n.parse::<usize>().is_ok())
        })
        .unwrap_or_else(|| panic!("no summary line for box: {text}"));
    assert_eq!(summary.split_whitespace().nth(4), Some("-"), "{summary}");
}

/// A reader that closes the pipe after the first line (`bench-mbm … | head -1`) ends the
/// program quietly with exit code 0: no panic, no backtrace on stderr.
#[test]
fn bench_mbm_ends_quietly_when_the_reader_closes_the_pipe() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let d = data();
    let mut child = Command::new(BIN)
        .args([
            "bench-mbm",
            d.join("problems/box_panda").to_str().unwrap(),
            "--robot",
            d.join("robot/panda_spherized.urdf").to_str().unwrap(),
            "--srdf",
            d.join("robot/panda.srdf").to_str().unwrap(),
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary runs");
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    // The reader is dropped here: the next line the program prints meets a closed pipe.
    let o = child.wait_with_output().unwrap();
    let line: serde_json::Value = serde_json::from_str(&first).unwrap();
    assert_eq!(line["family"], "box", "{first}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(o.status.code(), Some(0), "{err}");
}

#[test]
fn plan_with_a_scene_says_which_planner_made_the_trajectory() {
    let dir = scratch("scene");
    let scene = dir.join("wall.json");
    std::fs::write(
        &scene,
        r#"{"obstacles": [{"type": "box", "name": "wall", "size_m": [0.12, 0.04, 0.25], "position_m": [0.5, 0.0, 0.125]}]}"#,
    )
    .unwrap();
    let base = [
        "plan", "--start", "0.5", "-0.2", "0.15", "--target", "0.5", "0.2", "0.15", "--json",
    ];
    let json = |extra: &[&str], out: &Path| -> (Output, Option<serde_json::Value>) {
        let mut a: Vec<&str> = base.to_vec();
        a.extend(["--out", out.to_str().unwrap()]);
        a.extend(extra);
        let o = run(&a);
        let j = serde_json::from_slice(&o.stdout).ok();
        (o, j)
    };
    let (o, j) = json(&[], &dir.join("free"));
    assert!(o.status.success(), "{o:?}");
    assert_eq!(j.unwrap()["planner"], "policy");
    // With obstacles the embedded obstacle policy plans, and goes around the wall.
    let (o, j) = json(&["--scene", scene.to_str().unwrap()], &dir.join("wall"));
    assert!(o.status.success(), "{o:?}");
    let j = j.unwrap();
    assert_eq!(j["planner"], "policy", "{j}");
    assert!(j["policy_rejected"].is_null(), "{j}");
    assert!(j["min_clearance_m"].as_f64().unwrap() > 0.0);
    // The free-space default drives through the wall: `auto` falls back and says why.
    let default = Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/default");
    let free_policy = [
        "--scene",
        scene.to_str().unwrap(),
        "--policy",
        default.to_str().unwrap(),
    ];
    let (o, j) = json(&free_policy, &dir.join("wall-default"));
    assert!(o.status.success(), "{o:?}");
    let j = j.unwrap();
    assert_ne!(j["planner"], "policy");
    assert!(j["min_clearance_m"].as_f64().unwrap() > 0.0);
    assert!(j["policy_rejected"].as_str().unwrap().contains("collides"));
    // That policy alone is refused (exit 3: no plan, not bad input) and writes nothing.
    let out = dir.join("policy");
    let mut alone = free_policy.to_vec();
    alone.extend(["--planner", "policy"]);
    let (o, _) = json(&alone, &out);
    assert_eq!(o.status.code(), Some(3), "{o:?}");
    assert!(files_in(&out).is_empty());
}

/// `motion-plan --mcap`: a ROS 2 bag beside the CSV files (the topics of the timed trajectory,
/// no rollout), byte-identical for the same command; an unwritable `--mcap` path is exit 2,
/// one line, and leaves neither the recording nor the CSV files.
#[test]
fn motion_plan_records_a_ros2_bag_all_or_nothing() {
    let dir = scratch("mcap");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ros2_scene.json");
    let args = |out: &Path, mcap: &str| -> Vec<String> {
        [
            "motion-plan",
            "--scene",
            scene.to_str().unwrap(),
            "--start",
            "0,0,0,0,0,0,0",
            "--goal",
            "0.4,0.3,0.2,0.5,0.1,0.3,0.2",
            "--out",
            out.to_str().unwrap(),
            "--mcap",
            mcap,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let mcap = |name: &str| dir.join(name).display().to_string();
    for run in ["a", "b"] {
        let o = run_s(&args(&dir.join(run), &mcap(&format!("{run}.mcap"))));
        assert!(o.status.success(), "{o:?}");
    }
    let a = std::fs::read(dir.join("a.mcap")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("b.mcap")).unwrap());
    let msgs = m2acd_sim::read_ros2_recording(dir.join("a.mcap")).unwrap();
    let topics: std::collections::BTreeSet<&str> = msgs.iter().map(|m| m.topic.as_str()).collect();
    assert_eq!(
        topics.into_iter().collect::<Vec<_>>(),
        [
            "/joint_states",
            "/m2acd/joint_trajectory",
            "/m2acd/markers",
            "/robot_description",
            "/tf",
            "/tf_static"
        ]
    );
    let rows = std::fs::read_to_string(dir.join("a/joint_trajectory.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    let count = |t: &str| msgs.iter().filter(|m| m.topic == t).count();
    assert_eq!((count("/joint_states"), count("/tf")), (rows, rows));
    let out = dir.join("bad");
    let missing = dir.join("no-such-dir").join("x.mcap");
    let existing_dir = dir.join("a");
    for (path, needle) in [
        (missing.display().to_string(), "cannot record"),
        (format!("{}/", mcap("c.mcap")), "not a file name"),
        (existing_dir.display().to_string(), "is a directory"),
    ] {
        assert_fails(&args(&out, &path), 2, needle, &out);
    }
    assert!(!dir.join("c.mcap").exists() && !dir.join("no-such-dir").exists());
}
