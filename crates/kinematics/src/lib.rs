//! Kinematics of serial chains loaded from URDF: forward kinematics, the geometric
//! Jacobian and the paper's Newton-MP inverse kinematics (filled in by the kinematics issue).
