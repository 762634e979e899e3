//! Joints as CASPR defines them (`src/Model/Bodies/Joints/*.m`).
//!
//! A joint gives the pose of a link's *joint frame* in its parent's joint
//! frame: a rotation `R(q)` (CASPR's `R_pe`, "vector_in_parent = R_pe *
//! vector_in_child") and a translation `r(q)` (CASPR's `r_rel`, written in
//! the parent frame). Every CASPR joint is a translation linear in its
//! translational coordinates followed by a product of rotations about fixed
//! axes, one per rotational coordinate:
//!
//! | CASPR name | q | R(q) | r(q) |
//! |---|---|---|---|
//! | `R_X`, `R_Y`, `R_Z` | θ | Rx(θ), Ry(θ), Rz(θ) | 0 |
//! | `R_AXIS` | θ | rotation by θ about the unit `axis` (Rodrigues) | 0 |
//! | `U_XY`, `U_XZ`, `U_YZ` | (a, b) | R1(a) R2(b) about the named axes | 0 |
//! | `P_X` | x | I | (x, 0, 0) |
//! | `P_XY`, `P_XZ` | 2 lengths | I | in the named plane |
//! | `P_AXIS` | d | I | d · axis |
//! | `T_XYZ` | (x, y, z) | I | (x, y, z) |
//! | `PLANAR_XY` | (x, y, θ) | Rz(θ) | (x, y, 0) |
//! | `PLANAR_XZ` | (x, z, θ) | Ry(θ) | (x, 0, z) |
//! | `PLANAR_YZ` | (y, z, θ) | Rx(θ) | (0, y, z) |
//! | `S_EULER_XYZ` | (α, β, γ) | Rx(α) Ry(β) Rz(γ) | 0 |
//! | `S_FIXED_XYZ` | (α, β, γ) | Rz(γ) Ry(β) Rx(α) | 0 |
//! | `SPATIAL_EULER_XYZ` | (x, y, z, α, β, γ) | Rx(α) Ry(β) Rz(γ) | (x, y, z) |
//!
//! CASPR's quaternion joints (`S_QUATERNION`, `SPATIAL_QUATERNION`) are
//! commented out of its `JointType` enum and no shipped model uses them, so
//! they are not offered. CASPR has no `P_Y`, `P_Z`, `P_YZ` or `P_XYZ`
//! (`P_AXIS` and `T_XYZ` cover them).
//!
//! Derivatives are analytic: `∂r/∂q_i` is a constant vector, and for a
//! product of rotations `∂R/∂q_i = [s_i]× R`, where `s_i` (in the parent
//! frame) is the axis of the i-th factor rotated by the factors before it.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use std::fmt;

/// The largest number of coordinates of one joint (`SPATIAL_EULER_XYZ`).
pub const MAX_JOINT_Q: usize = 6;

/// A joint type, one per CASPR `JointType` that a model file can name.
///
/// [`JointKind::caspr_name`] gives the exact CASPR spelling (`"R_X"`,
/// `"S_EULER_XYZ"`, ...), and [`JointKind::from_caspr_name`] reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// `R_X`: revolute about x.
    RevoluteX,
    /// `R_Y`: revolute about y.
    RevoluteY,
    /// `R_Z`: revolute about z.
    RevoluteZ,
    /// `R_AXIS`: revolute about the joint's `axis` attribute.
    RevoluteAxis,
    /// `U_XY`: universal, Rx(α) Ry(β).
    UniversalXY,
    /// `U_XZ`: universal, Rx(α) Rz(γ).
    UniversalXZ,
    /// `U_YZ`: universal, Ry(β) Rz(γ).
    UniversalYZ,
    /// `P_X`: prismatic along x.
    PrismaticX,
    /// `P_XY`: translation in the xy plane.
    PrismaticXY,
    /// `P_XZ`: translation in the xz plane.
    PrismaticXZ,
    /// `P_AXIS`: prismatic along the joint's `axis` attribute.
    PrismaticAxis,
    /// `T_XYZ`: translation in x, y, z.
    TranslationalXYZ,
    /// `PLANAR_XY`: x, y, then rotation about z.
    PlanarXY,
    /// `PLANAR_XZ`: x, z, then rotation about y.
    PlanarXZ,
    /// `PLANAR_YZ`: y, z, then rotation about x.
    PlanarYZ,
    /// `S_EULER_XYZ`: spherical, Rx(α) Ry(β) Rz(γ).
    SphericalEulerXYZ,
    /// `S_FIXED_XYZ`: spherical, fixed-axis XYZ: Rz(γ) Ry(β) Rx(α).
    SphericalFixedXYZ,
    /// `SPATIAL_EULER_XYZ`: (x, y, z) then Rx(α) Ry(β) Rz(γ).
    SpatialEulerXYZ,
}

