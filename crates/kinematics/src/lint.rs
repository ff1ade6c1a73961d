//! Checks of URDF text before urdf-rs reads it, each located at its line: nesting that
//! would overflow a recursive reader, duplicate link or joint names, and masses, inertias,
//! geometry and limits that no robot has (non-positive or non-finite). urdf-rs accepts all
//! of these; the physics plant would then simulate nonsense.

use std::collections::HashMap;
use std::path::Path;

use xml::common::Position;
use xml::reader::{EventReader, XmlEvent};

use crate::KinematicsError;

/// Deeper element nesting is refused (our URDFs nest 5 deep).
pub const MAX_DEPTH: usize = 64;

/// Which attributes of an element must be positive, and which only finite (or ≥ 0).
fn rules(element: &str) -> (&'static [&'static str], &'static [&'static str]) {
    match element {
        "mass" => (&["value"], &[]),
        "inertia" => (&["ixx", "iyy", "izz"], &["ixy", "ixz", "iyz"]),
        "cylinder" | "capsule" => (&["radius", "length"], &[]),
        "sphere" => (&["radius"], &[]),
        "limit" => (&[], &["lower", "upper", "effort", "velocity"]),
        _ => (&[], &[]),
    }
}

/// Attributes that may not be negative, besides being finite.
const NON_NEGATIVE: [&str; 2] = ["effort", "velocity"];

pub(crate) fn check(text: &str, file: &Path) -> Result<(), KinematicsError> {
    let fault = |line: u64, message: String| KinematicsError::Parse {
        file: file.to_path_buf(),
        line: Some(line as usize + 1),
        message,
    };
    let mut reader = EventReader::new(text.as_bytes());
    let mut depth = 0usize;
    // Names of links and joints (children of <robot>), with the line of the first.
    let mut seen: HashMap<(String, String), u64> = HashMap::new();
    // The movable joint being read (its name), whose <limit> must allow motion.
    let mut movable: Option<String> = None;
    loop {
        let event = match reader.next() {
            Ok(e) => e,
            // Syntax errors are reported by the reader's own pass, with their position.
            Err(_) => return Ok(()),
        };
        let line = reader.position().row;
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(fault(
                        line,
                        format!("elements nest deeper than {MAX_DEPTH} levels"),
                    ));
                }
                let element = name.local_name.as_str();
                let attr = |key: &str| {
                    attributes
                        .iter()
                        .find(|a| a.name.local_name == key)
                        .map(|a| a.value.as_str())
                };
                if depth == 2 {
                    movable = (element == "joint"
                        && matches!(attr("type"), Some("revolute" | "prismatic" | "continuous")))
                    .then(|| attr("name").unwrap_or("").to_string());
                }
                if let (3, "limit", Some(joint)) = (depth, element, &movable) {
                    let speed = attr("velocity").and_then(|v| v.trim().parse::<f64>().ok());
                    if speed.is_some_and(|v| v == 0.0)
                        || (speed.is_none() && attr("velocity").is_none())
                    {
                        return Err(fault(
                            line,
                            format!(
                                "joint \"{joint}\": <limit velocity=\"{}\">: a movable joint needs a positive speed limit",
                                attr("velocity").unwrap_or("")
                            ),
                        ));
                    }
                }
                if depth == 2 && (element == "link" || element == "joint") {
                    if let Some(n) = attr("name") {
                        let key = (element.to_string(), n.to_string());
                        if let Some(first) = seen.get(&key) {
                            return Err(fault(
                                line,
                                format!(
                                    "a second {element} named \"{n}\" (the first is on line {})",
                                    first + 1
                                ),
                            ));
                        }
                        seen.insert(key, line);
                    }
                }
                let (positive, finite) = rules(element);
                for &key in positive.iter().chain(finite) {
                    let Some(raw) = attr(key) else { continue };
                    let value: f64 = match raw.trim().parse() {
                        Ok(v) => v,
                        // Not a number at all: urdf-rs names it.
                        Err(_) => continue,
                    };
                    let must_be_positive = positive.contains(&key);
                    let bad = !value.is_finite()
                        || (must_be_positive && value <= 0.0)
                        || (NON_NEGATIVE.contains(&key) && value < 0.0);
                    if bad {
                        let need = if must_be_positive {
                            "a positive number"
                        } else if NON_NEGATIVE.contains(&key) {
                            "a finite number ≥ 0"
                        } else {
                            "a finite number"
                        };
                        return Err(fault(
                            line,
                            format!("<{element} {key}=\"{raw}\">: {key} must be {need}"),
                        ));
                    }
                }
                if element == "box" {
                    if let Some(size) = attr("size") {
                        let ok = size
                            .split_whitespace()
                            .map(|s| s.parse::<f64>())
                            .all(|v| v.is_ok_and(|v| v.is_finite() && v > 0.0));
                        if !ok {
                            return Err(fault(
                                line,
                                format!("<box size=\"{size}\">: every side must be positive"),
                            ));
                        }
                    }
                }
            }
            XmlEvent::EndElement { .. } => depth = depth.saturating_sub(1),
            XmlEvent::EndDocument => return Ok(()),
            _ => {}
        }
    }
}

