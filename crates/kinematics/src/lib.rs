//! Kinematics of serial chains loaded from URDF, after the paper *M2ACD trajectory planning*
//! (section "Kinematic solution"):
//!
//! - [`Robot`]: a serial chain between a named base link and tip link (revolute, continuous,
//!   prismatic and fixed joints), with forward kinematics [`Robot::fk`], every link's pose
//!   [`Robot::link_poses`] and the geometric Jacobian [`Robot::jacobian`] at the tip.
//! - [`ik`]: inverse kinematics behind the [`InverseKinematicsSolver`] trait: the paper's
//!   Newton-MP iteration ([`NewtonMp`], Eq. 2–5) on any chain, and the SCR3 decoupled solver
//!   ([`Scr3Decoupled`]: θ1–θ4 by Newton-MP on the wrist centre, θ5–θ7 in closed form), plus
//!   [`ik_path`] for the paper's "teaching reproduction" task (Table 2).
//!
//! Units: metres, radians, seconds (names carry `_m`, `_rad`, `_s`). Poses are `base → frame`
//! isometries: the base frame is the chain's base link (`base_link` for SCR3, `panda_link0` for
//! the Panda), the tip frame is the chain's tip link (`tcp` for SCR3, `panda_link8`, the flange,
//! for the Panda).
//!
//! The robot models shipped with the crate live in `robots/` and are embedded with
//! `include_str!`: `scr3.urdf` (a model of the SIASUN SCR3 built from the paper and the vendor's
//! published figures) and `panda.urdf` (the Franka Emika Panda from its published DH table).

pub mod error;
pub mod ik;
mod linalg;
pub mod robot;
mod trig;
pub mod urdf;

pub use error::{KinematicsError, Sig};
pub use ik::{
    build_solver, ik_path, BoxedSolver, IkOptions, IkSolution, InverseKinematicsSolver, NewtonMp,
    Scr3Decoupled, SolverKind,
};
pub use robot::{JointKind, Robot};

/// The SCR3 URDF text shipped with the crate (`robots/scr3.urdf`).
pub const SCR3_URDF: &str = include_str!("../robots/scr3.urdf");
/// The Panda URDF text shipped with the crate (`robots/panda.urdf`).
pub const PANDA_URDF: &str = include_str!("../robots/panda.urdf");
