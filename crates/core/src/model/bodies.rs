//! Multibody networks: a tree of rigid links joined by joints, driven by
//! cables routed over attachment points — CASPR's model library (parallel
//! cable robots, arms, necks, snakes, legs), read from its XML files by
//! [`taut_multibody`] (crates/multibody: joints, kinematics, the analytic
//! length Jacobian, gravity, M and C). Here it becomes a network like the
//! others: `n` joint coordinates, `m` cables with force ranges
//! `[f_min, f_max]` (MATH.md §1.1), `G(q) = −Lᵀ`, coordinate names and
//! kinds (angles in rad, lengths in m) from the joints.

use super::units::Kind;
use super::{Degenerate, ModelError, ZERO_LENGTH_RTOL};
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};
use taut_multibody::Model;

/// A CASPR model with one cable set, as taut evaluates it.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyNetwork {
    pub name: String,
    pub model: Model,
    /// The bodies file it was read from (for messages and the manifest).
    pub source: PathBuf,
    /// A length scale (m) for relative tolerances: the largest distance of
    /// an attachment point from the base origin at the initial pose, and
    /// the links' offsets.
    size: f64,
}

impl BodyNetwork {
    /// The model in `path` — the folder holding `NAME_bodies.xml` and
    /// `NAME_cables.xml`, or the bodies file — with cable set `cable_set`
    /// (`None`: the cables file's default).
    pub fn load(path: &Path, cable_set: Option<&str>) -> Result<BodyNetwork, ModelError> {
        let read = if path.is_dir() {
            taut_multibody::bodies_in(path)
                .and_then(|b| Model::from_caspr_bodies(&b, cable_set).map(|m| (b, m)))
        } else {
            Model::from_caspr_bodies(path, cable_set).map(|m| (path.to_path_buf(), m))
        };
        let (source, model) = read.map_err(|e| ModelError::Bodies(e.to_string()))?;
        let net = BodyNetwork::new(model, source);
        net.validate()?;
        Ok(net)
    }

    pub fn new(model: Model, source: PathBuf) -> BodyNetwork {
        let q0 = model.q_initial();
        let reach = model
            .attachment_positions(&q0)
            .iter()
            .flatten()
            .map(|p| p.norm())
            .fold(0.0, f64::max);
        let offsets: f64 = model.links().iter().map(|l| l.parent_location.norm()).sum();
        BodyNetwork {
            name: model.name.clone(),
            size: (reach + offsets).max(f64::MIN_POSITIVE),
            model,
            source,
        }
    }

    pub fn n(&self) -> usize {
        self.model.num_q()
    }

    pub fn m(&self) -> usize {
        self.model.num_cables()
    }

    pub fn size(&self) -> f64 {
        self.size
    }

    /// `f_max` per cable.
    pub fn yields(&self) -> Vec<f64> {
        self.model.f_max()
    }

    /// `f_min` per cable.
    pub fn force_min(&self) -> Vec<f64> {
        self.model.f_min()
    }

    /// Sets every cable's `f_max` (a study's `yield`).
    pub fn set_uniform_yield(&mut self, fy: f64) {
        for c in self.model.cable_set.cables.iter_mut() {
            c.f_max = fy;
        }
    }

    /// Each cable's range must be finite with `0 ≤ f_min < f_max`.
    pub fn validate(&self) -> Result<(), ModelError> {
        if self.m() == 0 {
            return Err(ModelError::NoTendons);
        }
        for c in self.model.cables() {
            let bad = |problem: String| ModelError::InvalidItem {
                item: format!("cable `{}`", c.name),
                problem,
            };
            if !(c.f_min.is_finite() && c.f_max.is_finite()) {
                return Err(bad(format!(
                    "force range [{}, {}] must be finite",
                    c.f_min, c.f_max
                )));
            }
            if !(c.f_min >= 0.0 && c.f_min < c.f_max) {
                return Err(bad(format!(
                    "force range [{}, {}] needs 0 ≤ f_min < f_max (N)",
                    c.f_min, c.f_max
                )));
            }
        }
        Ok(())
    }

    /// `G(q) = −Lᵀ` (n × m), or the first cable with a segment of zero
    /// length (its direction, and so its column, is undefined).
    pub fn coupling(&self, q: &[f64]) -> Result<DMatrix<f64>, Degenerate> {
        let kin = self.model.kinematics(q);
        let tol = ZERO_LENGTH_RTOL * self.size;
        for (c, cable) in self.model.cables().iter().enumerate() {
            let pts: Vec<_> = cable
                .attachments
                .iter()
                .map(|a| kin.point(a.link, &a.location))
                .collect();
            let crosses = cable.attachments.windows(2).zip(pts.windows(2));
            for (a, p) in crosses {
                if a[0].link != a[1].link && (p[1] - p[0]).norm() <= tol {
                    return Err(Degenerate {
                        tendon: self.model.cables()[c].name.clone(),
                    });
                }
            }
        }
        Ok(self.model.cable_kinematics_at(&kin).cable_matrix())
    }

