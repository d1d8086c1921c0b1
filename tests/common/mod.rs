//! Helpers shared by the CLI tests: reading the written joint trajectory back.

use std::path::Path;

/// The rows of a `joint_trajectory.csv` (`time_s`, q rad, qd rad/s), header skipped.
pub fn trajectory_rows(file: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(file)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// Largest `|6 · third divided difference|` of the rows' joint positions (columns `1..=dof`),
/// rad/s³, over the windows whose steps are all ≥ 1 ms: a weighted mean of the jerk (the
/// B-spline Peano kernel is ≥ 0), so at most its largest magnitude.
#[allow(clippy::needless_range_loop)] // joint j of rows i..i+3
pub fn largest_jerk(rows: &[Vec<f64>], dof: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for w in rows.windows(4) {
        let t: Vec<f64> = w.iter().map(|r| r[0]).collect();
        if (0..3).any(|i| t[i + 1] - t[i] < 1e-3) {
            continue;
        }
        for j in 1..=dof {
            let d1: Vec<f64> = (0..3)
                .map(|i| (w[i + 1][j] - w[i][j]) / (t[i + 1] - t[i]))
                .collect();
            let d2: Vec<f64> = (0..2)
                .map(|i| (d1[i + 1] - d1[i]) / (t[i + 2] - t[i]))
                .collect();
            worst = worst.max((6.0 * (d2[1] - d2[0]) / (t[3] - t[0])).abs());
        }
    }
    worst
}
