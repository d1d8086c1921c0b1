//! `m2acd._native.ReachTask`, `VecEnv` and `McapRecorder`: bindings of `m2acd-sim`, used by the
//! gymnasium envs of `m2acd.envs` (which add the spaces, seeding and rendering).
//!
//! Float32 observations/actions/rewards (the env dtype), float64 for poses and joint values.
//! The task configuration crosses the boundary as the JSON of `m2acd_sim::TaskConfig`.

use std::sync::{Arc, Mutex, MutexGuard};

use m2acd_kinematics::{NewtonMp, SolverKind};
use m2acd_sim::{
    McapRecorder, ReachTask, Ros2EpisodeRecorder, SharedIk, SimError, StepFrame, StepInfo,
    TaskConfig, VecEnv, ACTION_DIM, OBSERVATION_NAMES, OBS_DIM,
};
use numpy::PyArrayDyn;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    actions_f32, array, check_finite, check_shape, poses_array, to_owned, value_error,
};
use crate::kinematics::PyRobot;

/// Maps a [`SimError`]: bad input (config, robot, action, episode, buffer, kinematics) is a
/// `ValueError`; a failed episode sampling, diverged physics or recording failure is a
/// `RuntimeError`; I/O is an `OSError`.
pub(crate) fn sim_error(e: SimError) -> PyErr {
    let msg = e.to_string();
    match e {
        SimError::InvalidConfig(_)
        | SimError::InvalidRobot(_)
        | SimError::NonFiniteAction { .. }
        | SimError::InvalidEpisode(_)
        | SimError::BufferLength { .. }
        | SimError::Kinematics(_) => PyValueError::new_err(msg),
        SimError::Io(_) => PyOSError::new_err(msg),
        _ => PyRuntimeError::new_err(msg),
    }
}

/// Parses and validates a `TaskConfig` JSON (missing fields take their defaults).
fn parse_config(config_json: &str) -> PyResult<TaskConfig> {
    TaskConfig::from_json(config_json).map_err(sim_error)
}

/// A task for `robot` (default: the SCR3) with the IK solver named `ik_solver`
/// (`m2acd_kinematics::SolverKind`): `"decoupled"` is the simulator's own pair of
/// `Scr3Decoupled` solvers (the same task as `ReachTask::new` and the Rust planner),
/// `"newton-mp"` one `NewtonMp` for both uses, `"auto"` the first for the SCR3 and the second
/// otherwise.
fn make_task(config: TaskConfig, robot: Option<&PyRobot>, ik_solver: &str) -> PyResult<ReachTask> {
    let robot = robot.map_or_else(
        || Arc::new(m2acd_kinematics::Robot::scr3()),
        |r| r.inner.clone(),
    );
    let kind: SolverKind = ik_solver.parse().map_err(|_| {
        value_error(
            "ik_solver",
            format!("expected {}, got {ik_solver:?}", SolverKind::NAMES),
        )
    })?;
    match kind.resolve(&robot, false) {
        SolverKind::Scr3Decoupled => {
            let (sample_ik, step_ik) = ReachTask::decoupled_solvers();
            ReachTask::with_solvers(config, robot, sample_ik, step_ik)
        }
        _ => {
            let ik: SharedIk = Arc::new(NewtonMp::default());
            ReachTask::with_robot(config, robot, ik)
        }
    }
    .map_err(sim_error)
}

/// Locks a mutex, turning poisoning (a panic in another thread) into a `RuntimeError`.
fn lock<T>(m: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    m.lock()
        .map_err(|_| PyRuntimeError::new_err("internal state poisoned by an earlier panic"))
}

/// One action of shape (3,), any real dtype, as `f32`; finite.
fn action3(obj: &Bound<'_, PyAny>) -> PyResult<[f32; 3]> {
    let a = actions_f32(obj, "action")?;
    check_shape("action", &a.shape, &[Some(ACTION_DIM)], "(3,)")?;
    Ok([a.data[0], a.data[1], a.data[2]])
}

