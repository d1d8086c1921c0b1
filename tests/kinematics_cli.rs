//! `m2acd fk` / `m2acd ik`: JSON output, an FK → IK → FK round trip through the binary, and bad
//! input as one line on stderr with exit code 2.

use std::process::{Command, Output};

fn m2acd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_m2acd"))
        .args(args)
        .output()
        .expect("run m2acd")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn fk_at_zero_points_straight_up() {
    let v = json(&m2acd(&["fk", "--robot", "scr3", "--q", "0,0,0,0,0,0,0"]));
    assert_eq!(v["robot"], "scr3");
    assert_eq!(v["tip"], "tcp");
    let p = floats(&v["tcp"]["position_m"]);
    assert!(
        p[0].abs() < 1e-12 && p[1].abs() < 1e-12 && (p[2] - 1.20).abs() < 1e-12,
        "{p:?}"
    );
    // The pitch of the zero pose is computed as -0.0: printed as 0, never "-0".
    let text = String::from_utf8_lossy(&m2acd(&["fk", "--q", "0,0,0,0,0,0,0"]).stdout).to_string();
    assert!(text.contains("\"rpy_rad\":[0.0,0.0,0.0]"), "{text}");
    assert!(!text.contains("-0.0"), "{text}");
}

#[test]
fn fk_links_lists_every_link() {
    let v = json(&m2acd(&[
        "fk",
        "--robot",
        "panda",
        "--q",
        "0,-0.785,0,-2.356,0,1.571,0.785",
        "--links",
    ]));
    let links = v["links"].as_object().unwrap();
    assert_eq!(links.len(), 9);
    assert!(links.contains_key("panda_link8"));
}

#[test]
fn ik_round_trip_through_the_binary() {
    for (robot, q) in [
        ("scr3", "0.3,0.8,-0.2,1.1,0.4,0.7,-0.3"),
        ("panda", "0.2,-0.5,0.1,-2.0,0.3,1.8,0.5"),
    ] {
        let fk = json(&m2acd(&["fk", "--robot", robot, "--q", q]));
        let p = floats(&fk["tcp"]["position_m"]);
        let quat = floats(&fk["tcp"]["quaternion_xyzw"]);
        let pos = format!("{},{},{}", p[0], p[1], p[2]);
        let qs = format!("{},{},{},{}", quat[0], quat[1], quat[2], quat[3]);
        let ik = json(&m2acd(&[
            "ik",
            "--robot",
            robot,
            "--position",
            &pos,
            "--quaternion",
            &qs,
        ]));
        assert!(ik["position_error_m"].as_f64().unwrap() <= 1e-9);
        assert!(ik["rotation_error_rad"].as_f64().unwrap() <= 1e-9);
        let sol: Vec<String> = floats(&ik["q_rad"]).iter().map(|v| v.to_string()).collect();
        let back = json(&m2acd(&["fk", "--robot", robot, "--q", &sol.join(",")]));
        let p2 = floats(&back["tcp"]["position_m"]);
        let d: f64 = p
            .iter()
            .zip(&p2)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d < 1e-8, "{robot}: FK(IK) off by {d} m");
    }
}

#[test]
fn ik_rpy_position_only_and_solver_choice() {
    let v = json(&m2acd(&[
        "ik",
        "--robot",
        "scr3",
        "--position",
        "0.5448,0.0229,0.4706",
        "--rpy",
        "0,3.141592653589793,0",
    ]));
    assert_eq!(v["solver"], "scr3-decoupled");
    let v = json(&m2acd(&[
        "ik",
        "--robot",
        "scr3",
        "--position",
        "0.5,0.1,0.3",
        "--position-only",
        "--solver",
        "newton",
    ]));
    assert_eq!(v["solver"], "newton-mp");
    assert!(v["position_error_m"].as_f64().unwrap() <= 1e-9);
}

fn assert_error(args: &[&str], needle: &str) {
    let out = m2acd(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "{args:?}: {err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    assert_error(
        &["fk", "--robot", "scr3", "--q", "0,0,0"],
        "expected 7, got 3",
    );
    assert_error(
        &["fk", "--robot", "scr3", "--q", "0,0,0,NaN,0,0,0"],
        "non-finite",
    );
    assert_error(&["fk", "--robot", "scr3", "--q", "0,x,0"], "not a number");
    assert_error(
        &[
            "fk",
            "--robot",
            "/nonexistent.urdf",
            "--base",
            "a",
            "--tip",
            "b",
            "--q",
            "0",
        ],
        "cannot read",
    );
    // A URDF file that is not there is named as such (it said --base and --tip were needed).
    assert_error(
        &["fk", "--robot", "/nonexistent.urdf", "--q", "0"],
        "cannot read --robot /nonexistent.urdf",
    );
    // Joint values outside their limits and chains the built-in robots do not have are
    // errors, not answered (fk) or ignored (--tip).
    assert_error(
        &["fk", "--robot", "scr3", "--q", "10,0,0,0,0,0,0"],
        "joint `joint1` = 10 is outside its limits",
    );
    assert_error(
        &[
            "fk",
            "--robot",
            "scr3",
            "--q",
            "0,0,0,0,0,0,0",
            "--tip",
            "link3",
        ],
        "--base/--tip choose the chain of a URDF file",
    );
    assert_error(
        &[
            "ik",
            "--robot",
            "scr3",
            "--position",
            "0.5,0,0.3",
            "--seed",
            "0,0,0,0,0,0,-9",
        ],
        "joint `joint7` = -9 is outside its limits",
    );
    assert_error(
        &["ik", "--robot", "scr3", "--position", "3,0,0.3"],
        "unreachable",
    );
    assert_error(
        &[
            "ik",
            "--robot",
            "panda",
            "--position",
            "0.4,0,0.4",
            "--solver",
            "decoupled",
        ],
        "S-R-S",
    );
    assert_error(
        &["ik", "--robot", "scr3", "--position", "0.4,0"],
        "expected 3 values",
    );
}