#[derive(Clone, Copy)]
enum Ax {
    X,
    Y,
    Z,
    /// The joint's own `axis` (R_AXIS, P_AXIS).
    Given,
}

/// One coordinate: translation along an axis or rotation about one.
#[derive(Clone, Copy)]
struct Dof {
    rotation: bool,
    axis: Ax,
}

const fn dof(rotation: bool, axis: Ax) -> Dof {
    Dof { rotation, axis }
}
const TX: Dof = dof(false, Ax::X);
const TY: Dof = dof(false, Ax::Y);
const TZ: Dof = dof(false, Ax::Z);
const TG: Dof = dof(false, Ax::Given);
const RX: Dof = dof(true, Ax::X);
const RY: Dof = dof(true, Ax::Y);
const RZ: Dof = dof(true, Ax::Z);
const RG: Dof = dof(true, Ax::Given);

impl JointKind {
    /// Every kind, in CASPR's `JointType` order.
    pub const ALL: [JointKind; 18] = [
        JointKind::RevoluteX,
        JointKind::RevoluteY,
        JointKind::RevoluteZ,
        JointKind::RevoluteAxis,
        JointKind::UniversalXY,
        JointKind::UniversalYZ,
        JointKind::UniversalXZ,
        JointKind::PrismaticX,
        JointKind::PrismaticXY,
        JointKind::PrismaticXZ,
        JointKind::PrismaticAxis,
        JointKind::PlanarXY,
        JointKind::PlanarYZ,
        JointKind::PlanarXZ,
        JointKind::SphericalEulerXYZ,
        JointKind::SphericalFixedXYZ,
        JointKind::TranslationalXYZ,
        JointKind::SpatialEulerXYZ,
    ];

