//! Reading CASPR's `NAME_bodies.xml` and `NAME_cables.xml`.
//!
//! The schema is CASPR's (`data/model_config/templates/template_*.xml`, read
//! by `BodyModelRigid.LoadXmlObj`, `JointBase.LoadXmlObj`,
//! `CableModelIdeal.LoadXmlObj` and `CableModelBase.LoadSegmentsXmlObj`).
//! Elements are checked strictly: an element this reader does not know is an
//! error, and one CASPR knows but taut does not model is refused with
//! [`ModelError::Unsupported`]:
//!
//! * `<joint actuated="true">` (the joint-actuated hybrid models, HCDM):
//!   taut's G maps cable forces only, so a joint torque would be missing;
//! * the cable types `cable_linear_spring`, `cable_passive_linear_spring`,
//!   `cable_vsd_flexure_linear`, `cable_vsd_polynomial`,
//!   `cable_vsd_torsion_spring`, `muscle_hill_type`,
//!   `pneumatic_artificial_muscle` (their force is not a free tension
//!   within `[f_min, f_max]`);
//! * the attachments `base_rotating_pulley`, `screw_base_rotating_pulley`
//!   (the cable leaves from a point that moves with the cable's direction).
//!
//! These are ignored because they are harmless: the attributes of `<links>`
//! (`display_range`, `view_angle`: drawing only), `<end_location>` (drawing
//! only; kept in [`Link::end`]), a cable's `<diameter>` (CASPR uses it for
//! interference checks, not for the dynamics) and `<force_error>` (in
//! `Myorob_shoulder`; no CASPR code reads it), `actuated="false"`, unknown
//! attributes, comments, and the cable sets other than the one loaded (only
//! their ids are read). The operational-space and trajectory files are not
//! read at all: they define outputs and paths, not the robot, so G, l, M and
//! the gravity term do not depend on them.

use crate::error::ModelError;
use crate::joint::{Joint, JointKind};
use crate::model::{Attachment, AttachmentReference, Cable, CableSet, Link};
use crate::xml_ctx::{parse_doc, Ctx, Result};
use nalgebra::{Matrix3, Vector3};
use roxmltree::Node;
use std::path::Path;

/// What a cables file yields: the loaded set, every set's id and the default.
#[derive(Debug, Clone, PartialEq)]
pub struct CablesFile {
    /// The set loaded (the one asked for, else `default_cable_set`).
    pub set: CableSet,
    /// Ids of all sets, in file order.
    pub ids: Vec<String>,
    /// The `default_cable_set` attribute.
    pub default: String,
}

