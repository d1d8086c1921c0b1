//! Writing a [`Plan`] to files, all or nothing.
//!
//! Files (in the output directory; `FORMAT` is `csv` or `json`):
//! * `joint_trajectory.FORMAT`: `time_s, q1..q7 (rad), qd1..qd7 (rad/s)`, one row per 16 ms
//!   sample (the last interval may be shorter); with [`Format::Ros2Yaml`] it is
//!   `joint_trajectory.yaml`, a `control_msgs/action/FollowJointTrajectory` goal (see
//!   [`ros2`]), and the two TCP files are CSV;
//! * `tcp_raw.FORMAT`: the policy's raw TCP path, `step, time_s, x_m, y_m, z_m` (`base`);
//! * `tcp_smoothed.FORMAT`: the smoothed, timed TCP path, `time_s, x/y/z_m, vx/vy/vz_m_s,
//!   ax/ay/az_m_s2` (`base`);
//! * optionally an MCAP recording: by default ROS 2 ([`McapProfile::Ros2`], see [`ros2`]:
//!   `ros2 bag`, `rosbags` and Foxglove read it), or the older JSON channels for Foxglove
//!   ([`McapProfile::Json`]).
//!
//! Every file is written to `NAME.tmp` first and renamed only when all of them were written, so
//! an error leaves no partial output. Numbers are printed in Rust's shortest round-trip form,
//! so equal plans give byte-identical files.
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use m2acd_kinematics::Robot;
use m2acd_sim::McapRecorder;

use crate::plan::Plan;

pub mod ros2;

pub use ros2::SceneInfo;

/// File format of the trajectory files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object per file, columns as arrays.
    Json,
    /// The joint trajectory as a `control_msgs/action/FollowJointTrajectory` goal in YAML
    /// (`ros2 action send_goal`); the TCP paths as CSV.
    Ros2Yaml,
}

/// Which channels the MCAP recording has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum McapProfile {
    /// The ROS 2 profile: CDR messages of standard ROS 2 types (see [`ros2`]).
    Ros2,
    /// JSON channels (`foxglove.*` and `m2acd.*` schemas), Foxglove only.
    Json,
}

/// An MCAP recording to write along with the files.
#[derive(Debug, Clone, Copy)]
pub struct McapRequest<'a> {
    /// Path of the recording.
    pub path: &'a Path,
    /// Channel profile.
    pub profile: McapProfile,
    /// The planner's robot (URDF and FK of the final trajectory; used by [`McapProfile::Ros2`]).
    pub robot: &'a Robot,
    /// Obstacles and target size for the markers.
    pub scene: SceneInfo<'a>,
}

