//! Choosing a solver: [`SolverKind`] by name and [`IkOptions`], the one place where every front
//! end (CLI, Python, simulator) turns "which IK, with which tolerances" into a solver.

use std::str::FromStr;
use std::sync::Arc;

use super::{InverseKinematicsSolver, NewtonMp, Scr3Decoupled};
use crate::error::KinematicsError;
use crate::robot::Robot;

/// Which IK solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// [`SolverKind::Scr3Decoupled`] for the SCR3 when the full pose is solved, otherwise
    /// [`SolverKind::NewtonMp`] (default).
    #[default]
    Auto,
    /// The paper's Newton-MP on the full chain ([`NewtonMp`]).
    NewtonMp,
    /// θ1–θ4 by Newton-MP on the wrist centre, θ5–θ7 in closed form ([`Scr3Decoupled`]).
    Scr3Decoupled,
}

impl SolverKind {
    /// The names accepted by [`FromStr`]: `auto`, `newton-mp` (or `newton`), `decoupled` (or
    /// `scr3-decoupled`).
    pub const NAMES: &'static str = "\"auto\", \"newton-mp\" or \"decoupled\"";

    /// The concrete solver `Auto` stands for on `robot` (never `Auto`).
    pub fn resolve(self, robot: &Robot, position_only: bool) -> SolverKind {
        match self {
            SolverKind::Auto if !position_only && robot.dof() == 7 && robot.name() == "scr3" => {
                SolverKind::Scr3Decoupled
            }
            SolverKind::Auto => SolverKind::NewtonMp,
            other => other,
        }
    }

    /// The canonical name: `auto`, `newton-mp`, `decoupled`.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Auto => "auto",
            SolverKind::NewtonMp => "newton-mp",
            SolverKind::Scr3Decoupled => "decoupled",
        }
    }
}

impl FromStr for SolverKind {
    type Err = KinematicsError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(SolverKind::Auto),
            "newton-mp" | "newton" => Ok(SolverKind::NewtonMp),
            "decoupled" | "scr3-decoupled" => Ok(SolverKind::Scr3Decoupled),
            other => Err(KinematicsError::InvalidParameter(format!(
                "IK solver: expected {}, got {other:?}",
                SolverKind::NAMES
            ))),
        }
    }
}

/// The options every solver takes. `None` keeps the solver's own default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Success threshold on the position error, m (> 0, default `1e-9`).
    pub position_tolerance_m: f64,
    /// Success threshold on the rotation error, rad (> 0, default `1e-9`).
    pub rotation_tolerance_rad: f64,
    /// Random restarts after the seeded attempt.
    pub max_restarts: Option<usize>,
    /// Newton iterations per attempt.
    pub max_iterations: Option<usize>,
    /// Match the position only (Newton-MP; the decoupled solver always solves the full pose).
    pub position_only: bool,
    /// Seed of the random restarts.
    pub restart_seed: u64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            position_tolerance_m: 1e-9,
            rotation_tolerance_rad: 1e-9,
            max_restarts: None,
            max_iterations: None,
            position_only: false,
            restart_seed: 0,
        }
    }
}

/// A solver chosen by [`build_solver`], shareable between threads.
pub type BoxedSolver = Arc<dyn InverseKinematicsSolver + Send + Sync>;

/// The solver `kind` (resolved on `robot`) with `options`; bad options (non-positive
/// tolerances, `position_only` with the decoupled solver) are
/// [`KinematicsError::InvalidParameter`].
pub fn build_solver(
    kind: SolverKind,
    robot: &Robot,
    options: &IkOptions,
) -> Result<(SolverKind, BoxedSolver), KinematicsError> {
    for (name, v) in [
        ("position_tolerance_m", options.position_tolerance_m),
        ("rotation_tolerance_rad", options.rotation_tolerance_rad),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(KinematicsError::InvalidParameter(format!(
                "{name} must be finite and > 0, got {v}"
            )));
        }
    }
    let kind = kind.resolve(robot, options.position_only);
    let (pos, rot) = (options.position_tolerance_m, options.rotation_tolerance_rad);
    let solver: BoxedSolver = match kind {
        SolverKind::Scr3Decoupled => {
            if options.position_only {
                return Err(KinematicsError::InvalidParameter(
                    "the decoupled solver always solves the full pose; position-only needs newton-mp"
                        .into(),
                ));
            }
            let mut s = Scr3Decoupled::new()
                .with_tolerances(pos, rot)
                .with_seed(options.restart_seed);
            if let Some(n) = options.max_restarts {
                s = s.with_max_restarts(n);
            }
            if let Some(n) = options.max_iterations {
                s.max_iterations = n;
            }
            Arc::new(s)
        }
        SolverKind::NewtonMp | SolverKind::Auto => {
            let mut s = NewtonMp::new()
                .with_tolerances(pos, rot)
                .with_position_only(options.position_only)
                .with_seed(options.restart_seed);
            if let Some(n) = options.max_restarts {
                s = s.with_max_restarts(n);
            }
            if let Some(n) = options.max_iterations {
                s = s.with_max_iterations(n);
            }
            Arc::new(s)
        }
    };
    Ok((kind, solver))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_auto_resolves_per_robot() {
        for k in [
            SolverKind::Auto,
            SolverKind::NewtonMp,
            SolverKind::Scr3Decoupled,
        ] {
            assert_eq!(k.name().parse::<SolverKind>().unwrap(), k);
        }
        assert!("lm".parse::<SolverKind>().is_err());
        let scr3 = Robot::scr3();
        let panda = Robot::panda();
        assert_eq!(
            SolverKind::Auto.resolve(&scr3, false),
            SolverKind::Scr3Decoupled
        );
        assert_eq!(SolverKind::Auto.resolve(&scr3, true), SolverKind::NewtonMp);
        assert_eq!(
            SolverKind::Auto.resolve(&panda, false),
            SolverKind::NewtonMp
        );
        let bad = IkOptions {
            position_only: true,
            ..IkOptions::default()
        };
        assert!(build_solver(SolverKind::Scr3Decoupled, &scr3, &bad).is_err());
        let bad = IkOptions {
            position_tolerance_m: 0.0,
            ..IkOptions::default()
        };
        assert!(build_solver(SolverKind::NewtonMp, &scr3, &bad).is_err());
    }

    #[test]
    fn built_solvers_solve_the_same_pose() {
        let robot = Robot::scr3();
        let q = [0.3, 0.6, -0.2, 1.4, 0.1, 0.9, -0.4];
        let target = robot.fk(&q).unwrap();
        for kind in [SolverKind::NewtonMp, SolverKind::Scr3Decoupled] {
            let (_, s) = build_solver(kind, &robot, &IkOptions::default()).unwrap();
            let sol = s.solve(&robot, &target, &robot.neutral_q()).unwrap();
            let reached = robot.fk(&sol.q).unwrap();
            assert!((reached.translation.vector - target.translation.vector).norm() < 1e-8);
        }
    }
}
