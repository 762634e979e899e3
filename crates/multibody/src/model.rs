//! The model types: links, cables, cable sets and the whole model.

use crate::joint::Joint;
use nalgebra::{Matrix3, Vector3};
use std::ops::Range;

/// CASPR's gravitational acceleration (`SystemModel.GRAVITY_CONSTANT` =
/// 9.81, acting along −z: `G_b = R_0k' * [0; 0; -m g]` in
/// `SystemModelBodies.update_dynamics`).
pub const CASPR_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// A rigid link (CASPR `<link_rigid>`), with the joint that connects it to
/// its parent.
///
/// Every vector is written in this link's *joint frame*: the frame whose
/// origin is the joint location and whose orientation is the parent's
/// rotated by the joint's R(q).
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// CASPR's `num` (1-based; links are numbered in file order).
    pub id: usize,
    /// CASPR's `name` attribute (empty if absent).
    pub name: String,
    /// The joint to the parent.
    pub joint: Joint,
    /// `<mass>`.
    pub mass: f64,
    /// `<com_location>`: centre of mass, from the joint origin (CASPR's `r_G`).
    pub com: Vector3<f64>,
    /// `<end_location>` (CASPR's `r_Pe`, only used for drawing), if given.
    pub end: Option<Vector3<f64>>,
    /// Inertia tensor about the centre of mass, in the link frame
    /// (CASPR's `I_G`). An `<inertia ref="joint">` is moved to the centre of
    /// mass with the parallel axis theorem, as `BodyModelRigid.LoadXmlObj`
    /// does: `I_G = I_O − m (|r_G|² I − r_G r_Gᵀ)`. The off-diagonal entries
    /// are the matrix entries as written (`[Ixx Ixy Ixz; Ixy Iyy Iyz; Ixz Iyz Izz]`).
    pub inertia: Matrix3<f64>,
    /// `<parent><num>`: the parent link's id, 0 for the base.
    pub parent: usize,
    /// `<parent><location>`: this link's joint location, from the parent's
    /// joint origin, in the parent's frame (CASPR's `r_Parent`; for parent 0
    /// it is in the base frame).
    pub parent_location: Vector3<f64>,
}

/// How a cable's attachment locations on links are measured
/// (`attachment_reference` of a cable, CASPR's `CableAttachmentReferenceType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttachmentReference {
    /// `"com"`: from the link's centre of mass (in the link frame).
    Com,
    /// `"joint"`: from the link's joint location (in the link frame).
    Joint,
}

/// One point of a cable's polyline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attachment {
    /// The link it is fixed to; 0 is the base (ground).
    pub link: usize,
    /// The point in the link's frame, measured from the link's joint origin
    /// (so already resolved from `attachment_reference`). For the base it is
    /// the point in the base frame, whatever the reference (CASPR sets
    /// `r_PG = 0` for link 0).
    pub location: Vector3<f64>,
    /// The `<location>` as written in the file.
    pub written: Vector3<f64>,
}

/// An ideal cable (CASPR `<cable_ideal>`): a polyline through its
/// attachments, in file order; its length is the sum of its segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Cable {
    /// `name` attribute.
    pub name: String,
    /// `attachment_reference` attribute.
    pub attachment_reference: AttachmentReference,
    /// The attachments, at least two.
    pub attachments: Vec<Attachment>,
    /// `<properties><force_min>` (CASPR requires it; no default).
    pub f_min: f64,
    /// `<properties><force_max>` (CASPR requires it; no default).
    pub f_max: f64,
}

/// A `<cable_set id="...">` of the cables file.
#[derive(Debug, Clone, PartialEq)]
pub struct CableSet {
    /// The set's `id`.
    pub id: String,
    /// Its cables, in file order (the columns of G, the rows of L).
    pub cables: Vec<Cable>,
}