/// Why output files could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file system operation failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The MCAP recorder failed.
    #[error("cannot record {path}: {message}")]
    Mcap {
        /// The path.
        path: String,
        /// What failed.
        message: String,
    },
    /// An output path that may not be written: it names another output of the same command,
    /// or something other than a regular file (a directory, a device such as `/dev/null`, a
    /// FIFO, a symbolic link), which renaming onto it would replace.
    #[error("will not write {path}: {message}")]
    Refused {
        /// The path.
        path: String,
        /// Why.
        message: String,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// `v` with a negative zero written as `0` (`-0.0 + 0.0 = +0.0`; every other value is
/// unchanged): a velocity or an angle that rounds to zero reads `0`, not `-0`.
pub fn unsigned_zero(v: f64) -> f64 {
    v + 0.0
}

/// A table: column names and rows of numbers.
struct Table {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    /// CSV or JSON (the tables of [`Format::Ros2Yaml`] are CSV).
    fn render(&self, format: Format) -> String {
        let mut s = String::new();
        match format {
            Format::Csv | Format::Ros2Yaml => {
                s.push_str(&self.columns.join(","));
                s.push('\n');
                for row in &self.rows {
                    for (i, v) in row.iter().enumerate() {
                        if i > 0 {
                            s.push(',');
                        }
                        let _ = write!(s, "{}", unsigned_zero(*v));
                    }
                    s.push('\n');
                }
            }
            Format::Json => {
                let mut obj = serde_json::Map::new();
                for (c, name) in self.columns.iter().enumerate() {
                    let col: Vec<f64> = self.rows.iter().map(|r| unsigned_zero(r[c])).collect();
                    obj.insert(name.clone(), serde_json::json!(col));
                }
                s = serde_json::to_string(&serde_json::Value::Object(obj))
                    .expect("finite numbers serialise");
                s.push('\n');
            }
        }
        s
    }
}

fn joint_table(plan: &Plan) -> Table {
    let n = plan.joint_names.len();
    let mut columns = vec!["time_s".to_string()];
    columns.extend((1..=n).map(|i| format!("q{i}_rad")));
    columns.extend((1..=n).map(|i| format!("qd{i}_rad_s")));
    let rows = plan
        .joints
        .iter()
        .map(|s| {
            let mut r = vec![s.time_s];
            r.extend(&s.q_rad);
            r.extend(&s.qd_rad_s);
            r
        })
        .collect();
    Table { columns, rows }
}

fn raw_table(plan: &Plan) -> Table {
    let columns = ["step", "time_s", "x_m", "y_m", "z_m"]
        .map(String::from)
        .to_vec();
    let rows = plan
        .raw_tcp_m
        .iter()
        .zip(&plan.rollout)
        .enumerate()
        .map(|(i, (p, f))| vec![i as f64, f.time_s, p[0], p[1], p[2]])
        .collect();
    Table { columns, rows }
}

fn smoothed_table(plan: &Plan) -> Table {
    let columns = [
        "time_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "ax_m_s2", "ay_m_s2",
        "az_m_s2",
    ]
    .map(String::from)
    .to_vec();
    let rows = plan
        .tcp_path
        .iter()
        .map(|s| {
            let mut r = vec![s.time_s];
            r.extend(s.position_m);
            r.extend(s.velocity_m_s);
            r.extend(s.acceleration_m_s2);
            r
        })
        .collect();
    Table { columns, rows }
}

fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// Temporary files written so far; removed on drop unless committed.
struct Staged {
    files: Vec<(PathBuf, PathBuf)>,
    /// The output directories this command created, deepest first: removed again (when
    /// empty) if it fails, so that a refused output leaves no empty folder behind.
    created_dirs: Vec<PathBuf>,
    committed: bool,
}

impl Staged {
    /// Creates `out_dir` (and its missing parents) for the files to stage.
    fn in_dir(out_dir: &Path) -> Result<Self, OutputError> {
        let mut created_dirs = Vec::new();
        let mut d = Some(out_dir);
        while let Some(dir) = d.filter(|d| !d.as_os_str().is_empty() && !d.exists()) {
            created_dirs.push(dir.to_path_buf());
            d = dir.parent();
        }
        let staged = Staged {
            files: Vec::new(),
            created_dirs,
            committed: false,
        };
        std::fs::create_dir_all(out_dir).map_err(io_err(out_dir))?;
        Ok(staged)
    }
}

impl Staged {
    /// Renames every temporary onto its final path, after checking them all: the final paths
    /// are distinct, and none is anything but a regular file where it exists (a rename would
    /// replace a device node or a FIFO with a file, and the check keeps a later rename from
    /// failing after earlier ones succeeded). Returns the final paths in order.
    fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        let refuse = |path: &Path, message: &str| OutputError::Refused {
            path: path.display().to_string(),
            message: message.into(),
        };
        for (k, (_, path)) in self.files.iter().enumerate() {
            if self.files[..k].iter().any(|(_, p)| p == path) {
                return Err(refuse(path, "it is also another output of this command"));
            }
            match std::fs::symlink_metadata(path) {
                Ok(m) if !m.file_type().is_file() => {
                    return Err(refuse(
                        path,
                        "it exists and is not a regular file (a directory, device, FIFO or \
                         symbolic link)",
                    ))
                }
                _ => {}
            }
        }
        let mut finals = Vec::with_capacity(self.files.len());
        for (tmp, path) in &self.files {
            std::fs::rename(tmp, path).map_err(io_err(path))?;
            finals.push(path.clone());
        }
        self.committed = true;
        Ok(finals)
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            for (tmp, _) in &self.files {
                let _ = std::fs::remove_file(tmp);
            }
            for dir in &self.created_dirs {
                let _ = std::fs::remove_dir(dir);
            }
        }
    }
}

/// Records an MCAP file for `mcap_path` among the staged files: `record` writes
/// `NAME.tmp` (itself through `NAME.tmp.tmp`, renamed when complete) and returns its path; it
/// is renamed onto `mcap_path` with the others. A path that is no file name or a directory is
/// refused before anything is written.
fn stage_mcap(
    staged: &mut Staged,
    mcap_path: &Path,
    record: impl FnOnce(&Path) -> Result<PathBuf, m2acd_sim::SimError>,
) -> Result<(), OutputError> {
    let refuse = |message: &str| OutputError::Mcap {
        path: mcap_path.display().to_string(),
        message: message.into(),
    };
    if mcap_path.file_name().is_none() || mcap_path.as_os_str().to_string_lossy().ends_with('/') {
        return Err(refuse("not a file name"));
    }
    if mcap_path.is_dir() {
        return Err(refuse("is a directory"));
    }
    let written = record(&tmp_path(mcap_path)).map_err(|e| refuse(&e.to_string()))?;
    staged.files.push((written, mcap_path.to_path_buf()));
    Ok(())
}

