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

/// The deepest element nesting a URDF may have. urdf-rs's XML reader recurses once per level,
/// and tens of thousands of levels overflow the stack (an abort, not an error); a robot
/// description needs fewer than ten.
const MAX_DEPTH: usize = 256;

/// The deepest element nesting of `xml` (comments, CDATA sections, declarations and
/// processing instructions skipped; `>` inside quoted attribute values is not a tag's end).
fn nesting_depth(xml: &str) -> usize {
    let b = xml.as_bytes();
    let skip_to = |from: usize, end: &str| {
        xml[from..]
            .find(end)
            .map_or(b.len(), |k| from + k + end.len())
    };
    let (mut depth, mut deepest) = (0usize, 0usize);
    let mut i = 0;
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        // `<` is ASCII, so `i` is a char boundary.
        let rest = &xml[i..];
        if rest.starts_with("<!--") {
            i = skip_to(i, "-->");
            continue;
        }
        if rest.starts_with("<![CDATA[") {
            i = skip_to(i, "]]>");
            continue;
        }
        if rest.starts_with("<?") || rest.starts_with("<!") {
            i = skip_to(i, ">");
            continue;
        }
        let mut j = i + 1;
        let mut quote = None;
        while j < b.len() {
            match (quote, b[j]) {
                (None, b'"' | b'\'') => quote = Some(b[j]),
                (Some(q), c) if c == q => quote = None,
                (None, b'>') => break,
                _ => {}
            }
            j += 1;
        }
        if b.get(i + 1) == Some(&b'/') {
            depth = depth.saturating_sub(1);
        } else if j < b.len() && b[j - 1] == b'/' {
            // An empty element: a level of its own, closed at once.
            deepest = deepest.max(depth + 1);
        } else {
            depth += 1;
            deepest = deepest.max(depth);
        }
        i = j + 1;
    }
    deepest
}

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
    let depth = nesting_depth(xml);
    if depth > MAX_DEPTH {
        return Err(KinematicsError::InvalidUrdf(format!(
            "elements nested {depth} deep (at most {MAX_DEPTH})"
        )));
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

    #[test]
    fn nesting_is_counted_and_a_deep_text_is_refused_before_the_parser_sees_it() {
        // Python's ElementTree gives 5 for both (the depth of the deepest element).
        assert_eq!(nesting_depth(crate::SCR3_URDF), 5);
        assert_eq!(nesting_depth(crate::PANDA_URDF), 5);
        let text = r#"<?xml version="1.0"?><!-- <a><b> --><robot name="x>y"><link name="a"/>
            <link name='b'><visual><![CDATA[<c><d><e>]]></visual></link></robot>"#;
        assert_eq!(nesting_depth(text), 3);
        // 30,000 levels overflowed urdf-rs's stack (an abort).
        let deep = format!(
            "<robot name=\"r\">{}{}</robot>",
            "<x>".repeat(30_000),
            "</x>".repeat(30_000)
        );
        assert_eq!(nesting_depth(&deep), 30_001);
        match parse(&deep) {
            Err(KinematicsError::InvalidUrdf(m)) => assert!(m.contains("30001 deep"), "{m}"),
            other => panic!("{other:?}"),
        }
    }
}