/// A tree of links with one set of cables: what a CASPR bodies file and one
/// cable set of its cables file describe.
///
/// The generalised coordinates q are the joints' coordinates, link 1 first,
/// each joint's in its CASPR order (see [`crate::joint`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The model's name (the file name before `_bodies.xml`).
    pub name: String,
    links: Vec<Link>,
    q_offsets: Vec<usize>,
    num_q: usize,
    /// The cable set loaded.
    pub cable_set: CableSet,
    /// The ids of all cable sets in the cables file, in file order.
    pub cable_set_ids: Vec<String>,
    /// The cables file's `default_cable_set`.
    pub default_cable_set: String,
    /// Gravitational acceleration in the base frame; [`CASPR_GRAVITY`] when read.
    pub gravity: Vector3<f64>,
}

impl Model {
    /// Assemble a model from links already checked by the reader (ids
    /// 1..=n in order, parents before children).
    pub(crate) fn assemble(
        name: String,
        links: Vec<Link>,
        cable_set: CableSet,
        cable_set_ids: Vec<String>,
        default_cable_set: String,
    ) -> Model {
        let mut q_offsets = Vec::with_capacity(links.len());
        let mut num_q = 0;
        for l in &links {
            q_offsets.push(num_q);
            num_q += l.joint.num_q();
        }
        Model {
            name,
            links,
            q_offsets,
            num_q,
            cable_set,
            cable_set_ids,
            default_cable_set,
            gravity: Vector3::from(CASPR_GRAVITY),
        }
    }

