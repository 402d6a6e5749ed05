//! Reading a URDF document with urdf-rs, and naming the element at fault
//! when urdf-rs refuses it.
//!
//! urdf-rs's deserialiser reports an unknown joint type or a malformed
//! number without saying where. When it fails, a light scan of the text
//! (start tags and their attributes, comments skipped) looks for the first
//! such attribute and names its link or joint; anything else is reported
//! with urdf-rs's own message.

use std::path::Path;

use sha2::Digest;

use super::error::UrdfError;

/// Largest URDF file read: 16 MiB, as for a scenario. A URDF's meshes are
/// separate files; the largest URDF of robots/ is under 40 KiB, and ROS's
/// biggest published robots stay under 2 MiB.
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Deepest nesting of elements read. URDF itself nests 5 deep
/// (`robot/link/visual/geometry/mesh`), `<gazebo>` extensions a few more;
/// urdf-rs's parser recurses once per level, so a document nested 100,000
/// deep overflowed the stack.
pub const MAX_DEPTH: usize = 100;

/// Parses a URDF document (refused without parsing when its elements nest
/// deeper than [`MAX_DEPTH`]).
pub fn read_str(xml: &str) -> Result<urdf_rs::Robot, UrdfError> {
    if let Some(line) = too_deep(xml, MAX_DEPTH) {
        return Err(UrdfError::TooDeep { line, max: MAX_DEPTH });
    }
    urdf_rs::read_from_string(xml).map_err(|e| diagnose(xml).unwrap_or(UrdfError::Xml { message: e.to_string() }))
}

/// The text of a URDF file: a regular file (not a device, FIFO or
/// directory) of at most [`MAX_URDF_BYTES`] ([`crate::bounded`]).
pub fn read_text(path: &Path) -> Result<String, UrdfError> {
    crate::bounded::read_regular(path, MAX_URDF_BYTES, "a URDF")
        .map_err(|message| UrdfError::Io { path: path.display().to_string(), message })
}

/// Reads and parses a URDF file.
pub fn read_file(path: &Path) -> Result<urdf_rs::Robot, UrdfError> {
    read_str(&read_text(path)?)
}

/// The SHA-256 of `text`, in lower-case hex.
pub fn sha256_hex(text: &str) -> String {
    sha2::Sha256::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

/// The 1-based line of the first start tag that nests deeper than `max`,
/// if one does: a scan of the tags (comments, CDATA sections, declarations
/// and processing instructions skipped; a `>` inside a quoted attribute
/// value does not end its tag), done before urdf-rs recurses into them.
fn too_deep(xml: &str, max: usize) -> Option<usize> {
    let b = xml.as_bytes();
    let find = |from: usize, pat: &[u8]| b[from.min(b.len())..].windows(pat.len()).position(|w| w == pat).map(|p| from + p);
    let mut depth = 0usize;
    let mut i = 0;
    while let Some(open) = b[i..].iter().position(|&c| c == b'<').map(|p| i + p) {
        let rest = &b[open..];
        let skip_to = |pat: &[u8]| find(open, pat).map_or(b.len(), |p| p + pat.len());
        if rest.starts_with(b"<!--") {
            i = skip_to(b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_to(b"]]>");
        } else if rest.starts_with(b"<?") {
            i = skip_to(b"?>");
        } else if rest.starts_with(b"<!") {
            i = skip_to(b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_to(b">");
        } else {
            let mut j = open + 1;
            let mut quote = None;
            while j < b.len() {
                match (quote, b[j]) {
                    (Some(q), c) if c == q => quote = None,
                    (None, c @ (b'"' | b'\'')) => quote = Some(c),
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            if b.get(j.wrapping_sub(1)) != Some(&b'/') {
                depth += 1;
                if depth > max {
                    return Some(1 + b[..open].iter().filter(|&&c| c == b'\n').count());
                }
            }
            i = (j + 1).min(b.len());
        }
    }
    None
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
    fn nesting_is_counted_with_comments_empty_elements_and_quoted_brackets() {
        let nested = |n: usize| format!("<robot name=\"r\">{}{}</robot>", "<a x='>'>".repeat(n), "</a>".repeat(n));
        assert_eq!(too_deep(&nested(9), 10), None);
        assert_eq!(too_deep(&nested(10), 10), Some(1), "robot and 10 a's are 11 levels");
        let flat = format!("<robot>\n{}<!-- <a><a><a> --><![CDATA[<a><a>]]><?pi <a>?></robot>", "<a/><b></b>".repeat(50));
        assert_eq!(too_deep(&flat, 2), None);
        assert_eq!(too_deep("<r>\n<a>\n<b>", 2), Some(3));
        // 100,000 levels are refused at once, not parsed (a stack overflow).
        let e = read_str(&nested(100_000)).unwrap_err();
        assert_eq!(e, UrdfError::TooDeep { line: 1, max: MAX_DEPTH });
        // The deepest document read parses on a thread with a 2 MiB stack
        // (a sweep's workers), past the first error it meets.
        let ok = std::thread::Builder::new().stack_size(2 << 20).spawn(move || read_str(&nested(MAX_DEPTH - 1)).map(|_| ())).unwrap();
        assert!(!matches!(ok.join().unwrap(), Err(UrdfError::TooDeep { .. })));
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
