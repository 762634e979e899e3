//! A tendon network of either kind: planar chains ([`Network`]) or 3-D bars
//! ([`SpatialNetwork`]). Studies, the engine, rankings and `taut eval` take
//! an [`AnyNetwork`]; what they ask of it is the same for both kinds — `n`,
//! `m`, the yields, `G(q)` and the default configuration — so every metric
//! and reduction runs unchanged on a tensegrity tower. [`AnyDynamics`] is
//! the same for the equations of motion (MATH.md §7.6): minimum time,
//! replays and feedback simulations run on both kinds. What is planar by its
//! maths (a tip path's inverse kinematics, the network drawings) takes the
//! [`AnyNetwork::planar`] side and says so otherwise.

use super::bodies::BodyNetwork;
use super::dynamics::{rk4_second_order, Dynamics, ForceLaw};
use super::spatial::{SpatialDynamics, SpatialNetwork};
use super::{Degenerate, ModelError, Network};
use glam::DVec3;
use nalgebra::{DMatrix, DVector};

#[derive(Clone, Debug, PartialEq)]
pub enum AnyNetwork {
    Planar(Network),
    Spatial(SpatialNetwork),
    /// A tree of rigid bodies with cables (CASPR's models).
    Bodies(BodyNetwork),
}

impl From<BodyNetwork> for AnyNetwork {
    fn from(n: BodyNetwork) -> Self {
        AnyNetwork::Bodies(n)
    }
}

impl From<Network> for AnyNetwork {
    fn from(n: Network) -> Self {
        AnyNetwork::Planar(n)
    }
}

impl From<SpatialNetwork> for AnyNetwork {
    fn from(n: SpatialNetwork) -> Self {
        AnyNetwork::Spatial(n)
    }
}

impl AnyNetwork {
    pub fn name(&self) -> &str {
        match self {
            AnyNetwork::Planar(n) => &n.name,
            AnyNetwork::Spatial(n) => &n.name,
            AnyNetwork::Bodies(n) => &n.name,
        }
    }