    /// A model from its parts (another reader than the XML one: taut's
    /// network TOML), checked as the XML reader checks a file: link ids
    /// `1..=n` in order, each parent numbered before its child, joint
    /// limits and `q_initial` with the joint's number of coordinates, every
    /// cable with at least two attachments on existing links (0 = the
    /// base) and `0 ≤ f_min ≤ f_max`, every number finite (limits may be
    /// infinite). The message says which item is wrong.
    pub fn from_parts(
        name: String,
        links: Vec<Link>,
        cable_set: CableSet,
        gravity: Vector3<f64>,
    ) -> Result<Model, String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        for (i, l) in links.iter().enumerate() {
            let at = format!("link {} (`{}`)", i + 1, l.name);
            if l.id != i + 1 {
                return Err(format!(
                    "{at}: numbered {}, links are numbered 1, 2, … in order",
                    l.id
                ));
            }
            if l.parent > i {
                return Err(format!(
                    "{at}: parent {} is not a link numbered before it",
                    l.parent
                ));
            }
            let nq = l.joint.num_q();
            for (what, v) in [
                ("q_min", &l.joint.q_min),
                ("q_max", &l.joint.q_max),
                ("q_initial", &l.joint.q_initial),
            ] {
                if v.len() != nq {
                    return Err(format!(
                        "{at}: `{what}` has {} entries, its {} joint has {nq}",
                        v.len(),
                        l.joint.kind.caspr_name()
                    ));
                }
            }
            if !finite(&l.joint.q_initial)
                || l.joint
                    .q_min
                    .iter()
                    .chain(&l.joint.q_max)
                    .any(|x| x.is_nan())
            {
                return Err(format!(
                    "{at}: joint values must be numbers (limits may be ±inf)"
                ));
            }
            let nums = [l.mass]
                .into_iter()
                .chain(l.com.iter().copied())
                .chain(l.inertia.iter().copied())
                .chain(l.parent_location.iter().copied());
            if !nums.into_iter().all(f64::is_finite) || l.mass < 0.0 {
                return Err(format!(
                    "{at}: mass (≥ 0), centre of mass, inertia and location must be finite"
                ));
            }
        }
        for c in &cable_set.cables {
            let at = format!("cable `{}`", c.name);
            if c.attachments.len() < 2 {
                return Err(format!("{at}: needs at least two attachments"));
            }
            if let Some(a) = c.attachments.iter().find(|a| a.link > links.len()) {
                return Err(format!(
                    "{at}: attached to link {}, the model has {} links",
                    a.link,
                    links.len()
                ));
            }
            if !c.attachments.iter().all(|a| finite(a.location.as_slice())) {
                return Err(format!("{at}: attachment locations must be finite"));
            }
            if !(c.f_min.is_finite() && c.f_max.is_finite() && 0.0 <= c.f_min && c.f_min <= c.f_max)
            {
                return Err(format!(
                    "{at}: force range [{}, {}] needs 0 ≤ f_min ≤ f_max",
                    c.f_min, c.f_max
                ));
            }
        }
        if !finite(gravity.as_slice()) {
            return Err("gravity must be finite".into());
        }
        let id = cable_set.id.clone();
        let mut m = Model::assemble(name, links, cable_set, vec![id.clone()], id);
        m.gravity = gravity;
        Ok(m)
    }

    /// The links, link `id` at index `id - 1`.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The link with CASPR number `id` (1-based); `None` for 0 (the base) or
    /// past the end.
    pub fn link(&self, id: usize) -> Option<&Link> {
        id.checked_sub(1).and_then(|i| self.links.get(i))
    }

    /// Mutable access to a link's physical values (mass, centre of mass,
    /// inertia, locations, limits). Changing the joint's kind is not allowed
    /// (q's layout would no longer match), so only the fields are exposed
    /// through [`LinkMut`].
    pub fn link_mut(&mut self, id: usize) -> Option<LinkMut<'_>> {
        let l = id.checked_sub(1).and_then(|i| self.links.get_mut(i))?;
        Some(LinkMut {
            mass: &mut l.mass,
            com: &mut l.com,
            inertia: &mut l.inertia,
            parent_location: &mut l.parent_location,
            q_min: &mut l.joint.q_min,
            q_max: &mut l.joint.q_max,
        })
    }

    /// Number of generalised coordinates n_q.
    pub fn num_q(&self) -> usize {
        self.num_q
    }

    /// Number of cables m in the loaded set.
    pub fn num_cables(&self) -> usize {
        self.cable_set.cables.len()
    }

    /// The cables of the loaded set.
    pub fn cables(&self) -> &[Cable] {
        &self.cable_set.cables
    }

    /// Where link `id`'s coordinates sit in q.
    ///
    /// # Panics
    /// If `id` is 0 or past the last link.
    pub fn q_range(&self, id: usize) -> Range<usize> {
        let i = id - 1;
        self.q_offsets[i]..self.q_offsets[i] + self.links[i].joint.num_q()
    }

    fn stack(&self, f: impl Fn(&Joint) -> &Vec<f64>) -> Vec<f64> {
        self.links
            .iter()
            .flat_map(|l| f(&l.joint).clone())
            .collect()
    }

    /// All joints' lower limits, in q order.
    pub fn q_min(&self) -> Vec<f64> {
        self.stack(|j| &j.q_min)
    }

    /// All joints' upper limits, in q order.
    pub fn q_max(&self) -> Vec<f64> {
        self.stack(|j| &j.q_max)
    }

    /// All joints' `q_initial`, in q order.
    pub fn q_initial(&self) -> Vec<f64> {
        self.stack(|j| &j.q_initial)
    }

    /// Each cable's `f_min`, in cable order.
    pub fn f_min(&self) -> Vec<f64> {
        self.cables().iter().map(|c| c.f_min).collect()
    }

    /// Each cable's `f_max`, in cable order.
    pub fn f_max(&self) -> Vec<f64> {
        self.cables().iter().map(|c| c.f_max).collect()
    }

    pub(crate) fn q_offset(&self, index: usize) -> usize {
        self.q_offsets[index]
    }
}

/// The editable physical values of a link (see [`Model::link_mut`]).
#[derive(Debug)]
pub struct LinkMut<'a> {
    /// Mass.
    pub mass: &'a mut f64,
    /// Centre of mass from the joint origin, link frame. Cable attachments
    /// keep the locations resolved when the model was read (an attachment
    /// given relative to the centre of mass does not follow a change here).
    pub com: &'a mut Vector3<f64>,
    /// Inertia about the centre of mass, link frame.
    pub inertia: &'a mut Matrix3<f64>,
    /// Joint location in the parent frame.
    pub parent_location: &'a mut Vector3<f64>,
    /// Lower joint limits.
    pub q_min: &'a mut [f64],
    /// Upper joint limits.
    pub q_max: &'a mut [f64],
}
