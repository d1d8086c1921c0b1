//! `m2acd._native.Policy` and `plan`: bindings of `m2acd-planner` (no logic here). The numpy
//! `m2acd.export.Policy` is a thin wrapper over `Policy`, so Python and the Rust planner act
//! with one implementation of the acting rules.

use std::sync::Mutex;

use m2acd_planner::plan::{PlanError, PlanRequest, Smoothing, TrajectoryLimits};
use m2acd_planner::{default_policy, Policy, PolicyError};
use numpy::PyArrayDyn;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, check_finite, positive, rows_f64, to_owned, value_error};

fn policy_error(e: PolicyError) -> PyErr {
    match e {
        PolicyError::Io { .. } => PyOSError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

fn plan_error(e: PlanError) -> PyErr {
    match e {
        PlanError::Policy(p) => policy_error(p),
        PlanError::Sim(s) => crate::sim::sim_error(s),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A trained policy (``policy.json`` + ``policy.safetensors``), acting deterministically by
/// its file's rule (``m2acd-eq8``, ``darc`` or ``actor``). ``Policy.load(dir)``,
/// ``Policy.default()`` (the embedded one).
#[pyclass(module = "m2acd", frozen, name = "Policy")]
pub struct PyPolicy {
    inner: Mutex<Policy>,
}

impl PyPolicy {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Policy>> {
        self.inner
            .lock()
            .map_err(|_| PyRuntimeError::new_err("policy lock poisoned"))
    }
}

#[pymethods]
impl PyPolicy {
    /// Loads a policy directory.
    #[staticmethod]
    fn load(directory: std::path::PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Mutex::new(Policy::load_dir(&directory).map_err(policy_error)?),
        })
    }

    /// The embedded default policy.
    #[staticmethod]
    fn default() -> PyResult<Self> {
        Ok(Self {
            inner: Mutex::new(default_policy().map_err(policy_error)?),
        })
    }

    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> PyResult<usize> {
        Ok(self.lock()?.observation_dim())
    }

    /// Action length.
    #[getter]
    fn act_dim(&self) -> PyResult<usize> {
        Ok(self.lock()?.action_dim())
    }

    /// The algorithm that trained it.
    #[getter]
    fn algorithm(&self) -> PyResult<String> {
        Ok(self.lock()?.algorithm().to_string())
    }

    /// Raw observations ``(N, obs_dim)`` float32 → actions ``(N, act_dim)`` float32.
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let p = self.lock()?;
        let (od, ad) = (p.observation_dim(), p.action_dim());
        let a = to_owned::<f32>(obs, "obs", "float32")?;
        if a.shape.len() != 2 || a.shape[1] != od {
            return Err(value_error(
                "obs",
                format!("observation must be [n, {od}], got {:?}", a.shape),
            ));
        }
        check_finite("obs", &a.data)?;
        let n = a.shape[0];
        let mut out = vec![0.0f32; n * ad];
        for (o, act) in a.data.chunks_exact(od).zip(out.chunks_exact_mut(ad)) {
            p.act(o, act).map_err(policy_error)?;
        }
        array(py, &[n, ad], out)
    }
}

/// Plans with the policy (default: the embedded one; an ``m2acd.Policy``, the
/// ``m2acd.export.Policy`` of ``load_policy``, or a policy directory) from ``start`` to ``target`` (TCP
/// positions, m, ``base`` frame), as ``m2acd plan`` does. Returns a dict: ``success``,
/// ``steps``, ``final_error_m``, ``path_length_m``, ``g1_raw``, ``g1_smoothed``,
/// ``duration_s``, ``max_joint_speed_rad_s``, ``planning_time_s``, ``joint_names``,
/// ``time_s`` ``(T,)``, ``q_rad`` / ``qd_rad_s`` ``(T, dof)``, ``tcp_m`` ``(T, 3)`` and
/// ``raw_tcp_m`` ``(S, 3)``.
#[pyfunction]
#[pyo3(signature = (start, target, *, policy=None, start_rpy=None, smoothing="keypoints", keypoints=11, tolerance_m=0.006, max_speed_m_s=0.25, max_accel_m_s2=1.0))]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    start: &Bound<'py, PyAny>,
    target: &Bound<'py, PyAny>,
    policy: Option<&Bound<'py, PyAny>>,
    start_rpy: Option<&Bound<'py, PyAny>>,
    smoothing: &str,
    keypoints: i64,
    tolerance_m: f64,
    max_speed_m_s: f64,
    max_accel_m_s2: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let v3 = |o: &Bound<'py, PyAny>, name: &str| -> PyResult<[f64; 3]> {
        let v = crate::convert::vector_f64(o, name, 3)?;
        Ok([v[0], v[1], v[2]])
    };
    let smoothing = match smoothing {
        "keypoints" => Smoothing::Keypoints(crate::convert::count("keypoints", keypoints)?),
        "approximate" => Smoothing::Approximate {
            tolerance_m: positive("tolerance_m", tolerance_m, false)?,
        },
        "none" => Smoothing::None,
        other => {
            return Err(value_error(
                "smoothing",
                format!("expected \"keypoints\", \"approximate\" or \"none\", got {other:?}"),
            ))
        }
    };
    let request = PlanRequest {
        start_m: v3(start, "start")?,
        start_rpy_rad: start_rpy.map(|r| v3(r, "start_rpy")).transpose()?,
        target_m: v3(target, "target")?,
        smoothing,
        limits: TrajectoryLimits {
            tcp_max_speed_m_s: positive("max_speed_m_s", max_speed_m_s, false)?,
            tcp_max_accel_m_s2: positive("max_accel_m_s2", max_accel_m_s2, false)?,
            ..TrajectoryLimits::default()
        },
    };
    // `m2acd.Policy`, the `m2acd.export.Policy` wrapping one (`load_policy`), or a policy
    // directory.
    let native: Option<Bound<'py, PyPolicy>> = match policy {
        None => None,
        Some(p) => Some(if let Ok(n) = p.cast::<PyPolicy>() {
            n.clone()
        } else if let Ok(n) = p
            .getattr("_native")
            .and_then(|n| Ok(n.cast_into::<PyPolicy>()?))
        {
            n
        } else if let Ok(dir) = p.extract::<std::path::PathBuf>() {
            Bound::new(py, PyPolicy::load(dir)?)?
        } else {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "policy: expected m2acd.Policy, m2acd.export.Policy or a policy directory, got {}",
                p.get_type().name()?
            )));
        }),
    };
    let owned;
    let borrowed;
    let guard;
    let policy: &Policy = match &native {
        Some(p) => {
            borrowed = p.borrow();
            guard = borrowed.lock()?;
            &guard
        }
        None => {
            owned = default_policy().map_err(policy_error)?;
            &owned
        }
    };
    let result = m2acd_planner::plan(policy, &request).map_err(plan_error)?;
    let d = &result.diagnostics;
    let out = PyDict::new(py);
    out.set_item("success", d.success)?;
    out.set_item("steps", d.steps)?;
    out.set_item("final_error_m", d.final_error_m)?;
    out.set_item("path_length_m", d.path_length_m)?;
    out.set_item("raw_path_length_m", d.raw_path_length_m)?;
    out.set_item("g1_raw", d.g1_raw)?;
    out.set_item("g1_smoothed", d.g1_smoothed)?;
    out.set_item("duration_s", d.duration_s)?;
    out.set_item("max_joint_speed_rad_s", d.max_joint_speed_rad_s)?;
    out.set_item("planning_time_s", d.planning_time_s)?;
    out.set_item("joint_names", result.joint_names.clone())?;
    let t = result.joints.len();
    let dof = result.joint_names.len();
    out.set_item(
        "time_s",
        array(py, &[t], result.joints.iter().map(|j| j.time_s).collect())?,
    )?;
    out.set_item(
        "q_rad",
        array(
            py,
            &[t, dof],
            result
                .joints
                .iter()
                .flat_map(|j| j.q_rad.iter().copied())
                .collect(),
        )?,
    )?;
    out.set_item(
        "qd_rad_s",
        array(
            py,
            &[t, dof],
            result
                .joints
                .iter()
                .flat_map(|j| j.qd_rad_s.iter().copied())
                .collect(),
        )?,
    )?;
    out.set_item(
        "tcp_m",
        array(
            py,
            &[result.tcp_path.len(), 3],
            result.tcp_path.iter().flat_map(|s| s.position_m).collect(),
        )?,
    )?;
    out.set_item(
        "raw_tcp_m",
        array(
            py,
            &[result.raw_tcp_m.len(), 3],
            result.raw_tcp_m.iter().flatten().copied().collect(),
        )?,
    )?;
    let _ = rows_f64;
    Ok(out)
}

