//! `m2acd`: the command-line planner (subcommands are added by the kinematics and plan issues).
fn main() {
    println!("m2acd {}", env!("CARGO_PKG_VERSION"));
}