    /// `LINK.x`, `LINK.rz`, … per coordinate, in q order (the link's name,
    /// or `link K` when it has none).
    pub fn coordinate_names(&self) -> Vec<String> {
        self.model
            .links()
            .iter()
            .flat_map(|l| {
                let link = if l.name.is_empty() {
                    format!("link{}", l.id)
                } else {
                    l.name.clone()
                };
                l.joint
                    .kind
                    .coordinate_labels()
                    .into_iter()
                    .map(move |c| format!("{link}.{c}"))
            })
            .collect()
    }

    /// Coordinate `k`: an angle (rad) or a length (m).
    pub fn coordinate_kind(&self, k: usize) -> Kind {
        let mut at = 0;
        for l in self.model.links() {
            let nq = l.joint.num_q();
            if k < at + nq {
                return if l.joint.kind.is_rotation(k - at) {
                    Kind::Angle
                } else {
                    Kind::Length
                };
            }
            at += nq;
        }
        Kind::Angle
    }

    pub fn tendon_names(&self) -> Vec<&str> {
        self.model
            .cables()
            .iter()
            .map(|c| c.name.as_str())
            .collect()
    }

    /// The generalized force gravity asks of the cables to hold pose `q`
    /// (N·m or N per coordinate): `∂V/∂q`, the `g(q)` of `M q̈ + C + g = τ`.
    pub fn gravity_torque(&self, q: &[f64]) -> Vec<f64> {
        self.model.gravity_force(q).iter().map(|g| -g).collect()
    }

    /// Every link's origin in the base frame (a motion's tracking points).
    pub fn link_origins(&self, q: &[f64]) -> Vec<glam::DVec3> {
        self.model
            .link_poses(q)
            .iter()
            .map(|p| glam::DVec3::new(p.origin[0], p.origin[1], p.origin[2]))
            .collect()
    }
}

/// The equations of motion `M(q) q̈ + V(q, q̇) q̇ + g(q) = τ` of a
/// multibody network (MATH.md §7.6), from [`taut_multibody`]'s analytic
/// `M`, `C(q, q̇)q̇` (Newton–Euler) and gravity; `g = ∂V/∂q` is what the
/// cables must supply to hold a pose.
#[derive(Clone, Debug)]
pub struct BodyDynamics {
    pub n: usize,
    pub gravity: [f64; 3],
    model: Model,
}

impl BodyDynamics {
    pub fn new(net: &BodyNetwork, gravity: [f64; 3]) -> BodyDynamics {
        let mut model = net.model.clone();
        model.gravity = nalgebra::Vector3::from(gravity);
        BodyDynamics {
            n: net.n(),
            gravity,
            model,
        }
    }

    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        self.model.mass_matrix(q)
    }

    /// `V(q, q̇)` in Christoffel form, `V_ij = ½ Σ_k (∂_k M_ij + ∂_j M_ik −
    /// ∂_i M_jk) q̇_k`, with `∂M/∂q` by central differences (step 1e-6 of
    /// each coordinate's scale): the matrix the passivity-based control law
    /// multiplies by vectors other than `q̇` (`Ṁ − 2V` is skew). Its product
    /// with `q̇` is [`BodyDynamics::coriolis_times`] to ~1e-8 relative.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
        let n = self.n;
        let dm: Vec<DMatrix<f64>> = (0..n)
            .map(|k| {
                let h = 1e-6 * q[k].abs().max(1.0);
                let (mut a, mut b) = (q.to_vec(), q.to_vec());
                a[k] += h;
                b[k] -= h;
                (self.model.mass_matrix(&a) - self.model.mass_matrix(&b)) / (2.0 * h)
            })
            .collect();
        DMatrix::from_fn(n, n, |i, j| {
            0.5 * (0..n)
                .map(|k| (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                .sum::<f64>()
        })
    }

    /// `V(q, q̇) q̇`, analytic (Newton–Euler with `q̈ = 0`).
    pub fn coriolis_times(&self, q: &[f64], qd: &[f64]) -> nalgebra::DVector<f64> {
        self.model.coriolis(q, qd)
    }

    /// `g(q) = ∂V/∂q`.
    pub fn gravity_torque(&self, q: &[f64]) -> nalgebra::DVector<f64> {
        -self.model.gravity_force(q)
    }

    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        self.model.kinetic_energy(q, qd)
    }

    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        self.model.potential_energy(q)
    }

    /// `q̈ = M⁻¹(τ − V q̇ − g)`; `None` when `M` is singular.
    pub fn acceleration(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<nalgebra::DVector<f64>> {
        let rhs = nalgebra::DVector::from_column_slice(tau)
            - self.coriolis_times(q, qd)
            - self.gravity_torque(q);
        self.mass_matrix(q).cholesky().map(|c| c.solve(&rhs))
    }
}
