//! Planar tendon networks and their coupling matrix `G(q)` (MATH.md §7).
//!
//! A [`Network`] is a set of independent serial chains of rigid bars, nodes
//! (fixed on the base or carried by a bar) and tendons (straight between two
//! nodes, or routed over pulleys with constant moment arms).
//!
//! **Coordinates.** The generalized coordinates are the *absolute* bar angles
//! of the paper (§7): bar `i` of a chain points along `(cos θᵢ, sin θᵢ)`
//! measured from the world x axis, chain after chain in file order, so
//! `q = (θ_chain0_bar0, θ_chain0_bar1, …, θ_chain1_bar0, …)` and `n` is the total
//! number of bars. The tip of bar `i` is
//! `pᵢ = p_o + Σ_{k≤i} a_k (cos θ_k, sin θ_k)`.
//! A relative joint angle is `φᵢ = θᵢ − θᵢ₋₁`; the generalized forces transform
//! as `τ_abs,k = τ_rel,k − τ_rel,k+1` (see [`Tendon`] for pulleys).
//!
//! **Straight tendon** between nodes A and B with unit vector
//! `u = (p_A − p_B)/‖p_A − p_B‖`: its column of `G` is `J_Bᵀu − J_Aᵀu`
//! (virtual work, `G = H Cᵀ D` of the paper), with `J_X = ∂p_X/∂q`.

pub mod builtin;
pub mod dynamics;
mod error;
pub mod file;
pub mod interference;

pub use error::{check_name, ModelError};

use nalgebra::DMatrix;

/// A rigid bar of a serial chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    pub name: String,
    /// Length `a_i` (m), > 0.
    pub length: f64,
    /// Distance from the bar's joint to its centre of mass `a_ci` (m).
    pub com: f64,
    /// Mass `m_i` (kg).
    pub mass: f64,
    /// Moment of inertia about the centre of mass (kg m²); the paper uses
    /// `m_i a_i² / 12`, the default.
    pub inertia: f64,
}

/// A serial chain of bars pinned at `base`.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    pub name: String,
    pub base: [f64; 2],
    pub bars: Vec<Bar>,
    /// Interference layer of all its bars (default 0): parts on different
    /// layers lie in different planes and never interfere
    /// ([`interference`]).
    pub layer: u32,
}

/// How a node's position along a bar is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Along {
    /// Metres from the bar's joint.
    Metres(f64),
    /// Fraction of the bar's length (0 = joint, 1 = tip), so the node follows
    /// the tip when a study changes the length.
    Fraction(f64),
}

impl Along {
    /// Metres from the bar's joint (pinned or first end), on a bar of `length`.
    pub fn metres(self, length: f64) -> f64 {
        match self {
            Along::Metres(v) => v,
            Along::Fraction(f) => f * length,
        }
    }
}

/// Where a node sits.
#[derive(Clone, Debug, PartialEq)]
pub enum NodeAt {
    /// Fixed world coordinates (m).
    Base { x: f64, y: f64 },
    /// On bar `bar` of chain `chain`: `along` the bar from its joint and
    /// `across` it (m, to the left of the bar direction).
    Bar {
        chain: usize,
        bar: usize,
        along: Along,
        across: f64,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub name: String,
    pub at: NodeAt,
}

/// How a tendon acts on the bars.
#[derive(Clone, Debug, PartialEq)]
pub enum TendonKind {
    /// A straight segment from node `from` to node `to` (indices into `nodes`).
    Straight { from: usize, to: usize },
    /// Routed over pulleys of chain `chain`: `radii[j]` is the signed pulley
    /// radius at joint `j` (m), i.e. the torque per unit tension about the
    /// relative joint angle `φ_j`. Its column of `G` in absolute angles is
    /// `G_k = radii[k] − radii[k+1]` (the `τ_abs` map in the module docs), so a
    /// tendon wrapped equally over joints 0 and 1 acts on bar 1 alone.
    Pulley { chain: usize, radii: Vec<f64> },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Tendon {
    pub name: String,
    pub kind: TendonKind,
    /// Yield (maximum admissible tension) `f_y,i` (N), > 0.
    pub yield_force: f64,
    /// Interference layer (default 0), as [`Chain::layer`].
    pub layer: u32,
}

/// A validated tendon network. Build one with [`file::parse_network`] or the
/// functions in [`builtin`]; [`Network::validate`] states the invariants.
#[derive(Clone, Debug, PartialEq)]
pub struct Network {
    pub name: String,
    pub chains: Vec<Chain>,
    pub nodes: Vec<Node>,
    pub tendons: Vec<Tendon>,
}

/// A tendon whose two nodes coincide: its direction, hence its column of
/// `G`, is undefined. Every saturation outcome at such a configuration is
/// infeasible.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("tendon `{tendon}` has zero length at this configuration")]
pub struct Degenerate {
    pub tendon: String,
}

/// Relative length below which a straight tendon counts as zero length
/// (relative to the network's size, the sum of bar lengths and anchor radii).
pub const ZERO_LENGTH_RTOL: f64 = 1e-12;

/// Entries of `G` (moment arms, m) below this fraction of the network's size
/// are rounding noise (e.g. `sin π`) and are set to exactly 0, so a `G` that
/// vanishes in exact arithmetic has rank 0, not a rank decided by noise.
pub const NOISE_RTOL: f64 = 1e-13;

impl Network {
    /// Number of generalized coordinates `n` (one absolute angle per bar).
    pub fn n(&self) -> usize {
        self.chains.iter().map(|c| c.bars.len()).sum()
    }