    /// CASPR's name, as written in `<joint type="...">`.
    pub fn caspr_name(self) -> &'static str {
        match self {
            JointKind::RevoluteX => "R_X",
            JointKind::RevoluteY => "R_Y",
            JointKind::RevoluteZ => "R_Z",
            JointKind::RevoluteAxis => "R_AXIS",
            JointKind::UniversalXY => "U_XY",
            JointKind::UniversalXZ => "U_XZ",
            JointKind::UniversalYZ => "U_YZ",
            JointKind::PrismaticX => "P_X",
            JointKind::PrismaticXY => "P_XY",
            JointKind::PrismaticXZ => "P_XZ",
            JointKind::PrismaticAxis => "P_AXIS",
            JointKind::TranslationalXYZ => "T_XYZ",
            JointKind::PlanarXY => "PLANAR_XY",
            JointKind::PlanarXZ => "PLANAR_XZ",
            JointKind::PlanarYZ => "PLANAR_YZ",
            JointKind::SphericalEulerXYZ => "S_EULER_XYZ",
            JointKind::SphericalFixedXYZ => "S_FIXED_XYZ",
            JointKind::SpatialEulerXYZ => "SPATIAL_EULER_XYZ",
        }
    }

    /// The kind CASPR names `name` (exact, case-sensitive, as CASPR's
    /// `JointType.(name)`), if any.
    pub fn from_caspr_name(name: &str) -> Option<JointKind> {
        JointKind::ALL.into_iter().find(|k| k.caspr_name() == name)
    }

    /// Whether the joint needs an `axis` attribute (`R_AXIS`, `P_AXIS`).
    pub fn needs_axis(self) -> bool {
        matches!(self, JointKind::RevoluteAxis | JointKind::PrismaticAxis)
    }

    /// Coordinates in q order, and the rotational ones in the order their
    /// rotations multiply (R = R_first · ... · R_last).
    fn layout(self) -> (&'static [Dof], &'static [usize]) {
        match self {
            JointKind::RevoluteX => (&[RX], &[0]),
            JointKind::RevoluteY => (&[RY], &[0]),
            JointKind::RevoluteZ => (&[RZ], &[0]),
            JointKind::RevoluteAxis => (&[RG], &[0]),
            JointKind::UniversalXY => (&[RX, RY], &[0, 1]),
            JointKind::UniversalXZ => (&[RX, RZ], &[0, 1]),
            JointKind::UniversalYZ => (&[RY, RZ], &[0, 1]),
            JointKind::PrismaticX => (&[TX], &[]),
            JointKind::PrismaticXY => (&[TX, TY], &[]),
            JointKind::PrismaticXZ => (&[TX, TZ], &[]),
            JointKind::PrismaticAxis => (&[TG], &[]),
            JointKind::TranslationalXYZ => (&[TX, TY, TZ], &[]),
            JointKind::PlanarXY => (&[TX, TY, RZ], &[2]),
            JointKind::PlanarXZ => (&[TX, TZ, RY], &[2]),
            JointKind::PlanarYZ => (&[TY, TZ, RX], &[2]),
            JointKind::SphericalEulerXYZ => (&[RX, RY, RZ], &[0, 1, 2]),
            JointKind::SphericalFixedXYZ => (&[RX, RY, RZ], &[2, 1, 0]),
            JointKind::SpatialEulerXYZ => (&[TX, TY, TZ, RX, RY, RZ], &[3, 4, 5]),
        }
    }

    /// Number of coordinates (CASPR's `numDofs` = `numVars` for these kinds).
    pub fn num_q(self) -> usize {
        self.layout().0.len()
    }

    /// A short name per coordinate, in q order: `x`, `y`, `z` for a
    /// translation along that axis (`d` along a given axis), `rx`, `ry`,
    /// `rz` for a rotation about it (the Euler angles α, β, γ of the
    /// spherical and spatial kinds; `theta` about a given axis).
    pub fn coordinate_labels(self) -> Vec<&'static str> {
        self.layout()
            .0
            .iter()
            .map(|d| match (d.rotation, d.axis) {
                (false, Ax::X) => "x",
                (false, Ax::Y) => "y",
                (false, Ax::Z) => "z",
                (false, Ax::Given) => "d",
                (true, Ax::X) => "rx",
                (true, Ax::Y) => "ry",
                (true, Ax::Z) => "rz",
                (true, Ax::Given) => "theta",
            })
            .collect()
    }

    /// Whether coordinate `i` is an angle (CASPR's `DoFType.ROTATION`).
    pub fn is_rotation(self, i: usize) -> bool {
        self.layout().0.get(i).is_some_and(|d| d.rotation)
    }

    /// CASPR's default bounds (`q_lb`, `q_ub`): ±π for angles, ±∞ for lengths.
    pub fn default_bounds(self) -> (Vec<f64>, Vec<f64>) {
        let (dofs, _) = self.layout();
        let hi: Vec<f64> = dofs
            .iter()
            .map(|d| {
                if d.rotation {
                    std::f64::consts::PI
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        (hi.iter().map(|v| -v).collect(), hi)
    }
}

impl fmt::Display for JointKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.caspr_name())
    }
}

/// A joint: its kind, its axis (for `R_AXIS` / `P_AXIS`) and its limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The joint type.
    pub kind: JointKind,
    /// Unit axis of `R_AXIS` / `P_AXIS` (CASPR normalises the attribute);
    /// `None` for the other kinds.
    pub axis: Option<Vector3<f64>>,
    /// Lower limits (`q_min`; CASPR's `q_lb` where the file gives none).
    pub q_min: Vec<f64>,
    /// Upper limits (`q_max`; CASPR's `q_ub` where the file gives none).
    pub q_max: Vec<f64>,
    /// `q_initial` (zeros where the file gives none).
    pub q_initial: Vec<f64>,
}

