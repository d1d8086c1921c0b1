//! Prints the IK table of BENCHMARKS.md: for 10,000 random reachable poses per robot
//! (`FK(q)`, `q` uniform within the limits, ChaCha8 seed 2026), solved from a fixed ready
//! configuration with restarts on one thread: success %, median and p95 µs per solve, mean
//! iterations, max position and rotation error of the successful solves.
//!
//! `cargo run --release --example ik_table [-- --poses-out FILE]`; with `--poses-out` the Panda
//! poses are also written as CSV (`q1..q7,x,y,z,qx,qy,qz,qw`, metres / rad, base `panda_link0`,
//! tip `panda_link8`) for `benches/compare_ik.py`.

use std::io::Write;
use std::time::Instant;

use m2acd_kinematics::{InverseKinematicsSolver, NewtonMp, Robot, Scr3Decoupled};
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 10_000;
const SCR3_READY: [f64; 7] = [0.0, 0.6, 0.0, 1.2, 0.0, 0.9, 0.0];
const PANDA_READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn poses(robot: &Robot, seed: u64) -> Vec<(Vec<f64>, Isometry3<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..N)
        .map(|_| {
            let q: Vec<f64> = robot
                .lower_limits_rad()
                .iter()
                .zip(robot.upper_limits_rad())
                .map(|(lo, hi)| rng.random_range(*lo..=*hi))
                .collect();
            let t = robot.fk(&q).expect("q within limits");
            (q, t)
        })
        .collect()
}

fn row(
    label: &str,
    robot: &Robot,
    solver: &dyn InverseKinematicsSolver,
    seed: &[f64],
    targets: &[(Vec<f64>, Isometry3<f64>)],
) {
    let mut times_us = Vec::with_capacity(targets.len());
    let (mut ok, mut iters, mut maxp, mut maxr) = (0usize, 0usize, 0.0_f64, 0.0_f64);
    for (_, t) in targets {
        let start = Instant::now();
        let r = solver.solve(robot, t, seed);
        times_us.push(start.elapsed().as_secs_f64() * 1e6);
        match r {
            Ok(s) => {
                ok += 1;
                iters += s.iterations;
                maxp = maxp.max(s.position_error_m);
                maxr = maxr.max(s.rotation_error_rad);
            }
            Err(m2acd_kinematics::KinematicsError::Unreachable { best }) => {
                iters += best.iterations
            }
            Err(e) => panic!("{label}: {e}"),
        }
    }
    times_us.sort_by(f64::total_cmp);
    let pct = |p: f64| times_us[((times_us.len() as f64 - 1.0) * p).round() as usize];
    println!(
        "| {label} | {:.2} % | {:.1} | {:.1} | {:.1} | {:.1e} | {:.1e} |",
        100.0 * ok as f64 / targets.len() as f64,
        pct(0.5),
        pct(0.95),
        iters as f64 / targets.len() as f64,
        maxp,
        maxr
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let poses_out = args
        .iter()
        .position(|a| a == "--poses-out")
        .and_then(|i| args.get(i + 1));
    let scr3 = Robot::scr3();
    let panda = Robot::panda();
    let scr3_targets = poses(&scr3, 2026);
    let panda_targets = poses(&panda, 2026);
    if let Some(path) = poses_out {
        let tmp = format!("{path}.tmp");
        let mut f =
            std::io::BufWriter::new(std::fs::File::create(&tmp).expect("create the poses file"));
        writeln!(f, "q1,q2,q3,q4,q5,q6,q7,x,y,z,qx,qy,qz,qw").unwrap();
        for (q, t) in &panda_targets {
            let p = t.translation.vector;
            let r = t.rotation.coords;
            let qs: Vec<String> = q.iter().map(|v| format!("{v:.17e}")).collect();
            writeln!(
                f,
                "{},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e}",
                qs.join(","),
                p.x,
                p.y,
                p.z,
                r.x,
                r.y,
                r.z,
                r.w
            )
            .unwrap();
        }
        f.into_inner().expect("flush").sync_all().expect("sync");
        std::fs::rename(&tmp, path).expect("rename the poses file");
        eprintln!("wrote {path}");
    }
    println!("10,000 random reachable poses per row, fixed seed configuration, one thread.\n");
    println!("| robot / solver / tolerance | success | median µs | p95 µs | mean iterations | max pos. err. (m) | max rot. err. (rad) |");
    println!("|---|---|---|---|---|---|---|");
    for tol in [1e-6, 1e-9] {
        let d = Scr3Decoupled::default().with_tolerances(tol, tol);
        row(
            &format!("SCR3 / Scr3Decoupled / {tol:.0e}"),
            &scr3,
            &d,
            &SCR3_READY,
            &scr3_targets,
        );
    }
    for tol in [1e-6, 1e-9] {
        let n = NewtonMp::default().with_tolerances(tol, tol);
        row(
            &format!("SCR3 / NewtonMp / {tol:.0e}"),
            &scr3,
            &n,
            &SCR3_READY,
            &scr3_targets,
        );
    }
    for tol in [1e-6, 1e-9] {
        let n = NewtonMp::default().with_tolerances(tol, tol);
        row(
            &format!("Panda / NewtonMp / {tol:.0e}"),
            &panda,
            &n,
            &PANDA_READY,
            &panda_targets,
        );
    }
    // Warm start, as the simulator calls the decoupled solver every step: seed 0.01 rad off.
    let d = Scr3Decoupled::default();
    let mut times_us = Vec::with_capacity(N);
    let mut ok = 0;
    for (q, t) in &scr3_targets {
        let seed: Vec<f64> = q.iter().map(|v| v + 0.01).collect();
        let start = Instant::now();
        ok += d.solve(&scr3, t, &seed).is_ok() as usize;
        times_us.push(start.elapsed().as_secs_f64() * 1e6);
    }
    times_us.sort_by(f64::total_cmp);
    println!(
        "\nSCR3 / Scr3Decoupled / 1e-9, warm start (seed = answer + 0.01 rad): success {:.2} %, median {:.2} µs, p95 {:.2} µs",
        100.0 * ok as f64 / N as f64,
        times_us[N / 2],
        times_us[N * 95 / 100]
    );
}
