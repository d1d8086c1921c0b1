//! `m2acd._native.Scene` and `CollisionModel`: bindings of `m2acd-scene` (no logic here).
//!
//! A scene crosses the boundary as the JSON of our scene format (a list of obstacle dicts);
//! joint vectors are `(dof,)` float64, batches `(N, dof)`. Bad input (wrong length, NaN, an
//! unknown link, a malformed file) raises `ValueError`; an unreadable file `OSError`.

use std::sync::{Arc, Mutex};

use m2acd_kinematics::Robot;
use m2acd_scene::{
    Closest, CollisionError, CollisionModel, CollisionOptions, CollisionWorkspace, Scene,
    SceneError,
};
use numpy::PyArrayDyn;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

use crate::convert::{array, positive, rows_f64, value_error, vector_f64};
use crate::kinematics::PyRobot;

fn scene_error(e: SceneError) -> PyErr {
    match e {
        SceneError::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn collision_error(e: CollisionError) -> PyErr {
    match e {
        CollisionError::Scene(s) => scene_error(s),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// Static obstacles in the robot's ``base`` frame.
///
/// ``Scene(obstacles=[...])`` takes dicts of the JSON scene format
/// (``{"type": "box", "size_m": [x, y, z], "position_m": [...], "quaternion_xyzw": [...]}``,
/// ``sphere`` with ``radius_m``, ``cylinder``/``capsule`` with ``radius_m`` and ``height_m``,
/// ``mesh`` with ``path`` or ``vertices_m`` + ``triangles``); ``Scene.from_file(path)`` reads
/// that JSON or a MoveIt ``PlanningScene`` YAML.
#[pyclass(module = "m2acd", frozen, name = "Scene")]
#[derive(Clone)]
pub struct PyScene {
    pub(crate) inner: Arc<Scene>,
}

impl PyScene {
    /// Wraps a scene.
    pub(crate) fn from_scene(scene: Scene) -> Self {
        Self {
            inner: Arc::new(scene),
        }
    }
}

#[pymethods]
impl PyScene {
    #[new]
    #[pyo3(signature = (obstacles=None))]
    fn new(py: Python<'_>, obstacles: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let Some(obstacles) = obstacles else {
            return Ok(Self {
                inner: Arc::new(Scene::new()),
            });
        };
        let json = py.import("json")?;
        let dict = pyo3::types::PyDict::new(py);
        dict.set_item("obstacles", obstacles)?;
        // `allow_nan=False`: Python would write `NaN`, which is no JSON, and the parser's
        // "expected value at column 68" would not say why.
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("allow_nan", false)?;
        let text: String = json
            .call_method("dumps", (dict,), Some(&kwargs))
            .map_err(|e| {
                let why = if e.is_instance_of::<pyo3::exceptions::PyValueError>(py) {
                    "a number is NaN or infinite (every size and position must be finite)".into()
                } else {
                    format!("not JSON-serialisable ({e})")
                };
                value_error("obstacles", why)
            })?
            .extract()?;
        let scene = Scene::from_json_str(&text, ".").map_err(scene_error)?;
        Ok(Self {
            inner: Arc::new(scene),
        })
    }

    /// Reads a scene file: our JSON (``.json``) or a MoveIt ``PlanningScene`` (``.yaml``).
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(Scene::from_file(&path).map_err(scene_error)?),
        })
    }

    /// The scene as JSON text of our format.
    fn to_json(&self) -> String {
        self.inner.to_json().to_string()
    }

    /// Obstacle names, in order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner
            .obstacles
            .iter()
            .map(|o| o.name.clone())
            .collect()
    }

    fn __len__(&self) -> usize {
        self.inner.obstacles.len()
    }

    fn __repr__(&self) -> String {
        format!("Scene({} obstacles)", self.inner.obstacles.len())
    }
}