/// Writes the trajectory files into `out_dir` (created if missing) and, if `mcap` is given,
/// the MCAP recording. Returns the final paths, in the order of the module docs.
pub fn write_plan(
    plan: &Plan,
    out_dir: &Path,
    format: Format,
    mcap: Option<&McapRequest<'_>>,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut staged = Staged::in_dir(out_dir)?;
    let (table_format, joints_file) = match format {
        Format::Csv => (Format::Csv, None),
        Format::Json => (Format::Json, None),
        Format::Ros2Yaml => (
            Format::Csv,
            Some((
                "joint_trajectory.yaml",
                ros2::follow_joint_trajectory_yaml(plan),
            )),
        ),
    };
    let ext = match table_format {
        Format::Json => "json",
        _ => "csv",
    };
    let mut files: Vec<(String, String)> = Vec::new();
    match joints_file {
        Some((name, text)) => files.push((name.to_string(), text)),
        None => files.push((
            format!("joint_trajectory.{ext}"),
            joint_table(plan).render(table_format),
        )),
    }
    files.push((
        format!("tcp_raw.{ext}"),
        raw_table(plan).render(table_format),
    ));
    files.push((
        format!("tcp_smoothed.{ext}"),
        smoothed_table(plan).render(table_format),
    ));
    for (name, text) in files {
        let path = out_dir.join(name);
        let tmp = tmp_path(&path);
        let mut file = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
        staged.files.push((tmp.clone(), path));
        file.write_all(text.as_bytes())
            .and_then(|_| file.sync_all())
            .map_err(io_err(&tmp))?;
    }
    if let Some(request) = mcap {
        stage_mcap(&mut staged, request.path, |staging| match request.profile {
            McapProfile::Ros2 => ros2::record_plan(plan, request.robot, &request.scene, staging),
            McapProfile::Json => {
                let mut rec = McapRecorder::create(staging)?;
                for f in plan.frames() {
                    rec.record(&f)?;
                }
                let smoothed: Vec<[f64; 3]> = plan.tcp_path.iter().map(|s| s.position_m).collect();
                let end_s = plan.rollout.last().map_or(0.0, |f| f.time_s);
                rec.record_path("/smoothed_path", end_s, &smoothed)?;
                rec.record_path("/raw_path", end_s, &plan.raw_tcp_m)?;
                rec.finish()
            }
        })?;
    }
    staged.commit()
}

/// A CSV file to write with [`write_csv_files`]: its name, header and rows.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvFile {
    /// File name inside the output directory.
    pub name: String,
    /// Column names.
    pub columns: Vec<String>,
    /// Rows of numbers (each as long as `columns`).
    pub rows: Vec<Vec<f64>>,
}

/// Writes every file of `files` into `out_dir` (created if missing), all or nothing (each to
/// `NAME.tmp` first, renamed when all were written). Returns the final paths in order.
pub fn write_csv_files(out_dir: &Path, files: &[CsvFile]) -> Result<Vec<PathBuf>, OutputError> {
    write_csv_files_and_mcap(out_dir, files, None)
}

/// A recording to write beside CSV files: its path and the function that records it to the
/// staging path it is given (returning the path it wrote, see [`ros2::record_joint_trajectory`]).
pub type McapWrite<'a> = (
    &'a Path,
    &'a dyn Fn(&Path) -> Result<PathBuf, m2acd_sim::SimError>,
);

/// [`write_csv_files`] and, if given, an MCAP recording, all or nothing: the CSV files and the
/// recording are written to temporary names first and renamed only when every one succeeded
/// (an unwritable `--mcap` path leaves no CSV file either). Returns the final paths in order,
/// the recording last.
pub fn write_csv_files_and_mcap(
    out_dir: &Path,
    files: &[CsvFile],
    mcap: Option<McapWrite<'_>>,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut staged = Staged::in_dir(out_dir)?;
    for f in files {
        let text = Table {
            columns: f.columns.clone(),
            rows: f.rows.clone(),
        }
        .render(Format::Csv);
        let path = out_dir.join(&f.name);
        let tmp = tmp_path(&path);
        let mut file = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
        staged.files.push((tmp.clone(), path));
        file.write_all(text.as_bytes())
            .and_then(|_| file.sync_all())
            .map_err(io_err(&tmp))?;
    }
    if let Some((path, record)) = mcap {
        stage_mcap(&mut staged, path, record)?;
    }
    staged.commit()
}

/// Writes `text` to `path` all or nothing: to `NAME.tmp` first (synced), renamed onto `path`
/// when complete, the temporary removed on failure.
pub fn write_text_file(path: &Path, text: &str) -> Result<PathBuf, OutputError> {
    let tmp = tmp_path(path);
    let staged = Staged {
        files: vec![(tmp.clone(), path.to_path_buf())],
        created_dirs: Vec::new(),
        committed: false,
    };
    let mut file = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
    file.write_all(text.as_bytes())
        .and_then(|_| file.sync_all())
        .map_err(io_err(&tmp))?;
    staged.commit()?;
    Ok(path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_write_negative_zero_as_zero() {
        let t = Table {
            columns: vec!["a".into(), "b".into(), "c".into()],
            rows: vec![vec![-0.0, -1.5, 0.25]],
        };
        assert_eq!(t.render(Format::Csv), "a,b,c\n0,-1.5,0.25\n");
        assert_eq!(
            t.render(Format::Json),
            "{\"a\":[0.0],\"b\":[-1.5],\"c\":[0.25]}\n"
        );
        // Tiny negatives keep their sign: only the zero's is dropped.
        assert_eq!(unsigned_zero(-1e-300), -1e-300);
        assert!(unsigned_zero(-0.0).is_sign_positive());
    }
}