/// The line (1-based) of joint `joint`'s `<limit>` element in URDF `text`, or of the
/// joint itself when it has none: where a fault of that joint's limits is reported.
pub fn joint_limit_line(text: &str, joint: &str) -> Option<usize> {
    let mut reader = EventReader::new(text.as_bytes());
    let mut depth = 0usize;
    let mut found: Option<u64> = None;
    loop {
        let event = reader.next().ok()?;
        let line = reader.position().row;
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                depth += 1;
                let element = name.local_name.as_str();
                if depth == 2 && element == "joint" {
                    let named = attributes
                        .iter()
                        .any(|a| a.name.local_name == "name" && a.value == joint);
                    if named {
                        found = Some(line);
                    }
                } else if depth == 3 && element == "limit" && found.is_some() {
                    return Some(line as usize + 1);
                }
            }
            XmlEvent::EndElement { .. } => {
                if depth == 2 && found.is_some() {
                    return found.map(|l| l as usize + 1);
                }
                depth = depth.saturating_sub(1);
            }
            XmlEvent::EndDocument => return found.map(|l| l as usize + 1),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn verdict(text: &str) -> Result<(), String> {
        check(text, Path::new("r.urdf")).map_err(|e| e.to_string())
    }

    #[test]
    fn faults_are_named_at_their_line() {
        let dup = "<robot name=\"r\">\n<link name=\"a\"/>\n<link name=\"a\"/>\n</robot>";
        let e = verdict(dup).unwrap_err();
        assert!(
            e.starts_with("r.urdf:3:") && e.contains("first is on line 2"),
            "{e}"
        );
        let mass = "<robot name=\"r\">\n<link name=\"a\">\n<inertial>\n<mass value=\"-1\"/>\n</inertial>\n</link>\n</robot>";
        let e = verdict(mass).unwrap_err();
        assert!(e.starts_with("r.urdf:4:") && e.contains("mass"), "{e}");
        let nan = "<robot name=\"r\">\n<link name=\"a\"><visual><geometry><cylinder radius=\"NaN\" length=\"1\"/></geometry></visual></link>\n</robot>";
        assert!(verdict(nan).unwrap_err().contains("radius"));
        let effort = "<robot name=\"r\">\n<joint name=\"j\" type=\"revolute\">\n<limit effort=\"-3\" velocity=\"1\" lower=\"0\" upper=\"1\"/>\n</joint>\n</robot>";
        assert!(verdict(effort).unwrap_err().starts_with("r.urdf:3:"));
        let still = "<robot name=\"r\">\n<joint name=\"j\" type=\"prismatic\">\n<limit effort=\"3\" velocity=\"0\" lower=\"0\" upper=\"1\"/>\n</joint>\n</robot>";
        let e = verdict(still).unwrap_err();
        assert!(e.starts_with("r.urdf:3:") && e.contains("\"j\""), "{e}");
        assert_eq!(joint_limit_line(still, "j"), Some(3));
        assert_eq!(joint_limit_line(still, "k"), None);
        // A joint and a link may share a name; nothing else here is wrong.
        let fine =
            "<robot name=\"r\">\n<link name=\"a\"/>\n<joint name=\"a\" type=\"fixed\"/>\n</robot>";
        assert_eq!(verdict(fine), Ok(()));
    }

    #[test]
    fn deep_nesting_is_refused_without_recursion() {
        let n = 100_000;
        let text = format!("<robot>{}{}</robot>", "<x>".repeat(n), "</x>".repeat(n));
        let e = verdict(&text).unwrap_err();
        assert!(e.contains("nest deeper"), "{e}");
    }
}