    /// `"planar"`, `"3-D"` or `"multibody"`, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            AnyNetwork::Planar(_) => "planar",
            AnyNetwork::Spatial(_) => "3-D",
            AnyNetwork::Bodies(_) => "multibody",
        }
    }

    pub fn planar(&self) -> Option<&Network> {
        match self {
            AnyNetwork::Planar(n) => Some(n),
            _ => None,
        }
    }

    pub fn spatial(&self) -> Option<&SpatialNetwork> {
        match self {
            AnyNetwork::Spatial(n) => Some(n),
            _ => None,
        }
    }

    /// The planar network, or an error naming `what` (the command or
    /// feature that needs one).
    pub fn into_planar(self, what: &str) -> Result<Network, ModelError> {
        let kind = self.kind();
        match self {
            AnyNetwork::Planar(n) => Ok(n),
            other => Err(ModelError::NotPlanar {
                network: other.name().to_string(),
                kind,
                what: what.to_string(),
            }),
        }
    }

    pub fn n(&self) -> usize {
        match self {
            AnyNetwork::Planar(n) => n.n(),
            AnyNetwork::Spatial(n) => n.n(),
            AnyNetwork::Bodies(n) => n.n(),
        }
    }

    pub fn m(&self) -> usize {
        match self {
            AnyNetwork::Planar(n) => n.m(),
            AnyNetwork::Spatial(n) => n.m(),
            AnyNetwork::Bodies(n) => n.m(),
        }
    }

    /// The upper end of each tendon's force range: its yield `f_y`, a
    /// cable's `f_max`.
    pub fn yields(&self) -> Vec<f64> {
        match self {
            AnyNetwork::Planar(n) => n.yields(),
            AnyNetwork::Spatial(n) => n.yields(),
            AnyNetwork::Bodies(n) => n.yields(),
        }
    }

    /// The lower end of each tendon's force range: 0 for the tendons of
    /// planar and 3-D networks, a cable's `f_min` (MATH.md §1.1).
    pub fn force_min(&self) -> Vec<f64> {
        match self {
            AnyNetwork::Bodies(n) => n.force_min(),
            _ => vec![0.0; self.m()],
        }
    }

    pub fn set_uniform_yield(&mut self, fy: f64) {
        match self {
            AnyNetwork::Planar(n) => n.set_uniform_yield(fy),
            AnyNetwork::Spatial(n) => n.set_uniform_yield(fy),
            AnyNetwork::Bodies(n) => n.set_uniform_yield(fy),
        }
    }

    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            AnyNetwork::Planar(n) => n.validate(),
            AnyNetwork::Spatial(n) => n.validate(),
            AnyNetwork::Bodies(n) => n.validate(),
        }
    }

    /// A length scale (m) for relative tolerances.
    pub fn size(&self) -> f64 {
        match self {
            AnyNetwork::Planar(n) => n.size(),
            AnyNetwork::Spatial(n) => n.size(),
            AnyNetwork::Bodies(n) => n.size(),
        }
    }

    /// `G(q)`, `n × m`.
    pub fn coupling(&self, q: &[f64]) -> Result<DMatrix<f64>, Degenerate> {
        match self {
            AnyNetwork::Planar(n) => n.coupling(q),
            AnyNetwork::Spatial(n) => n.coupling(q),
            AnyNetwork::Bodies(n) => n.coupling(q),
        }
    }

    /// The configuration of coordinates nothing else sets: zeros for a
    /// planar network (every bar along the x axis), the home pose for a 3-D
    /// network that has one (zeros there would stack every free bar's
    /// centre at the origin).
    pub fn default_q(&self) -> Vec<f64> {
        match self {
            AnyNetwork::Spatial(SpatialNetwork { home: Some(h), .. }) => h.clone(),
            AnyNetwork::Bodies(n) => n.model.q_initial(),
            _ => vec![0.0; self.n()],
        }
    }

    /// A name per generalized coordinate, in `q` order: a planar network's
    /// bar names (absolute bar angles); for a 3-D network `BAR.theta`,
    /// `BAR.phi` per pinned bar and `BAR.x`, `BAR.y`, `BAR.z`, `BAR.theta`,
    /// `BAR.phi` per free one.
    pub fn coordinate_names(&self) -> Vec<String> {
        match self {
            AnyNetwork::Planar(n) => n
                .chains
                .iter()
                .flat_map(|c| c.bars.iter().map(|b| b.name.clone()))
                .collect(),
            AnyNetwork::Spatial(n) => n
                .bars
                .iter()
                .flat_map(|b| {
                    let axes: &[&str] = match b.mount {
                        super::spatial::Mount::Pinned { .. } => &["theta", "phi"],
                        super::spatial::Mount::Free => &["x", "y", "z", "theta", "phi"],
                    };
                    axes.iter().map(move |a| format!("{}.{a}", b.name))
                })
                .collect(),
            AnyNetwork::Bodies(n) => n.coordinate_names(),
        }
    }

    pub fn tendon_names(&self) -> Vec<&str> {
        match self {
            AnyNetwork::Planar(n) => n.tendons.iter().map(|t| t.name.as_str()).collect(),
            AnyNetwork::Spatial(n) => n.tendons.iter().map(|t| t.name.as_str()).collect(),
            AnyNetwork::Bodies(n) => n.tendon_names(),
        }
    }

    pub fn find_node(&self, name: &str) -> Option<usize> {
        match self {
            AnyNetwork::Planar(n) => n.find_node(name),
            AnyNetwork::Spatial(n) => n.find_node(name),
            AnyNetwork::Bodies(_) => None,
        }
    }

    pub fn node_names(&self) -> Vec<&str> {
        match self {
            AnyNetwork::Planar(n) => n.nodes.iter().map(|t| t.name.as_str()).collect(),
            AnyNetwork::Spatial(n) => n.nodes.iter().map(|t| t.name.as_str()).collect(),
            AnyNetwork::Bodies(_) => Vec::new(),
        }
    }
}

impl AnyNetwork {
    /// The number of bars (a planar network's bars are its coordinates; a
    /// 3-D bar has 2 or 5).
    pub fn bar_count(&self) -> usize {
        match self {
            AnyNetwork::Planar(n) => n.n(),
            AnyNetwork::Spatial(n) => n.bars.len(),
            AnyNetwork::Bodies(n) => n.model.links().len(),
        }
    }