/// A target position of shape (3,), metres, finite.
fn point3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    let a = to_owned::<f64>(obj, name, "float64")?;
    check_shape(name, &a.shape, &[Some(3)], "(3,)")?;
    check_finite(name, &a.data)?;
    Ok([a.data[0], a.data[1], a.data[2]])
}

/// The step diagnostics as a dict (``is_success``, ``distance_m``, ``collided``,
/// ``left_workspace``, ``ik_failed``, ``safety_filtered``, ``episode_step``, ``contacts``,
/// ``reward_terms``; with the reward's clearance term on, ``clearance_m``).
fn info_dict<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("is_success", info.success)?;
    d.set_item("distance_m", info.distance_m)?;
    d.set_item("collided", info.collided)?;
    d.set_item("swept_collision", info.swept_collision)?;
    d.set_item("left_workspace", info.left_workspace)?;
    d.set_item("ik_failed", info.ik_failed)?;
    d.set_item("safety_filtered", info.safety_filtered)?;
    d.set_item("episode_step", info.episode_step)?;
    if let Some(c) = info.clearance_m {
        d.set_item("clearance_m", c)?;
    }
    let c = PyDict::new(py);
    c.set_item("table", info.contacts.table)?;
    c.set_item("obstacle", info.contacts.obstacle)?;
    c.set_item("self_collision", info.contacts.self_collision)?;
    d.set_item("contacts", c)?;
    let r = PyDict::new(py);
    let b = &info.reward;
    r.set_item("capture_weight", b.capture_weight)?;
    r.set_item("approach", b.approach)?;
    r.set_item("close", b.close)?;
    r.set_item("shaping", b.shaping)?;
    r.set_item("terminal", b.terminal)?;
    r.set_item("collision", b.collision)?;
    r.set_item("clearance", b.clearance)?;
    r.set_item("detour", b.detour)?;
    r.set_item("total", b.total)?;
    d.set_item("reward_terms", r)?;
    Ok(d)
}

/// The problem ``(family, seed)`` of the SCR3's scene families as JSON: our scene format
/// (``obstacles``) plus a ``problem`` object (``family``, ``seed``, ``start_m``, ``target_m``,
/// ``start_q_rad``, ``target_q_rad``, ``straight_line_free``). Seeds from
/// ``TEST_SEED_OFFSET`` on are the held-out test split.
#[pyfunction]
pub fn generate_problem_json(py: Python<'_>, family: &str, seed: u64) -> PyResult<String> {
    let family = m2acd_sim::Family::from_name(family).map_err(sim_error)?;
    py.detach(|| {
        let generator =
            m2acd_sim::ProblemGenerator::new(&TaskConfig::kinematic()).map_err(sim_error)?;
        let p = generator.generate(family, seed).map_err(sim_error)?;
        Ok(p.to_json().to_string())
    })
}

/// The obstacle-aware task of issue 13 (``TaskConfig::obstacles``: every scene family, the
/// obstacle encoding, motion checks, collisions end the episode, 200 steps) as JSON, in
/// ``mode`` (``"dynamic"`` or ``"kinematic"``).
#[pyfunction]
pub fn obstacle_task_config_json(mode: &str) -> PyResult<String> {
    let mode = match mode {
        "dynamic" => m2acd_sim::ControlMode::Dynamic,
        "kinematic" => m2acd_sim::ControlMode::Kinematic,
        other => {
            return Err(value_error(
                "mode",
                format!("expected 'dynamic' or 'kinematic', got {other:?}"),
            ))
        }
    };
    Ok(TaskConfig::obstacles(mode).to_json())
}

/// The default task configuration as JSON (every field, with its documented default).
#[pyfunction]
pub fn default_task_config_json() -> String {
    TaskConfig::default().to_json()
}

/// Validates a task configuration JSON (missing fields take their defaults) and returns the
/// complete configuration as JSON. Raises ``ValueError`` naming the bad field.
#[pyfunction]
pub fn validate_task_config_json(config_json: &str) -> PyResult<String> {
    Ok(parse_config(config_json)?.to_json())
}

