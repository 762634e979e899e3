//! 3-D bars and tensegrity networks (MATH.md §7, the paper's free-link
//! model and Plant 2 of §8).
//!
//! **Bar direction.** Every bar points along
//! `ψ(θ, φ) = (cos θ cos φ, cos θ sin φ, sin θ)`: `θ` is the elevation above
//! the world x–y plane, `φ` the azimuth from the x axis. Then
//! `ψ_θ = (−sθ cφ, −sθ sφ, cθ)`, `ψ_φ = (−cθ sφ, cθ cφ, 0)`, `|ψ_θ| = 1`,
//! `|ψ_φ| = cos θ`, `ψ_θ·ψ_φ = 0`. The angles are singular at `cos θ = 0`
//! (a vertical bar): the `φ` column vanishes and `M` is singular there.
//!
//! **Coordinates**, bar after bar in network order:
//! - a **pinned** bar (the serial-link model with one bar) has `(θ, φ)`; its
//!   pin `p₀` is fixed and a point `s` metres along it is `p₀ + s ψ`;
//! - a **free** bar (the free-link model, Fig. 4a) has `(x, y, z, θ, φ)`: its
//!   centre of mass `p_c` and direction; a point `s` metres from its first
//!   end is `p_c + (s − a_c) ψ`, with `a_c` the distance of the centre of mass
//!   from the first end.
//!
//! **Nodes** are on the base (fixed) or on a bar's axis (`along` it). A
//! straight tendon from A to B, `u = (p_A − p_B)/‖p_A − p_B‖`, has the column
//! `J_Bᵀu − J_Aᵀu` of `G` (virtual work, `G = H Cᵀ D`), as in the plane.
//!
//! **Dynamics.** Bars are slender: no inertia about their own axis, `I` about
//! the centre of mass across it. With `|ψ̇|² = θ̇² + cos²θ φ̇²`:
//! - pinned: `K = ½ (m a_c² + I)(θ̇² + cos²θ φ̇²)`, so `M = J_o diag(1, cos²θ)`,
//!   `J_o = m a_c² + I`;
//! - free: `K = ½ m |ṗ_c|² + ½ I (θ̇² + cos²θ φ̇²)`, `M = diag(m, m, m, I, I cos²θ)`
//!   (the paper's `diag(m I, I₁(q))`);
//! - `V` from the Christoffel symbols of `M` (eq. 7), so `Ṁ − 2V` is skew;
//! - `g(q) = ∂U/∂q`, `U = −Σ m γ·p_c` for a uniform field `γ`; Plant 2 is in
//!   zero gravity (§8), `γ = 0`.

use super::{Along, Degenerate, NOISE_RTOL, ZERO_LENGTH_RTOL};
use nalgebra::{DMatrix, DVector};