/// A joint's relative pose and its first derivatives at one q.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMotion {
    /// R(q): child joint frame orientation in the parent joint frame.
    pub rotation: Matrix3<f64>,
    /// r(q): child joint frame origin offset, in the parent joint frame.
    pub translation: Vector3<f64>,
    /// `linear[i]` = ∂r/∂q_i (parent frame); zero for angles.
    pub linear: [Vector3<f64>; MAX_JOINT_Q],
    /// `angular[i]` = s_i with `∂R/∂q_i = [s_i]× R` (parent frame): the
    /// relative angular velocity per unit q̇_i; zero for lengths.
    pub angular: [Vector3<f64>; MAX_JOINT_Q],
    /// Number of coordinates used in `linear` / `angular`.
    pub num_q: usize,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

impl Joint {
    /// A joint of `kind` with CASPR's default limits and zero `q_initial`.
    /// `axis` is used (normalised) only by `R_AXIS` and `P_AXIS`; a zero or
    /// non-finite axis there gives `None`, as does an axis for another kind.
    pub fn new(kind: JointKind, axis: Option<Vector3<f64>>) -> Option<Joint> {
        let axis = match (kind.needs_axis(), axis) {
            (true, Some(a)) => {
                let n = a.norm();
                if !(n.is_finite() && n > 0.0) {
                    return None;
                }
                Some(a / n)
            }
            (false, None) => None,
            _ => return None,
        };
        let (q_min, q_max) = kind.default_bounds();
        Some(Joint {
            kind,
            axis,
            q_min,
            q_max,
            q_initial: vec![0.0; kind.num_q()],
        })
    }

    /// Number of coordinates.
    pub fn num_q(&self) -> usize {
        self.kind.num_q()
    }

    fn axis_vector(&self, ax: Ax) -> Vector3<f64> {
        match ax {
            Ax::X => Vector3::x(),
            Ax::Y => Vector3::y(),
            Ax::Z => Vector3::z(),
            Ax::Given => self.axis.unwrap_or_else(Vector3::z),
        }
    }

    /// R(q), r(q) and their derivatives. `q` holds this joint's coordinates
    /// (at least [`Joint::num_q`] values; extra ones are ignored).
    ///
    /// # Panics
    /// If `q` is shorter than [`Joint::num_q`].
    pub fn motion(&self, q: &[f64]) -> JointMotion {
        let (dofs, order) = self.kind.layout();
        assert!(
            q.len() >= dofs.len(),
            "joint {} needs {} coordinates, got {}",
            self.kind,
            dofs.len(),
            q.len()
        );
        let zero = Vector3::zeros();
        let mut m = JointMotion {
            rotation: Matrix3::identity(),
            translation: zero,
            linear: [zero; MAX_JOINT_Q],
            angular: [zero; MAX_JOINT_Q],
            num_q: dofs.len(),
        };
        for (i, d) in dofs.iter().enumerate() {
            if !d.rotation {
                let a = self.axis_vector(d.axis);
                m.linear[i] = a;
                m.translation += a * q[i];
            }
        }
        for &i in order {
            let a = self.axis_vector(dofs[i].axis);
            m.angular[i] = m.rotation * a;
            let factor = Rotation3::from_axis_angle(&Unit::new_unchecked(a), q[i]);
            m.rotation *= factor.matrix();
        }
        m
    }

    /// R(q), the child joint frame's orientation in the parent joint frame.
    pub fn relative_rotation(&self, q: &[f64]) -> Matrix3<f64> {
        self.motion(q).rotation
    }

    /// r(q), the child joint frame's origin in the parent joint frame
    /// (measured from the parent-side joint location).
    pub fn relative_translation(&self, q: &[f64]) -> Vector3<f64> {
        self.motion(q).translation
    }