/// One reach-task env over the rapier simulation (``m2acd_sim::ReachTask``): action
/// ``a ∈ [−1, 1]³`` → TCP goal ``p + max_step_m · a`` → IK → joint command → physics; the
/// paper's TSR reward (Eq. 12, 20–22) or an ablation.
///
/// ``ReachTask(config_json, robot=None, ik_solver="auto")``; ``robot`` defaults to the
/// SCR3. The observation (26,) float32 is laid out as ``OBSERVATION_NAMES``.
#[pyclass(module = "m2acd.envs", frozen, name = "ReachTask")]
pub struct PyReachTask {
    inner: Mutex<ReachTask>,
}

#[pymethods]
impl PyReachTask {
    #[new]
    #[pyo3(signature = (config_json, robot=None, ik_solver="auto"))]
    fn new(
        config_json: &str,
        robot: Option<PyRef<'_, PyRobot>>,
        ik_solver: &str,
    ) -> PyResult<Self> {
        let cfg = parse_config(config_json)?;
        Ok(Self {
            inner: Mutex::new(make_task(cfg, robot.as_deref(), ik_solver)?),
        })
    }

    /// The complete task configuration as JSON.
    #[getter]
    fn config_json(&self) -> PyResult<String> {
        Ok(lock(&self.inner)?.config().to_json())
    }