/// How a 3-D bar is held.
#[derive(Clone, Debug, PartialEq)]
pub enum Mount {
    /// Pinned (ball joint) at `pivot`; coordinates `(θ, φ)`.
    Pinned { pivot: [f64; 3] },
    /// Free in space; coordinates `(x, y, z, θ, φ)` of its centre of mass and direction.
    Free,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SpatialBar {
    pub name: String,
    pub mount: Mount,
    /// Length `a` (m), > 0.
    pub length: f64,
    /// Distance of the centre of mass from the pinned / first end, `a_c` (m).
    pub com: f64,
    pub mass: f64,
    /// Moment of inertia about the centre of mass, across the bar (kg m²).
    pub inertia: f64,
}

impl SpatialBar {
    /// Number of generalized coordinates (2 pinned, 5 free).
    pub fn dofs(&self) -> usize {
        match self.mount {
            Mount::Pinned { .. } => 2,
            Mount::Free => 5,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum SpatialNodeAt {
    Base([f64; 3]),
    /// On bar `bar`'s axis, `along` it from the pinned / first end.
    Bar {
        bar: usize,
        along: Along,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct SpatialNode {
    pub name: String,
    pub at: SpatialNodeAt,
}

/// A straight tendon between two nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialTendon {
    pub name: String,
    pub from: usize,
    pub to: usize,
    pub yield_force: f64,
}

/// A 3-D tendon network of pinned and free bars.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialNetwork {
    pub name: String,
    pub bars: Vec<SpatialBar>,
    pub nodes: Vec<SpatialNode>,
    pub tendons: Vec<SpatialTendon>,
    /// The rest pose the network was described in (`n` coordinates), the
    /// default configuration of studies and `taut eval --q home`.
    pub home: Option<Vec<f64>>,
}

/// `ψ`, `ψ_θ`, `ψ_φ` (module docs).
pub fn direction(theta: f64, phi: f64) -> [[f64; 3]; 3] {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    [
        [ct * cp, ct * sp, st],
        [-st * cp, -st * sp, ct],
        [-ct * sp, ct * cp, 0.0],
    ]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl SpatialNetwork {
    /// `n`: 2 per pinned bar, 5 per free bar.
    pub fn n(&self) -> usize {
        self.bars.iter().map(SpatialBar::dofs).sum()
    }

    pub fn m(&self) -> usize {
        self.tendons.len()
    }

    pub fn yields(&self) -> Vec<f64> {
        self.tendons.iter().map(|t| t.yield_force).collect()
    }

    pub fn set_uniform_yield(&mut self, fy: f64) {
        for t in &mut self.tendons {
            t.yield_force = fy;
        }
    }

    /// Index of each bar's first coordinate.
    pub fn offsets(&self) -> Vec<usize> {
        let mut k = 0;
        self.bars
            .iter()
            .map(|b| {
                let o = k;
                k += b.dofs();
                o
            })
            .collect()
    }

    /// The bar whose coordinates include `q_k`.
    pub fn bar_of_coordinate(&self, k: usize) -> Option<usize> {
        let offs = self.offsets();
        (0..self.bars.len()).find(|&b| k >= offs[b] && k < offs[b] + self.bars[b].dofs())
    }

    /// A length scale (m) for relative tolerances.
    pub fn size(&self) -> f64 {
        let mut s: f64 = self.bars.iter().map(|b| b.length).sum();
        for b in &self.bars {
            if let Mount::Pinned { pivot } = b.mount {
                s += pivot.iter().map(|v| v.abs()).sum::<f64>();
            }
        }
        for nd in &self.nodes {
            if let SpatialNodeAt::Base(p) = nd.at {
                s += p.iter().map(|v| v.abs()).sum::<f64>();
            }
        }
        s.max(1e-300)
    }

    /// The invariants the maths relies on, with a message naming the item.
    pub fn validate(&self) -> Result<(), String> {
        if self.bars.is_empty() {
            return Err("the network has no bars".into());
        }
        if self.tendons.is_empty() {
            return Err("the network has no tendons".into());
        }
        for b in &self.bars {
            if !(b.length.is_finite() && b.length > 0.0) {
                return Err(format!(
                    "bar `{}`: length must be > 0, got {}",
                    b.name, b.length
                ));
            }
            for (what, v) in [("com", b.com), ("mass", b.mass), ("inertia", b.inertia)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(format!("bar `{}`: {what} must be ≥ 0, got {v}", b.name));
                }
            }
            if let Mount::Pinned { pivot } = b.mount {
                if !pivot.iter().all(|v| v.is_finite()) {
                    return Err(format!("bar `{}`: pivot must be finite", b.name));
                }
            }
        }
        for nd in &self.nodes {
            match &nd.at {
                SpatialNodeAt::Base(p) if !p.iter().all(|v| v.is_finite()) => {
                    return Err(format!("node `{}`: coordinates must be finite", nd.name));
                }
                SpatialNodeAt::Bar { bar, .. } if *bar >= self.bars.len() => {
                    return Err(format!("node `{}`: bar does not exist", nd.name));
                }
                SpatialNodeAt::Bar {
                    along: Along::Metres(v) | Along::Fraction(v),
                    ..
                } if !v.is_finite() => {
                    return Err(format!("node `{}`: `along` must be finite", nd.name));
                }
                _ => {}
            }
        }
        if let Some(h) = &self.home {
            self.check_q(h).map_err(|e| format!("home pose: {e}"))?;
        }
        for t in &self.tendons {
            if !(t.yield_force.is_finite() && t.yield_force > 0.0) {
                return Err(format!(
                    "tendon `{}`: yield must be > 0, got {}",
                    t.name, t.yield_force
                ));
            }
            if t.from >= self.nodes.len() || t.to >= self.nodes.len() {
                return Err(format!("tendon `{}`: node does not exist", t.name));
            }
            if t.from == t.to {
                return Err(format!(
                    "tendon `{}`: `from` and `to` are the same node, a zero-length tendon",
                    t.name
                ));
            }
            if let (SpatialNodeAt::Base(a), SpatialNodeAt::Base(b)) =
                (&self.nodes[t.from].at, &self.nodes[t.to].at)
            {
                if norm(sub(*a, *b)) <= ZERO_LENGTH_RTOL * self.size() {
                    return Err(format!(
                        "tendon `{}`: base nodes `{}` and `{}` coincide",
                        t.name, self.nodes[t.from].name, self.nodes[t.to].name
                    ));
                }
            }
        }
        Ok(())
    }

    /// Checks that `q` has `n` finite entries.
    pub fn check_q(&self, q: &[f64]) -> Result<(), String> {
        if q.len() != self.n() {
            return Err(format!(
                "configuration has {} entries, network `{}` has {} coordinates",
                q.len(),
                self.name,
                self.n()
            ));
        }
        if !q.iter().all(|v| v.is_finite()) {
            return Err("configuration entries must be finite".into());
        }
        Ok(())
    }

    /// Position of a point `s` metres along bar `b` (from the pinned / first
    /// end) and its Jacobian columns for the bar's own coordinates
    /// (`jac[c] = ∂p/∂q_{off+c}`).
    fn point_on_bar(&self, q: &[f64], b: usize, s: f64, jac: &mut [[f64; 3]; 5]) -> [f64; 3] {
        let bar = &self.bars[b];
        let off = self.offsets()[b];
        match bar.mount {
            Mount::Pinned { pivot } => {
                let [psi, pt, pp] = direction(q[off], q[off + 1]);
                jac[0] = [s * pt[0], s * pt[1], s * pt[2]];
                jac[1] = [s * pp[0], s * pp[1], s * pp[2]];
                [
                    pivot[0] + s * psi[0],
                    pivot[1] + s * psi[1],
                    pivot[2] + s * psi[2],
                ]
            }
            Mount::Free => {
                let [psi, pt, pp] = direction(q[off + 3], q[off + 4]);
                let r = s - bar.com;
                jac[0] = [1.0, 0.0, 0.0];
                jac[1] = [0.0, 1.0, 0.0];
                jac[2] = [0.0, 0.0, 1.0];
                jac[3] = [r * pt[0], r * pt[1], r * pt[2]];
                jac[4] = [r * pp[0], r * pp[1], r * pp[2]];
                [
                    q[off] + r * psi[0],
                    q[off + 1] + r * psi[1],
                    q[off + 2] + r * psi[2],
                ]
            }
        }
    }

    /// Position of node `i` and its full Jacobian `∂p/∂q` (`jac[k] = ∂p/∂q_k`).
    pub fn node_kinematics(&self, q: &[f64], i: usize, jac: &mut [[f64; 3]]) -> [f64; 3] {
        jac.iter_mut().for_each(|c| *c = [0.0; 3]);
        match self.nodes[i].at {
            SpatialNodeAt::Base(p) => p,
            SpatialNodeAt::Bar { bar, along } => {
                let s = match along {
                    Along::Metres(v) => v,
                    Along::Fraction(f) => f * self.bars[bar].length,
                };
                let mut local = [[0.0; 3]; 5];
                let p = self.point_on_bar(q, bar, s, &mut local);
                let off = self.offsets()[bar];
                let d = self.bars[bar].dofs();
                jac[off..off + d].copy_from_slice(&local[..d]);
                p
            }
        }
    }

    pub fn node_positions(&self, q: &[f64]) -> Vec<[f64; 3]> {
        let mut jac = vec![[0.0; 3]; self.n()];
        (0..self.nodes.len())
            .map(|i| self.node_kinematics(q, i, &mut jac))
            .collect()
    }

    /// Both ends of every bar at `q`.
    pub fn bar_endpoints(&self, q: &[f64]) -> Vec<[[f64; 3]; 2]> {
        let mut jac = [[0.0; 3]; 5];
        (0..self.bars.len())
            .map(|b| {
                [
                    self.point_on_bar(q, b, 0.0, &mut jac),
                    self.point_on_bar(q, b, self.bars[b].length, &mut jac),
                ]
            })
            .collect()
    }

    pub fn find_bar(&self, name: &str) -> Option<usize> {
        self.bars.iter().position(|b| b.name == name)
    }

    pub fn find_node(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    pub fn find_tendon(&self, name: &str) -> Option<usize> {
        self.tendons.iter().position(|t| t.name == name)
    }

    /// Turns bar `b` in `q` by `angle` (rad) about a vertical axis: a free
    /// bar rigidly about the world z axis (its centre of mass `(x, y)`
    /// rotates, its azimuth `φ` grows by `angle`), a pinned bar about the
    /// vertical through its pivot (`φ` grows). Elevations do not change.
    /// Turning a set of bars this way is the study binding `turn_z.BAR`.
    pub fn turn_z(&self, q: &mut [f64], b: usize, angle: f64) {
        let o = self.offsets()[b];
        match self.bars[b].mount {
            Mount::Pinned { .. } => q[o + 1] += angle,
            Mount::Free => {
                let (s, c) = angle.sin_cos();
                let (x, y) = (q[o], q[o + 1]);
                q[o] = c * x - s * y;
                q[o + 1] = s * x + c * y;
                q[o + 4] += angle;
            }
        }
    }

    /// The bars tendon `j` acts on (0, 1 or 2 of them).
    pub fn tendon_bars(&self, j: usize) -> Vec<usize> {
        let t = &self.tendons[j];
        let mut out = Vec::new();
        for node in [t.from, t.to] {
            if let SpatialNodeAt::Bar { bar, .. } = self.nodes[node].at {
                if !out.contains(&bar) {
                    out.push(bar);
                }
            }
        }
        out
    }

    /// `G(q)` (n × m), `τ = G t`; [`Degenerate`] when a tendon has zero length.
    pub fn coupling(&self, q: &[f64]) -> Result<DMatrix<f64>, Degenerate> {
        let n = self.n();
        assert_eq!(q.len(), n, "configuration length (use check_q first)");
        let mut g = DMatrix::zeros(n, self.m());
        let mut ja = vec![[0.0; 3]; n];
        let mut jb = vec![[0.0; 3]; n];
        let size = self.size();
        for (j, t) in self.tendons.iter().enumerate() {
            let pa = self.node_kinematics(q, t.from, &mut ja);
            let pb = self.node_kinematics(q, t.to, &mut jb);
            let d = sub(pa, pb);
            let len = norm(d);
            if !(len > ZERO_LENGTH_RTOL * size) {
                return Err(Degenerate {
                    tendon: t.name.clone(),
                });
            }
            let u = [d[0] / len, d[1] / len, d[2] / len];
            for k in 0..n {
                let v: f64 = (0..3).map(|c| (jb[k][c] - ja[k][c]) * u[c]).sum();
                g[(k, j)] = if v.abs() < NOISE_RTOL * size { 0.0 } else { v };
            }
        }
        Ok(g)
    }
}

/// `M(q)`, `V(q, q̇)`, `g(q)` of a [`SpatialNetwork`] (module docs).
#[derive(Clone, Debug)]
pub struct SpatialDynamics {
    bars: Vec<SpatialBar>,
    offsets: Vec<usize>,
    pub n: usize,
    pub gravity: [f64; 3],
}

impl SpatialDynamics {
    pub fn new(net: &SpatialNetwork, gravity: [f64; 3]) -> Self {
        SpatialDynamics {
            bars: net.bars.clone(),
            offsets: net.offsets(),
            n: net.n(),
            gravity,
        }
    }

    /// Rotational inertia `J` of bar `b` in `M_θθ = J`, `M_φφ = J cos²θ`, and
    /// the index of its `θ`.
    fn rot(&self, b: usize) -> (f64, usize) {
        let bar = &self.bars[b];
        let off = self.offsets[b];
        match bar.mount {
            Mount::Pinned { .. } => (bar.mass * bar.com * bar.com + bar.inertia, off),
            Mount::Free => (bar.inertia, off + 3),
        }
    }

    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.n, self.n);
        for b in 0..self.bars.len() {
            if self.bars[b].mount == Mount::Free {
                let off = self.offsets[b];
                for c in 0..3 {
                    m[(off + c, off + c)] = self.bars[b].mass;
                }
            }
            let (j, t) = self.rot(b);
            let c = q[t].cos();
            m[(t, t)] = j;
            m[(t + 1, t + 1)] = j * c * c;
        }
        m
    }

    /// `∂M/∂q_l` for every `l`: only `∂M_φφ/∂θ = −J sin 2θ` is non-zero.
    pub fn mass_matrix_partials(&self, q: &[f64]) -> Vec<DMatrix<f64>> {
        let mut out = vec![DMatrix::zeros(self.n, self.n); self.n];
        for b in 0..self.bars.len() {
            let (j, t) = self.rot(b);
            out[t][(t + 1, t + 1)] = -j * (2.0 * q[t]).sin();
        }
        out
    }

    /// `V(q, q̇)`, `V_kj = Σ_i c_ijk q̇_i`,
    /// `c_ijk = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k)`.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
        let n = self.n;
        let dm = self.mass_matrix_partials(q);
        DMatrix::from_fn(n, n, |k, j| {
            (0..n)
                .map(|i| 0.5 * (dm[i][(k, j)] + dm[j][(k, i)] - dm[k][(i, j)]) * qd[i])
                .sum()
        })
    }

    /// Centre of mass of bar `b` and its Jacobian columns (bar coordinates).
    fn com(&self, q: &[f64], b: usize) -> ([f64; 3], Vec<[f64; 3]>) {
        let bar = &self.bars[b];
        let off = self.offsets[b];
        match bar.mount {
            Mount::Pinned { pivot } => {
                let [psi, pt, pp] = direction(q[off], q[off + 1]);
                let s = bar.com;
                (
                    [
                        pivot[0] + s * psi[0],
                        pivot[1] + s * psi[1],
                        pivot[2] + s * psi[2],
                    ],
                    vec![pt.map(|v| s * v), pp.map(|v| s * v)],
                )
            }
            Mount::Free => (
                [q[off], q[off + 1], q[off + 2]],
                vec![
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    [0.0, 0.0, 1.0],
                    [0.0; 3],
                    [0.0; 3],
                ],
            ),
        }
    }

    /// `g(q) = −Σ m J_cᵀ γ`.
    pub fn gravity_torque(&self, q: &[f64]) -> DVector<f64> {
        let mut g = DVector::zeros(self.n);
        for b in 0..self.bars.len() {
            let (_, jac) = self.com(q, b);
            for (c, col) in jac.iter().enumerate() {
                let d: f64 = (0..3).map(|x| col[x] * self.gravity[x]).sum();
                g[self.offsets[b] + c] = -self.bars[b].mass * d;
            }
        }
        g
    }

    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let v = DVector::from_column_slice(qd);
        0.5 * v.dot(&(self.mass_matrix(q) * &v))
    }

