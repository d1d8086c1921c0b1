//! [`Robot`]: a serial chain from URDF, with forward kinematics and the geometric Jacobian.
//!
//! Model/workspace split: the `Robot` is the immutable model (joint origins, axes, limits), built
//! once; FK walks it without allocating. A chain is a list of joints from the base link to the
//! tip link; each joint `i` contributes `T_i(q_i) = O_i · M_i(q_i)`, where `O_i` is the URDF
//! `<origin>` (parent link → joint frame, `R = Rz(yaw) Ry(pitch) Rx(roll)`) and `M_i` is a
//! rotation `Rot(aᵢ, qᵢ)` about the unit axis `aᵢ` (revolute), a translation `qᵢ aᵢ`
//! (prismatic), or the identity (fixed). `base → link_k = Π_{i ≤ k} T_i(q_i)` (product of
//! exponentials in the URDF convention).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::KinematicsError;

/// The kind of a movable joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis; the joint value is in rad.
    Revolute,
    /// Translation along the axis; the joint value is in m.
    Prismatic,
}

/// One movable joint after folding the fixed joints before it into its origin.
#[derive(Debug, Clone)]
pub(crate) struct Segment {
    /// Previous movable joint frame (or base) → this joint's frame at `q = 0`.
    pub(crate) origin: Isometry3<f64>,
    /// Unit axis in this joint's frame.
    pub(crate) axis: Unit<Vector3<f64>>,
    pub(crate) kind: JointKind,
    /// `axis` expressed in the previous frame (`origin.rotation · axis`).
    pub(crate) axis_in_parent: Vector3<f64>,
}

impl Segment {
    /// `O · M(q)`: previous frame → this joint's frame after its motion, fused into one
    /// isometry (`(t_O, R_O Rot(a, q))` or `(t_O + R_O a q, R_O)`).
    #[inline]
    pub(crate) fn local(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                self.origin.translation,
                self.origin.rotation * UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.origin.translation.vector + self.axis_in_parent * q),
                self.origin.rotation,
            ),
        }
    }

    /// `M(q)`: the joint's own motion.
    #[inline]
    pub(crate) fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        }
    }
}

/// One URDF joint along the chain, unfolded (for [`Robot::link_poses`]).
#[derive(Debug, Clone)]
struct ChainJoint {
    origin: Isometry3<f64>,
    /// `Some(index into q)` for a movable joint.
    movable: Option<usize>,
}

/// The rotation a movable joint applies about its axis, specialised for the coordinate axes.
#[derive(Debug, Clone, Copy)]
enum AxisRotation {
    /// About `±x`, `±y`, `±z` (index 0–2; `sign` ±1).
    Coordinate { index: usize, sign: f64 },
    /// About a general unit axis.
    General(Vector3<f64>),
}

/// One URDF joint along the chain in matrix form (for [`Robot::link_frames_into`]), rows
/// first.
#[derive(Debug, Clone)]
struct MatrixJoint {
    /// Origin rotation; `None` when it is exactly the identity.
    rot: Option<FixedRotation>,
    /// Origin translation, parent frame, m.
    trans: FixedTranslation,
    /// `(index into q, kind, rotation, unit axis)` for a movable joint.
    movable: Option<(usize, JointKind, AxisRotation, [f64; 3])>,
}

/// A joint origin's rotation `M` in [`MatrixJoint`]: `R ← R·M` for the frame `R` above it.
/// The sparse forms skip only products with entries that are exactly 0 or 1, so every form
/// gives the full product's value bit for bit.
#[derive(Debug, Clone, Copy)]
enum FixedRotation {
    /// About coordinate axis `axis` (its row and column of `M` exactly those of the identity,
    /// as URDF `rpy` values with two zeros give): only the other two columns of `R` change,
    /// `a < b` being their indices and `m = [M_aa, M_ba, M_ab, M_bb]`.
    Axis { a: usize, b: usize, m: [f64; 4] },
    /// Any other rotation, rows first.
    General([f64; 9]),
}