/// Read a bodies file's text. `file` names it in errors.
pub fn read_bodies_str(text: &str, file: &Path) -> std::result::Result<Vec<Link>, ModelError> {
    let doc = parse_doc(text, file)?;
    let cx = Ctx { file, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "bodies_system" {
        return Err(cx.invalid(root, "root element must be <bodies_system>"));
    }
    cx.children(root, &["links"])?;
    let links_node = cx.child(root, "links")?;
    let nodes = cx.children(links_node, &["link_rigid"])?;
    let mut links: Vec<Link> = Vec::new();
    for &node in &nodes {
        let link = read_link(&cx, node, &links, nodes.len())?;
        links.push(link);
    }
    Ok(links)
}

fn read_link(cx: &Ctx, node: Node, before: &[Link], total: usize) -> Result<Link> {
    let id = cx.index(node, cx.attr(node, "num")?)?;
    let expected = before.len() + 1;
    if id != expected {
        return Err(cx.invalid(
            node,
            format!("link num {id} does not follow its order (expected {expected})"),
        ));
    }
    let name = node.attribute("name").unwrap_or("").to_string();
    cx.children(node, &["joint", "physical", "parent"])?;
    let joint = read_joint(cx, cx.child(node, "joint")?)?;

    let phys = cx.child(node, "physical")?;
    cx.children(phys, &["mass", "com_location", "end_location", "inertia"])?;
    let mass = cx.scalar(phys, "mass", false)?;
    if mass < 0.0 {
        return Err(cx.invalid(cx.child(phys, "mass")?, format!("negative mass {mass}")));
    }
    let com = cx.vec3(phys, "com_location")?;
    let end = match cx.opt_child(phys, "end_location") {
        Some(_) => Some(cx.vec3(phys, "end_location")?),
        None => None,
    };
    let inode = cx.child(phys, "inertia")?;
    const KEYS: [&str; 6] = ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"];
    cx.children(inode, &KEYS)?;
    let mut iv = [0.0; 6];
    for (v, k) in iv.iter_mut().zip(KEYS) {
        *v = cx.scalar(inode, k, false)?;
    }
    let [ixx, iyy, izz, ixy, ixz, iyz] = iv;
    let written = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let inertia = match cx.attr(inode, "ref")? {
        "com" => written,
        "joint" => written - mass * (com.dot(&com) * Matrix3::identity() - com * com.transpose()),
        other => {
            return Err(cx.invalid(
                inode,
                format!("inertia ref \"{other}\" (expected \"com\" or \"joint\")"),
            ))
        }
    };

    let pnode = cx.child(node, "parent")?;
    cx.children(pnode, &["num", "location"])?;
    let num = cx.child(pnode, "num")?;
    let parent = cx.index(num, num.text().unwrap_or(""))?;
    if parent > total {
        return Err(ModelError::MissingLink {
            at: cx.at(num),
            link: parent,
            num_links: total,
            context: format!(" (parent of link {id})"),
        });
    }
    if parent >= id {
        return Err(cx.invalid(
            num,
            format!(
                "parent {parent} of link {id}: CASPR requires a parent numbered before its child"
            ),
        ));
    }
    let parent_location = cx.vec3(pnode, "location")?;
    Ok(Link {
        id,
        name,
        joint,
        mass,
        com,
        end,
        inertia,
        parent,
        parent_location,
    })
}

fn read_joint(cx: &Ctx, node: Node) -> Result<Joint> {
    let ty = cx.attr(node, "type")?;
    let kind = JointKind::from_caspr_name(ty).ok_or_else(|| ModelError::UnknownJointType {
        at: cx.at(node),
        found: ty.to_string(),
        known: JointKind::ALL.map(|k| k.caspr_name()).join(", "),
    })?;
    match node.attribute("actuated") {
        None | Some("false") => {}
        Some("true") => {
            return Err(ModelError::Unsupported {
                at: cx.at(node),
                what: "actuated=\"true\" (joint-actuated hybrid model, HCDM): taut maps cable \
                       forces only"
                    .to_string(),
            })
        }
        Some(v) => return Err(cx.invalid(node, format!("actuated=\"{v}\" (expected true/false)"))),
    }
    let axis = match node.attribute("axis") {
        Some(text) => {
            if !kind.needs_axis() {
                return Err(cx.invalid(node, "axis is only allowed for R_AXIS/P_AXIS joints"));
            }
            let v = cx.vector(node, text, "attribute \"axis\"", 3, false)?;
            Some(Vector3::new(v[0], v[1], v[2]))
        }
        None if kind.needs_axis() => return Err(cx.missing(node, "attribute \"axis\"")),
        None => None,
    };
    let mut joint =
        Joint::new(kind, axis).ok_or_else(|| cx.invalid(node, "axis must not be a zero vector"))?;
    let n = kind.num_q();
    for (name, slot, inf) in [
        ("q_initial", &mut joint.q_initial, false),
        ("q_min", &mut joint.q_min, true),
        ("q_max", &mut joint.q_max, true),
    ] {
        if let Some(text) = node.attribute(name) {
            *slot = cx.vector(node, text, &format!("attribute \"{name}\""), n, inf)?;
        }
    }
    if let Some(i) = (0..n).find(|&i| joint.q_min[i] > joint.q_max[i]) {
        return Err(cx.invalid(
            node,
            format!(
                "q_min[{i}] = {} > q_max[{i}] = {}",
                joint.q_min[i], joint.q_max[i]
            ),
        ));
    }
    Ok(joint)
}

const UNSUPPORTED_CABLES: [(&str, &str); 7] = [
    (
        "cable_linear_spring",
        "cable in series with a linear spring",
    ),
    ("cable_passive_linear_spring", "passive linear spring"),
    ("cable_vsd_flexure_linear", "variable-stiffness cable"),
    ("cable_vsd_polynomial", "variable-stiffness cable"),
    ("cable_vsd_torsion_spring", "variable-stiffness cable"),
    ("muscle_hill_type", "Hill-type muscle"),
    ("pneumatic_artificial_muscle", "pneumatic artificial muscle"),
];

/// Read a cables file's text for a model with links `links`, loading the
/// set `set` (or the file's `default_cable_set`). `file` names it in errors.
pub fn read_cables_str(
    text: &str,
    file: &Path,
    links: &[Link],
    set: Option<&str>,
) -> std::result::Result<CablesFile, ModelError> {
    let doc = parse_doc(text, file)?;
    let cx = Ctx { file, doc: &doc };
    let root = doc.root_element();
    if root.tag_name().name() != "cables" {
        return Err(cx.invalid(root, "root element must be <cables>"));
    }
    let default = cx.attr(root, "default_cable_set")?.to_string();
    let sets = cx.children(root, &["cable_set"])?;
    let mut ids: Vec<String> = Vec::new();
    for s in &sets {
        let id = cx.attr(*s, "id")?.to_string();
        if ids.contains(&id) {
            return Err(cx.invalid(*s, format!("duplicate cable set id \"{id}\"")));
        }
        ids.push(id);
    }
    let want = set.unwrap_or(&default);
    let Some(k) = ids.iter().position(|i| i == want) else {
        return Err(ModelError::UnknownCableSet {
            at: cx.at(root),
            id: want.to_string(),
            available: ids,
        });
    };
    let mut cables = Vec::new();
    for c in sets[k].children().filter(|c| c.is_element()) {
        let tag = c.tag_name().name();
        if tag == "cable_ideal" {
            cables.push(read_cable(&cx, c, links)?);
        } else if let Some((_, what)) = UNSUPPORTED_CABLES.iter().find(|(t, _)| *t == tag) {
            return Err(ModelError::Unsupported {
                at: cx.at(c),
                what: format!("<{tag}> ({what}): only <cable_ideal> cables are modelled"),
            });
        } else {
            return Err(cx.invalid(c, format!("unknown cable type <{tag}>")));
        }
    }
    Ok(CablesFile {
        set: CableSet {
            id: want.to_string(),
            cables,
        },
        ids,
        default,
    })
}

fn read_cable(cx: &Ctx, node: Node, links: &[Link]) -> Result<Cable> {
    let name = cx.attr(node, "name")?.to_string();
    if name.is_empty() {
        return Err(cx.invalid(node, "empty cable name"));
    }
    let reference = match cx.attr(node, "attachment_reference")? {
        "com" => AttachmentReference::Com,
        "joint" => AttachmentReference::Joint,
        other => {
            return Err(cx.invalid(
                node,
                format!("attachment_reference \"{other}\" (expected \"com\" or \"joint\")"),
            ))
        }
    };
    cx.children(node, &["properties", "attachments"])?;
    let props = cx.child(node, "properties")?;
    cx.children(
        props,
        &["force_min", "force_max", "diameter", "force_error"],
    )?;
    let f_min = cx.scalar(props, "force_min", false)?;
    let f_max = cx.scalar(props, "force_max", true)?;
    if f_min > f_max {
        return Err(ModelError::ForceRange {
            at: cx.at(props),
            cable: name,
            f_min,
            f_max,
        });
    }
    let anode = cx.child(node, "attachments")?;
    let mut attachments = Vec::new();
    for a in cx.children(
        anode,
        &[
            "attachment",
            "base_rotating_pulley",
            "screw_base_rotating_pulley",
        ],
    )? {
        if a.tag_name().name() != "attachment" {
            return Err(ModelError::Unsupported {
                at: cx.at(a),
                what: format!(
                    "<{}> (rotating pulley at the base): only point attachments are modelled",
                    a.tag_name().name()
                ),
            });
        }
        cx.children(a, &["link", "location"])?;
        let lnode = cx.child(a, "link")?;
        let link = cx.index(lnode, lnode.text().unwrap_or(""))?;
        if link > links.len() {
            return Err(ModelError::MissingLink {
                at: cx.at(lnode),
                link,
                num_links: links.len(),
                context: format!(" (attachment of cable \"{name}\")"),
            });
        }
        let written = cx.vec3(a, "location")?;
        let location = match (link, reference) {
            (0, _) | (_, AttachmentReference::Joint) => written,
            (l, AttachmentReference::Com) => links[l - 1].com + written,
        };
        attachments.push(Attachment {
            link,
            location,
            written,
        });
    }
    if attachments.len() < 2 {
        return Err(cx.invalid(
            anode,
            format!(
                "cable \"{name}\" has {} attachment(s), at least 2 are needed",
                attachments.len()
            ),
        ));
    }
    Ok(Cable {
        name,
        attachment_reference: reference,
        attachments,
        f_min,
        f_max,
    })
}
