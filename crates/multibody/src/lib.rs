//! # taut-multibody
//!
//! A tree of rigid links joined by joints, with cables routed over
//! attachment points on the links, read from the XML model files of CASPR
//! (the MATLAB cable-robot toolbox, BSD-3, `github.com/darwinlau/CASPR`).
//!
//! ```no_run
//! use taut_multibody::Model;
//! let model = Model::from_caspr_dir("models/SCDM/spatial_manipulators/IPAnema_1", None)?;
//! let q = model.q_initial();
//! let g = model.cable_matrix(&q);          // n_q × m, τ = G t
//! let grav = model.gravity_force(&q);      // what gravity exerts; hold with G t = −grav
//! let (lo, hi) = (model.f_min(), model.f_max());
//! # Ok::<(), taut_multibody::ModelError>(())
//! ```
//!
//! ## Conventions (CASPR's)
//!
//! * q: every link's joint coordinates, link 1 first, each joint's in CASPR
//!   order ([`joint`] lists them); Euler angles `S_EULER_XYZ` are
//!   R = Rx(α) Ry(β) Rz(γ) (intrinsic x-y-z), `S_FIXED_XYZ` is
//!   Rz(γ) Ry(β) Rx(α).
//! * Frames: each link has a joint frame, origin at its joint. Its pose is
//!   `R_k = R_parent R(q_k)`, `o_k = o_parent + R_parent (parent_location +
//!   r(q_k))` ([`kinematics`]).
//! * Cables: polylines through attachments; `attachment_reference="com"`
//!   locations are measured from the link's centre of mass, `"joint"` from
//!   its joint; base (link 0) points are in the base frame.
//! * G(q) = −Lᵀ, L = ∂l/∂q: τ_cables = G t, as in CASPR's
//!   `M q̈ + C + G_grav + w_e = −Lᵀ f`.
//! * Gravity (0, 0, −9.81) m/s² ([`CASPR_GRAVITY`]);
//!   [`Model::gravity_force`] is −∂V/∂q (CASPR's `G_grav` with the opposite
//!   sign), so a pose is held at rest by tensions with `G t = −g(q)`.

#![warn(missing_docs)]

pub mod dynamics;
pub mod error;
pub mod joint;
pub mod kinematics;
mod load;
pub mod model;
pub mod xml;
mod xml_ctx;

pub use error::{Location, ModelError};
pub use joint::{Joint, JointKind, JointMotion};
pub use kinematics::{CableKinematics, Kinematics, Pose};
pub use load::{bodies_in, cables_beside, read_bodies};
pub use model::{
    Attachment, AttachmentReference, Cable, CableSet, Link, LinkMut, Model, CASPR_GRAVITY,
};
pub use xml::{read_bodies_str, read_cables_str, CablesFile};
