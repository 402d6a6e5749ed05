//! Reading a URDF document with urdf-rs, and naming the element at fault
//! when urdf-rs refuses it.
//!
//! urdf-rs's deserialiser reports an unknown joint type or a malformed
//! number without saying where. When it fails, a light scan of the text
//! (start tags and their attributes, comments skipped) looks for the first
//! such attribute and names its link or joint; anything else is reported
//! with urdf-rs's own message.

use std::path::Path;

use super::error::UrdfError;

/// Parses a URDF document.
pub fn read_str(xml: &str) -> Result<urdf_rs::Robot, UrdfError> {
    urdf_rs::read_from_string(xml).map_err(|e| diagnose(xml).unwrap_or(UrdfError::Xml { message: e.to_string() }))
}

/// Reads and parses a URDF file.
pub fn read_file(path: &Path) -> Result<urdf_rs::Robot, UrdfError> {
    let xml = std::fs::read_to_string(path).map_err(|e| UrdfError::Io { path: path.display().to_string(), message: e.to_string() })?;
    read_str(&xml)
}

const JOINT_TYPES: [&str; 7] = ["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical"];

/// `(tag, attribute, count)`: the numeric attributes of URDF and how many
/// numbers each holds.
const NUMERIC: [(&str, &str, usize); 22] = [
    ("mass", "value", 1),
    ("inertia", "ixx", 1),
    ("inertia", "ixy", 1),
    ("inertia", "ixz", 1),
    ("inertia", "iyy", 1),
    ("inertia", "iyz", 1),
    ("inertia", "izz", 1),
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    ("limit", "lower", 1),
    ("limit", "upper", 1),
    ("limit", "effort", 1),
    ("limit", "velocity", 1),
    ("dynamics", "damping", 1),
    ("dynamics", "friction", 1),
    ("mimic", "multiplier", 1),
    ("mimic", "offset", 1),
    ("safety_controller", "soft_lower_limit", 1),
    ("safety_controller", "soft_upper_limit", 1),
    ("safety_controller", "k_position", 1),
    ("safety_controller", "k_velocity", 1),
];

/// The first unknown joint type or malformed number in `xml`, if any.
fn diagnose(xml: &str) -> Option<UrdfError> {
    let mut element = String::from("robot");
    for (tag, attrs) in start_tags(xml) {
        let attr = |name: &str| attrs.iter().find(|(k, _)| *k == name).map(|(_, v)| *v);
        match tag {
            "link" | "joint" if attr("name").is_some() && (tag == "link" || attr("type").is_some()) => {
                let name = attr("name").unwrap_or_default();
                element = format!("{tag} `{name}`");
                if let Some(kind) = attr("type").filter(|k| tag == "joint" && !JOINT_TYPES.contains(&k.trim())) {
                    return Some(UrdfError::UnknownJointType { joint: name.to_string(), kind: kind.to_string() });
                }
            }
            _ => {}
        }
        for (t, a, count) in NUMERIC {
            let Some(value) = attr(a).filter(|_| t == tag) else {
                continue;
            };
            let parsed: Vec<_> = value.split_whitespace().map(str::parse::<f64>).collect();
            if parsed.len() != count || parsed.iter().any(Result::is_err) {
                return Some(UrdfError::BadNumber {
                    element,
                    tag: tag.to_string(),
                    attribute: a.to_string(),
                    value: value.to_string(),
                    expected: if count == 1 { "a number".into() } else { format!("{count} numbers") },
                });
            }
        }
    }
    None
}

/// The start tags of `xml` (and empty-element tags) with their attributes,
/// comments, processing instructions and declarations skipped.
fn start_tags(xml: &str) -> Vec<(&str, Vec<(&str, &str)>)> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(open) = rest.find('<') {
        rest = &rest[open + 1..];
        if let Some(body) = rest.strip_prefix("!--") {
            rest = body.find("-->").map_or("", |end| &body[end + 3..]);
            continue;
        }
        let Some(close) = rest.find('>') else { break };
        let inner = &rest[..close];
        rest = &rest[close + 1..];
        if inner.starts_with(['/', '?', '!']) {
            continue;
        }
        let inner = inner.trim_end_matches('/');
        let name_end = inner.find(char::is_whitespace).unwrap_or(inner.len());
        out.push((&inner[..name_end], attributes(&inner[name_end..])));
    }
    out
}

/// `key="value"` or `key='value'` pairs.
fn attributes(mut s: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    while let Some(eq) = s.find('=') {
        let key = s[..eq].trim();
        let after = s[eq + 1..].trim_start();
        let Some(quote) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            break;
        };
        let Some(end) = after[1..].find(quote) else {
            break;
        };
        out.push((key, &after[1..1 + end]));
        s = &after[end + 2..];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_in_either_quotes_and_comments_skipped() {
        let tags = start_tags("<!-- <joint name=\"x\" type=\"bad\"> --><robot name='r'><joint name = \"j\" type='fixed'/></robot>");
        assert_eq!(tags.len(), 2);
        assert_eq!(tags[1], ("joint", vec![("name", "j"), ("type", "fixed")]));
    }

    #[test]
    fn an_unknown_type_and_a_bad_number_are_named() {
        let e = diagnose("<robot><joint name=\"j\" type=\"hinge\"/></robot>").unwrap();
        assert_eq!(e, UrdfError::UnknownJointType { joint: "j".into(), kind: "hinge".into() });
        let e = diagnose("<robot><link name=\"l\"><inertial><origin xyz=\"0 0\"/></inertial></link></robot>").unwrap();
        assert_eq!(e.to_string(), "link `l`: <origin xyz=\"0 0\">: not 3 numbers");
        // A transmission's <joint name> (no type) does not change the element.
        let e = diagnose("<robot><link name=\"a\"/><transmission><joint name=\"t\"/></transmission><mass value=\"x\"/></robot>");
        assert_eq!(e.unwrap().to_string(), "link `a`: <mass value=\"x\">: not a number");
    }
}