    /// Number of tendons `m`.
    pub fn m(&self) -> usize {
        self.tendons.len()
    }

    /// Index of the first coordinate of each chain.
    pub fn chain_offsets(&self) -> Vec<usize> {
        let mut off = Vec::with_capacity(self.chains.len());
        let mut k = 0;
        for c in &self.chains {
            off.push(k);
            k += c.bars.len();
        }
        off
    }

    /// Yield forces `f_y` in tendon order.
    pub fn yields(&self) -> Vec<f64> {
        self.tendons.iter().map(|t| t.yield_force).collect()
    }

    /// Sets every tendon's yield force.
    pub fn set_uniform_yield(&mut self, fy: f64) {
        for t in &mut self.tendons {
            t.yield_force = fy;
        }
    }

    /// Checks the invariants the maths relies on. Returns a message naming the
    /// offending item; [`file::parse_network`] maps it to the file's field.
    pub fn validate(&self) -> Result<(), ModelError> {
        use crate::numeric::{non_negative, positive, signed};
        if self.chains.iter().all(|c| c.bars.is_empty()) {
            return Err(ModelError::NoBars { planar: true });
        }
        if self.tendons.is_empty() {
            return Err(ModelError::NoTendons);
        }
        check_name("network", &self.name)?;
        let names = self.chains.iter().map(|c| ("chain", &c.name));
        let names = names.chain(
            self.chains
                .iter()
                .flat_map(|c| c.bars.iter().map(|b| ("bar", &b.name))),
        );
        let names = names.chain(self.nodes.iter().map(|n| ("node", &n.name)));
        for (what, name) in names.chain(self.tendons.iter().map(|t| ("tendon", &t.name))) {
            check_name(what, name)?;
        }
        for c in &self.chains {
            for (i, v) in c.base.iter().enumerate() {
                signed(format_args!("chain `{}`: base[{i}]", c.name), *v)?;
            }
            for b in &c.bars {
                positive(format_args!("bar `{}`: length", b.name), b.length)?;
                for (what, v) in [("com", b.com), ("mass", b.mass), ("inertia", b.inertia)] {
                    non_negative(format_args!("bar `{}`: {what}", b.name), v)?;
                }
            }
        }
        for nd in &self.nodes {
            match &nd.at {
                NodeAt::Base { x, y } => {
                    signed(format_args!("node `{}`: x", nd.name), *x)?;
                    signed(format_args!("node `{}`: y", nd.name), *y)?;
                }
                NodeAt::Bar { chain, bar, .. }
                    if *chain >= self.chains.len() || *bar >= self.chains[*chain].bars.len() =>
                {
                    return Err(ModelError::item(
                        format_args!("node `{}`", nd.name),
                        "bar does not exist",
                    ));
                }
                NodeAt::Bar {
                    along: Along::Metres(v) | Along::Fraction(v),
                    ..
                } => {
                    signed(format_args!("node `{}`: along", nd.name), *v)?;
                }
            }
        }
        for t in &self.tendons {
            positive(format_args!("tendon `{}`: yield", t.name), t.yield_force)?;
            match &t.kind {
                TendonKind::Straight { from, to } => {
                    if *from >= self.nodes.len() || *to >= self.nodes.len() {
                        return Err(ModelError::item(
                            format_args!("tendon `{}`", t.name),
                            "node does not exist",
                        ));
                    }
                    if from == to {
                        return Err(ModelError::item(
                            format_args!("tendon `{}`", t.name),
                            "`from` and `to` are the same node, a zero-length tendon",
                        ));
                    }
                    if let (NodeAt::Base { x: xa, y: ya }, NodeAt::Base { x: xb, y: yb }) =
                        (&self.nodes[*from].at, &self.nodes[*to].at)
                    {
                        if (xa - xb).hypot(ya - yb) <= ZERO_LENGTH_RTOL * self.size() {
                            return Err(ModelError::item(
                                format_args!("tendon `{}`", t.name),
                                format!(
                                    "base nodes `{}` and `{}` coincide, a zero-length tendon",
                                    self.nodes[*from].name, self.nodes[*to].name
                                ),
                            ));
                        }
                    }
                }
                TendonKind::Pulley { chain, radii } => {
                    if *chain >= self.chains.len() {
                        return Err(ModelError::item(
                            format_args!("tendon `{}`", t.name),
                            "chain does not exist",
                        ));
                    }
                    let nb = self.chains[*chain].bars.len();
                    if radii.len() != nb {
                        return Err(ModelError::item(
                            format_args!("tendon `{}`", t.name),
                            format!(
                                "radii has {} entries, chain `{}` has {} joints",
                                radii.len(),
                                self.chains[*chain].name,
                                nb
                            ),
                        ));
                    }
                    for (i, r) in radii.iter().enumerate() {
                        signed(format_args!("tendon `{}`: radii[{i}]", t.name), *r)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// A length scale of the network (m) for relative tolerances.
    pub fn size(&self) -> f64 {
        let mut s = 0.0f64;
        for c in &self.chains {
            s += c.base[0].abs() + c.base[1].abs();
            s += c.bars.iter().map(|b| b.length).sum::<f64>();
        }
        for nd in &self.nodes {
            if let NodeAt::Base { x, y } = nd.at {
                s += x.abs() + y.abs();
            }
        }
        s.max(1e-300)
    }

    /// Position of node `i` and its Jacobian `∂p/∂q` (2 × n, column-major as
    /// `jac[k] = [∂x/∂q_k, ∂y/∂q_k]`) at configuration `q`.
    /// WGSL twin: `node_kinematics` in `shaders/geometry.wgsl` (f32).
    pub fn node_kinematics(&self, q: &[f64], i: usize, jac: &mut [[f64; 2]]) -> [f64; 2] {
        self.node_kinematics_with(|k| q[k].sin_cos(), i, jac)
    }

    /// [`Network::node_kinematics`] with `(sin q_k, cos q_k)` given by `trig`
    /// (so [`Network::coupling_into`] computes each once per configuration;
    /// the same values in the same operations, so the same bits).
    fn node_kinematics_with(
        &self,
        trig: impl Fn(usize) -> (f64, f64),
        i: usize,
        jac: &mut [[f64; 2]],
    ) -> [f64; 2] {
        jac.iter_mut().for_each(|c| *c = [0.0, 0.0]);
        match self.nodes[i].at {
            NodeAt::Base { x, y } => [x, y],
            NodeAt::Bar {
                chain,
                bar,
                along,
                across,
            } => {
                let off: usize = self.chains[..chain].iter().map(|c| c.bars.len()).sum();
                let ch = &self.chains[chain];
                let mut p = ch.base;
                for (k, b) in ch.bars.iter().enumerate().take(bar) {
                    let (s, c) = trig(off + k);
                    p[0] += b.length * c;
                    p[1] += b.length * s;
                    jac[off + k] = [-b.length * s, b.length * c];
                }
                let b = &ch.bars[bar];
                let x = along.metres(b.length);
                let (s, c) = trig(off + bar);
                // p += x e + y e⊥ with e = (c, s), e⊥ = (−s, c); ∂/∂θ: x e⊥ − y e.
                p[0] += x * c - across * s;
                p[1] += x * s + across * c;
                jac[off + bar] = [-x * s - across * c, x * c - across * s];
                p
            }
        }
    }

    /// All node positions at `q`.
    pub fn node_positions(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let mut jac = vec![[0.0; 2]; self.n()];
        (0..self.nodes.len())
            .map(|i| self.node_kinematics(q, i, &mut jac))
            .collect()
    }

    /// Joint and tip positions of every chain at `q` (for drawing).
    pub fn bar_endpoints(&self, q: &[f64]) -> Vec<Vec<[f64; 2]>> {
        let offs = self.chain_offsets();
        self.chains
            .iter()
            .zip(offs)
            .map(|(ch, off)| {
                let mut p = ch.base;
                let mut pts = vec![p];
                for (k, b) in ch.bars.iter().enumerate() {
                    let (s, c) = q[off + k].sin_cos();
                    p = [p[0] + b.length * c, p[1] + b.length * s];
                    pts.push(p);
                }
                pts
            })
            .collect()
    }

    /// The coupling matrix `G(q)` (n × m), `τ = G t`.
    ///
    /// Fails with [`Degenerate`] when a straight tendon has zero length.
    pub fn coupling(&self, q: &[f64]) -> Result<DMatrix<f64>, Degenerate> {
        let mut g = DMatrix::zeros(self.n(), self.m());
        self.coupling_into(q, g.as_mut_slice())?;
        Ok(g)
    }

    /// [`Network::coupling`] into `g` (n × m, column-major), allocating
    /// nothing for up to 16 coordinates: the sweeps build one `G` per grid
    /// point. `sin`/`cos` of each coordinate are taken once.
    /// WGSL twin: `coupling` in `shaders/geometry.wgsl` (f32; tendons shorter
    /// than `encode::LEN_RTOL` × size go to the host there).
    pub fn coupling_into(&self, q: &[f64], g: &mut [f64]) -> Result<(), Degenerate> {
        const STACK: usize = 16;
        let n = self.n();
        assert_eq!(
            q.len(),
            n,
            "configuration has {} entries, network has {n} coordinates",
            q.len()
        );
        assert_eq!(g.len(), n * self.m(), "G has n × m entries");
        if n <= STACK {
            let mut trig = [(0.0, 0.0); STACK];
            let (mut ja, mut jb) = ([[0.0; 2]; STACK], [[0.0; 2]; STACK]);
            self.coupling_with(q, g, &mut trig[..n], &mut ja[..n], &mut jb[..n])
        } else {
            let mut trig = vec![(0.0, 0.0); n];
            let (mut ja, mut jb) = (vec![[0.0; 2]; n], vec![[0.0; 2]; n]);
            self.coupling_with(q, g, &mut trig, &mut ja, &mut jb)
        }
    }

    fn coupling_with(
        &self,
        q: &[f64],
        g: &mut [f64],
        trig: &mut [(f64, f64)],
        ja: &mut [[f64; 2]],
        jb: &mut [[f64; 2]],
    ) -> Result<(), Degenerate> {
        let n = q.len();
        for (t, v) in trig.iter_mut().zip(q) {
            *t = v.sin_cos();
        }
        let trig = &*trig;
        let size = self.size();
        for j in 0..self.tendons.len() {
            self.tendon_column(j, trig, size, ja, jb, &mut g[j * n..(j + 1) * n])?;
        }
        Ok(())
    }

    /// Column `j` of `G` into `col` (n entries), with `trig[k] = sin_cos(q_k)`,
    /// `size` = [`Network::size`] and `ja`, `jb` scratch (n entries each).
    /// WGSL twin: the per-tendon loop of `coupling` in `shaders/geometry.wgsl`.
    pub(crate) fn tendon_column(
        &self,
        j: usize,
        trig: &[(f64, f64)],
        size: f64,
        ja: &mut [[f64; 2]],
        jb: &mut [[f64; 2]],
        col: &mut [f64],
    ) -> Result<(), Degenerate> {
        let n = col.len();
        let t = &self.tendons[j];
        match &t.kind {
            TendonKind::Straight { from, to } => {
                let tol = ZERO_LENGTH_RTOL * size;
                let noise = NOISE_RTOL * size;
                let pa = self.node_kinematics_with(|k| trig[k], *from, ja);
                let pb = self.node_kinematics_with(|k| trig[k], *to, jb);
                let d = [pa[0] - pb[0], pa[1] - pb[1]];
                let len = d[0].hypot(d[1]);
                if !(len > tol) {
                    return Err(Degenerate {
                        tendon: t.name.clone(),
                    });
                }
                let u = [d[0] / len, d[1] / len];
                for k in 0..n {
                    let v = (jb[k][0] - ja[k][0]) * u[0] + (jb[k][1] - ja[k][1]) * u[1];
                    col[k] = if v.abs() < noise { 0.0 } else { v };
                }
            }
            TendonKind::Pulley { chain, radii } => {
                let off: usize = self.chains[..*chain].iter().map(|c| c.bars.len()).sum();
                col.iter_mut().for_each(|v| *v = 0.0);
                for (k, r) in radii.iter().enumerate() {
                    let next = radii.get(k + 1).copied().unwrap_or(0.0);
                    col[off + k] = r - next;
                }
            }
        }
        Ok(())
    }

    /// Index of the bar called `name` as `(chain, bar)`.
    pub fn find_bar(&self, name: &str) -> Option<(usize, usize)> {
        self.chains.iter().enumerate().find_map(|(ci, c)| {
            c.bars
                .iter()
                .position(|b| b.name == name)
                .map(|bi| (ci, bi))
        })
    }

    pub fn find_node(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    pub fn find_chain(&self, name: &str) -> Option<usize> {
        self.chains.iter().position(|c| c.name == name)
    }

    pub fn find_tendon(&self, name: &str) -> Option<usize> {
        self.tendons.iter().position(|t| t.name == name)
    }
}

pub mod any;
pub mod bodies;
pub mod bodies_file;
pub mod columns;
pub mod params;
pub mod units;

pub use any::{AnyDynamics, AnyNetwork};
pub mod spatial;
