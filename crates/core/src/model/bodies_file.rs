//! A multibody network as network TOML: what `taut import caspr` writes and
//! every command reads like any network file. The links and cables of the
//! model, attachment points measured from each link's joint origin
//! (CASPR's `attachment_reference = "joint"`, whatever the source used).
//!
//! ```toml
//! name = "cdpr8"
//! gravity = [0.0, 0.0, -9.81]
//! cable_set = "crossed"                 # the CASPR cable set it came from (a note)
//!
//! [[links]]
//! name = "platform"
//! joint = "SPATIAL_EULER_XYZ"            # CASPR's joint types; `axis = [x, y, z]` for R_AXIS, P_AXIS
//! q_initial = [0.0, 0.0, 1.25, 0.0, 0.0, 0.0]
//! q_min = [...]                          # both or neither (neither: CASPR's defaults, ±π and ±∞)
//! q_max = [...]
//! mass = 10.0                            # kg
//! com = [0.0, 0.0, 0.0]                  # m, from the joint origin, link frame
//! inertia = [[0.12, 0.0, 0.0], [0.0, 0.12, 0.0], [0.0, 0.0, 0.18]]   # kg·m², about the com
//! parent = 0                             # 0: the base; else a link's number (1, 2, … in file order)
//! location = [0.0, 0.0, 0.0]             # m: the joint, in the parent's frame
//!
//! [[cables]]
//! name = "cable 1"
//! f_min = 20.0                           # N
//! f_max = 1500.0
//! attachments = [{ link = 0, at = [2.0, 1.5, 2.5] }, { link = 1, at = [0.15, -0.12, 0.08] }]
//! ```