    /// Seeds the episode RNG with ``seed`` and starts a new episode; returns the observation.
    fn reset<'py>(&self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let obs = py.detach(|| -> PyResult<Vec<f32>> {
            Ok(lock(&self.inner)?.reset(seed).map_err(sim_error)?.to_vec())
        })?;
        let n = obs.len();
        array(py, &[n], obs)
    }

    /// Starts the next episode from the env's own RNG stream (what autoreset does).
    fn reset_next<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let obs = py.detach(|| -> PyResult<Vec<f32>> {
            Ok(lock(&self.inner)?.reset_next().map_err(sim_error)?.to_vec())
        })?;
        let n = obs.len();
        array(py, &[n], obs)
    }

    /// Starts an episode from joint angles ``start_q_rad`` (7,) and ``target_m`` (3,) (base
    /// frame); the tool orientation of the start is held during the episode.
    fn reset_to<'py>(
        &self,
        py: Python<'py>,
        start_q_rad: &Bound<'py, PyAny>,
        target_m: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let dof = lock(&self.inner)?.robot().dof();
        let q = crate::convert::vector_f64(start_q_rad, "start_q_rad", dof)?;
        let target = point3(target_m, "target_m")?;
        let obs = py.detach(|| -> PyResult<Vec<f32>> {
            Ok(lock(&self.inner)?
                .reset_to(&q, target)
                .map_err(sim_error)?
                .to_vec())
        })?;
        let n = obs.len();
        array(py, &[n], obs)
    }

    /// Advances one control period with ``action`` (3,); returns ``(observation (D,) float32,
    /// reward: float, terminated: bool, truncated: bool, info: dict)``. The GIL is released
    /// while simulating.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArrayDyn<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let a = action3(action)?;
        let (o, obs) = py.detach(|| -> PyResult<_> {
            let mut t = lock(&self.inner)?;
            let o = t.step(a).map_err(sim_error)?;
            Ok((o, t.observation().to_vec()))
        })?;
        let dim = obs.len();
        Ok((
            array(py, &[dim], obs)?,
            f64::from(o.reward),
            o.terminated,
            o.truncated,
            info_dict(py, &o.info)?,
        ))
    }

    /// Names of the observation's components (26, or 42 with ``obstacle_observation``).
    #[getter]
    fn observation_names(&self) -> PyResult<Vec<&'static str>> {
        let t = lock(&self.inner)?;
        Ok(m2acd_sim::observation::observation_names(
            t.config().obstacle_observation,
        ))
    }

    /// Sets the obstacles (a ``Scene``) of the following episodes started by ``reset_to``
    /// (beyond the table and the config's boxes). A reset that draws a scene-family problem
    /// replaces it.
    fn set_scene(&self, scene: PyRef<'_, crate::scene::PyScene>) -> PyResult<()> {
        lock(&self.inner)?
            .set_scene(&scene.inner)
            .map_err(sim_error)
    }

    /// Sets ``scene`` and starts an episode drawn (start and target, as in free space, from
    /// the sampling region) with the RNG seeded by ``seed``, both collision-free in it.
    fn reset_in_scene<'py>(
        &self,
        py: Python<'py>,
        scene: PyRef<'py, crate::scene::PyScene>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let scene = Arc::clone(&scene.inner);
        let obs = py.detach(|| -> PyResult<Vec<f32>> {
            Ok(lock(&self.inner)?
                .reset_in_scene(&scene, seed)
                // No free start or target in a scene the caller gave is its fault, not ours.
                .map_err(|e| match e {
                    SimError::SamplingFailed { .. } => PyValueError::new_err(format!(
                        "the scene leaves no collision-free start and target: {e}"
                    )),
                    e => sim_error(e),
                })?
                .to_vec())
        })?;
        let n = obs.len();
        array(py, &[n], obs)
    }

    /// The episode's obstacles beyond the table and the config's boxes, as a ``Scene``.
    #[getter]
    fn scene(&self) -> PyResult<crate::scene::PyScene> {
        let t = lock(&self.inner)?;
        Ok(crate::scene::PyScene::from_scene(t.scene().clone()))
    }

    /// The scene-family problem of the episode as JSON (``generate_problem``'s format), or
    /// ``None`` when the episode is not one.
    #[getter]
    fn problem_json(&self) -> PyResult<Option<String>> {
        Ok(lock(&self.inner)?
            .problem()
            .map(|p| p.to_json().to_string()))
    }

    /// Starts the episode of the problem ``(family, seed)`` of the scene families (its
    /// obstacles, start and target); returns the observation.
    fn reset_to_problem<'py>(
        &self,
        py: Python<'py>,
        family: &str,
        seed: u64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let family = m2acd_sim::Family::from_name(family).map_err(sim_error)?;
        let obs = py.detach(|| -> PyResult<Vec<f32>> {
            let mut t = lock(&self.inner)?;
            let problem = t.generator().generate(family, seed).map_err(sim_error)?;
            Ok(t.reset_to_problem(&problem).map_err(sim_error)?.to_vec())
        })?;
        let n = obs.len();
        array(py, &[n], obs)
    }

    /// The current observation (D,) float32 (``observation_names``).
    fn observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let obs = lock(&self.inner)?.observation().to_vec();
        let n = obs.len();
        array(py, &[n], obs)
    }

    /// Diagnostics of the last step (or reset) as a dict, like ``step``'s info.
    fn last_info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let info = *lock(&self.inner)?.last_info();
        info_dict(py, &info)
    }

    /// TCP position (3,), m, base frame.
    #[getter]
    fn tcp_position_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = lock(&self.inner)?.tcp_position_m();
        array(py, &[3], p.to_vec())
    }

    /// Target position (3,), m, base frame.
    #[getter]
    fn target_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = lock(&self.inner)?.target_m();
        array(py, &[3], p.to_vec())
    }

    /// The TCP's detour in the episode's detour field, m (0 with the reward's ``detour_weight``
    /// at 0 or without obstacles; ``crates/sim/src/detour.rs``).
    #[getter]
    fn detour_m(&self) -> PyResult<f64> {
        Ok(lock(&self.inner)?.detour_m())
    }

    /// Measured joint angles (7,), rad.
    #[getter]
    fn joint_positions_rad<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = lock(&self.inner)?.joint_positions_rad().to_vec();
        array(py, &[q.len()], q)
    }

    /// Measured joint velocities (7,), rad/s.
    #[getter]
    fn joint_velocities_rad_s<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = lock(&self.inner)?.joint_velocities_rad_s().to_vec();
        array(py, &[q.len()], q)
    }

    /// Poses base → link (L, 4, 4) of every entry of ``link_names`` at the measured joints.
    fn link_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = lock(&self.inner)?.link_poses();
        poses_array(py, &p)
    }

    /// The chain's link names, base first.
    #[getter]
    fn link_names(&self) -> PyResult<Vec<String>> {
        Ok(lock(&self.inner)?.robot().link_names().to_vec())
    }

    /// The movable joints' names.
    #[getter]
    fn joint_names(&self) -> PyResult<Vec<String>> {
        Ok(lock(&self.inner)?.robot().joint_names().to_vec())
    }

    /// Steps taken in the current episode.
    #[getter]
    fn episode_step(&self) -> PyResult<u32> {
        Ok(lock(&self.inner)?.episode_step())
    }

    /// Simulated time of the current episode, s.
    #[getter]
    fn time_s(&self) -> PyResult<f64> {
        Ok(lock(&self.inner)?.time_s())
    }

    /// TCP–target distance, m.
    #[getter]
    fn distance_m(&self) -> PyResult<f64> {
        Ok(lock(&self.inner)?.distance_m())
    }

    /// Whether the last step ended the episode.
    #[getter]
    fn is_done(&self) -> PyResult<bool> {
        Ok(lock(&self.inner)?.is_done())
    }
}