    /// Scales bar `k` (in [`AnyNetwork::coordinate_names`]' bar order): its
    /// mass and inertia by `mass`, its length and centre of mass by `length`
    /// (and the inertia by `length²`). Nodes keep their `along` values.
    pub fn scale_bar(&mut self, k: usize, mass: f64, length: f64) {
        let (m, i, l, c) = match self {
            AnyNetwork::Planar(n) => {
                let b = n
                    .chains
                    .iter_mut()
                    .flat_map(|c| c.bars.iter_mut())
                    .nth(k)
                    .expect("bar index in range");
                (&mut b.mass, &mut b.inertia, &mut b.length, &mut b.com)
            }
            AnyNetwork::Spatial(n) => {
                let b = &mut n.bars[k];
                (&mut b.mass, &mut b.inertia, &mut b.length, &mut b.com)
            }
            AnyNetwork::Bodies(n) => {
                // a link: mass and inertia scaled, its centre of mass moved
                // out by `length` (its joint and attachments stay)
                let id = n.model.links()[k].id;
                let l = n.model.link_mut(id).expect("link index in range");
                *l.mass *= mass;
                *l.inertia *= mass * length * length;
                *l.com *= length;
                return;
            }
        };
        *m *= mass;
        *i *= mass * length * length;
        *l *= length;
        *c *= length;
    }

    /// Whether coordinate `k` is an angle (rad): every planar coordinate, a
    /// 3-D bar's `theta` and `phi` (not a free bar's `x`, `y`, `z`, in m).
    pub fn is_angle(&self, k: usize) -> bool {
        self.coordinate_kind(k) == super::units::Kind::Angle
    }

    /// What coordinate `k` is: an angle (rad) or a length (m, a free 3-D bar's x, y, z).
    pub fn coordinate_kind(&self, k: usize) -> super::units::Kind {
        match self {
            AnyNetwork::Planar(_) => super::units::Kind::Angle,
            AnyNetwork::Spatial(n) => n.coordinate_kind(k),
            AnyNetwork::Bodies(n) => n.coordinate_kind(k),
        }
    }

    /// What generalized force `k` is: a torque (N·m) for an angle, a force
    /// (N) for a length coordinate.
    pub fn force_kind(&self, k: usize) -> super::units::Kind {
        self.coordinate_kind(k).conjugate_force()
    }

    /// The points a motion's tracking error is measured at: the tip of
    /// every planar chain (in the plane `z = 0`), both ends of every 3-D bar.
    pub fn tracking_points(&self, q: &[f64]) -> Vec<DVec3> {
        match self {
            AnyNetwork::Planar(n) => n
                .bar_endpoints(q)
                .iter()
                .filter_map(|c| c.last().map(|p| DVec3::new(p[0], p[1], 0.0)))
                .collect(),
            AnyNetwork::Spatial(n) => n.bar_endpoints(q).into_iter().flatten().collect(),
            AnyNetwork::Bodies(n) => n.link_origins(q),
        }
    }

    /// `g(q) = ∂V/∂q` for the gravitational acceleration `gravity`
    /// ([`AnyNetwork::space_dim`] components, m/s²): the generalized force
    /// the tendons must supply to hold pose `q` (MATH.md §7.6).
    pub fn gravity_torque(&self, q: &[f64], gravity: &[f64]) -> Vec<f64> {
        match self {
            AnyNetwork::Planar(n) => Dynamics::new(n, [gravity[0], gravity[1]])
                .gravity_torque(q)
                .iter()
                .copied()
                .collect(),
            AnyNetwork::Spatial(n) => SpatialDynamics::new(n, [gravity[0], gravity[1], gravity[2]])
                .gravity_torque(q)
                .iter()
                .copied()
                .collect(),
            AnyNetwork::Bodies(n) => {
                let kin = n.model.kinematics(q);
                let g = nalgebra::Vector3::new(gravity[0], gravity[1], gravity[2]);
                n.model
                    .gravity_force_in(&kin, &g)
                    .iter()
                    .map(|v| -v)
                    .collect()
            }
        }
    }

    /// The dimension of the space the network moves in (2 or 3): how many
    /// components its gravity vector has.
    pub fn space_dim(&self) -> usize {
        match self {
            AnyNetwork::Planar(_) => 2,
            AnyNetwork::Spatial(_) | AnyNetwork::Bodies(_) => 3,
        }
    }
}

/// The equations of motion `M(q) q̈ + V(q, q̇) q̇ + g(q) = τ` of either kind
/// of network (MATH.md §7.6): [`Dynamics`] for planar chains,
/// [`SpatialDynamics`] for 3-D bars.
#[derive(Clone, Debug)]
pub enum AnyDynamics {
    Planar(Dynamics),
    Spatial(SpatialDynamics),
    Bodies(super::bodies::BodyDynamics),
}

