//! URDF text parsed once per process.
//!
//! A planner call builds the robot's chain, its collision geometry and its rapier world from
//! the same URDF text, each of which parsed it again: 9 % of the instructions of planning
//! among obstacles went to XML parsing (callgrind, `bench_scenes`, BENCHMARKS "Sound bounds
//! for the cylinder pairs"). [`parse`] keeps the last few distinct texts' parses; the result is
//! the same `urdf_rs::Robot` a fresh parse gives.

use std::sync::{Arc, Mutex};

use crate::KinematicsError;

/// Distinct URDF texts whose parses are kept (the oldest is dropped).
const KEPT: usize = 8;

/// The parses kept, most recent last.
static PARSED: Mutex<Vec<(String, Arc<urdf_rs::Robot>)>> = Mutex::new(Vec::new());

/// `urdf_rs::read_from_string(xml)`, from the parses kept when `xml` was parsed before.
/// Errors are not kept (a bad text is parsed, and refused, every time).
pub fn parse(xml: &str) -> Result<Arc<urdf_rs::Robot>, KinematicsError> {
    {
        let kept = PARSED.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, robot)) = kept.iter().rev().find(|(text, _)| text == xml) {
            return Ok(Arc::clone(robot));
        }
    }
    let robot = Arc::new(
        urdf_rs::read_from_string(xml).map_err(|e| KinematicsError::InvalidUrdf(e.to_string()))?,
    );
    let mut kept = PARSED.lock().unwrap_or_else(|p| p.into_inner());
    if !kept.iter().any(|(text, _)| text == xml) {
        if kept.len() == KEPT {
            kept.remove(0);
        }
        kept.push((xml.to_owned(), Arc::clone(&robot)));
    }
    Ok(robot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_kept_parse_equals_a_fresh_one_and_errors_are_not_kept() {
        let xml = crate::Robot::scr3().urdf_xml().to_owned();
        let fresh = urdf_rs::read_from_string(&xml).unwrap();
        let first = parse(&xml).unwrap();
        let again = parse(&xml).unwrap();
        assert!(
            Arc::ptr_eq(&first, &again),
            "the second parse is the kept one"
        );
        assert_eq!(format!("{fresh:?}"), format!("{:?}", *again));
        for _ in 0..2 {
            assert!(matches!(
                parse("<robot"),
                Err(KinematicsError::InvalidUrdf(_))
            ));
        }
        // More distinct texts than are kept: each still parses to its own robot.
        for k in 0..KEPT + 2 {
            let text = format!(r#"<robot name="r{k}"><link name="a"/></robot>"#);
            assert_eq!(parse(&text).unwrap().name, format!("r{k}"));
        }
        assert_eq!(parse(&xml).unwrap().name, fresh.name);
    }
}
