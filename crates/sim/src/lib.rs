//! The rapier3d simulation of the reach task (filled in by the simulator issue).