use super::bodies::BodyNetwork;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use taut_multibody::{
    Attachment, AttachmentReference, Cable, CableSet, Joint, JointKind, Link, Model,
};

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodiesFile {
    name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cable_set: Option<String>,
    gravity: Option<[f64; 3]>,
    links: Vec<LinkFile>,
    cables: Vec<CableFile>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkFile {
    name: String,
    joint: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    axis: Option<[f64; 3]>,
    q_initial: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    q_min: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    q_max: Option<Vec<f64>>,
    mass: f64,
    com: [f64; 3],
    inertia: [[f64; 3]; 3],
    parent: usize,
    location: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    end: Option<[f64; 3]>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CableFile {
    name: String,
    f_min: f64,
    f_max: f64,
    attachments: Vec<AttachFile>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AttachFile {
    link: usize,
    at: [f64; 3],
}

/// Whether network TOML `src` describes a multibody network (`[[links]]`).
pub fn is_bodies_toml(src: &str) -> bool {
    toml::from_str::<toml::Table>(src).is_ok_and(|t| t.contains_key("links"))
}

/// Writes a multibody network as network TOML.
pub fn to_toml(net: &BodyNetwork) -> Result<String, String> {
    let m = &net.model;
    let links = m
        .links()
        .iter()
        .map(|l| {
            let (lo, hi) = l.joint.kind.default_bounds();
            let finite = l.joint.q_min.iter().chain(&l.joint.q_max).all(|x| x.is_finite());
            let defaults = l.joint.q_min == lo && l.joint.q_max == hi;
            let (q_min, q_max) = match (finite, defaults) {
                (true, _) => (Some(l.joint.q_min.clone()), Some(l.joint.q_max.clone())),
                (false, true) => (None, None),
                (false, false) => {
                    return Err(format!(
                        "link `{}`: joint limits mix infinite and chosen values, which network TOML cannot write",
                        l.name
                    ))
                }
            };
            let i = &l.inertia;
            Ok(LinkFile {
                name: l.name.clone(),
                joint: l.joint.kind.caspr_name().to_string(),
                axis: l.joint.axis.map(|a| [a[0], a[1], a[2]]),
                q_initial: l.joint.q_initial.clone(),
                q_min,
                q_max,
                mass: l.mass,
                com: [l.com[0], l.com[1], l.com[2]],
                inertia: [
                    [i[(0, 0)], i[(0, 1)], i[(0, 2)]],
                    [i[(1, 0)], i[(1, 1)], i[(1, 2)]],
                    [i[(2, 0)], i[(2, 1)], i[(2, 2)]],
                ],
                parent: l.parent,
                location: [l.parent_location[0], l.parent_location[1], l.parent_location[2]],
                end: l.end.map(|e| [e[0], e[1], e[2]]),
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let cables = m
        .cables()
        .iter()
        .map(|c| CableFile {
            name: c.name.clone(),
            f_min: c.f_min,
            f_max: c.f_max,
            attachments: c
                .attachments
                .iter()
                .map(|a| AttachFile {
                    link: a.link,
                    at: [a.location[0], a.location[1], a.location[2]],
                })
                .collect(),
        })
        .collect();
    let file = BodiesFile {
        name: Some(net.name.clone()),
        cable_set: Some(m.cable_set.id.clone()),
        gravity: Some([m.gravity[0], m.gravity[1], m.gravity[2]]),
        links,
        cables,
    };
    let head = format!(
        "# A multibody network (taut network TOML), from {}\n",
        net.source.display()
    );
    toml::to_string(&file)
        .map(|t| head + &t)
        .map_err(|e| e.to_string())
}

/// Parses multibody network TOML read from `origin` (its source; the
/// caller's error names the file).
pub fn parse(
    src: &str,
    origin: &std::path::Path,
    default_name: &str,
) -> Result<BodyNetwork, String> {
    let bad = |message: String| message;
    let file: BodiesFile = toml::from_str(src).map_err(|e| bad(e.to_string()))?;
    let v3 = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
    let mut links = Vec::new();
    for (i, l) in file.links.into_iter().enumerate() {
        let kind = JointKind::from_caspr_name(&l.joint).ok_or_else(|| {
            let names: Vec<&str> = JointKind::ALL.iter().map(|k| k.caspr_name()).collect();
            bad(format!(
                "links[{i}] (`{}`): unknown joint `{}` (joints: {})",
                l.name,
                l.joint,
                names.join(", ")
            ))
        })?;
        let mut joint = Joint::new(kind, l.axis.map(v3)).ok_or_else(|| {
            bad(format!(
                "links[{i}] (`{}`): joint `{}` {} an `axis`",
                l.name,
                l.joint,
                if kind.needs_axis() {
                    "needs"
                } else {
                    "takes no"
                }
            ))
        })?;
        match (l.q_min, l.q_max) {
            (Some(lo), Some(hi)) => {
                joint.q_min = lo;
                joint.q_max = hi;
            }
            (None, None) => {}
            _ => {
                return Err(bad(format!(
                    "links[{i}] (`{}`): give `q_min` and `q_max`, or neither",
                    l.name
                )))
            }
        }
        joint.q_initial = l.q_initial;
        let r = l.inertia;
        links.push(Link {
            id: i + 1,
            name: l.name,
            joint,
            mass: l.mass,
            com: v3(l.com),
            end: l.end.map(v3),
            inertia: Matrix3::new(
                r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
            ),
            parent: l.parent,
            parent_location: v3(l.location),
        });
    }
    let cables = file
        .cables
        .into_iter()
        .map(|c| Cable {
            name: c.name,
            attachment_reference: AttachmentReference::Joint,
            attachments: c
                .attachments
                .into_iter()
                .map(|a| Attachment {
                    link: a.link,
                    location: v3(a.at),
                    written: v3(a.at),
                })
                .collect(),
            f_min: c.f_min,
            f_max: c.f_max,
        })
        .collect();
    let set = CableSet {
        id: file.cable_set.unwrap_or_else(|| "toml".into()),
        cables,
    };
    let gravity = v3(file.gravity.unwrap_or(taut_multibody::CASPR_GRAVITY));
    let name = file.name.unwrap_or_else(|| default_name.to_string());
    let model = Model::from_parts(name, links, set, gravity).map_err(bad)?;
    let net = BodyNetwork::new(model, origin.to_path_buf());
    net.validate().map_err(|e| bad(e.to_string()))?;
    Ok(net)
}
