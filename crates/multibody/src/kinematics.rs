//! Forward kinematics, cable lengths and the analytic length Jacobian.
//!
//! Frames follow CASPR's `SystemModelBodies.defaultUpdate`: with p the
//! parent of link k, R_p and o_p its joint frame's orientation and origin in
//! the base frame (identity and zero for the base),
//!
//! ```text
//! R_k = R_p · R_joint(q_k)
//! o_k = o_p + R_p · (parent_location_k + r_joint(q_k))
//! ```
//!
//! A point `a` of link k (in its frame, from its joint origin) is at
//! `o_k + R_k a` in the base frame. Derivatives are propagated down the tree
//! analytically: each link has an angular Jacobian Jω (`∂R_k/∂q_i =
//! [Jω_i]× R_k`) and a Jacobian Jo of its origin, so that a point's Jacobian
//! is `Jo_i + Jω_i × (R_k a)`. The length Jacobian is then
//! `L_c = Σ_segments u_sᵀ (J_{end} − J_{start})` with u_s the segment's unit
//! vector: no finite differences.

use crate::joint::JointMotion;
use crate::model::Model;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3xX, Vector3};

/// A link's joint frame in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Orientation: base-frame vector = `rotation` · link-frame vector
    /// (CASPR's `R_0k`).
    pub rotation: Matrix3<f64>,
    /// Origin (the joint location) in the base frame (CASPR's `R_0k * r_OP`).
    pub origin: Vector3<f64>,
}

impl Pose {
    /// The base-frame position of a point given in this frame.
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.origin + self.rotation * p
    }
}

/// Poses and first-order kinematics of every link at one configuration.
#[derive(Debug, Clone)]
pub struct Kinematics {
    /// `poses[k - 1]` is link k's joint frame.
    pub poses: Vec<Pose>,
    angular: Vec<Matrix3xX<f64>>,
    origin: Vec<Matrix3xX<f64>>,
    pub(crate) motions: Vec<JointMotion>,
    /// R_p · (parent_location + r_joint): the offset from the parent's origin
    /// to this link's origin, base frame.
    pub(crate) offsets: Vec<Vector3<f64>>,
    num_q: usize,
}

/// Cable lengths and their Jacobian at one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct CableKinematics {
    /// l(q), one entry per cable.
    pub lengths: DVector<f64>,
    /// L = ∂l/∂q (m × n_q).
    pub jacobian: DMatrix<f64>,
}

impl CableKinematics {
    /// G = −Lᵀ (n_q × m): the generalised force of cable tensions t is G t.
    pub fn cable_matrix(&self) -> DMatrix<f64> {
        -self.jacobian.transpose()
    }
}

impl Kinematics {
    /// The joint frame of link `link` (0: the base, identity).
    ///
    /// # Panics
    /// If `link` is past the last link.
    pub fn pose(&self, link: usize) -> Pose {
        match link {
            0 => Pose {
                rotation: Matrix3::identity(),
                origin: Vector3::zeros(),
            },
            k => self.poses[k - 1],
        }
    }

    /// Base-frame position of point `p` of link `link` (0: the base).
    pub fn point(&self, link: usize, p: &Vector3<f64>) -> Vector3<f64> {
        self.pose(link).transform_point(p)
    }

    /// Jω of link `link` (3 × n_q): its angular velocity in the base frame
    /// is Jω q̇. Zero for the base.
    pub fn angular_jacobian(&self, link: usize) -> Matrix3xX<f64> {
        match link {
            0 => Matrix3xX::zeros(self.num_q),
            k => self.angular[k - 1].clone(),
        }
    }

    /// ∂(base-frame position)/∂q (3 × n_q) of point `p` of link `link`.
    pub fn point_jacobian(&self, link: usize, p: &Vector3<f64>) -> Matrix3xX<f64> {
        let mut j = Matrix3xX::zeros(self.num_q);
        if link == 0 {
            return j;
        }
        let r = self.poses[link - 1].rotation * p;
        let (jw, jo) = (&self.angular[link - 1], &self.origin[link - 1]);
        for i in 0..self.num_q {
            let c = jo.column(i) + jw.column(i).cross(&r);
            j.set_column(i, &c);
        }
        j
    }

    /// Adds wᵀ J_p to `row`, with J_p the Jacobian of point `p` of `link`,
    /// without forming J_p: wᵀ(Jo_i + Jω_i × r) = w·Jo_i + (r × w)·Jω_i.
    fn add_projected(&self, link: usize, p: &Vector3<f64>, w: &Vector3<f64>, row: &mut [f64]) {
        if link == 0 {
            return;
        }
        let r = self.poses[link - 1].rotation * p;
        let b = r.cross(w);
        let (jw, jo) = (&self.angular[link - 1], &self.origin[link - 1]);
        for (i, v) in row.iter_mut().enumerate() {
            *v += w.dot(&jo.column(i)) + b.dot(&jw.column(i));
        }
    }

    pub(crate) fn angular_ref(&self, index: usize) -> &Matrix3xX<f64> {
        &self.angular[index]
    }
}

impl Model {
    fn check_q(&self, q: &[f64]) {
        assert_eq!(
            q.len(),
            self.num_q(),
            "model {} has {} coordinates, q has {}",
            self.name,
            self.num_q(),
            q.len()
        );
    }

