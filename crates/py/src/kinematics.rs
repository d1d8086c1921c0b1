//! `m2acd.Robot`, `m2acd.IkResult`, `m2acd.IkBatchResult`: bindings of `m2acd-kinematics`.
//!
//! Float64 throughout. Poses are `(4, 4)` homogeneous transforms `base → tip` (row-major numpy),
//! joint vectors `(dof,)` in rad (m for prismatic joints).

use std::sync::Arc;

use m2acd_kinematics::{
    build_solver, ik_path, BoxedSolver, IkOptions, IkSolution, KinematicsError, Robot, SolverKind,
};
use nalgebra::Isometry3;
use numpy::PyArrayDyn;
use pyo3::prelude::*;

use crate::convert::{
    array, check_finite, check_shape, count, isometry_rows_into, pose, pose_array, poses,
    poses_array, positive, rows_f64, to_owned, value_error, vector_f64,
};
use crate::errors::kinematics_error;

/// The result of one inverse kinematics solve, with its diagnostics.
///
/// Attributes: ``q`` (dof,) joint values [rad], within the joint limits;
/// ``position_error_m`` = ‖p_target − p(q)‖ [m]; ``rotation_error_rad`` = angle of
/// R_target R(q)ᵀ [rad]; ``iterations`` (Newton iterations over all attempts); ``restarts``
/// (random restarts used, 0 = solved from the seed).
#[pyclass(module = "m2acd", frozen, name = "IkResult")]
#[derive(Debug, Clone)]
pub struct IkResult {
    inner: IkSolution,
}

impl From<IkSolution> for IkResult {
    fn from(inner: IkSolution) -> Self {
        Self { inner }
    }
}

#[pymethods]
impl IkResult {
    /// Joint values, rad (m for prismatic joints), shape (dof,).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[self.inner.q.len()], self.inner.q.clone())
    }
    /// ‖p_target − p(q)‖, m.
    #[getter]
    fn position_error_m(&self) -> f64 {
        self.inner.position_error_m
    }
    /// Angle of R_target · R(q)ᵀ, rad.
    #[getter]
    fn rotation_error_rad(&self) -> f64 {
        self.inner.rotation_error_rad
    }
    /// Newton iterations over all attempts.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
    /// Random restarts used (0: solved from the seed).
    #[getter]
    fn restarts(&self) -> usize {
        self.inner.restarts
    }
    fn __repr__(&self) -> String {
        format!(
            "IkResult(q={:?}, position_error_m={:.3e}, rotation_error_rad={:.3e}, iterations={}, restarts={})",
            self.inner.q,
            self.inner.position_error_m,
            self.inner.rotation_error_rad,
            self.inner.iterations,
            self.inner.restarts
        )
    }
}

/// The results of ``Robot.ik_batch``: one row per target. Unsolved targets do not raise; their
/// row holds the best attempt and ``success`` is False.
///
/// Attributes (numpy arrays): ``q`` (N, dof) [rad], ``success`` (N,) bool,
/// ``position_error_m`` (N,) [m], ``rotation_error_rad`` (N,) [rad], ``iterations`` (N,),
/// ``restarts`` (N,).
#[pyclass(module = "m2acd", frozen, name = "IkBatchResult")]
pub struct IkBatchResult {
    dof: usize,
    rows: Vec<(bool, IkSolution)>,
}