    /// `U = −Σ m γ·p_c`.
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        (0..self.bars.len())
            .map(|b| {
                let (p, _) = self.com(q, b);
                -self.bars[b].mass * (0..3).map(|x| p[x] * self.gravity[x]).sum::<f64>()
            })
            .sum()
    }

    /// `q̈ = M⁻¹(τ − V q̇ − g)`; `None` when `M` is singular (a vertical bar,
    /// a massless one).
    pub fn acceleration(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<DVector<f64>> {
        let v = DVector::from_column_slice(qd);
        let rhs =
            DVector::from_column_slice(tau) - self.coriolis(q, qd) * v - self.gravity_torque(q);
        self.mass_matrix(q).cholesky().map(|c| c.solve(&rhs))
    }

    /// One classical RK4 step under generalized forces `tau(t, q, q̇)`.
    pub fn rk4_step(
        &self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        h: f64,
        tau: &super::dynamics::ForceLaw,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        super::dynamics::rk4_second_order(t, q, qd, h, |t, q, qd| {
            self.acceleration(q, qd, &tau(t, q, qd))
                .map(|a| a.iter().copied().collect())
        })
    }
}

/// Plant 2 (Fig. 6): a two-stage, three-bar tensegrity tower.
///
/// The paper draws the bars and names the nodes but lists no tendons; this is
/// the network taut uses, the classic Snelson-type tower of two twisted
/// three-bar prisms stacked with overlap and joined by saddle tendons:
///
/// - **bars**: stage 1, `bar_i1` (i = 1..3), pinned at `p_i11` on the ground
///   circle of radius `R = 0.3` m at azimuth `120°(i−1)`, upper end `p_i12`;
///   stage 2, `bar_i2`, free, from `p_i21` to `p_i22`. Every bar is 1 m long,
///   1 kg, centre of mass at mid-length, `I = m a²/12`. `n = 3·2 + 3·5 = 21`.
/// - **home configuration** ([`plant2_home`]): each stage is a twisted prism
///   (a bar rises from azimuth `ϑ` to `ϑ + 160°` at radius `R`), stage 2's
///   lower ends 55° past stage 1's upper ends in azimuth and 0.2 of a stage
///   height below them. These proportions were picked by a grid search
///   (the ignored test `search_prestressable_plant2`) so that the home
///   configuration is prestressable: `S∞(τ = 0) ≈ 0.67 < 1`, i.e. a self-stress
///   keeps every tendon taut and below yield (with the first guess, twist 150°
///   and offset 60°, only the stage-1 tendons could carry prestress: `S∞(0) = 1`).
/// - **tendons** (m = 24, indices mod 3, `u_i = p_i12`, `l_i = p_i21`, `w_i = p_i22`,
///   `g_i` the ground node at the pin `p_i11`):
///   `vert1_i`: `g_i – u_{i−1}` (stage-1 verticals, the prism's sides);
///   `ring1_i`: `u_i – u_{i+1}` (stage-1 upper triangle);
///   `saddle_i_a`: `u_i – l_i`, `saddle_i_b`: `u_i – l_{i−1}` (the saddle hexagon
///   where the stages overlap);
///   `diag_i`: `l_i – g_{i−1}` (stage-2 lower ends to the ground);
///   `vert2_i`: `l_i – w_{i−1}` (stage-2 verticals);
///   `link_i`: `u_i – w_{i+1}` (stage-1 upper ends to stage-2 upper ends);
///   `top_i`: `w_i – w_{i+1}` (the top triangle).
///   The ground triangle joins fixed nodes only and drops out of `G`.
///
/// At the home configuration `G` has full rank 21, so `k = m − 21 = 3` free
/// tension parameters (checked by the tests and printed by `taut eval plant2`).
pub fn plant2(fy: f64) -> SpatialNetwork {
    plant2_with(&Plant2Shape::default(), fy)
}

/// The proportions of Plant 2's home configuration ([`plant2`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant2Shape {
    /// Radius of the circles the bar ends lie on (m).
    pub radius: f64,
    /// Azimuth a bar advances from its lower to its upper end (deg).
    pub twist_deg: f64,
    /// Azimuth of stage 2's lower ends past stage 1's upper ends (deg).
    pub offset_deg: f64,
    /// How far stage 2 starts below stage 1's top, as a fraction of a stage height.
    pub overlap: f64,
}