/// ``num_envs`` reach tasks stepped together on a thread pool (``m2acd_sim::VecEnv``) with
/// gymnasium's NEXT_STEP autoreset: the step after an episode ends resets that env from its
/// own RNG stream, ignores its action and returns reward 0 and both flags false.
///
/// ``VecEnv(config_json, num_envs, robot=None, ik_solver="auto")``. ``step`` releases the
/// GIL and returns fresh arrays every call.
#[pyclass(module = "m2acd.envs", frozen, name = "VecEnv")]
pub struct PyVecEnv {
    inner: Mutex<VecEnv>,
    num_envs: usize,
}

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (config_json, num_envs, robot=None, ik_solver="auto"))]
    fn new(
        config_json: &str,
        num_envs: i64,
        robot: Option<PyRef<'_, PyRobot>>,
        ik_solver: &str,
    ) -> PyResult<Self> {
        let n = crate::convert::count("num_envs", num_envs)?;
        if n == 0 {
            return Err(value_error("num_envs", "expected ≥ 1, got 0"));
        }
        let cfg = parse_config(config_json)?;
        let tasks = (0..n)
            .map(|_| make_task(cfg.clone(), robot.as_deref(), ik_solver))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            inner: Mutex::new(VecEnv::from_tasks(tasks)),
            num_envs: n,
        })
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Resets env ``i`` with ``seeds[i]`` (``num_envs`` non-negative ints); returns the
    /// observations (num_envs, 26) float32.
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seeds: Vec<u64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        if seeds.len() != self.num_envs {
            return Err(value_error(
                "seeds",
                format!("expected {} seeds, got {}", self.num_envs, seeds.len()),
            ));
        }
        let n = self.num_envs;
        let obs = py.detach(|| -> PyResult<Vec<f32>> {
            let mut v = lock(&self.inner)?;
            let mut obs = vec![0.0f32; n * v.observation_dim()];
            v.reset(&seeds, &mut obs).map_err(sim_error)?;
            Ok(obs)
        })?;
        let d = obs.len() / n.max(1);
        array(py, &[n, d], obs)
    }

    /// Steps every env with ``actions`` (num_envs, 3). Returns ``(observations (N, 26) float32,
    /// rewards (N,) float32, terminated (N,) bool, truncated (N,) bool, info)``, where ``info``
    /// holds (N,) arrays ``is_success``, ``distance_m``, ``collided``, ``left_workspace``,
    /// ``ik_failed``, ``safety_filtered``, ``episode_step`` and ``autoreset`` (the envs whose
    /// action was ignored because they were reset). The GIL is released while simulating.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArrayDyn<f32>>,
        Bound<'py, PyArrayDyn<f32>>,
        Bound<'py, PyArrayDyn<bool>>,
        Bound<'py, PyArrayDyn<bool>>,
        Bound<'py, PyDict>,
    )> {
        let n = self.num_envs;
        let a = actions_f32(actions, "actions")?;
        check_shape(
            "actions",
            &a.shape,
            &[Some(n), Some(ACTION_DIM)],
            &format!("({n}, {ACTION_DIM})"),
        )?;
        type Out = (
            Vec<f32>,
            Vec<f32>,
            Vec<bool>,
            Vec<bool>,
            Vec<StepInfo>,
            Vec<bool>,
        );
        let out = py.detach(|| -> PyResult<Out> {
            let mut v = lock(&self.inner)?;
            let mut obs = vec![0.0f32; n * v.observation_dim()];
            let mut rew = vec![0.0f32; n];
            let mut term = vec![false; n];
            let mut trunc = vec![false; n];
            v.step(&a.data, &mut obs, &mut rew, &mut term, &mut trunc)
                .map_err(sim_error)?;
            Ok((
                obs,
                rew,
                term,
                trunc,
                v.infos().to_vec(),
                v.autoreset_mask().to_vec(),
            ))
        });
        let (obs, rew, term, trunc, infos, auto) = out?;
        let info = PyDict::new(py);
        info.set_item(
            "is_success",
            array(py, &[n], infos.iter().map(|i| i.success).collect())?,
        )?;
        info.set_item(
            "distance_m",
            array(py, &[n], infos.iter().map(|i| i.distance_m).collect())?,
        )?;
        info.set_item(
            "collided",
            array(py, &[n], infos.iter().map(|i| i.collided).collect())?,
        )?;
        info.set_item(
            "swept_collision",
            array(py, &[n], infos.iter().map(|i| i.swept_collision).collect())?,
        )?;
        info.set_item(
            "left_workspace",
            array(py, &[n], infos.iter().map(|i| i.left_workspace).collect())?,
        )?;
        info.set_item(
            "ik_failed",
            array(py, &[n], infos.iter().map(|i| i.ik_failed).collect())?,
        )?;
        info.set_item(
            "safety_filtered",
            array(py, &[n], infos.iter().map(|i| i.safety_filtered).collect())?,
        )?;
        info.set_item(
            "episode_step",
            array(
                py,
                &[n],
                infos.iter().map(|i| i.episode_step as i64).collect(),
            )?,
        )?;
        info.set_item("autoreset", array(py, &[n], auto)?)?;
        let d = obs.len() / n.max(1);
        Ok((
            array(py, &[n, d], obs)?,
            array(py, &[n], rew)?,
            array(py, &[n], term)?,
            array(py, &[n], trunc)?,
            info,
        ))
    }

    /// Link poses (L, 4, 4) of env ``index`` at its measured joints (for rendering).
    fn link_poses<'py>(
        &self,
        py: Python<'py>,
        index: i64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let index = crate::convert::count("index", index)?;
        let v = lock(&self.inner)?;
        let env = v.envs().get(index).ok_or_else(|| {
            value_error(
                "index",
                format!("expected 0..{}, got {index}", self.num_envs),
            )
        })?;
        poses_array(py, &env.link_poses())
    }
}

