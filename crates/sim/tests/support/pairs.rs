//! Shared by the tests that check a query of the reach task against an independent collision
//! model (`tests/clearance.rs`, `tests/safety.rs`, included with `#[path]`).

use m2acd_kinematics::Robot;
use m2acd_scene::{CollisionModel, Scene};

/// Every pair of `robot`'s collision links, so that a model built with them disabled measures
/// only robot–obstacle distances.
pub fn all_link_pairs(robot: &Robot) -> Vec<(String, String)> {
    let links: Vec<String> = CollisionModel::new(robot, &Scene::new(), &Default::default())
        .unwrap()
        .link_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut pairs = Vec::new();
    for i in 0..links.len() {
        for j in i + 1..links.len() {
            pairs.push((links[i].clone(), links[j].clone()));
        }
    }
    pairs
}