impl Default for Plant2Shape {
    fn default() -> Self {
        Plant2Shape {
            radius: PLANT2_RADIUS,
            twist_deg: PLANT2_TWIST_DEG,
            offset_deg: PLANT2_OFFSET_DEG,
            overlap: PLANT2_OVERLAP,
        }
    }
}

/// Plant 2's bars, nodes and tendons with the pins placed for `shape`.
pub fn plant2_with(shape: &Plant2Shape, fy: f64) -> SpatialNetwork {
    let g = plant2_geometry(shape);
    let bar = |name: String, mount: Mount| SpatialBar {
        name,
        mount,
        length: PLANT2_BAR,
        com: PLANT2_BAR / 2.0,
        mass: 1.0,
        inertia: PLANT2_BAR * PLANT2_BAR / 12.0,
    };
    let mut bars = Vec::new();
    for i in 0..3 {
        bars.push(bar(
            format!("bar{}1", i + 1),
            Mount::Pinned { pivot: g.ground[i] },
        ));
    }
    for i in 0..3 {
        bars.push(bar(format!("bar{}2", i + 1), Mount::Free));
    }
    let mut nodes = Vec::new();
    for i in 0..3 {
        nodes.push(SpatialNode {
            name: format!("p{}11", i + 1),
            at: SpatialNodeAt::Base(g.ground[i]),
        });
    }
    let on = |name: String, bar: usize, f: f64| SpatialNode {
        name,
        at: SpatialNodeAt::Bar {
            bar,
            along: Along::Fraction(f),
        },
    };
    for i in 0..3 {
        nodes.push(on(format!("p{}12", i + 1), i, 1.0)); // u_i: 3 + i
    }
    for i in 0..3 {
        nodes.push(on(format!("p{}21", i + 1), 3 + i, 0.0)); // l_i: 6 + i
    }
    for i in 0..3 {
        nodes.push(on(format!("p{}22", i + 1), 3 + i, 1.0)); // w_i: 9 + i
    }
    let (gn, u, l, w) = (
        |i: usize| i % 3,
        |i: usize| 3 + i % 3,
        |i: usize| 6 + i % 3,
        |i: usize| 9 + i % 3,
    );
    let mut tendons = Vec::new();
    let mut add = |name: String, from: usize, to: usize| {
        tendons.push(SpatialTendon {
            name,
            from,
            to,
            yield_force: fy,
        })
    };
    for i in 0..3 {
        add(format!("vert1_{}", i + 1), gn(i), u(i + 2));
    }
    for i in 0..3 {
        add(format!("ring1_{}", i + 1), u(i), u(i + 1));
    }
    for i in 0..3 {
        add(format!("saddle{}_a", i + 1), u(i), l(i));
        add(format!("saddle{}_b", i + 1), u(i), l(i + 2));
    }
    for i in 0..3 {
        add(format!("diag_{}", i + 1), l(i), gn(i + 2));
    }
    for i in 0..3 {
        add(format!("vert2_{}", i + 1), l(i), w(i + 2));
    }
    for i in 0..3 {
        add(format!("link_{}", i + 1), u(i), w(i + 1));
    }
    for i in 0..3 {
        add(format!("top_{}", i + 1), w(i), w(i + 1));
    }
    SpatialNetwork {
        name: "plant2".into(),
        bars,
        nodes,
        tendons,
        home: Some(plant2_home_with(shape)),
    }
}

