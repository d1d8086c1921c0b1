//! Criterion benchmarks of the NURBS crate (issue 3): interpolation of n = 11..10,000 3-D
//! points, evaluation of 10,000 parameters, approximation of 10,000 points with 1,000 control
//! points. `benches/compare_nurbs.py` runs scipy/geomdl on the same data (same generator).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use m2acd_nurbs::{
    approximate, interpolate, ApproximationOptions, ApproximationTarget, InterpolationOptions,
};
use nalgebra::Vector3;
use std::hint::black_box;

/// The comparison data: a 3-turn helix (radius 0.1 m, pitch 0.05 m) with a deterministic
/// ±1 mm wobble, `n` points — the same formula as `compare_nurbs.py`'s `points(n)`.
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

fn bench_interpolate(c: &mut Criterion) {
    let mut g = c.benchmark_group("nurbs_interpolate");
    for n in [11usize, 100, 1_000, 10_000] {
        let pts = points(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &pts, |b, pts| {
            b.iter(|| interpolate(black_box(pts), &InterpolationOptions::default()).unwrap())
        });
    }
    g.finish();
}

fn bench_evaluate(c: &mut Criterion) {
    let curve = interpolate(&points(1_000), &InterpolationOptions::default()).unwrap();
    let us: Vec<f64> = (0..10_000).map(|i| i as f64 / 9_999.0).collect();
    let mut g = c.benchmark_group("nurbs_evaluate_10000");
    g.throughput(Throughput::Elements(us.len() as u64));
    let mut out = Vec::with_capacity(us.len());
    g.bench_function("points", |b| {
        b.iter(|| {
            curve.points_into(black_box(&us), &mut out);
            black_box(out.len())
        })
    });
    g.bench_function("points_and_first_derivatives", |b| {
        b.iter(|| {
            let mut ev = curve.evaluator();
            let mut acc = Vector3::zeros();
            for &u in black_box(&us) {
                let (p, d) = ev.point_and_tangent(u);
                acc += p + d;
            }
            black_box(acc)
        })
    });
    g.finish();
}

fn bench_approximate(c: &mut Criterion) {
    let pts = points(10_000);
    let opts = ApproximationOptions {
        target: ApproximationTarget::ControlPoints(1_000),
        ..Default::default()
    };
    let mut g = c.benchmark_group("nurbs_approximate");
    g.throughput(Throughput::Elements(pts.len() as u64));
    g.bench_function("n10000_ctrl1000", |b| {
        b.iter(|| approximate(black_box(&pts), &opts).unwrap())
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_interpolate,
    bench_evaluate,
    bench_approximate
);
criterion_main!(benches);