/// The collision model of a robot in a scene (``m2acd-scene``): robot geometry from the URDF's
/// ``<collision>`` elements, self pairs from adjacency and an optional SRDF, a padding in
/// metres. ``q`` is the arm's movable joints in URDF order, rad.
///
/// ``CollisionModel(robot, scene, srdf=None, padding_m=0.0)`` for an ``m2acd.Robot``;
/// ``CollisionModel.from_urdf(urdf_path, scene, srdf=None, padding_m=0.0)`` reads the URDF
/// (chain: the root link to the last movable joint; mesh paths relative to the file). ``srdf``
/// is the path of an SRDF file whose ``disable_collisions`` pairs are never tested.
#[pyclass(module = "m2acd", frozen, name = "CollisionModel")]
pub struct PyCollisionModel {
    pub(crate) model: Arc<CollisionModel>,
    ws: Mutex<CollisionWorkspace>,
}

fn build(
    robot: &Robot,
    scene: &Scene,
    srdf: Option<std::path::PathBuf>,
    padding_m: f64,
    mesh_dir: Option<std::path::PathBuf>,
) -> PyResult<PyCollisionModel> {
    let mut options = CollisionOptions {
        padding_m: positive("padding_m", padding_m, true)?,
        mesh_dir,
        ..CollisionOptions::default()
    };
    if let Some(path) = srdf {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))?;
        options = options.with_srdf(&text).map_err(collision_error)?;
    }
    let model = CollisionModel::new(robot, scene, &options).map_err(collision_error)?;
    let ws = Mutex::new(model.workspace());
    Ok(PyCollisionModel {
        model: Arc::new(model),
        ws,
    })
}

impl PyCollisionModel {
    fn with_ws<T>(
        &self,
        f: impl FnOnce(&CollisionModel, &mut CollisionWorkspace) -> Result<T, CollisionError>,
    ) -> PyResult<T> {
        let mut ws = self.ws.lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err("collision workspace poisoned")
        })?;
        f(&self.model, &mut ws).map_err(collision_error)
    }

    fn q(&self, q: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
        vector_f64(q, name, self.model.dof())
    }
}

#[pymethods]
impl PyCollisionModel {
    #[new]
    #[pyo3(signature = (robot, scene, srdf=None, padding_m=0.0))]
    fn new(
        robot: &PyRobot,
        scene: &PyScene,
        srdf: Option<std::path::PathBuf>,
        padding_m: f64,
    ) -> PyResult<Self> {
        build(&robot.inner, &scene.inner, srdf, padding_m, None)
    }

    /// The model of the arm of the URDF file ``urdf_path`` in ``scene``.
    #[staticmethod]
    #[pyo3(signature = (urdf_path, scene, srdf=None, padding_m=0.0))]
    fn from_urdf(
        urdf_path: std::path::PathBuf,
        scene: &PyScene,
        srdf: Option<std::path::PathBuf>,
        padding_m: f64,
    ) -> PyResult<Self> {
        let xml = std::fs::read_to_string(&urdf_path)
            .map_err(|e| PyOSError::new_err(format!("{}: {e}", urdf_path.display())))?;
        let (base, tip) =
            Robot::default_chain(&xml).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let robot = Robot::from_urdf_str(&xml, &base, &tip)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let dir = urdf_path.parent().map(|d| d.to_path_buf());
        build(&robot, &scene.inner, srdf, padding_m, dir)
    }