    /// ∂R/∂q_i, analytic.
    ///
    /// # Panics
    /// If `i >= num_q()` or `q` is too short.
    pub fn rotation_derivative(&self, q: &[f64], i: usize) -> Matrix3<f64> {
        assert!(i < self.num_q(), "coordinate {i} out of range");
        let m = self.motion(q);
        skew(&m.angular[i]) * m.rotation
    }

    /// ∂r/∂q_i, analytic (constant: r is linear in q).
    ///
    /// # Panics
    /// If `i >= num_q()`.
    pub fn translation_derivative(&self, i: usize) -> Vector3<f64> {
        assert!(i < self.num_q(), "coordinate {i} out of range");
        let (dofs, _) = self.kind.layout();
        if dofs[i].rotation {
            Vector3::zeros()
        } else {
            self.axis_vector(dofs[i].axis)
        }
    }

    /// The velocity-product part of the relative angular acceleration
    /// (parent frame): d/dt(Σ s_i q̇_i) at q̈ = 0, which is
    /// Σ_j (ω_{<j} × s_j) q̇_j with ω_{<j} the rates of the factors before j.
    pub(crate) fn angular_bias(&self, m: &JointMotion, qd: &[f64]) -> Vector3<f64> {
        let (_, order) = self.kind.layout();
        let mut before = Vector3::zeros();
        let mut bias = Vector3::zeros();
        for &i in order {
            let s = m.angular[i] * qd[i];
            bias += before.cross(&s);
            before += s;
        }
        bias
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(kind: JointKind) -> Joint {
        let axis = kind.needs_axis().then(|| Vector3::new(0.3, -0.5, 0.8));
        Joint::new(kind, axis).unwrap()
    }

    #[test]
    fn names_round_trip() {
        for k in JointKind::ALL {
            assert_eq!(JointKind::from_caspr_name(k.caspr_name()), Some(k));
        }
        assert_eq!(JointKind::from_caspr_name("r_x"), None);
    }

    #[test]
    fn caspr_matrices() {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let ry = Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
        assert!((joint(JointKind::RevoluteY).relative_rotation(&[0.3]) - ry).norm() < 1e-15);
        assert!(
            (joint(JointKind::PlanarXZ).relative_rotation(&[1.0, 2.0, 0.3]) - ry).norm() < 1e-15
        );
        let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a).into_inner();
        let rx = |a: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), a).into_inner();
        let ryf = |a: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), a).into_inner();
        let q = [0.1, -0.4, 0.7];
        let e = joint(JointKind::SphericalEulerXYZ).relative_rotation(&q);
        assert!((e - rx(0.1) * ryf(-0.4) * rz(0.7)).norm() < 1e-14);
        let f = joint(JointKind::SphericalFixedXYZ).relative_rotation(&q);
        assert!((f - rz(0.7) * ryf(-0.4) * rx(0.1)).norm() < 1e-14);
        let tr = joint(JointKind::PlanarYZ).relative_translation(&[1.0, 2.0, 0.0]);
        assert_eq!(tr, Vector3::new(0.0, 1.0, 2.0));
    }

    #[test]
    fn derivatives_match_central_differences() {
        let h = 1e-6;
        for k in JointKind::ALL {
            let j = joint(k);
            let n = j.num_q();
            let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.37 * i as f64).collect();
            for i in 0..n {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[i] += h;
                qm[i] -= h;
                let dr = (j.relative_rotation(&qp) - j.relative_rotation(&qm)) / (2.0 * h);
                let dt = (j.relative_translation(&qp) - j.relative_translation(&qm)) / (2.0 * h);
                assert!(
                    (dr - j.rotation_derivative(&q, i)).norm() < 1e-8,
                    "{k} dR/dq{i}"
                );
                assert!(
                    (dt - j.translation_derivative(i)).norm() < 1e-8,
                    "{k} dr/dq{i}"
                );
            }
            let r = j.relative_rotation(&q);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        }
    }
}