/// The two recording profiles behind `McapRecorder`.
enum AnyRecorder {
    Ros2(Ros2EpisodeRecorder),
    Json(McapRecorder),
}

/// Writes one episode to an MCAP file. ``profile="ros2"`` (default): a ROS 2 bag that
/// ``ros2 bag``, ``rosbags`` and Foxglove read (``/robot_description``, ``/joint_states``,
/// ``/tf``, ``/tf_static``, ``/m2acd/markers``: obstacles, target, TCP path); ``"json"``: the
/// Foxglove JSON channels (``/tf``, ``/tcp``, ``/target``, ``/joint_states``, ``/step``). Log
/// time = simulation time. The file is written to ``<path>.tmp`` and renamed onto ``path`` by
/// ``finish()``; an unfinished recording leaves no file under ``path``. The ROS 2 profile needs
/// the task at creation: ``McapRecorder(path, task=task)``.
#[pyclass(module = "m2acd.envs", frozen, name = "McapRecorder")]
pub struct PyMcapRecorder {
    inner: Mutex<Option<AnyRecorder>>,
}

#[pymethods]
impl PyMcapRecorder {
    #[new]
    #[pyo3(signature = (path, profile="ros2", task=None))]
    fn new(path: std::path::PathBuf, profile: &str, task: Option<&PyReachTask>) -> PyResult<Self> {
        // A file that cannot be created names its path.
        let named = |e: SimError| match e {
            SimError::Io(io) => PyOSError::new_err(format!("{}: {io}", path.display())),
            e => sim_error(e),
        };
        let rec = match profile {
            "ros2" => {
                let task = task.ok_or_else(|| {
                    value_error("task", "the ros2 profile needs the task (task=...)")
                })?;
                let t = lock(&task.inner)?;
                AnyRecorder::Ros2(Ros2EpisodeRecorder::create(&path, &t).map_err(named)?)
            }
            "json" => AnyRecorder::Json(McapRecorder::create(&path).map_err(named)?),
            other => {
                return Err(value_error(
                    "profile",
                    format!("expected 'ros2' or 'json', got {other:?}"),
                ))
            }
        };
        Ok(Self {
            inner: Mutex::new(Some(rec)),
        })
    }

