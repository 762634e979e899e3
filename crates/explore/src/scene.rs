//! The network at a point as data the page draws itself (a canvas, planar
//! or orbited in 3-D): bars, nodes, tendons with their tensions, pulleys,
//! and the drag handles — a node, a chain's base or a pinned bar's pivot
//! with the parameters that move it and `∂position/∂parameter` (by a
//! difference of the model's own positions: exact to rounding, as a
//! position is affine in these parameters at a fixed configuration), so
//! the page turns a drag into parameter values without knowing the model.

use serde::Serialize;
use taut_core::model::params::Param;
use taut_core::model::spatial::Mount;
use taut_core::model::{AnyNetwork, NodeAt, TendonKind};

#[derive(Clone, Debug, Serialize)]
pub struct SceneBar {
    pub name: String,
    pub ends: [[f64; 3]; 2],
}

#[derive(Clone, Debug, Serialize)]
pub struct SceneNode {
    pub name: String,
    pub p: [f64; 3],
    /// A base node (fixed to the ground).
    pub fixed: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct SceneTendon {
    pub name: String,
    /// The tendon's line (for a pulley tendon, a sketch of its routing
    /// through the pulleys it wraps).
    pub path: Vec<[f64; 3]>,
    /// Its S∞-optimal tension at the point (N), when the point has one.
    pub tension: Option<f64>,
    pub fy: f64,
    /// The nodes it runs between (straight tendons).
    pub nodes: Option<[String; 2]>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ScenePulley {
    pub c: [f64; 3],
    pub r: f64,
}

/// Something the page may drag, and what dragging it sets.
#[derive(Clone, Debug, Serialize)]
pub struct Handle {
    pub name: String,
    pub p: [f64; 3],
    pub params: Vec<String>,
    /// `jac[k]`: how the handle moves per unit of `params[k]` (m per unit).
    pub jac: Vec<[f64; 3]>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Scene {
    /// 2 (planar: z = 0) or 3.
    pub space: usize,
    pub bars: Vec<SceneBar>,
    pub nodes: Vec<SceneNode>,
    pub tendons: Vec<SceneTendon>,
    pub pulleys: Vec<ScenePulley>,
    pub handles: Vec<Handle>,
}

/// What a handle is.
#[derive(Clone, Copy)]
enum Grip {
    Node(usize),
    ChainBase(usize),
    Pivot(usize),
}

fn pos(net: &AnyNetwork, q: &[f64], g: Grip) -> [f64; 3] {
    match (net, g) {
        (AnyNetwork::Planar(n), Grip::Node(i)) => {
            let mut jac = vec![[0.0; 2]; n.n()];
            let p = n.node_kinematics(q, i, &mut jac);
            [p[0], p[1], 0.0]
        }
        (AnyNetwork::Planar(n), Grip::ChainBase(c)) => {
            [n.chains[c].base[0], n.chains[c].base[1], 0.0]
        }
        (AnyNetwork::Spatial(n), Grip::Node(i)) => n.node_positions(q)[i].to_array(),
        (AnyNetwork::Spatial(n), Grip::Pivot(b)) => match n.bars[b].mount {
            Mount::Pinned { pivot } => pivot,
            Mount::Free => [0.0; 3],
        },
        _ => [0.0; 3],
    }
}

/// The handle of `g` moved by the parameters of `paths` that the page may
/// set (`settable`); none when it has none.
fn handle(
    net: &AnyNetwork,
    q: &[f64],
    g: Grip,
    name: &str,
    paths: &[String],
    settable: &[&str],
) -> Option<Handle> {
    let p = pos(net, q, g);
    let mut params = Vec::new();
    let mut jac = Vec::new();
    for path in paths.iter().filter(|p| settable.contains(&p.as_str())) {
        let Some(par) = Param::try_resolve_any(net, path) else {
            continue;
        };
        let v = par.value_any(net);
        let h = 1e-6 * v.abs().max(net.size().max(1e-3));
        let mut moved = net.clone();
        par.apply_any(&mut moved, v + h);
        let p1 = pos(&moved, q, g);
        params.push(path.clone());
        jac.push([0, 1, 2].map(|k| (p1[k] - p[k]) / h));
    }
    (!params.is_empty()).then(|| Handle {
        name: name.to_string(),
        p,
        params,
        jac,
    })
}

fn xyz(p: [f64; 2]) -> [f64; 3] {
    [p[0], p[1], 0.0]
}

/// The scene of `net` at `q` with tensions `t` (if any); handles for the
/// parameters in `settable`. `None` for a multibody network (not drawn).
pub fn scene(net: &AnyNetwork, q: &[f64], t: Option<&[f64]>, settable: &[&str]) -> Option<Scene> {
    let fy = net.yields();
    let names: Vec<String> = net.tendon_names().into_iter().map(String::from).collect();
    let mut out = Scene {
        space: net.space_dim(),
        bars: Vec::new(),
        nodes: Vec::new(),
        tendons: Vec::new(),
        pulleys: Vec::new(),
        handles: Vec::new(),
    };
    let tendon = |j: usize, path: Vec<[f64; 3]>, nodes: Option<[String; 2]>| SceneTendon {
        name: names[j].clone(),
        path,
        tension: t.map(|t| t[j]),
        fy: fy[j],
        nodes,
    };
    match net {
        AnyNetwork::Planar(n) => {
            let chains = n.bar_endpoints(q);
            let nodes = n.node_positions(q);
            let offs = n.chain_offsets();
            for (c, ch) in n.chains.iter().enumerate() {
                for (k, b) in ch.bars.iter().enumerate() {
                    out.bars.push(SceneBar {
                        name: b.name.clone(),
                        ends: [xyz(chains[c][k]), xyz(chains[c][k + 1])],
                    });
                }
                let paths = [
                    format!("chain.{}.x", ch.name),
                    format!("chain.{}.y", ch.name),
                ];
                let name = format!("base of {}", ch.name);
                out.handles
                    .extend(handle(net, q, Grip::ChainBase(c), &name, &paths, settable));
            }
            for (i, nd) in n.nodes.iter().enumerate() {
                out.nodes.push(SceneNode {
                    name: nd.name.clone(),
                    p: xyz(nodes[i]),
                    fixed: matches!(nd.at, NodeAt::Base { .. }),
                });
                let paths = [format!("node.{}.x", nd.name), format!("node.{}.y", nd.name)];
                out.handles
                    .extend(handle(net, q, Grip::Node(i), &nd.name, &paths, settable));
            }
            for (j, td) in n.tendons.iter().enumerate() {
                match &td.kind {
                    TendonKind::Straight { from, to } => {
                        let ends = [n.nodes[*from].name.clone(), n.nodes[*to].name.clone()];
                        out.tendons.push(tendon(
                            j,
                            vec![xyz(nodes[*from]), xyz(nodes[*to])],
                            Some(ends),
                        ));
                    }
                    TendonKind::Pulley { chain, radii } => {
                        // Through each wrapped pulley on the side of its
                        // radius' sign, coming up along the first bar.
                        let mut path = Vec::new();
                        for (k, &r) in radii.iter().enumerate().filter(|(_, r)| **r != 0.0) {
                            let c = chains[*chain][k];
                            let (s, co) = q[offs[*chain] + k].sin_cos();
                            let p = [c[0] - r * s, c[1] + r * co, 0.0];
                            if path.is_empty() {
                                let back = 2.5 * r.abs();
                                path.push([p[0] - back * co, p[1] - back * s, 0.0]);
                            }
                            path.push(p);
                            out.pulleys.push(ScenePulley {
                                c: xyz(c),
                                r: r.abs(),
                            });
                        }
                        out.tendons.push(tendon(j, path, None));
                    }
                }
            }
        }
        AnyNetwork::Spatial(n) => {
            let nodes = n.node_positions(q);
            for (b, (bar, ends)) in n.bars.iter().zip(n.bar_endpoints(q)).enumerate() {
                out.bars.push(SceneBar {
                    name: bar.name.clone(),
                    ends: [ends[0].to_array(), ends[1].to_array()],
                });
                if matches!(bar.mount, Mount::Pinned { .. }) {
                    let paths = ["x", "y", "z"].map(|c| format!("bar.{}.{c}", bar.name));
                    let name = format!("pivot of {}", bar.name);
                    out.handles
                        .extend(handle(net, q, Grip::Pivot(b), &name, &paths, settable));
                }
            }
            for (i, nd) in n.nodes.iter().enumerate() {
                out.nodes.push(SceneNode {
                    name: nd.name.clone(),
                    p: nodes[i].to_array(),
                    fixed: matches!(nd.at, taut_core::model::spatial::SpatialNodeAt::Base(_)),
                });
                let paths = ["x", "y", "z"].map(|c| format!("node.{}.{c}", nd.name));
                out.handles
                    .extend(handle(net, q, Grip::Node(i), &nd.name, &paths, settable));
            }
            for (j, td) in n.tendons.iter().enumerate() {
                let ends = [n.nodes[td.from].name.clone(), n.nodes[td.to].name.clone()];
                out.tendons.push(tendon(
                    j,
                    vec![nodes[td.from].to_array(), nodes[td.to].to_array()],
                    Some(ends),
                ));
            }
        }
        AnyNetwork::Bodies(_) => return None,
    }
    Some(out)
}