/// A joint origin's translation `o` in [`MatrixJoint`]: `t ← t + R·o`.
#[derive(Debug, Clone, Copy)]
enum FixedTranslation {
    /// Along one coordinate axis only (most URDF origins; `value` 0 for none):
    /// `t ← t + o_k · (column k of R)`.
    Axis {
        index: usize,
        value: f64,
    },
    General([f64; 3]),
}

impl FixedRotation {
    fn new(m: &Matrix3<f64>) -> Self {
        let is_axis = |k: usize| {
            (0..3).all(|i| m[(k, i)] == m[(i, k)] && m[(k, i)] == f64::from(u8::from(i == k)))
        };
        match (0..3).find(|&k| is_axis(k)) {
            Some(k) => {
                let (a, b) = match k {
                    0 => (1, 2),
                    1 => (0, 2),
                    _ => (0, 1),
                };
                Self::Axis {
                    a,
                    b,
                    m: [m[(a, a)], m[(b, a)], m[(a, b)], m[(b, b)]],
                }
            }
            None => Self::General(std::array::from_fn(|k| m[(k / 3, k % 3)])),
        }
    }

    /// `R·M` (rows first), in the full product's order of summation.
    #[inline(always)]
    fn apply(&self, r: &mut [f64; 9]) {
        match *self {
            Self::Axis { a, b, m } => {
                for row in 0..3 {
                    let (ra, rb) = (r[3 * row + a], r[3 * row + b]);
                    r[3 * row + a] = ra * m[0] + rb * m[1];
                    r[3 * row + b] = ra * m[2] + rb * m[3];
                }
            }
            Self::General(m) => {
                *r = std::array::from_fn(|k| {
                    let (i, j) = (k / 3, k % 3);
                    r[3 * i] * m[j] + r[3 * i + 1] * m[3 + j] + r[3 * i + 2] * m[6 + j]
                });
            }
        }
    }
}

impl FixedTranslation {
    fn new(t: &Vector3<f64>) -> Self {
        let nonzero: Vec<usize> = (0..3).filter(|&k| t[k] != 0.0).collect();
        match nonzero.as_slice() {
            [] => Self::Axis {
                index: 0,
                value: 0.0,
            },
            [k] => Self::Axis {
                index: *k,
                value: t[*k],
            },
            _ => Self::General([t.x, t.y, t.z]),
        }
    }

    /// `t + R·o`.
    #[inline(always)]
    fn apply(&self, r: &[f64; 9], t: &mut [f64; 3]) {
        match *self {
            Self::Axis { index, value } => {
                for (i, ti) in t.iter_mut().enumerate() {
                    *ti += r[3 * i + index] * value;
                }
            }
            Self::General(o) => {
                for (i, ti) in t.iter_mut().enumerate() {
                    *ti += r[3 * i] * o[0] + r[3 * i + 1] * o[1] + r[3 * i + 2] * o[2];
                }
            }
        }
    }
}

/// A serial kinematic chain (base link → tip link) loaded from URDF. See the module docs for the
/// transform convention.
#[derive(Debug, Clone)]
pub struct Robot {
    name: String,
    urdf_xml: String,
    joint_names: Vec<String>,
    link_names: Vec<String>,
    lower_rad: Vec<f64>,
    upper_rad: Vec<f64>,
    velocity_rad_s: Vec<f64>,
    chain: Vec<ChainJoint>,
    /// `chain` as matrices.
    matrix_chain: Vec<MatrixJoint>,
    segments: Vec<Segment>,
    /// Last movable joint frame (or base) → tip.
    tool: Isometry3<f64>,
}