/// Plant 2's bar length (m), ground radius (m), prism twist and stage overlap.
pub const PLANT2_BAR: f64 = 1.0;
pub const PLANT2_RADIUS: f64 = 0.3;
pub const PLANT2_TWIST_DEG: f64 = 160.0;
pub const PLANT2_OVERLAP: f64 = 0.2;
pub const PLANT2_OFFSET_DEG: f64 = 55.0;

struct Plant2Geometry {
    ground: [[f64; 3]; 3],
    upper1: [[f64; 3]; 3],
    lower2: [[f64; 3]; 3],
    upper2: [[f64; 3]; 3],
}

fn plant2_geometry(shape: &Plant2Shape) -> Plant2Geometry {
    let r = shape.radius;
    let tw = shape.twist_deg.to_radians();
    let chord = 2.0 * r * (tw / 2.0).sin();
    let h = (PLANT2_BAR * PLANT2_BAR - chord * chord).sqrt();
    let at = |deg: f64, z: f64| {
        let a = deg.to_radians();
        [r * a.cos(), r * a.sin(), z]
    };
    let tw_deg = shape.twist_deg;
    let z2 = h * (1.0 - shape.overlap);
    let mut g = Plant2Geometry {
        ground: [[0.0; 3]; 3],
        upper1: [[0.0; 3]; 3],
        lower2: [[0.0; 3]; 3],
        upper2: [[0.0; 3]; 3],
    };
    for i in 0..3 {
        let a = 120.0 * i as f64;
        g.ground[i] = at(a, 0.0);
        g.upper1[i] = at(a + tw_deg, h);
        g.lower2[i] = at(a + tw_deg + shape.offset_deg, z2);
        g.upper2[i] = at(a + 2.0 * tw_deg + shape.offset_deg, z2 + h);
    }
    g
}