impl AnyDynamics {
    /// The dynamics of `net` in the uniform gravity field `gravity` (m/s²):
    /// two components in the plane of a planar network, three for a 3-D one.
    pub fn new(net: &AnyNetwork, gravity: &[f64]) -> Result<Self, ModelError> {
        let want = net.space_dim();
        if gravity.len() != want {
            return Err(ModelError::GravityLength {
                kind: net.kind(),
                got: gravity.len(),
                want,
            });
        }
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(ModelError::GravityNotFinite(gravity.to_vec()));
        }
        Ok(match net {
            AnyNetwork::Planar(n) => {
                AnyDynamics::Planar(Dynamics::new(n, [gravity[0], gravity[1]]))
            }
            AnyNetwork::Spatial(n) => AnyDynamics::Spatial(SpatialDynamics::new(
                n,
                [gravity[0], gravity[1], gravity[2]],
            )),
            AnyNetwork::Bodies(n) => AnyDynamics::Bodies(super::bodies::BodyDynamics::new(
                n,
                [gravity[0], gravity[1], gravity[2]],
            )),
        })
    }

    pub fn n(&self) -> usize {
        match self {
            AnyDynamics::Planar(d) => d.n,
            AnyDynamics::Spatial(d) => d.n,
            AnyDynamics::Bodies(d) => d.n,
        }
    }

    /// The gravity vector (2 or 3 components).
    pub fn gravity(&self) -> Vec<f64> {
        match self {
            AnyDynamics::Planar(d) => d.gravity.to_vec(),
            AnyDynamics::Spatial(d) => d.gravity.to_vec(),
            AnyDynamics::Bodies(d) => d.gravity.to_vec(),
        }
    }

    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        match self {
            AnyDynamics::Planar(d) => d.mass_matrix(q),
            AnyDynamics::Spatial(d) => d.mass_matrix(q),
            AnyDynamics::Bodies(d) => d.mass_matrix(q),
        }
    }

    /// `V(q, q̇)`.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
        match self {
            AnyDynamics::Planar(d) => d.coriolis(q, qd),
            AnyDynamics::Spatial(d) => d.coriolis(q, qd),
            AnyDynamics::Bodies(d) => d.coriolis(q, qd),
        }
    }

    /// `V(q, q̇) q̇`.
    pub fn coriolis_times(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        match self {
            AnyDynamics::Planar(d) => d.coriolis_times(q, qd),
            AnyDynamics::Spatial(d) => d.coriolis(q, qd) * DVector::from_column_slice(qd),
            AnyDynamics::Bodies(d) => d.coriolis_times(q, qd),
        }
    }

    /// `g(q)`.
    pub fn gravity_torque(&self, q: &[f64]) -> DVector<f64> {
        match self {
            AnyDynamics::Planar(d) => d.gravity_torque(q),
            AnyDynamics::Spatial(d) => d.gravity_torque(q),
            AnyDynamics::Bodies(d) => d.gravity_torque(q),
        }
    }

    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        match self {
            AnyDynamics::Planar(d) => d.kinetic_energy(q, qd),
            AnyDynamics::Spatial(d) => d.kinetic_energy(q, qd),
            AnyDynamics::Bodies(d) => d.kinetic_energy(q, qd),
        }
    }

    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        match self {
            AnyDynamics::Planar(d) => d.potential_energy(q),
            AnyDynamics::Spatial(d) => d.potential_energy(q),
            AnyDynamics::Bodies(d) => d.potential_energy(q),
        }
    }

    /// Forward dynamics `q̈ = M⁻¹(τ − V q̇ − g)`; `None` when `M` is singular.
    pub fn acceleration(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<DVector<f64>> {
        match self {
            AnyDynamics::Planar(d) => d.acceleration(q, qd, tau),
            AnyDynamics::Spatial(d) => d.acceleration(q, qd, tau),
            AnyDynamics::Bodies(d) => d.acceleration(q, qd, tau),
        }
    }

    /// One classical RK4 step of `M q̈ + V q̇ + g = τ(t, q, q̇)` from time `t`
    /// over `h`; `None` when `M` is singular along the step.
    pub fn rk4_step(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        h: f64,
        tau: &ForceLaw,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        rk4_second_order(t, q, qd, h, |t, q, qd| {
            self.acceleration(q, qd, &tau(t, q, qd))
                .map(|a| a.iter().copied().collect())
        })
    }
}