    /// Records the current state of ``task`` as one frame; ``reward`` and ``action`` (3,) are
    /// those of the step that led to it (0 and zeros for the reset frame; only the json
    /// profile records them).
    #[pyo3(signature = (task, reward=0.0, action=None))]
    fn record(
        &self,
        task: &PyReachTask,
        reward: f64,
        action: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let action = match action {
            Some(a) if !a.is_none() => action3(a)?.map(|v| v.clamp(-1.0, 1.0)),
            _ => [0.0; 3],
        };
        if !reward.is_finite() {
            return Err(value_error(
                "reward",
                format!("expected a finite number, got {reward}"),
            ));
        }
        let t = lock(&task.inner)?;
        let mut guard = lock(&self.inner)?;
        let rec = guard
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the recording is already finished"))?;
        let rec = match rec {
            AnyRecorder::Ros2(r) => return r.record(&t).map_err(sim_error),
            AnyRecorder::Json(r) => r,
        };
        let poses = t.link_poses();
        let info = t.last_info();
        let frame = StepFrame {
            time_s: t.time_s(),
            step: t.episode_step(),
            link_names: t.robot().link_names(),
            link_poses: &poses,
            tcp: t.tcp_pose(),
            target_m: t.target_m(),
            joint_names: t.robot().joint_names(),
            q_rad: t.joint_positions_rad(),
            qd_rad_s: t.joint_velocities_rad_s(),
            reward,
            action,
            distance_m: t.distance_m(),
            success: info.success,
            collided: info.collided,
        };
        rec.record(&frame).map_err(sim_error)
    }

    /// Completes the file and renames it onto its path; returns the path.
    fn finish(&self) -> PyResult<std::path::PathBuf> {
        let rec = lock(&self.inner)?
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("the recording is already finished"))?;
        match rec {
            AnyRecorder::Ros2(r) => r.finish(),
            AnyRecorder::Json(r) => r.finish(),
        }
        .map_err(sim_error)
    }

    /// Whether ``finish()`` has not been called yet.
    #[getter]
    fn is_open(&self) -> PyResult<bool> {
        Ok(lock(&self.inner)?.is_some())
    }
}

/// Registers the simulation classes, functions and constants on the native module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyReachTask>()?;
    m.add_class::<PyVecEnv>()?;
    m.add_class::<PyMcapRecorder>()?;
    m.add_function(wrap_pyfunction!(default_task_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(validate_task_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(generate_problem_json, m)?)?;
    m.add_function(wrap_pyfunction!(obstacle_task_config_json, m)?)?;
    m.add(
        "SCENE_FAMILIES",
        m2acd_sim::Family::ALL.map(|f| f.name()).to_vec(),
    )?;
    m.add("TEST_SEED_OFFSET", m2acd_sim::families::TEST_SEED_OFFSET)?;
    m.add(
        "OBSTACLE_OBSERVATION_NAMES",
        m2acd_sim::observation::OBSTACLE_NAMES.to_vec(),
    )?;
    m.add("OBSERVATION_NAMES", OBSERVATION_NAMES.to_vec())?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("ACTION_DIM", ACTION_DIM)?;
    Ok(())
}