impl Robot {
    /// The SIASUN SCR3 model shipped in `robots/scr3.urdf`, base `base_link`, tip `tcp`.
    ///
    /// The URDF is parsed once per process (≈ 6 M instructions, more than a whole policy
    /// rollout); every call returns a clone of that model.
    pub fn scr3() -> Robot {
        static SCR3: std::sync::OnceLock<Robot> = std::sync::OnceLock::new();
        SCR3.get_or_init(|| {
            Self::from_urdf_str(crate::SCR3_URDF, "base_link", "tcp")
                .expect("the embedded scr3.urdf is valid (checked by the tests)")
        })
        .clone()
    }

    /// The Franka Emika Panda model shipped in `robots/panda.urdf`, base `panda_link0`, tip
    /// `panda_link8` (the flange, 0.107 m beyond joint 7).
    pub fn panda() -> Robot {
        Self::from_urdf_str(crate::PANDA_URDF, "panda_link0", "panda_link8")
            .expect("the embedded panda.urdf is valid (checked by the tests)")
    }

    /// Reads a URDF file and builds the chain from `base_link` to `tip_link`.
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Robot, KinematicsError> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|e| KinematicsError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&xml, base_link, tip_link)
    }

    /// The arm's chain of a URDF: the root link (the one link that is no joint's child) and
    /// the child link of the last movable joint in file order, `(base_link, tip_link)`. Links
    /// fixed below the tip (hand, tool) are not part of the chain.
    pub fn default_chain(xml: &str) -> Result<(String, String), KinematicsError> {
        let urdf = crate::urdf::parse(xml)?;
        let children: Vec<&str> = urdf.joints.iter().map(|j| j.child.link.as_str()).collect();
        let roots: Vec<&str> = urdf
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !children.contains(n))
            .collect();
        let [root] = roots[..] else {
            return Err(KinematicsError::InvalidUrdf(format!(
                "expected one root link, found {roots:?}"
            )));
        };
        let tip = urdf
            .joints
            .iter()
            .rev()
            .find(|j| j.joint_type != urdf_rs::JointType::Fixed)
            .map(|j| j.child.link.clone())
            .ok_or_else(|| KinematicsError::InvalidUrdf("the URDF has no movable joint".into()))?;
        Ok((root.to_string(), tip))
    }

    /// Parses URDF text and builds the chain from `base_link` to `tip_link` (the tip must be a
    /// descendant of the base). Supported joints: revolute, continuous (limits ±∞), prismatic,
    /// fixed.
    pub fn from_urdf_str(
        xml: &str,
        base_link: &str,
        tip_link: &str,
    ) -> Result<Robot, KinematicsError> {
        let urdf = crate::urdf::parse(xml)?;
        for link in [base_link, tip_link] {
            if !urdf.links.iter().any(|l| l.name == link) {
                return Err(KinematicsError::MissingLink(link.to_string()));
            }
        }
        let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &urdf.joints {
            if parent_joint.insert(j.child.link.as_str(), j).is_some() {
                return Err(KinematicsError::InvalidUrdf(format!(
                    "link `{}` is the child of more than one joint",
                    j.child.link
                )));
            }
        }
        // Walk up from the tip to the base.
        let mut joints_rev: Vec<&urdf_rs::Joint> = Vec::new();
        let mut link = tip_link;
        while link != base_link {
            let Some(j) = parent_joint.get(link) else {
                return Err(KinematicsError::InvalidUrdf(format!(
                    "tip link `{tip_link}` is not below base link `{base_link}`"
                )));
            };
            if joints_rev.len() > urdf.joints.len() {
                return Err(KinematicsError::InvalidUrdf(
                    "the joint graph has a cycle".into(),
                ));
            }
            joints_rev.push(j);
            link = j.parent.link.as_str();
        }
        joints_rev.reverse();

        let mut robot = Robot {
            name: urdf.name.clone(),
            urdf_xml: xml.to_string(),
            joint_names: Vec::new(),
            link_names: vec![base_link.to_string()],
            lower_rad: Vec::new(),
            upper_rad: Vec::new(),
            velocity_rad_s: Vec::new(),
            chain: Vec::new(),
            matrix_chain: Vec::new(),
            segments: Vec::new(),
            tool: Isometry3::identity(),
        };
        let mut pending = Isometry3::identity();
        for j in joints_rev {
            let origin = pose_to_isometry(&j.origin, &j.name)?;
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    Some(JointKind::Revolute)
                }
                urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
                ref other => {
                    return Err(KinematicsError::InvalidUrdf(format!(
                        "joint `{}` has unsupported type {other:?}",
                        j.name
                    )))
                }
            };
            robot.link_names.push(j.child.link.clone());
            match kind {
                None => {
                    pending *= origin;
                    robot.chain.push(ChainJoint {
                        origin,
                        movable: None,
                    });
                }
                Some(kind) => {
                    let axis = Vector3::from(j.axis.xyz.0);
                    if !axis.iter().all(|v| v.is_finite()) || axis.norm() < 1e-12 {
                        return Err(KinematicsError::InvalidUrdf(format!(
                            "joint `{}` has a zero or non-finite axis",
                            j.name
                        )));
                    }
                    let (lo, hi) = if j.joint_type == urdf_rs::JointType::Continuous {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (j.limit.lower, j.limit.upper)
                    };
                    if lo.is_nan() || hi.is_nan() || lo > hi {
                        return Err(KinematicsError::InvalidUrdf(format!(
                            "joint `{}` has invalid limits [{lo}, {hi}]",
                            j.name
                        )));
                    }
                    // urdf-rs reads a missing `<limit>` as [0, 0]: a joint that cannot move.
                    if lo == hi {
                        return Err(KinematicsError::InvalidUrdf(format!(
                            "joint `{}` has the range [{lo}, {hi}] and cannot move (a revolute or \
                             prismatic joint needs `<limit lower=.. upper=..>`; make it `fixed` \
                             to lock it)",
                            j.name
                        )));
                    }
                    let vel = j.limit.velocity;
                    if !(vel.is_finite() && vel >= 0.0) {
                        return Err(KinematicsError::InvalidUrdf(format!(
                            "joint `{}` has an invalid velocity limit {vel}",
                            j.name
                        )));
                    }
                    let index = robot.segments.len();
                    let seg_origin = pending * origin;
                    let axis = Unit::new_normalize(axis);
                    robot.segments.push(Segment {
                        origin: seg_origin,
                        axis,
                        kind,
                        axis_in_parent: seg_origin.rotation * axis.into_inner(),
                    });
                    pending = Isometry3::identity();
                    robot.chain.push(ChainJoint {
                        origin,
                        movable: Some(index),
                    });
                    robot.joint_names.push(j.name.clone());
                    robot.lower_rad.push(lo);
                    robot.upper_rad.push(hi);
                    robot.velocity_rad_s.push(vel);
                }
            }
        }
        robot.tool = pending;
        robot.matrix_chain = robot
            .chain
            .iter()
            .map(|cj| {
                let rot = cj.origin.rotation.to_rotation_matrix().into_inner();
                MatrixJoint {
                    rot: (rot != Matrix3::identity()).then(|| FixedRotation::new(&rot)),
                    trans: FixedTranslation::new(&cj.origin.translation.vector),
                    movable: cj.movable.map(|i| {
                        let seg = &robot.segments[i];
                        let a = seg.axis.into_inner();
                        let coordinate = (0..3).find_map(|k| {
                            let others_zero = (0..3).all(|m| m == k || a[m] == 0.0);
                            (others_zero && a[k].abs() == 1.0).then_some(AxisRotation::Coordinate {
                                index: k,
                                sign: a[k],
                            })
                        });
                        (
                            i,
                            seg.kind,
                            coordinate.unwrap_or(AxisRotation::General(a)),
                            [a.x, a.y, a.z],
                        )
                    }),
                }
            })
            .collect();
        Ok(robot)
    }

    /// The URDF `<robot name>`, e.g. `"scr3"`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The URDF source text the robot was built from.
    pub fn urdf_xml(&self) -> &str {
        &self.urdf_xml
    }

    /// Number of movable joints `n`.
    pub fn dof(&self) -> usize {
        self.segments.len()
    }

    /// Names of the movable joints, base first.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// The links along the chain, base link first, tip link last (fixed-joint links included).
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// Parallel to [`Robot::link_names`]: whether the link is attached to the previous one by
    /// a fixed URDF joint (its pose relative to its parent never changes). The base link,
    /// which has no parent in the chain, counts as fixed.
    pub fn link_is_fixed(&self) -> Vec<bool> {
        std::iter::once(true)
            .chain(self.chain.iter().map(|c| c.movable.is_none()))
            .collect()
    }

    /// Lower joint limits, rad (m for prismatic joints); `-∞` for continuous joints.
    pub fn lower_limits_rad(&self) -> &[f64] {
        &self.lower_rad
    }

    /// Upper joint limits, rad (m for prismatic joints); `+∞` for continuous joints.
    pub fn upper_limits_rad(&self) -> &[f64] {
        &self.upper_rad
    }

    /// Joint velocity limits, rad/s (m/s for prismatic joints).
    pub fn velocity_limits_rad_s(&self) -> &[f64] {
        &self.velocity_rad_s
    }

    /// Whether every value of `q` is within the joint limits (inclusive).
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(self.lower_rad.iter().zip(&self.upper_rad))
                .all(|(v, (lo, hi))| *v >= *lo && *v <= *hi)
    }

    pub(crate) fn segments(&self) -> &[Segment] {
        &self.segments
    }

    pub(crate) fn tool(&self) -> &Isometry3<f64> {
        &self.tool
    }

    /// Checks length and finiteness of a joint vector.
    pub(crate) fn check_q(&self, q: &[f64], what: &'static str) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::WrongDof {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if !q.iter().all(|v| v.is_finite()) {
            return Err(KinematicsError::NonFinite { what });
        }
        Ok(())
    }

    /// Forward kinematics: the pose `base → tip` at joint values `q` (rad / m),
    /// `Π_i O_i M_i(q_i) · T_tool`.
    pub fn fk(&self, q: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        self.check_q(q, "joint values")?;
        Ok(self.fk_unchecked(q))
    }

    /// FK without input checks (`q.len() == dof`, finite).
    #[inline]
    pub(crate) fn fk_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (seg, &qi) in self.segments.iter().zip(q) {
            t *= seg.local(qi);
        }
        t * self.tool
    }

    /// The pose `base → link` of every entry of [`Robot::link_names`] (the first is the
    /// identity).
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, KinematicsError> {
        self.check_q(q, "joint values")?;
        let mut out = Vec::with_capacity(self.link_names.len());
        let mut t = Isometry3::identity();
        out.push(t);
        for cj in &self.chain {
            t *= cj.origin;
            if let Some(i) = cj.movable {
                let seg = &self.segments[i];
                let m = match seg.kind {
                    JointKind::Revolute => Isometry3::from_parts(
                        Translation3::identity(),
                        UnitQuaternion::from_axis_angle(&seg.axis, q[i]),
                    ),
                    JointKind::Prismatic => Isometry3::from_parts(
                        Translation3::from(seg.axis.into_inner() * q[i]),
                        UnitQuaternion::identity(),
                    ),
                };
                t *= m;
            }
            out.push(t);
        }
        Ok(out)
    }

    /// [`Robot::link_poses`] written into `out` (length `link_names().len()`) without
    /// allocating, for loops such as collision checking.
    pub fn link_poses_into(
        &self,
        q: &[f64],
        out: &mut [Isometry3<f64>],
    ) -> Result<(), KinematicsError> {
        self.check_q(q, "joint values")?;
        if out.len() != self.link_names.len() {
            return Err(KinematicsError::WrongDof {
                expected: self.link_names.len(),
                got: out.len(),
            });
        }
        let mut t = Isometry3::identity();
        out[0] = t;
        for (cj, o) in self.chain.iter().zip(out[1..].iter_mut()) {
            t *= cj.origin;
            if let Some(i) = cj.movable {
                t *= self.segments[i].motion(q[i]);
            }
            *o = t;
        }
        Ok(())
    }

    /// [`Robot::link_poses_into`] as 3×4 frames `[R | t]`, rows first (`frames[k][4i + j]`
    /// is `R[i][j]` for `j < 3`, `t[i]` for `j = 3`; one per entry of
    /// [`Robot::link_names`]): `p_base = R · p_link + t`. Composes rotation matrices
    /// instead of quaternions, turns two columns for a joint about a coordinate axis and
    /// takes sine and cosine from one polynomial, so it is the cheaper form where the
    /// rotation is wanted as a matrix (collision checking); it agrees with
    /// `link_poses_into` to round-off (~1e-16).
    pub fn link_frames_into(
        &self,
        q: &[f64],
        frames: &mut [[f64; 12]],
    ) -> Result<(), KinematicsError> {
        self.check_q(q, "joint values")?;
        let n = self.link_names.len();
        if frames.len() != n {
            return Err(KinematicsError::WrongDof {
                expected: n,
                got: frames.len(),
            });
        }
        // Plain arrays (rows first): no generic matrix code in the loop, so it is as cheap in
        // builds with debug assertions.
        let mut r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let mut t = [0.0; 3];
        frames[0] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        for (mj, fk) in self.matrix_chain.iter().zip(&mut frames[1..]) {
            mj.trans.apply(&r, &mut t);
            if let Some(m) = &mj.rot {
                m.apply(&mut r);
            }
            if let Some((i, kind, axis, a)) = &mj.movable {
                let qi = q[*i];
                match kind {
                    JointKind::Prismatic => {
                        for (k, tk) in t.iter_mut().enumerate() {
                            *tk +=
                                (r[3 * k] * a[0] + r[3 * k + 1] * a[1] + r[3 * k + 2] * a[2]) * qi;
                        }
                    }
                    JointKind::Revolute => match *axis {
                        AxisRotation::Coordinate { index, sign } => {
                            let (s, c) = crate::trig::sin_cos(sign * qi);
                            // Columns (u, v) turn in their plane: R·Rot_k(q).
                            let (u, v) = match index {
                                0 => (1, 2),
                                1 => (2, 0),
                                _ => (0, 1),
                            };
                            for row in 0..3 {
                                let (cu, cv) = (r[3 * row + u], r[3 * row + v]);
                                r[3 * row + u] = cu * c + cv * s;
                                r[3 * row + v] = cv * c - cu * s;
                            }
                        }
                        AxisRotation::General(a) => {
                            let (s, c) = crate::trig::sin_cos(qi);
                            let kx = a.cross_matrix();
                            let m = Matrix3::identity() + kx * s + kx * kx * (1.0 - c);
                            r = std::array::from_fn(|k| {
                                let (i, j) = (k / 3, k % 3);
                                r[3 * i] * m[(0, j)]
                                    + r[3 * i + 1] * m[(1, j)]
                                    + r[3 * i + 2] * m[(2, j)]
                            });
                        }
                    },
                }
            }
            *fk = [
                r[0], r[1], r[2], t[0], r[3], r[4], r[5], t[1], r[6], r[7], r[8], t[2],
            ];
        }
        Ok(())
    }

    /// For each movable joint, the index into [`Robot::link_names`] of its child link (the
    /// link whose frame the joint moves; the joint's axis passes through that frame's origin).
    pub fn joint_child_links(&self) -> Vec<usize> {
        self.chain
            .iter()
            .enumerate()
            .filter(|(_, cj)| cj.movable.is_some())
            .map(|(k, _)| k + 1)
            .collect()
    }

    /// The unit axis of each movable joint, base first, in its child link's frame (the frame
    /// of [`Robot::joint_child_links`]; the joint turns or slides that frame about or along
    /// it, so the axis has the same coordinates before and after the joint's motion).
    pub fn joint_axes_in_child(&self) -> Vec<[f64; 3]> {
        let mut axes = vec![[0.0; 3]; self.dof()];
        for mj in &self.matrix_chain {
            if let Some((i, _, _, a)) = &mj.movable {
                axes[*i] = *a;
            }
        }
        axes
    }

    /// The kind of each movable joint, base first.
    pub fn joint_kinds(&self) -> Vec<JointKind> {
        self.segments.iter().map(|s| s.kind).collect()
    }

    /// The neutral configuration: every joint at 0 clamped into its limits (rad / m); one of
    /// the seeds of the planner's pose-goal IK (`m2acd_planner`'s `motion/goal.rs`).
    pub fn neutral_q(&self) -> Vec<f64> {
        self.lower_rad
            .iter()
            .zip(&self.upper_rad)
            .map(|(lo, hi)| 0.0f64.clamp(*lo, *hi))
            .collect()
    }

    /// The geometric Jacobian at the tip, in the base frame: column `i` is
    /// `[zᵢ × (p_tip − pᵢ); zᵢ]` for a revolute joint and `[zᵢ; 0]` for a prismatic one, where
    /// `zᵢ` is joint `i`'s world axis and `pᵢ` its world origin, so `[v; ω] = J q̇`.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, KinematicsError> {
        self.check_q(q, "joint values")?;
        let mut buf = vec![0.0; 6 * self.dof()];
        self.fk_jacobian_into(q, &mut buf);
        Ok(Matrix6xX::from_column_slice(&buf))
    }

    /// FK plus the Jacobian written column-major into `jac` (`6·n` values, rows `[v; ω]`),
    /// without allocating. One pass: first stores each joint's world axis and origin, then
    /// turns the origins into lever arms once the tip is known.
    #[inline]
    pub(crate) fn fk_jacobian_into(&self, q: &[f64], jac: &mut [f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (i, (seg, &qi)) in self.segments.iter().zip(q).enumerate() {
            let z = t.rotation * seg.axis_in_parent;
            let p = t.translation.vector + t.rotation * seg.origin.translation.vector;
            let c = &mut jac[6 * i..6 * i + 6];
            match seg.kind {
                JointKind::Revolute => {
                    c[0] = p.x;
                    c[1] = p.y;
                    c[2] = p.z;
                    c[3] = z.x;
                    c[4] = z.y;
                    c[5] = z.z;
                }
                JointKind::Prismatic => {
                    c[0] = z.x;
                    c[1] = z.y;
                    c[2] = z.z;
                    c[3] = 0.0;
                    c[4] = 0.0;
                    c[5] = 0.0;
                }
            }
            t *= seg.local(qi);
        }
        let tip = t * self.tool;
        let pt = tip.translation.vector;
        for (i, seg) in self.segments.iter().enumerate() {
            if seg.kind == JointKind::Revolute {
                let c = &mut jac[6 * i..6 * i + 6];
                let r = pt - Vector3::new(c[0], c[1], c[2]);
                let z = Vector3::new(c[3], c[4], c[5]);
                let v = z.cross(&r);
                c[0] = v.x;
                c[1] = v.y;
                c[2] = v.z;
            }
        }
        tip
    }
}