#[pymethods]
impl IkBatchResult {
    /// Joint values, shape (N, dof), rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let data = self
            .rows
            .iter()
            .flat_map(|(_, s)| s.q.iter().copied())
            .collect();
        array(py, &[self.rows.len(), self.dof], data)
    }
    /// Whether each target was solved within tolerance, shape (N,).
    #[getter]
    fn success<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        array(
            py,
            &[self.rows.len()],
            self.rows.iter().map(|r| r.0).collect(),
        )
    }
    /// Position errors, shape (N,), m.
    #[getter]
    fn position_error_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v = self.rows.iter().map(|r| r.1.position_error_m).collect();
        array(py, &[self.rows.len()], v)
    }
    /// Rotation errors, shape (N,), rad.
    #[getter]
    fn rotation_error_rad<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v = self.rows.iter().map(|r| r.1.rotation_error_rad).collect();
        array(py, &[self.rows.len()], v)
    }
    /// Newton iterations per target, shape (N,).
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u64>>> {
        let v = self.rows.iter().map(|r| r.1.iterations as u64).collect();
        array(py, &[self.rows.len()], v)
    }
    /// Random restarts per target, shape (N,).
    #[getter]
    fn restarts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u64>>> {
        let v = self.rows.iter().map(|r| r.1.restarts as u64).collect();
        array(py, &[self.rows.len()], v)
    }
    fn __len__(&self) -> usize {
        self.rows.len()
    }
    fn __repr__(&self) -> String {
        let ok = self.rows.iter().filter(|r| r.0).count();
        format!("IkBatchResult(n={}, solved={ok})", self.rows.len())
    }
}

/// The keyword options shared by `ik`, `ik_path` and `ik_batch`, validated, turned into a
/// solver by `m2acd_kinematics::build_solver` (the one place a solver is chosen).
#[allow(clippy::too_many_arguments)]
fn make_solver(
    robot: &Robot,
    solver: &str,
    position_tolerance_m: f64,
    rotation_tolerance_rad: f64,
    max_restarts: Option<i64>,
    max_iterations: Option<i64>,
    position_only: bool,
    restart_seed: u64,
) -> PyResult<BoxedSolver> {
    let options = IkOptions {
        position_tolerance_m: positive("position_tolerance_m", position_tolerance_m, false)?,
        rotation_tolerance_rad: positive("rotation_tolerance_rad", rotation_tolerance_rad, false)?,
        max_restarts: max_restarts.map(|v| count("max_restarts", v)).transpose()?,
        max_iterations: max_iterations
            .map(|v| count("max_iterations", v))
            .transpose()?,
        position_only,
        restart_seed,
    };
    let kind: SolverKind = solver.parse().map_err(|_| {
        value_error(
            "solver",
            format!("expected {}, got {solver:?}", SolverKind::NAMES),
        )
    })?;
    if position_only && kind == SolverKind::Scr3Decoupled {
        return Err(value_error(
            "position_only",
            "the decoupled solver always solves the full pose; use solver=\"newton-mp\"",
        ));
    }
    build_solver(kind, robot, &options)
        .map(|(_, s)| s)
        .map_err(|e| value_error("solver", e.to_string()))
}

/// A serial kinematic chain (base link → tip link) loaded from URDF: forward kinematics, the
/// geometric Jacobian and inverse kinematics (the paper's Newton-MP, Eq. 2–5, or the SCR3
/// decoupled solver).
///
/// Build one with ``Robot.scr3()`` (SIASUN SCR3, base ``base_link``, tip ``tcp``),
/// ``Robot.panda()`` (Franka Panda, base ``panda_link0``, tip ``panda_link8``),
/// ``Robot.from_urdf(path, base_link, tip_link)`` or
/// ``Robot.from_urdf_string(xml, base_link, tip_link)``.
///
/// Units: metres and radians. Poses are (4, 4) float64 homogeneous transforms base → tip;
/// joint vectors are (dof,) float64. Every method validates shapes and finiteness and raises
/// ``ValueError`` naming the argument; IK failures raise ``m2acd.IkError``.
#[pyclass(module = "m2acd", frozen, name = "Robot")]
#[derive(Clone)]
pub struct PyRobot {
    /// The Rust model (shared, immutable).
    pub(crate) inner: Arc<Robot>,
}

impl PyRobot {
    /// The default IK seed: `q = 0` clamped into the joint limits.
    fn default_seed(&self) -> Vec<f64> {
        self.inner.neutral_q()
    }

    fn seed_or_default(&self, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
        match seed {
            Some(s) if !s.is_none() => vector_f64(s, "seed", self.inner.dof()),
            _ => Ok(self.default_seed()),
        }
    }

