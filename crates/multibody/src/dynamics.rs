//! Rigid-body dynamics in joint space: gravity, mass matrix, Coriolis.
//!
//! The equation of motion is CASPR's (`SystemModel.m`):
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + G_grav(q) + w_e = −Lᵀ f = G f
//! ```
//!
//! Here [`Model::gravity_force`] returns g(q) = −∂V/∂q, the generalised
//! force gravity *exerts* (CASPR's `G_grav` is −g(q): `G = −Wᵀ G_b` with
//! `G_b` the links' weights). So the cable tensions t that hold a pose at
//! rest satisfy `G(q) t = −g(q)`, i.e. `G t + g = 0`.
//!
//! The Coriolis/centrifugal vector is computed analytically, by a forward
//! pass over the tree with q̈ = 0 (Newton–Euler velocity-product
//! accelerations of every link), projected with the link Jacobians:
//! `C q̇ = Σ_k Jv_kᵀ m_k a_k + Jω_kᵀ (I_k α_k + ω_k × I_k ω_k)`.

use crate::kinematics::Kinematics;
use crate::model::Model;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

impl Model {
    fn world_inertia(&self, kin: &Kinematics, k: usize) -> Matrix3<f64> {
        let r = kin.poses[k].rotation;
        r * self.links()[k].inertia * r.transpose()
    }

    /// Potential energy V(q) = −Σ m_k gravity · x_k, x_k the centres of mass.
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        let poses = self.link_poses(q);
        self.links()
            .iter()
            .zip(&poses)
            .map(|(l, p)| -l.mass * self.gravity.dot(&p.transform_point(&l.com)))
            .sum()
    }

    /// g(q) = −∂V/∂q = Σ_k Jv_kᵀ m_k gravity: the generalised force gravity
    /// exerts (the negative of CASPR's `G`). Holding still needs G t = −g.
    pub fn gravity_force(&self, q: &[f64]) -> DVector<f64> {
        self.gravity_force_at(&self.kinematics(q))
    }

    /// [`Model::gravity_force`] from kinematics already computed.
    pub fn gravity_force_at(&self, kin: &Kinematics) -> DVector<f64> {
        self.gravity_force_in(kin, &self.gravity)
    }

    /// [`Model::gravity_force_at`] for another gravitational acceleration
    /// `gravity` (base frame, m/s²) than the model's.
    pub fn gravity_force_in(&self, kin: &Kinematics, gravity: &Vector3<f64>) -> DVector<f64> {
        let mut g = DVector::zeros(self.num_q());
        for (k, l) in self.links().iter().enumerate() {
            let jv = kin.point_jacobian(k + 1, &l.com);
            g += jv.tr_mul(&(gravity * l.mass));
        }
        g
    }

    /// Mass matrix M(q) = Σ_k m_k Jv_kᵀ Jv_k + Jω_kᵀ I_k Jω_k, with Jv_k the
    /// Jacobian of link k's centre of mass and I_k its inertia about it in
    /// the base frame. Symmetric; positive definite when every coordinate
    /// moves some mass or inertia.
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        self.mass_matrix_at(&self.kinematics(q))
    }

    /// [`Model::mass_matrix`] from kinematics already computed.
    pub fn mass_matrix_at(&self, kin: &Kinematics) -> DMatrix<f64> {
        let n = self.num_q();
        let mut m = DMatrix::zeros(n, n);
        for (k, l) in self.links().iter().enumerate() {
            let jv = kin.point_jacobian(k + 1, &l.com);
            let jw = kin.angular_ref(k);
            m += jv.tr_mul(&jv) * l.mass;
            m += jw.tr_mul(&(self.world_inertia(kin, k) * jw));
        }
        (&m + m.transpose()) * 0.5
    }

    /// Kinetic energy ½ Σ_k (m_k |v_k|² + ω_kᵀ I_k ω_k) = ½ q̇ᵀ M q̇.
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let kin = self.kinematics(q);
        let qd = DVector::from_column_slice(qd);
        let mut t = 0.0;
        for (k, l) in self.links().iter().enumerate() {
            let v = kin.point_jacobian(k + 1, &l.com) * &qd;
            let w = kin.angular_ref(k) * &qd;
            t += 0.5 * (l.mass * v.norm_squared() + w.dot(&(self.world_inertia(&kin, k) * w)));
        }
        t
    }

    /// The Coriolis and centrifugal generalised force C(q, q̇) q̇ (the
    /// left-hand-side term of M q̈ + C q̇ + ...), computed analytically.
    ///
    /// # Panics
    /// If `q` or `qd` does not have [`Model::num_q`] entries.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        assert_eq!(qd.len(), self.num_q(), "q̇ has the wrong length");
        let kin = self.kinematics(q);
        let nl = self.links().len();
        // Per link: angular velocity ω, velocity-product angular
        // acceleration α and origin acceleration a (base frame).
        let mut w = vec![Vector3::zeros(); nl];
        let mut alpha = vec![Vector3::zeros(); nl];
        let mut acc = vec![Vector3::zeros(); nl];
        let mut c = DVector::zeros(self.num_q());
        for (k, l) in self.links().iter().enumerate() {
            let off = self.q_offset(k);
            let m = &kin.motions[k];
            let qdk = &qd[off..off + m.num_q];
            let (rp, wp, ap, accp) = match l.parent {
                0 => (
                    Matrix3::identity(),
                    Vector3::zeros(),
                    Vector3::zeros(),
                    Vector3::zeros(),
                ),
                p => (
                    kin.poses[p - 1].rotation,
                    w[p - 1],
                    alpha[p - 1],
                    acc[p - 1],
                ),
            };
            let mut w_rel = Vector3::zeros();
            let mut v_rel = Vector3::zeros();
            for (i, &qi) in qdk.iter().enumerate() {
                w_rel += m.angular[i] * qi;
                v_rel += m.linear[i] * qi;
            }
            let (w_rel, v_rel) = (rp * w_rel, rp * v_rel);
            let d = kin.offsets[k];
            w[k] = wp + w_rel;
            alpha[k] = ap + wp.cross(&w_rel) + rp * l.joint.angular_bias(m, qdk);
            acc[k] = accp + ap.cross(&d) + wp.cross(&wp.cross(&d)) + 2.0 * wp.cross(&v_rel);

            let r = kin.poses[k].rotation * l.com;
            let a_com = acc[k] + alpha[k].cross(&r) + w[k].cross(&w[k].cross(&r));
            let inertia = self.world_inertia(&kin, k);
            let torque = inertia * alpha[k] + w[k].cross(&(inertia * w[k]));
            c += kin.point_jacobian(k + 1, &l.com).tr_mul(&(a_com * l.mass));
            c += kin.angular_ref(k).tr_mul(&torque);
        }
        c
    }
}