/// ``m2acd.motion_plan(model, start, goal=None, *, goal_pose=None, seed=0, time_limit_s=1.0)``:
/// a collision-free joint path among the obstacles of ``model`` (an ``m2acd.CollisionModel``)
/// by RRT-Connect, shortcuts and NURBS corner rounding (``m2acd_planner::motion``).
///
/// ``start`` and ``goal`` are joint configurations, rad (``(dof,)``); or ``goal_pose`` is the
/// tip pose in the ``base`` frame, ``[x, y, z]`` (m, orientation free) or
/// ``[x, y, z, roll, pitch, yaw]`` (rad), reached by a collision-free IK solution. The same
/// seed gives the same path bit for bit. Returns a dict: ``planner`` (``"direct"`` or
/// ``"rrt-connect"``), ``path_rad`` ``(N, dof)`` (waypoints joined by free straight segments),
/// ``raw_path_rad`` (the search's path), ``goal_rad``, ``planning_time_s``,
/// ``simplify_time_s``, ``iterations``, ``path_length_rad``, ``min_clearance_m``.
///
/// Bad input (wrong length, NaN, values out of limits, a start or goal in collision, an
/// unreachable pose, both or neither goal) raises ``ValueError``; no path within the time limit
/// raises ``TimeoutError``.
#[pyfunction]
#[pyo3(signature = (model, start, goal=None, *, goal_pose=None, seed=0, time_limit_s=1.0))]
fn motion_plan<'py>(
    py: Python<'py>,
    model: &crate::scene::PyCollisionModel,
    start: &Bound<'py, PyAny>,
    goal: Option<&Bound<'py, PyAny>>,
    goal_pose: Option<&Bound<'py, PyAny>>,
    seed: u64,
    time_limit_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use m2acd_planner::motion::{self, Budget, Goal, MotionError, MotionOptions, MotionRequest};
    let m = model.model.clone();
    let dof = m.dof();
    let start_rad = crate::convert::vector_f64(start, "start", dof)?;
    let mut options = MotionOptions {
        seed,
        budget: Budget {
            time_limit_s: positive("time_limit_s", time_limit_s, false)?,
            ..Budget::default()
        },
        ..MotionOptions::default()
    };
    let goal = match (goal, goal_pose) {
        (Some(g), None) => Goal::Joints(crate::convert::vector_f64(g, "goal", dof)?),
        (None, Some(p)) => {
            let v: Vec<f64> = p
                .extract()
                .map_err(|_| value_error("goal_pose", "expected a sequence of 3 or 6 numbers"))?;
            check_finite("goal_pose", &v)?;
            let rotation = match v.len() {
                3 => {
                    options.goal.position_only = true;
                    nalgebra::UnitQuaternion::identity()
                }
                6 => nalgebra::UnitQuaternion::from_euler_angles(v[3], v[4], v[5]),
                n => {
                    return Err(value_error(
                        "goal_pose",
                        format!("expected 3 or 6 numbers, got {n}"),
                    ))
                }
            };
            Goal::Pose(nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::new(v[0], v[1], v[2]),
                rotation,
            ))
        }
        _ => {
            return Err(PyValueError::new_err(
                "give exactly one of goal (joints) and goal_pose",
            ))
        }
    };
    let request = MotionRequest { start_rad, goal };
    let result = py.detach(|| motion::motion_plan(&m, &request, &options));
    let p = match result {
        Ok(p) => p,
        Err(e @ MotionError::NoPlan { .. }) => {
            return Err(pyo3::exceptions::PyTimeoutError::new_err(e.to_string()))
        }
        Err(e @ MotionError::Internal(_)) => return Err(PyRuntimeError::new_err(e.to_string())),
        Err(e) => return Err(PyValueError::new_err(e.to_string())),
    };
    let out = PyDict::new(py);
    let rows = |path: &[Vec<f64>]| {
        array(
            py,
            &[path.len(), dof],
            path.iter().flatten().copied().collect(),
        )
    };
    out.set_item("planner", p.planner)?;
    out.set_item("path_rad", rows(&p.path_rad)?)?;
    out.set_item("raw_path_rad", rows(&p.raw_path_rad)?)?;
    out.set_item("goal_rad", array(py, &[dof], p.goal_rad.clone())?)?;
    out.set_item("planning_time_s", p.planning_time_s)?;
    out.set_item("simplify_time_s", p.simplify_time_s)?;
    out.set_item("iterations", p.stats.iterations)?;
    out.set_item("path_length_rad", p.path_length_rad())?;
    out.set_item("min_clearance_m", p.min_clearance_m)?;
    Ok(out)
}

/// Registers the class and the functions.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPolicy>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(motion_plan, m)?)?;
    Ok(())
}