    fn q(&self, q: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        vector_f64(q, "q", self.inner.dof())
    }
}

#[pymethods]
impl PyRobot {
    /// The SIASUN SCR3 model shipped with m2acd (7 revolute joints, base ``base_link``, tip
    /// ``tcp``).
    #[staticmethod]
    fn scr3() -> Self {
        Self {
            inner: Arc::new(Robot::scr3()),
        }
    }

    /// The Franka Emika Panda model shipped with m2acd (7 revolute joints, base
    /// ``panda_link0``, tip ``panda_link8``, the flange).
    #[staticmethod]
    fn panda() -> Self {
        Self {
            inner: Arc::new(Robot::panda()),
        }
    }

    /// Reads the URDF file at ``path`` and builds the chain from ``base_link`` to ``tip_link``.
    /// Raises ``OSError`` when the file cannot be read, ``ValueError`` for invalid URDF or a
    /// missing link.
    #[staticmethod]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        base_link: &str,
        tip_link: &str,
    ) -> PyResult<Self> {
        Robot::from_urdf_file(&path, base_link, tip_link)
            .map(|r| Self { inner: Arc::new(r) })
            .map_err(|e| kinematics_error(py, e))
    }

    /// Parses URDF text and builds the chain from ``base_link`` to ``tip_link``.
    #[staticmethod]
    fn from_urdf_string(
        py: Python<'_>,
        xml: &str,
        base_link: &str,
        tip_link: &str,
    ) -> PyResult<Self> {
        Robot::from_urdf_str(xml, base_link, tip_link)
            .map(|r| Self { inner: Arc::new(r) })
            .map_err(|e| kinematics_error(py, e))
    }

    /// The URDF ``<robot name>``, e.g. ``"scr3"``.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// The URDF source text the robot was built from.
    #[getter]
    fn urdf_xml(&self) -> String {
        self.inner.urdf_xml().to_string()
    }

    /// Number of movable joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// Names of the movable joints, base first.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names().to_vec()
    }

    /// The links along the chain, base link first, tip link last.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.inner.link_names().to_vec()
    }

    /// ``(lower, upper)`` joint limits, two (dof,) arrays, rad (±inf for continuous joints).
    #[getter]
    #[allow(clippy::type_complexity)]
    fn joint_limits<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>)> {
        let n = self.inner.dof();
        Ok((
            array(py, &[n], self.inner.lower_limits_rad().to_vec())?,
            array(py, &[n], self.inner.upper_limits_rad().to_vec())?,
        ))
    }

    /// Joint velocity limits, (dof,) array, rad/s.
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(
            py,
            &[self.inner.dof()],
            self.inner.velocity_limits_rad_s().to_vec(),
        )
    }

    /// Whether every joint value of ``q`` (dof,) is within the limits (inclusive).
    fn within_limits(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(self.inner.within_limits(&self.q(q)?))
    }

    /// Forward kinematics: the (4, 4) pose base → tip at joint values ``q`` (dof,),
    /// ``Π_i O_i M_i(q_i) · T_tool``.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(q)?;
        let t = self.inner.fk(&q).map_err(|e| kinematics_error(py, e))?;
        pose_array(py, &t)
    }

    /// Forward kinematics of many configurations ``qs`` (N, dof) → (N, 4, 4); the GIL is
    /// released while computing.
    fn fk_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let dof = self.inner.dof();
        let (n, data) = rows_f64(qs, "qs", dof)?;
        let robot = &*self.inner;
        let out = py.detach(|| -> Result<Vec<f64>, KinematicsError> {
            let mut out = vec![0.0; 16 * n];
            if dof == 0 {
                let t = robot.fk(&[])?;
                for o in out.chunks_exact_mut(16) {
                    isometry_rows_into(&t, o);
                }
                return Ok(out);
            }
            for (q, o) in data.chunks_exact(dof).zip(out.chunks_exact_mut(16)) {
                isometry_rows_into(&robot.fk(q)?, o);
            }
            Ok(out)
        });
        let out = out.map_err(|e| kinematics_error(py, e))?;
        array(py, &[n, 4, 4], out)
    }

    /// The (6, dof) geometric Jacobian at the tip in the base frame: column ``i`` is
    /// ``[z_i × (p_tip − p_i); z_i]`` for a revolute joint, so ``[v; ω] = J q̇``.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(q)?;
        let j = self
            .inner
            .jacobian(&q)
            .map_err(|e| kinematics_error(py, e))?;
        let n = j.ncols();
        let mut v = vec![0.0; 6 * n];
        for r in 0..6 {
            for c in 0..n {
                v[r * n + c] = j[(r, c)];
            }
        }
        array(py, &[6, n], v)
    }

    /// The (L, 4, 4) poses base → link of every entry of ``link_names`` at ``q`` (the first is
    /// the identity).
    fn link_poses<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self.q(q)?;
        let ts = self
            .inner
            .link_poses(&q)
            .map_err(|e| kinematics_error(py, e))?;
        poses_array(py, &ts)
    }

    /// Inverse kinematics: joint values putting the tip at ``target`` (4, 4), starting from
    /// ``seed`` (dof,; default ``q = 0`` clamped into the limits).
    ///
    /// ``solver="newton-mp"``: the paper's Newton-MP iteration ``Θ ← clamp(Θ + ω J⁺ F(Θ))``,
    /// ``J⁺ = Jᵀ(JJᵀ)⁻¹`` (Eq. 2–5), on any chain (``position_only=True`` solves the position
    /// with the 3×n Jacobian). ``solver="decoupled"``: SCR3 S-R-S layout only, θ1–θ4 by
    /// Newton-MP on the wrist centre, θ5–θ7 in closed form. Both restart from random
    /// configurations (ChaCha8 seeded with ``restart_seed``: deterministic) up to
    /// ``max_restarts`` times (default: the solver's, 100 resp. 200); ``max_iterations`` per
    /// attempt (default 64 resp. 50).
    ///
    /// Returns an ``IkResult``. Raises ``m2acd.IkError`` (with ``.best``) when no solution
    /// within ``position_tolerance_m`` / ``rotation_tolerance_rad`` is found.
    #[pyo3(signature = (target, seed=None, *, position_tolerance_m=1e-9, rotation_tolerance_rad=1e-9, max_restarts=None, max_iterations=None, solver="newton-mp", position_only=false, restart_seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
        position_tolerance_m: f64,
        rotation_tolerance_rad: f64,
        max_restarts: Option<i64>,
        max_iterations: Option<i64>,
        solver: &str,
        position_only: bool,
        restart_seed: u64,
    ) -> PyResult<IkResult> {
        let target = pose(target, "target")?;
        let seed = self.seed_or_default(seed)?;
        let s = make_solver(
            &self.inner,
            solver,
            position_tolerance_m,
            rotation_tolerance_rad,
            max_restarts,
            max_iterations,
            position_only,
            restart_seed,
        )?;
        let robot = &*self.inner;
        py.detach(|| s.as_ref().solve(robot, &target, &seed))
            .map(IkResult::from)
            .map_err(|e| kinematics_error(py, e))
    }

    /// Solves a Cartesian path ``targets`` (N, 4, 4) point by point (the paper's "teaching
    /// reproduction", Table 2): point ``i`` from the solution of point ``i − 1`` (point 0 from
    /// ``seed``). Returns (N, dof). Raises ``m2acd.IkError`` with ``.index`` when a point is
    /// unreachable or when a joint would move more than ``max_joint_step_rad`` between
    /// consecutive points. Solver options as for ``ik``. The GIL is released while solving.
    #[pyo3(signature = (targets, seed=None, *, max_joint_step_rad=0.5, position_tolerance_m=1e-9, rotation_tolerance_rad=1e-9, max_restarts=None, max_iterations=None, solver="newton-mp", position_only=false, restart_seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik_path<'py>(
        &self,
        py: Python<'py>,
        targets: &Bound<'py, PyAny>,
        seed: Option<&Bound<'py, PyAny>>,
        max_joint_step_rad: f64,
        position_tolerance_m: f64,
        rotation_tolerance_rad: f64,
        max_restarts: Option<i64>,
        max_iterations: Option<i64>,
        solver: &str,
        position_only: bool,
        restart_seed: u64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let targets = poses(targets, "targets")?;
        let seed = self.seed_or_default(seed)?;
        let step = positive("max_joint_step_rad", max_joint_step_rad, false)?;
        let s = make_solver(
            &self.inner,
            solver,
            position_tolerance_m,
            rotation_tolerance_rad,
            max_restarts,
            max_iterations,
            position_only,
            restart_seed,
        )?;
        let robot = &*self.inner;
        let qs = py
            .detach(|| ik_path(s.as_ref(), robot, &targets, &seed, step))
            .map_err(|e| kinematics_error(py, e))?;
        let n = qs.len();
        array(py, &[n, robot.dof()], qs.into_iter().flatten().collect())
    }

    /// Solves many independent targets ``targets`` (N, 4, 4) from ``seeds`` ((N, dof), or one
    /// (dof,) seed for all, or None for the default seed). Unsolved targets do not raise: see
    /// ``IkBatchResult.success``. Solver options as for ``ik``. The GIL is released while
    /// solving.
    #[pyo3(signature = (targets, seeds=None, *, position_tolerance_m=1e-9, rotation_tolerance_rad=1e-9, max_restarts=None, max_iterations=None, solver="newton-mp", position_only=false, restart_seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik_batch(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        seeds: Option<&Bound<'_, PyAny>>,
        position_tolerance_m: f64,
        rotation_tolerance_rad: f64,
        max_restarts: Option<i64>,
        max_iterations: Option<i64>,
        solver: &str,
        position_only: bool,
        restart_seed: u64,
    ) -> PyResult<IkBatchResult> {
        let targets: Vec<Isometry3<f64>> = poses(targets, "targets")?;
        let dof = self.inner.dof();
        let n = targets.len();
        let seeds: Vec<Vec<f64>> = match seeds {
            Some(s) if !s.is_none() => {
                let a = to_owned::<f64>(s, "seeds", "float64")?;
                check_finite("seeds", &a.data)?;
                if a.shape.len() == 1 {
                    check_shape(
                        "seeds",
                        &a.shape,
                        &[Some(dof)],
                        &format!("({dof},) or (N, {dof})"),
                    )?;
                    vec![a.data; n]
                } else {
                    check_shape(
                        "seeds",
                        &a.shape,
                        &[Some(n), Some(dof)],
                        &format!("({n}, {dof}) (one seed per target) or ({dof},)"),
                    )?;
                    if dof == 0 {
                        vec![Vec::new(); n]
                    } else {
                        a.data.chunks_exact(dof).map(<[f64]>::to_vec).collect()
                    }
                }
            }
            _ => vec![self.default_seed(); n],
        };
        let s = make_solver(
            &self.inner,
            solver,
            position_tolerance_m,
            rotation_tolerance_rad,
            max_restarts,
            max_iterations,
            position_only,
            restart_seed,
        )?;
        let robot = &*self.inner;
        let rows = py.detach(|| -> Result<Vec<(bool, IkSolution)>, KinematicsError> {
            targets
                .iter()
                .zip(&seeds)
                .map(|(t, q0)| match s.as_ref().solve(robot, t, q0) {
                    Ok(sol) => Ok((true, sol)),
                    Err(KinematicsError::Unreachable { best }) => Ok((false, best)),
                    Err(e) => Err(e),
                })
                .collect()
        });
        let rows = rows.map_err(|e| kinematics_error(py, e))?;
        Ok(IkBatchResult { dof, rows })
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={}, base={:?}, tip={:?})",
            self.inner.name(),
            self.inner.dof(),
            self.inner.link_names().first().map_or("", String::as_str),
            self.inner.link_names().last().map_or("", String::as_str)
        )
    }
}
