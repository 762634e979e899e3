//! Defective model files: each error names the file, the element and the line.

mod common;

use common::{bodies_path, cables_path};
use taut_multibody::{Model, ModelError};

const BODIES: &str = "bad_bodies.xml";
const CABLES: &str = "bad_cables.xml";

fn texts(name: &str) -> (String, String) {
    (
        std::fs::read_to_string(bodies_path(name)).unwrap(),
        std::fs::read_to_string(cables_path(name)).unwrap(),
    )
}

/// Replace the `nth` (0-based) occurrence of `from`; return the new text
/// and the 1-based line where the replacement starts.
fn replace(text: &str, from: &str, to: &str, nth: usize) -> (String, u32) {
    let (pos, _) = text
        .match_indices(from)
        .nth(nth)
        .expect("pattern not found");
    let line = text[..pos].matches('\n').count() as u32 + 1;
    (
        format!("{}{}{}", &text[..pos], to, &text[pos + from.len()..]),
        line,
    )
}

fn load(b: &str, c: &str, set: Option<&str>) -> ModelError {
    Model::from_caspr_str(b, BODIES, c, CABLES, set).expect_err("should fail")
}

/// The message names file, line and element.
fn names(e: &ModelError, file: &str, element: &str, line: u32) {
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{file}:{line}:")),
        "{msg}: want {file}:{line}"
    );
    assert!(
        msg.contains(&format!("<{element}>")),
        "{msg}: want <{element}>"
    );
    let at = e.location().expect("a location");
    assert_eq!((at.element.as_str(), at.line), (element, line), "{msg}");
}