/// `(θ, φ)` of the direction from `a` to `b`.
pub fn angles(a: [f64; 3], b: [f64; 3]) -> (f64, f64) {
    let d = sub(b, a);
    let horiz = d[0].hypot(d[1]);
    (d[2].atan2(horiz), d[1].atan2(d[0]))
}

/// Plant 2's home configuration (the geometry of [`plant2`]'s docs):
/// `q = (θ₁₁, φ₁₁, θ₂₁, φ₂₁, θ₃₁, φ₃₁, x, y, z, θ, φ of bar12, … bar32)`.
pub fn plant2_home() -> Vec<f64> {
    plant2_home_with(&Plant2Shape::default())
}

/// The home configuration for `shape`.
pub fn plant2_home_with(shape: &Plant2Shape) -> Vec<f64> {
    let g = plant2_geometry(shape);
    let mut q = Vec::with_capacity(21);
    for i in 0..3 {
        let (t, p) = angles(g.ground[i], g.upper1[i]);
        q.extend([t, p]);
    }
    for i in 0..3 {
        let (a, b) = (g.lower2[i], g.upper2[i]);
        let (t, p) = angles(a, b);
        q.extend([
            (a[0] + b[0]) / 2.0,
            (a[1] + b[1]) / 2.0,
            (a[2] + b[2]) / 2.0,
            t,
            p,
        ]);
    }
    q
}

/// Plant 2 with the upper stage turned by `twist` (rad) about the tower's
/// vertical axis, the lower stage held at home: a one-parameter family of
/// configurations for studies ([`SpatialNetwork::turn_z`] of every free bar).
pub fn plant2_twisted(twist: f64) -> Vec<f64> {
    let net = plant2(super::builtin::FY);
    let mut q = plant2_home();
    for b in 0..net.bars.len() {
        if net.bars[b].mount == Mount::Free {
            net.turn_z(&mut q, b, twist);
        }
    }
    q
}

/// The 3-D built-ins, for `taut plants` and `taut eval`.
pub const SPATIAL_PLANTS: &[(&str, &str)] = &[(
    "plant2",
    "Fig. 6: two-stage 3-bar tensegrity tower, 3 pinned + 3 free bars, 24 tendons (n=21, m=24)",
)];

