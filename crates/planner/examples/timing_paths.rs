//! Times joint paths with `m2acd_planner::timing::time_optimal` for `benches/compare_timing.py`.
//!
//! Reads one JSON object from stdin:
//! `{"max_velocity_rad_s": [...], "max_acceleration_rad_s2": [...], "grid_intervals": 1000,
//!   "polyline_tolerance_rad": null, "refine_rounds": 0, "repeats": 20,
//!   "paths": [[[q...], ...], ...]}`
//! and prints one JSON object: per path the duration, the stretch, the deviation from the
//! polyline, the knots and grid (so the script rebuilds the same spline and grid for
//! `toppra`), the median wall time and the mean thread CPU time (Linux) of `repeats` calls
//! after the first.
//!
//! `cargo run --release -p m2acd-planner --example timing_paths < paths.json`

use std::io::Read;
use std::time::Instant;

use m2acd_planner::timing::{time_optimal, JointLimits, TimingOptions};
use serde_json::{json, Value};

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// CPU time of this thread, s, from Linux's `/proc/thread-self/schedstat` (its first field is
/// the time on CPU in ns); `None` elsewhere.
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn main() {
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .expect("read stdin");
    let input: Value = serde_json::from_str(&text).expect("JSON on stdin");
    let limits = JointLimits {
        max_velocity_rad_s: floats(&input["max_velocity_rad_s"]),
        max_acceleration_rad_s2: floats(&input["max_acceleration_rad_s2"]),
        max_jerk_rad_s3: None,
    };
    let options = TimingOptions {
        grid_intervals: input["grid_intervals"].as_u64().unwrap_or(1000) as usize,
        polyline_tolerance_rad: input["polyline_tolerance_rad"].as_f64(),
        refine_rounds: input["refine_rounds"].as_u64().unwrap_or(0) as usize,
        ..TimingOptions::default()
    };
    let repeats = input["repeats"].as_u64().unwrap_or(20).max(1) as usize;
    let mut results = Vec::new();
    for path in input["paths"].as_array().expect("paths") {
        let path: Vec<Vec<f64>> = path
            .as_array()
            .expect("a path")
            .iter()
            .map(floats)
            .collect();
        let traj = match time_optimal(&path, &limits, &options) {
            Ok(t) => t,
            Err(e) => {
                results.push(json!({ "error": e.to_string() }));
                continue;
            }
        };
        let mut times = Vec::with_capacity(repeats);
        let cpu0 = thread_cpu_s();
        for _ in 0..repeats {
            let start = Instant::now();
            let again = time_optimal(&path, &limits, &options).expect("same as the first call");
            times.push(start.elapsed().as_secs_f64());
            assert_eq!(again.duration_s.to_bits(), traj.duration_s.to_bits());
        }
        // The kernel accounts CPU time in scheduler ticks here: the mean over all calls.
        let cpu_mean = cpu0
            .zip(thread_cpu_s())
            .map(|(a, b)| (b - a) / repeats as f64);
        times.sort_by(f64::total_cmp);
        results.push(json!({
            "duration_s": traj.duration_s,
            "limit_stretch": traj.limit_stretch,
            "max_deviation_from_polyline_rad": traj.max_deviation_from_polyline_rad,
            "samples": traj.time_s.len(),
            "knots_s": traj.knots_s,
            "knots_rad": traj.knots_rad,
            "grid_s": traj.grid_s,
            "time_median_s": times[times.len() / 2],
            "time_min_s": times[0],
            "cpu_mean_s": cpu_mean,
        }));
    }
    println!("{}", json!({ "results": results }));
}