    /// Number of joints of ``q``.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Names of the joints of ``q``, in order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.robot().joint_names().to_vec()
    }

    /// Names of the links with collision geometry.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model
            .link_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    /// Names of the obstacles.
    #[getter]
    fn obstacle_names(&self) -> Vec<String> {
        self.model
            .obstacle_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    /// The robot-robot link pairs that are tested.
    #[getter]
    fn self_pairs(&self) -> Vec<(String, String)> {
        self.model
            .self_pairs()
            .into_iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    }

    /// ``True`` when ``q`` has no robot-scene and no self contact.
    fn is_valid(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        let q = self.q(q, "q")?;
        self.with_ws(|m, ws| m.is_valid(ws, &q))
    }

    /// ``{"table": bool, "obstacle": bool, "self_collision": bool}`` of ``q`` (``table``: an
    /// obstacle marked ``support``).
    fn contacts(&self, q: &Bound<'_, PyAny>) -> PyResult<std::collections::HashMap<String, bool>> {
        let q = self.q(q, "q")?;
        let c = self.with_ws(|m, ws| m.contacts(ws, &q))?;
        Ok([
            ("table".to_string(), c.table),
            ("obstacle".to_string(), c.obstacle),
            ("self_collision".to_string(), c.self_collision),
        ]
        .into_iter()
        .collect())
    }

    /// ``(distance_m, link, obstacle)``: the smallest signed distance of ``q`` (negative:
    /// penetration depth), the robot link and what it is closest to — an obstacle name, or
    /// for a self pair the other link's name (``(inf, "", "")`` when there is nothing).
    fn min_distance(&self, q: &Bound<'_, PyAny>) -> PyResult<(f64, String, String)> {
        let q = self.q(q, "q")?;
        let p = self.with_ws(|m, ws| m.min_distance(ws, &q))?;
        let other = match p.other {
            Closest::Obstacle(o) | Closest::Link(o) => o,
            Closest::Nothing => String::new(),
        };
        Ok((p.distance_m, p.link, other))
    }

    /// ``True`` when every configuration of the joint-space segment ``q0 → q1`` is free,
    /// checked so that no collision point moves more than the motion resolution (3 mm)
    /// between checks.
    fn motion_valid(&self, q0: &Bound<'_, PyAny>, q1: &Bound<'_, PyAny>) -> PyResult<bool> {
        let (a, b) = (self.q(q0, "q0")?, self.q(q1, "q1")?);
        self.with_ws(|m, ws| m.motion_valid(ws, &a, &b))
    }

    /// ``is_valid`` of each row of ``qs`` ``(N, dof)`` → bool array ``(N,)``; releases the GIL.
    fn are_valid<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let (n, data) = rows_f64(qs, "qs", self.model.dof())?;
        let mut out = vec![false; n];
        py.detach(|| self.with_ws(|m, ws| m.are_valid(ws, &data, &mut out)))?;
        array(py, &[n], out)
    }

    /// ``min_distance(q)[0]`` of each row of ``qs`` ``(N, dof)`` → float array ``(N,)``.
    fn min_distances<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (n, data) = rows_f64(qs, "qs", self.model.dof())?;
        let d = py.detach(|| self.with_ws(|m, ws| m.min_distances(ws, &data)))?;
        array(py, &[n], d.into_iter().map(|p| p.distance_m).collect())
    }

    /// ``motion_valid`` of each segment ``q0s[i] → q1s[i]`` → bool array ``(N,)``.
    fn motions_valid<'py>(
        &self,
        py: Python<'py>,
        q0s: &Bound<'py, PyAny>,
        q1s: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let (n, a) = rows_f64(q0s, "q0s", self.model.dof())?;
        let (m, b) = rows_f64(q1s, "q1s", self.model.dof())?;
        if n != m {
            return Err(value_error("q1s", format!("{m} rows for {n} rows of q0s")));
        }
        let mut out = vec![false; n];
        py.detach(|| self.with_ws(|mo, ws| mo.motions_valid(ws, &a, &b, &mut out)))?;
        array(py, &[n], out)
    }

    fn __repr__(&self) -> String {
        format!(
            "CollisionModel({} links, {} obstacles, {} self pairs)",
            self.model.link_names().len(),
            self.model.obstacle_names().len(),
            self.model.self_pairs().len()
        )
    }
}

/// Registers the classes.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScene>()?;
    m.add_class::<PyCollisionModel>()?;
    Ok(())
}