fn pose_to_isometry(pose: &urdf_rs::Pose, joint: &str) -> Result<Isometry3<f64>, KinematicsError> {
    let [x, y, z] = pose.xyz.0;
    let [r, p, yaw] = pose.rpy.0;
    if ![x, y, z, r, p, yaw].iter().all(|v| v.is_finite()) {
        return Err(KinematicsError::InvalidUrdf(format!(
            "joint `{joint}` has a non-finite origin"
        )));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sparse forms of a joint origin give the full product bit for bit: quarter turns
    /// and other angles about each axis, rotations with no coordinate axis, translations
    /// along one axis or several, applied to frames `R` of random rotations.
    #[test]
    fn sparse_origin_forms_match_the_full_product_bit_for_bit() {
        let angles = [
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            // The spherized Panda's URDF writes the quarter turn with 11 digits.
            #[allow(clippy::approx_constant)]
            1.57079632679,
            std::f64::consts::PI,
            0.3,
            -2.2,
        ];
        let mut rotations = Vec::new();
        for &a in &angles {
            rotations.push(UnitQuaternion::from_euler_angles(a, 0.0, 0.0));
            rotations.push(UnitQuaternion::from_euler_angles(0.0, a, 0.0));
            rotations.push(UnitQuaternion::from_euler_angles(0.0, 0.0, a));
            rotations.push(UnitQuaternion::from_euler_angles(a, 0.4, -0.7));
        }
        let frames: Vec<[f64; 9]> = [(0.1, 0.2, 0.3), (-1.0, 2.5, 0.7), (3.0, -0.4, -2.9)]
            .iter()
            .map(|&(r, p, y)| {
                let m = UnitQuaternion::from_euler_angles(r, p, y).to_rotation_matrix();
                std::array::from_fn(|k| m[(k / 3, k % 3)])
            })
            .collect();
        let mut axis_forms = [0; 4];
        for (i, q) in rotations.iter().enumerate() {
            let m = q.to_rotation_matrix().into_inner();
            let full: [f64; 9] = std::array::from_fn(|k| m[(k / 3, k % 3)]);
            let form = FixedRotation::new(&m);
            axis_forms[i % 4] += usize::from(matches!(form, FixedRotation::Axis { .. }));
            for r in &frames {
                let mut sparse = *r;
                form.apply(&mut sparse);
                let mut reference = *r;
                FixedRotation::General(full).apply(&mut reference);
                assert_eq!(
                    sparse.map(f64::to_bits),
                    reference.map(f64::to_bits),
                    "{q:?}"
                );
            }
        }
        // A rotation about one axis takes the sparse form where its matrix from the quaternion
        // has exact zeros and a one (most angles); rotations about no coordinate axis never.
        assert!(
            axis_forms[..3].iter().all(|&n| n >= angles.len() - 1),
            "{axis_forms:?}"
        );
        assert_eq!(axis_forms[3], 0);
        // The Panda's origin rotations (quarter turns of roll) all take the sparse form (the
        // SCR3's origins have no rotation).
        {
            let robot = Robot::panda();
            let sparse = robot
                .matrix_chain
                .iter()
                .filter(|mj| matches!(mj.rot, Some(FixedRotation::Axis { .. })))
                .count();
            let rotated = robot
                .matrix_chain
                .iter()
                .filter(|mj| mj.rot.is_some())
                .count();
            assert!(
                rotated > 0 && sparse == rotated,
                "{}: {sparse} of {rotated}",
                robot.name()
            );
        }
        for o in [
            Vector3::new(0.0, -0.316, 0.0),
            Vector3::new(0.0825, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 0.333),
            Vector3::zeros(),
            Vector3::new(-0.0825, 0.384, 0.0),
        ] {
            let form = FixedTranslation::new(&o);
            for r in &frames {
                let (mut t, mut reference) = ([0.5, -0.25, 1.0], [0.5, -0.25, 1.0]);
                form.apply(r, &mut t);
                FixedTranslation::General([o.x, o.y, o.z]).apply(r, &mut reference);
                assert_eq!(t.map(f64::to_bits), reference.map(f64::to_bits), "{o:?}");
            }
        }
    }
}
