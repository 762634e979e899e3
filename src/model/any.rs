//! A tendon network of either kind: planar chains ([`Network`]) or 3-D bars
//! ([`SpatialNetwork`]). Studies, the engine, rankings and `taut eval` take
//! an [`AnyNetwork`]; what they ask of it is the same for both kinds — `n`,
//! `m`, the yields, `G(q)` and the default configuration — so every metric
//! and reduction runs unchanged on a tensegrity tower. Commands whose
//! maths is planar only (the GPU kernel, `mintime`, `simulate`, `compare`)
//! take the [`AnyNetwork::planar`] side and say so otherwise.

use super::spatial::SpatialNetwork;
use super::{Degenerate, ModelError, Network};
use nalgebra::DMatrix;

#[derive(Clone, Debug, PartialEq)]
pub enum AnyNetwork {
    Planar(Network),
    Spatial(SpatialNetwork),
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
        }
    }

    pub fn set_name(&mut self, name: String) {
        match self {
            AnyNetwork::Planar(n) => n.name = name,
            AnyNetwork::Spatial(n) => n.name = name,
        }
    }

    /// `"planar"` or `"3-D"`, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            AnyNetwork::Planar(_) => "planar",
            AnyNetwork::Spatial(_) => "3-D",
        }
    }

    pub fn planar(&self) -> Option<&Network> {
        match self {
            AnyNetwork::Planar(n) => Some(n),
            AnyNetwork::Spatial(_) => None,
        }
    }

    pub fn spatial(&self) -> Option<&SpatialNetwork> {
        match self {
            AnyNetwork::Spatial(n) => Some(n),
            AnyNetwork::Planar(_) => None,
        }
    }

    /// The planar network, or an error naming `what` (the command or
    /// feature that needs one).
    pub fn into_planar(self, what: &str) -> Result<Network, ModelError> {
        match self {
            AnyNetwork::Planar(n) => Ok(n),
            AnyNetwork::Spatial(n) => Err(ModelError::NotPlanar {
                network: n.name,
                what: what.to_string(),
            }),
        }
    }

    pub fn n(&self) -> usize {
        match self {
            AnyNetwork::Planar(n) => n.n(),
            AnyNetwork::Spatial(n) => n.n(),
        }
    }

    pub fn m(&self) -> usize {
        match self {
            AnyNetwork::Planar(n) => n.m(),
            AnyNetwork::Spatial(n) => n.m(),
        }
    }

    pub fn yields(&self) -> Vec<f64> {
        match self {
            AnyNetwork::Planar(n) => n.yields(),
            AnyNetwork::Spatial(n) => n.yields(),
        }
    }

    pub fn set_uniform_yield(&mut self, fy: f64) {
        match self {
            AnyNetwork::Planar(n) => n.set_uniform_yield(fy),
            AnyNetwork::Spatial(n) => n.set_uniform_yield(fy),
        }
    }

    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            AnyNetwork::Planar(n) => n.validate(),
            AnyNetwork::Spatial(n) => n.validate(),
        }
    }

    /// A length scale (m) for relative tolerances.
    pub fn size(&self) -> f64 {
        match self {
            AnyNetwork::Planar(n) => n.size(),
            AnyNetwork::Spatial(n) => n.size(),
        }
    }

    /// `G(q)`, `n × m`.
    pub fn coupling(&self, q: &[f64]) -> Result<DMatrix<f64>, Degenerate> {
        match self {
            AnyNetwork::Planar(n) => n.coupling(q),
            AnyNetwork::Spatial(n) => n.coupling(q),
        }
    }

    /// The configuration of coordinates nothing else sets: zeros for a
    /// planar network (every bar along the x axis), the home pose for a 3-D
    /// network that has one (zeros there would stack every free bar's
    /// centre at the origin).
    pub fn default_q(&self) -> Vec<f64> {
        match self {
            AnyNetwork::Spatial(SpatialNetwork { home: Some(h), .. }) => h.clone(),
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
        }
    }

    pub fn tendon_names(&self) -> Vec<&str> {
        match self {
            AnyNetwork::Planar(n) => n.tendons.iter().map(|t| t.name.as_str()).collect(),
            AnyNetwork::Spatial(n) => n.tendons.iter().map(|t| t.name.as_str()).collect(),
        }
    }

    pub fn find_node(&self, name: &str) -> Option<usize> {
        match self {
            AnyNetwork::Planar(n) => n.find_node(name),
            AnyNetwork::Spatial(n) => n.find_node(name),
        }
    }

    pub fn node_names(&self) -> Vec<&str> {
        match self {
            AnyNetwork::Planar(n) => n.nodes.iter().map(|t| t.name.as_str()).collect(),
            AnyNetwork::Spatial(n) => n.nodes.iter().map(|t| t.name.as_str()).collect(),
        }
    }
}