pub fn by_name(name: &str) -> Option<SpatialNetwork> {
    match name {
        "plant2" => Some(plant2(super::builtin::FY)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small network with one bar of each kind and nodes along both.
    fn two_bars() -> SpatialNetwork {
        let bar = |name: &str, mount: Mount, com: f64| SpatialBar {
            name: name.into(),
            mount,
            length: 0.8,
            com,
            mass: 1.3,
            inertia: 0.07,
        };
        let on = |name: &str, bar: usize, along: Along| SpatialNode {
            name: name.into(),
            at: SpatialNodeAt::Bar { bar, along },
        };
        SpatialNetwork {
            name: "two".into(),
            bars: vec![
                bar(
                    "pinned",
                    Mount::Pinned {
                        pivot: [0.1, -0.2, 0.3],
                    },
                    0.35,
                ),
                bar("free", Mount::Free, 0.3),
            ],
            nodes: vec![
                SpatialNode {
                    name: "base".into(),
                    at: SpatialNodeAt::Base([1.0, 0.5, -0.4]),
                },
                on("a", 0, Along::Fraction(1.0)),
                on("b", 0, Along::Metres(0.3)),
                on("c", 1, Along::Fraction(0.0)),
                on("d", 1, Along::Metres(0.65)),
            ],
            tendons: vec![
                SpatialTendon {
                    name: "t1".into(),
                    from: 0,
                    to: 1,
                    yield_force: 100.0,
                },
                SpatialTendon {
                    name: "t2".into(),
                    from: 2,
                    to: 3,
                    yield_force: 100.0,
                },
                SpatialTendon {
                    name: "t3".into(),
                    from: 4,
                    to: 0,
                    yield_force: 100.0,
                },
                SpatialTendon {
                    name: "t4".into(),
                    from: 1,
                    to: 4,
                    yield_force: 100.0,
                },
            ],
            home: None,
        }
    }

    #[test]
    fn node_jacobians_equal_finite_differences() {
        let mut rnd = crate::util::test_rng(3u64);
        for net in [two_bars(), plant2(100.0)] {
            net.validate().unwrap();
            let n = net.n();
            for trial in 0..20 {
                let q: Vec<f64> = if net.name == "plant2" {
                    plant2_home().iter().map(|v| v + 0.2 * rnd()).collect()
                } else {
                    (0..n).map(|_| 1.2 * rnd()).collect()
                };
                let mut jac = vec![[0.0; 3]; n];
                let mut scratch = vec![[0.0; 3]; n];
                for i in 0..net.nodes.len() {
                    net.node_kinematics(&q, i, &mut jac);
                    for k in 0..n {
                        let h = 1e-6;
                        let (mut qp, mut qm) = (q.clone(), q.clone());
                        qp[k] += h;
                        qm[k] -= h;
                        let pp = net.node_kinematics(&qp, i, &mut scratch);
                        let pm = net.node_kinematics(&qm, i, &mut scratch);
                        for c in 0..3 {
                            let fd = (pp[c] - pm[c]) / (2.0 * h);
                            assert!(
                                (fd - jac[k][c]).abs() < 1e-7,
                                "{} trial {trial} node {i} q{k} axis {c}: {fd} vs {}",
                                net.name,
                                jac[k][c]
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn g_is_the_gradient_of_tendon_lengths() {
        // Virtual work: a tendon pulling with unit tension does work −dℓ, so
        // its column of G is −∂ℓ/∂q, checked here by finite differences.
        let net = two_bars();
        let mut rnd = crate::util::test_rng(5u64);
        let q: Vec<f64> = (0..net.n()).map(|_| rnd()).collect();
        let g = net.coupling(&q).unwrap();
        let len = |q: &[f64], j: usize| {
            let p = net.node_positions(q);
            let t = &net.tendons[j];
            norm(sub(p[t.from], p[t.to]))
        };
        for j in 0..net.m() {
            for k in 0..net.n() {
                let h = 1e-6;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[k] += h;
                qm[k] -= h;
                let fd = -(len(&qp, j) - len(&qm, j)) / (2.0 * h);
                assert!(
                    (fd - g[(k, j)]).abs() < 1e-7,
                    "G[{k},{j}] {} vs {fd}",
                    g[(k, j)]
                );
            }
        }
    }

    #[test]
    fn m_dot_minus_2v_is_skew_and_m_matches_kinetic_energy() {
        let net = two_bars();
        let d = SpatialDynamics::new(&net, [0.0, 0.0, -9.81]);
        let mut rnd = crate::util::test_rng(9u64);
        let n = net.n();
        for _ in 0..20 {
            let q: Vec<f64> = (0..n).map(|_| rnd()).collect();
            let qd: Vec<f64> = (0..n).map(|_| 2.0 * rnd()).collect();
            let dm = d.mass_matrix_partials(&q);
            let mut mdot = DMatrix::zeros(n, n);
            for l in 0..n {
                mdot += &dm[l] * qd[l];
            }
            // Ṁ by finite differences along q̇, independently of the partials.
            let h = 1e-6;
            let qp: Vec<f64> = (0..n).map(|i| q[i] + h * qd[i]).collect();
            let qm: Vec<f64> = (0..n).map(|i| q[i] - h * qd[i]).collect();
            let fd = (d.mass_matrix(&qp) - d.mass_matrix(&qm)) / (2.0 * h);
            assert!((&fd - &mdot).amax() < 1e-7);
            let s = &fd - d.coriolis(&q, &qd) * 2.0;
            assert!(
                (&s + s.transpose()).amax() < 1e-7,
                "{}",
                (&s + s.transpose()).amax()
            );
            // ½ q̇ᵀMq̇ equals Σ ½ m |ṗ_c|² + ½ I |ψ̇|², from node velocities.
            let mut ke = 0.0;
            let mut jac = vec![[0.0; 3]; n];
            for (b, bar) in net.bars.iter().enumerate() {
                let com_node = SpatialNetwork {
                    nodes: vec![SpatialNode {
                        name: "c".into(),
                        at: SpatialNodeAt::Bar {
                            bar: b,
                            along: Along::Metres(bar.com),
                        },
                    }],
                    ..net.clone()
                };
                com_node.node_kinematics(&q, 0, &mut jac);
                let v: [f64; 3] =
                    std::array::from_fn(|c| (0..n).map(|k| jac[k][c] * qd[k]).sum::<f64>());
                ke += 0.5 * bar.mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                let off = net.offsets()[b] + if bar.mount == Mount::Free { 3 } else { 0 };
                let [_, pt, pp] = direction(q[off], q[off + 1]);
                let w: [f64; 3] = std::array::from_fn(|c| pt[c] * qd[off] + pp[c] * qd[off + 1]);
                ke += 0.5 * bar.inertia * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            }
            assert!((ke - d.kinetic_energy(&q, &qd)).abs() < 1e-12 * (1.0 + ke));
        }
    }

    #[test]
    fn energy_is_conserved_without_tendons() {
        let net = two_bars();
        for gravity in [[0.0; 3], [0.0, 0.0, -9.81]] {
            let d = SpatialDynamics::new(&net, gravity);
            // Elevations near the equator and a modest θ̇, away from cos θ = 0.
            let mut q = vec![0.4, 0.3, 0.1, 0.2, -0.3, -0.2, 1.0];
            let mut qd = vec![0.3, 1.5, 0.2, -0.4, 0.5, 0.25, -1.2];
            let energy = |q: &[f64], qd: &[f64]| d.kinetic_energy(q, qd) + d.potential_energy(q);
            let e0 = energy(&q, &qd);
            let zero = |_: f64, _: &[f64], _: &[f64]| vec![0.0; 7];
            let h = 1e-3;
            for s in 0..2000 {
                (q, qd) = d.rk4_step(s as f64 * h, &q, &qd, h, &zero).unwrap();
            }
            let drift = (energy(&q, &qd) - e0).abs() / e0.abs().max(d.kinetic_energy(&q, &qd));
            eprintln!("gravity {gravity:?}: relative energy drift {drift:.2e} over 2 s");
            assert!(
                drift < 1e-8,
                "gravity {gravity:?}: relative drift {drift:e}"
            );
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy() {
        let net = two_bars();
        let d = SpatialDynamics::new(&net, [0.3, -1.0, -9.81]);
        let q = vec![0.4, 0.3, 0.1, 0.2, -0.3, -0.2, 1.0];
        let g = d.gravity_torque(&q);
        for k in 0..7 {
            let h = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            let fd = (d.potential_energy(&qp) - d.potential_energy(&qm)) / (2.0 * h);
            assert!((fd - g[k]).abs() < 1e-7);
        }
    }

    #[test]
    #[ignore = "a form-finding search, run by hand"]
    fn search_prestressable_plant2() {
        let mut best = (f64::INFINITY, Plant2Shape::default());
        for tw in (0..=12).map(|i| 120.0 + 5.0 * i as f64) {
            for off in (0..=12).map(|i| 5.0 * i as f64) {
                for ov in [0.1, 0.2, 0.3, 0.4, 0.5] {
                    for r in [0.2, 0.3, 0.4] {
                        let shape = Plant2Shape {
                            radius: r,
                            twist_deg: tw,
                            offset_deg: off,
                            overlap: ov,
                        };
                        let net = plant2_with(&shape, 100.0);
                        let Ok(g) = net.coupling(&plant2_home_with(&shape)) else {
                            continue;
                        };
                        let Ok(e) = crate::saturation::evaluate(&g, &net.yields(), &[0.0; 21])
                        else {
                            continue;
                        };
                        if e.s_inf < best.0 {
                            best = (e.s_inf, shape);
                            eprintln!("S∞(0) = {:.6} rank {} at {shape:?}", e.s_inf, e.rank);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn plant2_shape_zero_pattern_and_rank() {
        let net = plant2(100.0);
        net.validate().unwrap();
        assert_eq!((net.n(), net.m()), (21, 24));
        let q = plant2_home();
        // The home configuration puts the nodes where the geometry says.
        let p = net.node_positions(&q);
        let geo = plant2_geometry(&Plant2Shape::default());
        for i in 0..3 {
            for (node, want) in [
                (3 + i, geo.upper1[i]),
                (6 + i, geo.lower2[i]),
                (9 + i, geo.upper2[i]),
            ] {
                assert!(norm(sub(p[node], want)) < 1e-12, "node {node}");
            }
        }
        let mut rnd = crate::util::test_rng(1u64);
        for trial in 0..10 {
            let q: Vec<f64> = if trial == 0 {
                q.clone()
            } else {
                plant2_home().iter().map(|v| v + 0.05 * rnd()).collect()
            };
            let g = net.coupling(&q).unwrap();
            for j in 0..net.m() {
                let touched = net.tendon_bars(j);
                for k in 0..net.n() {
                    let b = net.bar_of_coordinate(k).unwrap();
                    if !touched.contains(&b) {
                        assert_eq!(g[(k, j)], 0.0, "G[{k},{j}] off the tendon's bars");
                    }
                }
                // …and not identically zero on them (no tendon is colinear with a bar).
                assert!(g.column(j).amax() > 1e-3, "tendon {j} has a zero column");
            }
            let dec = crate::saturation::Decomposition::new(&g);
            assert_eq!(dec.rank, 21, "trial {trial}");
            assert_eq!(dec.null.ncols(), 3);
        }
        // Prestressable at home: S∞(0) < 1, the exchange agreeing with Clarabel.
        let g = net.coupling(&plant2_home()).unwrap();
        let e = crate::saturation::evaluate(&g, &net.yields(), &[0.0; 21]).unwrap();
        let crate::lp::LpOutcome::Solved { s_inf, .. } =
            crate::lp::s_inf(&g, &net.yields(), &[0.0; 21])
        else {
            panic!("Clarabel failed")
        };
        assert!((e.s_inf - s_inf).abs() < 1e-7, "{} vs {s_inf}", e.s_inf);
        assert!(e.s_inf < 0.7, "S∞(0) = {}", e.s_inf);
        assert!(e.t_inf.iter().all(|&t| t > 0.0 && t < 100.0));
    }
}
