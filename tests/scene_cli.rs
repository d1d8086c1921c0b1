//! `m2acd scene generate` through the binary: byte-identical files for the same command, the
//! problem readable back as a scene by `plan --scene`, bad input (exit 2, no file), and which
//! policy rollout made a plan.
use std::path::PathBuf;
use std::process::{Command, Output};

mod common;
use common::{largest_jerk, trajectory_rows};

const BIN: &str = env!("CARGO_BIN_EXE_m2acd");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("m2acd-scene-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("binary runs")
}

/// `m2acd plan --scene FILE --planner policy --out OUT` and the `extra` arguments.
fn plan_policy(file: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "plan",
        "--scene",
        file.to_str().unwrap(),
        "--planner",
        "policy",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

/// `m2acd scene generate --family FAMILY --seed SEED --test --out FILE` (a held-out problem),
/// which must succeed.
fn generate_held_out(family: &str, seed: u64, file: &std::path::Path) {
    let out = run(&[
        "scene",
        "generate",
        "--family",
        family,
        "--seed",
        &seed.to_string(),
        "--test",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
}

#[test]
fn generate_writes_the_same_problem_for_the_same_command() {
    let dir = scratch("same");
    let (a, b) = (dir.join("a.json"), dir.join("b.json"));
    for p in [&a, &b] {
        let out = run(&[
            "scene",
            "generate",
            "--family",
            "shelf",
            "--seed",
            "4",
            "--out",
            p.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ta, tb);
    // stdout without --out is the same document.
    let out = run(&["scene", "generate", "--family", "shelf", "--seed", "4"]);
    assert_eq!(out.stdout, ta);
    let v: serde_json::Value = serde_json::from_slice(&ta).unwrap();
    assert_eq!(v["problem"]["family"], "shelf");
    assert_eq!(v["problem"]["seed"], 4);
    assert!(
        v["obstacles"].as_array().unwrap().len() >= 6,
        "a shelf cell has 6 boards"
    );
    // The held-out split is another problem.
    let test = run(&[
        "scene", "generate", "--family", "shelf", "--seed", "4", "--test",
    ]);
    let vt: serde_json::Value = serde_json::from_slice(&test.stdout).unwrap();
    assert_eq!(vt["problem"]["seed"], 1_000_000_004u64);
    assert_ne!(vt["problem"]["target_m"], v["problem"]["target_m"]);
}

#[test]
fn a_generated_problem_plans_with_plan_scene() {
    let dir = scratch("plan");
    let file = dir.join("wall.json");
    let out = run(&[
        "scene",
        "generate",
        "--family",
        "wall",
        "--seed",
        "1",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
    let xyz = |k: &str| -> Vec<String> {
        v["problem"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap().to_string())
            .collect()
    };
    let (s, t) = (xyz("start_m"), xyz("target_m"));
    let plan_dir = dir.join("out");
    let mut args = vec![
        "plan",
        "--scene",
        file.to_str().unwrap(),
        "--out",
        plan_dir.to_str().unwrap(),
        "--start",
    ];
    args.extend(s.iter().map(String::as_str));
    args.push("--target");
    args.extend(t.iter().map(String::as_str));
    let out = run(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Without --start/--target the file's problem is used: the same plan, byte for byte.
    let from_file = dir.join("out-from-file");
    let out = run(&[
        "plan",
        "--scene",
        file.to_str().unwrap(),
        "--out",
        from_file.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in ["joint_trajectory.csv", "tcp_smoothed.csv"] {
        assert_eq!(
            std::fs::read(plan_dir.join(name)).unwrap(),
            std::fs::read(from_file.join(name)).unwrap(),
            "{name}"
        );
    }
    // Neither given nor in the file: exit 2 naming the flag, nothing written.
    let none = dir.join("out-none");
    let out = run(&[
        "plan",
        "--target",
        "0.4",
        "0.2",
        "0.3",
        "--out",
        none.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--start X Y Z is required"));
    assert!(!none.exists());
}

#[test]
fn bad_input_is_a_clear_error_and_writes_nothing() {
    let dir = scratch("bad");
    let file = dir.join("x.json");
    let out = run(&[
        "scene",
        "generate",
        "--family",
        "kitchen",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--family") && err.contains("kitchen") && err.contains("table_pick"),
        "{err}"
    );
    assert!(!file.exists());
    let missing = dir.join("no/such/dir/x.json");
    let out = run(&[
        "scene",
        "generate",
        "--family",
        "bin",
        "--out",
        missing.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/dir"));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);

    // A generated problem whose `problem.start_m` is malformed: `plan --scene` names it and
    // what it must be (it said before that `--start` was required), and writes nothing.
    let scene = dir.join("bin0.json");
    generate_held_out("bin", 0, &scene);
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    for bad in [serde_json::json!([0.5, 0.1]), serde_json::json!("abc")] {
        doc["problem"]["start_m"] = bad.clone();
        std::fs::write(&scene, doc.to_string()).unwrap();
        let o = plan_policy(&scene, &dir.join("out"), &[]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("`problem.start_m` of the --scene file must be three numbers")
                && err.contains(&bad.to_string()),
            "{bad}: {err}"
        );
        assert!(!dir.join("out").exists());
    }
}

/// `plan --scene` on held-out problems with the embedded obstacle policy alone (`--planner
/// policy`, no fallback): it is the policy used when the scene has obstacles (the same bytes as
/// with `--policy policies/obstacles`), it plans these six held-out bin problems (97 of 100 in
/// BENCHMARKS), and every written joint sample and the motion between consecutive samples is free
/// when re-checked here every 0.005 rad with the planner's collision model of the scene.
#[test]
fn plan_scene_uses_the_embedded_obstacle_policy_on_held_out_problems() {
    use m2acd_planner::auto::scene_model;
    use m2acd_scene::Scene;

    let dir = scratch("obstacle-policy");
    let policy = m2acd::obstacle_policy().unwrap();
    let explicit = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/obstacles");
    for seed in 0..6 {
        let file = dir.join(format!("bin{seed}.json"));
        generate_held_out("bin", seed, &file);
        let (a, b) = (dir.join(format!("a{seed}")), dir.join(format!("b{seed}")));
        let out = plan_policy(&file, &a, &["--json"]);
        assert!(
            out.status.success(),
            "bin {seed}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["planner"], "policy", "bin {seed}: {v}");
        assert_eq!(v["success"], true, "bin {seed}: {v}");
        let out = plan_policy(&file, &b, &["--policy", explicit.to_str().unwrap()]);
        assert!(out.status.success());
        let traj = std::fs::read_to_string(a.join("joint_trajectory.csv")).unwrap();
        assert_eq!(
            traj,
            std::fs::read_to_string(b.join("joint_trajectory.csv")).unwrap()
        );
        // Independent re-check of the written trajectory against the scene.
        let scene = Scene::from_file(&file).unwrap();
        let model = scene_model(&policy, &scene).unwrap();
        let mut ws = model.workspace();
        let rows: Vec<Vec<f64>> = trajectory_rows(&a.join("joint_trajectory.csv"))
            .into_iter()
            .map(|r| r[1..8].to_vec())
            .collect();
        assert!(rows.len() > 10);
        for w in rows.windows(2) {
            let step = w[0]
                .iter()
                .zip(&w[1])
                .map(|(x, y)| (y - x).abs())
                .fold(0.0, f64::max);
            let n = ((step / 0.005).ceil() as usize).max(1);
            for k in 0..=n {
                let t = k as f64 / n as f64;
                let q: Vec<f64> = w[0]
                    .iter()
                    .zip(&w[1])
                    .map(|(x, y)| x + (y - x) * t)
                    .collect();
                assert!(
                    model.is_valid(&mut ws, &q).unwrap(),
                    "bin {seed}: contact at {q:?}"
                );
            }
        }
    }
}

/// `plan --scene --planner policy` on held-out cage problems: where the embedded obstacle
/// policy's first rollout does not do, a later one (with action noise) gives the plan, the
/// JSON says which (`policy_attempts`), the summary says so; with `--policy-attempts 1` the
/// same problem is refused (exit 3, one line, no file).
#[test]
fn plan_scene_says_which_policy_rollout_made_the_plan() {
    let dir = scratch("attempts");
    let mut found = None;
    for seed in 0..30 {
        let file = dir.join(format!("cage{seed}.json"));
        generate_held_out("cage", seed, &file);
        let out = plan_policy(&file, &dir.join(format!("out{seed}")), &["--json"]);
        if !out.status.success() {
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["planner"], "policy");
        let k = v["policy_attempts"].as_u64().unwrap();
        if k > 1 {
            found = Some((file, k));
            break;
        }
    }
    let (file, k) = found.expect("a held-out cage problem among 30 that needs a later rollout");
    let text = plan_policy(&file, &dir.join("text"), &[]);
    assert!(text.status.success());
    let summary = String::from_utf8_lossy(&text.stdout);
    assert!(
        summary.contains(&format!("on rollout {k}, with action noise")),
        "{summary}"
    );
    let once_dir = dir.join("once");
    let once = plan_policy(&file, &once_dir, &["--policy-attempts", "1"]);
    assert_eq!(once.status.code(), Some(3), "{once:?}");
    let err = String::from_utf8_lossy(&once.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("the policy's plan is rejected"), "{err}");
    assert!(
        !err.contains("more rollout"),
        "one rollout was asked for: {err}"
    );
    assert!(!once_dir.exists() || std::fs::read_dir(&once_dir).unwrap().next().is_none());
}

/// `plan --scene … --policy-timing joint|simplified` through the binary: the policy's plan,
/// timed again under the joint limits (and first simplified as RRT-Connect's path is), is
/// shorter in time than the default TCP timing's, and the joint trajectory file keeps every
/// joint within its URDF velocity limit between samples.
#[test]
fn plan_scene_policy_timing_joint_and_simplified_are_faster_and_keep_the_joint_limits() {
    let dir = scratch("policy-timing");
    let file = dir.join("table_pick0.json");
    generate_held_out("table_pick", 0, &file);
    let plan = |timing: &str, out: &str| -> serde_json::Value {
        let o = plan_policy(
            &file,
            &dir.join(out),
            &["--policy-timing", timing, "--json"],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let tcp = plan("tcp", "tcp");
    // The velocity limits of the SCR3's URDF.
    let robot = m2acd_kinematics::Robot::scr3();
    let v_max = robot.velocity_limits_rad_s();
    for timing in ["joint", "simplified"] {
        let retimed = plan(timing, timing);
        assert_eq!(retimed["planner"], "policy");
        let (dt, dj) = (
            tcp["duration_s"].as_f64().unwrap(),
            retimed["duration_s"].as_f64().unwrap(),
        );
        assert!(dj < dt, "{timing} timing {dj} s against TCP timing {dt} s");
        let rows = trajectory_rows(&dir.join(timing).join("joint_trajectory.csv"));
        assert!(rows.len() > 10);
        for w in rows.windows(2) {
            let dt = w[1][0] - w[0][0];
            for (j, v) in v_max.iter().enumerate() {
                let speed = (w[1][1 + j] - w[0][1 + j]).abs() / dt;
                assert!(
                    speed <= v * 1.01,
                    "{timing}, joint {j}: {speed} rad/s over {v}"
                );
            }
        }
    }
}

/// `plan --scene … --max-jerk J` through the binary: the policy's simplified plan and
/// RRT-Connect's, timed under the jerk limit, keep it in the written samples (by third divided
/// differences) and last longer than without it; with the TCP timing the flag is refused.
#[test]
fn plan_scene_max_jerk_limits_the_joint_timed_trajectories() {
    let dir = scratch("max-jerk");
    let file = dir.join("table_pick0.json");
    generate_held_out("table_pick", 0, &file);
    let plan = |extra: &[&str], out: &str| -> serde_json::Value {
        let out = dir.join(out);
        let mut args = vec![
            "plan",
            "--scene",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let largest_jerk = |out: &str| -> f64 {
        largest_jerk(
            &trajectory_rows(&dir.join(out).join("joint_trajectory.csv")),
            7,
        )
    };
    for (name, extra) in [
        (
            "policy",
            ["--planner", "policy", "--policy-timing", "simplified"],
        ),
        ("rrt", ["--planner", "rrt-connect", "--seed", "0"]),
    ] {
        let free = plan(&extra, &format!("{name}-free"));
        let mut limited_args = extra.to_vec();
        limited_args.extend_from_slice(&["--max-jerk", "30"]);
        let limited = plan(&limited_args, &format!("{name}-limited"));
        assert_eq!(free["planner"], limited["planner"]);
        assert!(
            limited["duration_s"].as_f64().unwrap() > free["duration_s"].as_f64().unwrap(),
            "{name}"
        );
        let (jf, jl) = (
            largest_jerk(&format!("{name}-free")),
            largest_jerk(&format!("{name}-limited")),
        );
        assert!(jf > 60.0, "{name}: {jf} rad/s³ without the limit");
        assert!(jl <= 30.0 * (1.0 + 1e-6), "{name}: {jl} rad/s³ over 30");
    }
    // A jerk limit the joint timing cannot meet: the policy's plan is refused, not returned
    // TCP-timed without the limit.
    let unmet = plan_policy(
        &file,
        &dir.join("unmet"),
        &[
            "--policy-timing",
            "simplified",
            "--max-jerk",
            "0.0001",
            "--policy-attempts",
            "1",
        ],
    );
    assert_eq!(unmet.status.code(), Some(3));
    let err = String::from_utf8_lossy(&unmet.stderr);
    assert!(
        err.contains("could not be timed under the jerk limit"),
        "{err}"
    );
    // A limit below the measured range says so and what to do.
    assert!(err.contains("raise the jerk limit"), "{err}");
    assert!(!dir.join("unmet").exists());
    let refused = plan_policy(&file, &dir.join("refused"), &["--max-jerk", "30"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("--policy-timing joint or simplified")
    );
    assert!(!dir.join("refused").exists());
}

/// Largest chord speed of the TCP positions of a `tcp_smoothed.csv` (`time_s, x_m, y_m,
/// z_m, …`), m/s, over steps of at least 1 ms.
fn largest_tcp_chord_speed(file: &std::path::Path) -> f64 {
    let rows = trajectory_rows(file);
    rows.windows(2)
        .filter(|w| w[1][0] - w[0][0] >= 1e-3)
        .map(|w| {
            let d: f64 = (1..4).map(|c| (w[1][c] - w[0][c]).powi(2)).sum();
            d.sqrt() / (w[1][0] - w[0][0])
        })
        .fold(0.0, f64::max)
}

/// `plan --scene …` bounds RRT-Connect's joint-timed trajectory by the TCP limits too, the
/// default 0.25 m/s or a given `--max-speed V` (timed under the joint limits alone, its TCP
/// runs at more than 0.3 m/s here: `bench_scenes` without `--tcp-max-speed`), measured on the
/// written TCP positions; a bad limit is exit 2 with no file.
#[test]
fn plan_scene_max_speed_bounds_the_joint_timed_trajectory_too() {
    let dir = scratch("max-speed");
    let file = dir.join("table_pick0.json");
    generate_held_out("table_pick", 0, &file);
    let plan = |extra: &[&str], out: &str| -> Output {
        let out = dir.join(out);
        let mut args = vec![
            "plan",
            "--scene",
            file.to_str().unwrap(),
            "--planner",
            "rrt-connect",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        run(&args)
    };
    let free = plan(&[], "free");
    assert!(free.status.success(), "{free:?}");
    let limited = plan(&["--max-speed", "0.15"], "limited");
    assert!(limited.status.success(), "{limited:?}");
    let (vf, vl) = (
        largest_tcp_chord_speed(&dir.join("free").join("tcp_smoothed.csv")),
        largest_tcp_chord_speed(&dir.join("limited").join("tcp_smoothed.csv")),
    );
    assert!(vf <= 0.25 * (1.0 + 1e-3), "{vf} m/s over the default 0.25");
    assert!(vf > 0.2, "{vf} m/s: the default limit should bind");
    assert!(vl <= 0.15 * (1.0 + 1e-3), "{vl} m/s over 0.15");
    for bad in ["0", "-0.1", "nan"] {
        let out = format!("bad{bad}");
        let o = plan(&["--max-speed", bad], &out);
        assert_eq!(o.status.code(), Some(2), "{bad}: {o:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("speed"), "{bad}: {err}");
        assert!(!dir.join(&out).exists(), "{bad}");
    }
    // Limits so small that the trajectory would have more than 10⁶ samples are refused before
    // they are made (10⁻⁹ m/s took tens of gigabytes).
    for (flag, tiny) in [("--max-speed", "1e-9"), ("--max-accel", "1e-9")] {
        let out = format!("tiny{flag}");
        let o = plan(&[flag, tiny], &out);
        assert_eq!(o.status.code(), Some(2), "{flag} {tiny}: {o:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("more than 1000000 samples"), "{flag}: {err}");
        assert!(!dir.join(&out).exists(), "{flag}");
    }
}

/// With `--json`, a failure is one JSON object on stdout too (`success: false`, the error and
/// the exit code), for bad input (exit 2) and for no plan within the time limit (exit 3), from
/// `plan` and `motion-plan` alike; stdout was empty before for `plan`.
#[test]
fn json_failures_are_one_object_on_stdout() {
    let dir = scratch("json-failure");
    let file = dir.join("cage0.json");
    generate_held_out("cage", 0, &file);
    let f = file.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let cases: [(Vec<&str>, i32, &str); 3] = [
        (
            vec![
                "plan",
                "--scene",
                f,
                "--planner",
                "rrt-connect",
                "--time-limit",
                "1e-9",
            ],
            3,
            "no plan",
        ),
        (
            vec![
                "plan", "--start", "3", "0", "0.3", "--target", "0.5", "0", "0.3",
            ],
            2,
            "unreachable",
        ),
        (
            vec![
                "motion-plan",
                "--scene",
                f,
                "--start",
                "0,0,0",
                "--goal",
                "0,0,0",
            ],
            2,
            "joint values",
        ),
    ];
    for (mut args, code, needle) in cases {
        args.extend(["--out", o, "--json"]);
        let r = run(&args);
        assert_eq!(r.status.code(), Some(code), "{args:?}: {r:?}");
        let v: serde_json::Value = serde_json::from_slice(&r.stdout)
            .unwrap_or_else(|e| panic!("{args:?}: stdout is not one JSON object ({e}): {r:?}"));
        assert_eq!(v["success"], false, "{v}");
        assert_eq!(v["exit_code"], code, "{v}");
        assert!(
            v["error"].as_str().unwrap().contains(needle),
            "{needle}: {v}"
        );
        assert!(!out.exists(), "{args:?}");
    }
}