#[test]
fn malformed_xml() {
    let (b, c) = texts("point_xz");
    let (bad, line) = replace(&b, "</mass>", "</mas>", 0);
    let e = load(&bad, &c, None);
    assert!(matches!(e, ModelError::Xml { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("{BODIES}:{line}:")), "{msg}");
    let e = load(&b, &c[..c.len() / 2], None);
    assert!(
        matches!(&e, ModelError::Xml { file, .. } if file.ends_with(CABLES)),
        "{e}"
    );
}

#[test]
fn missing_parent_link() {
    let (b, c) = texts("arm_2r");
    let (bad, line) = replace(&b, "<num>1</num>", "<num>7</num>", 0);
    let e = load(&bad, &c, None);
    assert!(
        matches!(
            e,
            ModelError::MissingLink {
                link: 7,
                num_links: 2,
                ..
            }
        ),
        "{e}"
    );
    names(&e, BODIES, "num", line);
    // A parent that exists but comes later.
    let (bad, line) = replace(&b, "<num>1</num>", "<num>2</num>", 0);
    let e = load(&bad, &c, None);
    assert!(matches!(e, ModelError::Invalid { .. }), "{e}");
    names(&e, BODIES, "num", line);
}

#[test]
fn missing_attachment_link() {
    let (b, c) = texts("arm_2r");
    let (bad, line) = replace(&c, "<link>2</link>", "<link>3</link>", 0);
    let e = load(&b, &bad, None);
    assert!(matches!(e, ModelError::MissingLink { link: 3, .. }), "{e}");
    names(&e, CABLES, "link", line);
}

#[test]
fn unknown_joint_type() {
    let (b, c) = texts("arm_2r");
    let (bad, line) = replace(&b, "type=\"R_Y\"", "type=\"R_W\"", 1);
    let e = load(&bad, &c, None);
    assert!(
        matches!(&e, ModelError::UnknownJointType { found, .. } if found == "R_W"),
        "{e}"
    );
    names(&e, BODIES, "joint", line);
    assert!(e.to_string().contains("S_EULER_XYZ"));
}

#[test]
fn force_min_above_force_max() {
    let (b, c) = texts("point_xz");
    let (bad, line) = replace(
        &c,
        "<force_min>1.0</force_min>",
        "<force_min>90</force_min>",
        2,
    );
    let e = load(&b, &bad, None);
    assert!(
        matches!(&e, ModelError::ForceRange { cable, f_min, f_max, .. }
            if cable == "cable 3" && *f_min == 90.0 && *f_max == 80.0),
        "{e}"
    );
    // The error points at <properties>, the line before <force_min>.
    names(&e, CABLES, "properties", line - 1);
}

#[test]
fn malformed_numbers() {
    let (b, c) = texts("spatial_8");
    let (bad, line) = replace(&b, "<com_location>0.01", "<com_location>1.0 abc", 0);
    let e = load(&bad, &c, None);
    assert!(
        matches!(&e, ModelError::BadNumber { token, .. } if token == "abc"),
        "{e}"
    );
    names(&e, BODIES, "com_location", line);
    let (bad, line) = replace(&b, "<mass>3.0</mass>", "<mass>NaN</mass>", 0);
    names(&load(&bad, &c, None), BODIES, "mass", line);
    let (bad, line) = replace(&c, "<location>1.9", "<location>1.9e", 0);
    names(&load(&b, &bad, None), CABLES, "location", line);
    let (bad, line) = replace(&c, "<link>1</link>", "<link>one</link>", 0);
    names(&load(&b, &bad, None), CABLES, "link", line);
    let (bad, line) = replace(&b, "q_min=\"-0.8", "q_min=\"-0.8x", 0);
    names(&load(&bad, &c, None), BODIES, "joint", line);
}

#[test]
fn wrong_vector_lengths() {
    let (b, c) = texts("spatial_8");
    let (bad, line) = replace(
        &c,
        "<location>0.12 -0.1 0.06</location>",
        "<location>0.12 -0.1</location>",
        0,
    );
    let e = load(&b, &bad, None);
    assert!(
        matches!(
            e,
            ModelError::WrongLength {
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    names(&e, CABLES, "location", line);
    let (bad, line) = replace(
        &b,
        "q_max=\"0.8 0.6 0.7 0.6 0.6 0.8\"",
        "q_max=\"0.8 0.6\"",
        0,
    );
    let e = load(&bad, &c, None);
    assert!(
        matches!(
            e,
            ModelError::WrongLength {
                expected: 6,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    names(&e, BODIES, "joint", line);
}

#[test]
fn unknown_cable_set() {
    let (b, c) = texts("point_xz");
    let e = load(&b, &c, Some("five"));
    assert!(
        matches!(&e, ModelError::UnknownCableSet { id, available, .. }
        if id == "five" && available.len() == 2),
        "{e}"
    );
    let line = c[..c.find("<cables").unwrap()].matches('\n').count() as u32 + 1;
    names(&e, CABLES, "cables", line);
    let (bad, _) = replace(
        &c,
        "default_cable_set=\"four\"",
        "default_cable_set=\"six\"",
        0,
    );
    assert!(load(&b, &bad, None).to_string().contains("\"six\""));
}

#[test]
fn unsupported_elements_are_refused() {
    let (b, c) = texts("point_xz");
    let (bad, line) = replace(
        &c,
        "cable_ideal name=\"cable 2\"",
        "cable_vsd_polynomial name=\"cable 2\"",
        0,
    );
    let bad = bad.replacen(
        "</cable_ideal>\n    <cable_ideal name=\"cable 3\"",
        "</cable_vsd_polynomial>\n    <cable_ideal name=\"cable 3\"",
        1,
    );
    let e = load(&b, &bad, None);
    assert!(matches!(e, ModelError::Unsupported { .. }), "{e}");
    names(&e, CABLES, "cable_vsd_polynomial", line);
    // The same element in another set than the one loaded is harmless.
    assert!(Model::from_caspr_str(&b, BODIES, &bad, CABLES, Some("three")).is_ok());

    let (bad, line) = replace(
        &b,
        "<joint type=\"P_XZ\"",
        "<joint type=\"P_XZ\" actuated=\"true\"",
        0,
    );
    let e = load(&bad, &c, None);
    assert!(matches!(e, ModelError::Unsupported { .. }), "{e}");
    names(&e, BODIES, "joint", line);
    let (ok, _) = replace(
        &b,
        "<joint type=\"P_XZ\"",
        "<joint type=\"P_XZ\" actuated=\"false\"",
        0,
    );
    assert!(Model::from_caspr_str(&ok, BODIES, &c, CABLES, None).is_ok());

    let pulley = "<base_rotating_pulley><fixed_location>0 0 0</fixed_location>\
        <pulley_radius>0.1</pulley_radius><cable_entry_vector>0 0 1</cable_entry_vector>\
        </base_rotating_pulley>";
    let start = c.find("<attachment>").unwrap();
    let end = c[start..].find("</attachment>").unwrap() + start + "</attachment>".len();
    let (bad, line) = replace(&c, &c[start..end], pulley, 0);
    let e = load(&b, &bad, None);
    assert!(matches!(e, ModelError::Unsupported { .. }), "{e}");
    names(&e, CABLES, "base_rotating_pulley", line);
}

#[test]
fn other_defects() {
    let (b, c) = texts("arm_2r");
    // Links out of order.
    let (bad, line) = replace(&b, "num=\"2\"", "num=\"3\"", 0);
    names(&load(&bad, &c, None), BODIES, "link_rigid", line);
    // Missing <mass>.
    let (bad, line) = replace(&b, "<mass>2.0</mass>", "", 0);
    let e = load(&bad, &c, None);
    assert!(
        matches!(&e, ModelError::Missing { what, .. } if what.contains("mass")),
        "{e}"
    );
    names(&e, BODIES, "physical", line - 1);
    // Unknown element.
    let (bad, line) = replace(
        &b,
        "<mass>2.0</mass>",
        "<mass>2.0</mass><colour>red</colour>",
        0,
    );
    names(&load(&bad, &c, None), BODIES, "colour", line);
    // Missing force_max: CASPR has no default either.
    let (bad, line) = replace(&c, "<force_max>200</force_max>", "", 0);
    let e = load(&b, &bad, None);
    assert!(matches!(e, ModelError::Missing { .. }), "{e}");
    names(&e, CABLES, "properties", line - 2);
    // One attachment only.
    let one = "<attachment>\n          <link>0</link>\n          <location>0.1 0.0 0.15</location>\n        </attachment>";
    let (bad, line) = replace(&c, one, "", 0);
    names(&load(&b, &bad, None), CABLES, "attachments", line - 1);
    // A zero R_AXIS axis, and an axis where none belongs.
    let (zb, zc) = texts("axis_zoo");
    let (bad, line) = replace(&zb, "axis=\"0.3 -0.4 0.866\"", "axis=\"0 0 0\"", 0);
    names(&load(&bad, &zc, None), BODIES, "joint", line);
    let (bad, line) = replace(&zb, "type=\"R_X\"", "type=\"R_X\" axis=\"1 0 0\"", 0);
    names(&load(&bad, &zc, None), BODIES, "joint", line);
    // Bad inertia reference and attachment reference.
    let (bad, line) = replace(&b, "ref=\"joint\"", "ref=\"tip\"", 0);
    names(&load(&bad, &c, None), BODIES, "inertia", line);
    let (bad, line) = replace(
        &c,
        "attachment_reference=\"joint\"",
        "attachment_reference=\"tip\"",
        0,
    );
    names(&load(&b, &bad, None), CABLES, "cable_ideal", line);
}