    /// Each link's joint frame in the base frame (`[k - 1]` for link k).
    ///
    /// # Panics
    /// If `q.len() != self.num_q()` (likewise for every method taking q).
    pub fn link_poses(&self, q: &[f64]) -> Vec<Pose> {
        self.check_q(q);
        let mut poses: Vec<Pose> = Vec::with_capacity(self.links().len());
        for (k, link) in self.links().iter().enumerate() {
            let m = link.joint.motion(&q[self.q_offset(k)..]);
            let parent = match link.parent {
                0 => Pose {
                    rotation: Matrix3::identity(),
                    origin: Vector3::zeros(),
                },
                p => poses[p - 1],
            };
            poses.push(Pose {
                rotation: parent.rotation * m.rotation,
                origin: parent.origin + parent.rotation * (link.parent_location + m.translation),
            });
        }
        poses
    }

    /// Poses and Jacobians of all links at q.
    pub fn kinematics(&self, q: &[f64]) -> Kinematics {
        self.check_q(q);
        let n = self.num_q();
        let nl = self.links().len();
        let mut kin = Kinematics {
            poses: Vec::with_capacity(nl),
            angular: Vec::with_capacity(nl),
            origin: Vec::with_capacity(nl),
            motions: Vec::with_capacity(nl),
            offsets: Vec::with_capacity(nl),
            num_q: n,
        };
        for (k, link) in self.links().iter().enumerate() {
            let off = self.q_offset(k);
            let m = link.joint.motion(&q[off..]);
            let (parent, mut jw, mut jo) = match link.parent {
                0 => (kin.pose(0), Matrix3xX::zeros(n), Matrix3xX::zeros(n)),
                p => (
                    kin.poses[p - 1],
                    kin.angular[p - 1].clone(),
                    kin.origin[p - 1].clone(),
                ),
            };
            let d = parent.rotation * (link.parent_location + m.translation);
            if link.parent != 0 {
                // Ancestors' motion carries this origin: Jo_i += Jω_i × d.
                for i in 0..off {
                    let c = jw.column(i).cross(&d);
                    let mut col = jo.column_mut(i);
                    col += c;
                }
            }
            for i in 0..m.num_q {
                jw.set_column(off + i, &(parent.rotation * m.angular[i]));
                jo.set_column(off + i, &(parent.rotation * m.linear[i]));
            }
            kin.poses.push(Pose {
                rotation: parent.rotation * m.rotation,
                origin: parent.origin + d,
            });
            kin.angular.push(jw);
            kin.origin.push(jo);
            kin.motions.push(m);
            kin.offsets.push(d);
        }
        kin
    }

    /// Base-frame positions of every cable's attachments, cable by cable.
    pub fn attachment_positions(&self, q: &[f64]) -> Vec<Vec<Vector3<f64>>> {
        let kin = self.kinematics_poses_only(q);
        self.cables()
            .iter()
            .map(|c| {
                c.attachments
                    .iter()
                    .map(|a| kin.point(a.link, &a.location))
                    .collect()
            })
            .collect()
    }

    fn kinematics_poses_only(&self, q: &[f64]) -> Kinematics {
        Kinematics {
            poses: self.link_poses(q),
            angular: Vec::new(),
            origin: Vec::new(),
            motions: Vec::new(),
            offsets: Vec::new(),
            num_q: self.num_q(),
        }
    }

    /// Cable lengths l(q): each cable's polyline length.
    pub fn cable_lengths(&self, q: &[f64]) -> DVector<f64> {
        let pts = self.attachment_positions(q);
        DVector::from_iterator(
            pts.len(),
            pts.iter()
                .map(|p| p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>()),
        )
    }

    /// l(q) and L(q) = ∂l/∂q together (L analytic).
    pub fn cable_kinematics(&self, q: &[f64]) -> CableKinematics {
        let kin = self.kinematics(q);
        self.cable_kinematics_at(&kin)
    }

    /// l and L from kinematics already computed. A zero-length segment
    /// (coincident attachments) adds nothing to L (its direction is
    /// undefined; the zero subgradient is used).
    pub fn cable_kinematics_at(&self, kin: &Kinematics) -> CableKinematics {
        let (m, n) = (self.num_cables(), self.num_q());
        let mut lengths = DVector::zeros(m);
        let mut jac = DMatrix::zeros(m, n);
        let mut row = vec![0.0; n];
        for (c, cable) in self.cables().iter().enumerate() {
            row.iter_mut().for_each(|v| *v = 0.0);
            let pts: Vec<Vector3<f64>> = cable
                .attachments
                .iter()
                .map(|a| kin.point(a.link, &a.location))
                .collect();
            let mut total = 0.0;
            for (s, w) in pts.windows(2).enumerate() {
                let v = w[1] - w[0];
                let len = v.norm();
                total += len;
                if len <= 0.0 {
                    continue;
                }
                let u = v / len;
                let (a0, a1) = (&cable.attachments[s], &cable.attachments[s + 1]);
                if a0.link == a1.link {
                    continue; // rigidly fixed distance: no contribution
                }
                kin.add_projected(a1.link, &a1.location, &u, &mut row);
                kin.add_projected(a0.link, &a0.location, &(-u), &mut row);
            }
            lengths[c] = total;
            for (i, v) in row.iter().enumerate() {
                jac[(c, i)] = *v;
            }
        }
        CableKinematics {
            lengths,
            jacobian: jac,
        }
    }

    /// L(q) = ∂l/∂q (m × n_q), analytic.
    pub fn length_jacobian(&self, q: &[f64]) -> DMatrix<f64> {
        self.cable_kinematics(q).jacobian
    }

    /// G(q) = −Lᵀ (n_q × m): the generalised force of cable tensions t ≥ 0
    /// is τ = G t (CASPR's equation of motion reads
    /// M q̈ + C + G_grav + w_e = −Lᵀ f).
    pub fn cable_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        self.cable_kinematics(q).cable_matrix()
    }
}
