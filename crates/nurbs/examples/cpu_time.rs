//! CPU (user) time per call of the benchmark cases, less sensitive to a loaded shared machine
//! than criterion's wall clock: `cargo run --release -p m2acd-nurbs --example cpu_time`.
use m2acd_nurbs::{
    approximate, interpolate, ApproximationOptions, ApproximationTarget, InterpolationOptions,
};
use nalgebra::Vector3;
use std::hint::black_box;

fn points(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64 * 3.0 * std::f64::consts::TAU;
            let w = 0.001 * (37.0 * t).sin();
            Vector3::new(
                (0.1 + w) * t.cos(),
                (0.1 + w) * t.sin(),
                0.05 * t / std::f64::consts::TAU + w,
            )
        })
        .collect()
}

/// User CPU seconds of this process (Linux /proc, 10 ms ticks).
fn user_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    f.get(11).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0) / 100.0
}

fn measure(name: &str, reps: usize, mut f: impl FnMut()) {
    f();
    let (u0, t0) = (user_s(), std::time::Instant::now());
    for _ in 0..reps {
        f();
    }
    let (cpu, wall) = (user_s() - u0, t0.elapsed().as_secs_f64());
    println!(
        "{name:40} user {:9.4} ms/call   wall {:9.4} ms/call",
        cpu * 1e3 / reps as f64,
        wall * 1e3 / reps as f64
    );
}

fn main() {
    let p10k = points(10_000);
    measure("interpolate n=10000", 400, || {
        black_box(interpolate(&p10k, &InterpolationOptions::default()).unwrap());
    });
    let curve = interpolate(&points(1_000), &InterpolationOptions::default()).unwrap();
    let us: Vec<f64> = (0..10_000).map(|i| i as f64 / 9_999.0).collect();
    let mut out = Vec::with_capacity(us.len());
    measure("evaluate 10000 points", 1000, || {
        curve.points_into(&us, &mut out);
        black_box(&out);
    });
    measure("evaluate 10000 points + 1st derivative", 1000, || {
        let mut ev = curve.evaluator();
        let mut acc = Vector3::zeros();
        for &u in &us {
            let (p, d) = ev.point_and_tangent(u);
            acc += p + d;
        }
        black_box(acc);
    });
    let opts = ApproximationOptions {
        target: ApproximationTarget::ControlPoints(1_000),
        ..Default::default()
    };
    measure("approximate n=10000 ctrl=1000", 200, || {
        black_box(approximate(&p10k, &opts).unwrap());
    });
}
