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
//! **Where things live** (`crates/core/src/model/spatial/`): `mod.rs` the types, their
//! invariants ([`SpatialNetwork::validate`]), the angle convention
//! ([`direction`], [`angles`]) and the list of 3-D built-ins; `coupling.rs`
//! node positions, their Jacobians and `G(q)` ([`SpatialNetwork::coupling`]);
//! `dynamics.rs` the equations of motion ([`SpatialDynamics`]); `plant2.rs`
//! Plant 2 ([`plant2()`]). Everything public is re-exported here.

mod coupling;
mod dynamics;
mod plant2;

pub use dynamics::SpatialDynamics;
pub use plant2::{
    plant2, plant2_home, plant2_home_with, plant2_twisted, plant2_with, Plant2Shape, PLANT2_BAR,
    PLANT2_OFFSET_DEG, PLANT2_OVERLAP, PLANT2_RADIUS, PLANT2_TWIST_DEG,
};

use super::{Along, ModelError, ZERO_LENGTH_RTOL};
use glam::DVec3;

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
pub fn direction(theta: f64, phi: f64) -> [DVec3; 3] {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    [
        DVec3::new(ct * cp, ct * sp, st),
        DVec3::new(-st * cp, -st * sp, ct),
        DVec3::new(-ct * sp, ct * cp, 0.0),
    ]
}

/// `(θ, φ)` of the direction from `a` to `b`.
pub fn angles(a: DVec3, b: DVec3) -> (f64, f64) {
    let d = b - a;
    let horiz = d.x.hypot(d.y);
    (d.z.atan2(horiz), d.y.atan2(d.x))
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

    /// What coordinate `q_k` is: a pinned bar's two angles and a free bar's
    /// `theta`, `phi` are angles; a free bar's `x`, `y`, `z` lengths.
    pub fn coordinate_kind(&self, k: usize) -> crate::model::units::Kind {
        let b = self
            .bar_of_coordinate(k)
            .expect("coordinate index in range");
        let angle = match self.bars[b].mount {
            Mount::Pinned { .. } => true,
            Mount::Free => k - self.offsets()[b] >= 3,
        };
        if angle {
            crate::model::units::Kind::Angle
        } else {
            crate::model::units::Kind::Length
        }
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
    pub fn validate(&self) -> Result<(), ModelError> {
        use crate::numeric::{non_negative, positive, signed};
        if self.bars.is_empty() {
            return Err(ModelError::NoBars { planar: false });
        }
        if self.tendons.is_empty() {
            return Err(ModelError::NoTendons);
        }
        crate::model::check_name("network", &self.name)?;
        let names = self.bars.iter().map(|b| ("bar", &b.name));
        let names = names.chain(self.nodes.iter().map(|n| ("node", &n.name)));
        for (what, name) in names.chain(self.tendons.iter().map(|t| ("tendon", &t.name))) {
            crate::model::check_name(what, name)?;
        }
        for b in &self.bars {
            positive(format_args!("bar `{}`: length", b.name), b.length)?;
            for (what, v) in [("com", b.com), ("mass", b.mass), ("inertia", b.inertia)] {
                non_negative(format_args!("bar `{}`: {what}", b.name), v)?;
            }
            if let Mount::Pinned { pivot } = b.mount {
                crate::numeric::signed_all(format_args!("bar `{}`: pivot", b.name), &pivot)?;
            }
        }
        for nd in &self.nodes {
            match &nd.at {
                SpatialNodeAt::Base(p) => {
                    crate::numeric::signed_all(format_args!("node `{}`: base", nd.name), p)?;
                }
                SpatialNodeAt::Bar { bar, .. } if *bar >= self.bars.len() => {
                    return Err(ModelError::item(
                        format_args!("node `{}`", nd.name),
                        "bar does not exist",
                    ));
                }
                SpatialNodeAt::Bar {
                    along: Along::Metres(v) | Along::Fraction(v),
                    ..
                } => {
                    signed(format_args!("node `{}`: along", nd.name), *v)?;
                }
            }
        }
        if let Some(h) = &self.home {
            self.check_q(h)
                .map_err(|e| ModelError::HomePose(Box::new(e)))?;
        }
        for t in &self.tendons {
            positive(format_args!("tendon `{}`: yield", t.name), t.yield_force)?;
            if t.from >= self.nodes.len() || t.to >= self.nodes.len() {
                return Err(ModelError::item(
                    format_args!("tendon `{}`", t.name),
                    "node does not exist",
                ));
            }
            if t.from == t.to {
                return Err(ModelError::item(
                    format_args!("tendon `{}`", t.name),
                    "`from` and `to` are the same node, a zero-length tendon",
                ));
            }
            if let (SpatialNodeAt::Base(a), SpatialNodeAt::Base(b)) =
                (&self.nodes[t.from].at, &self.nodes[t.to].at)
            {
                if (DVec3::from_array(*a) - DVec3::from_array(*b)).length()
                    <= ZERO_LENGTH_RTOL * self.size()
                {
                    return Err(ModelError::item(
                        format_args!("tendon `{}`", t.name),
                        format!(
                            "base nodes `{}` and `{}` coincide",
                            self.nodes[t.from].name, self.nodes[t.to].name
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Checks that `q` has `n` finite entries.
    pub fn check_q(&self, q: &[f64]) -> Result<(), ModelError> {
        if q.len() != self.n() {
            return Err(ModelError::ConfigurationLength {
                network: self.name.clone(),
                got: q.len(),
                want: self.n(),
            });
        }
        Ok(crate::numeric::signed_all("configuration", q)?)
    }

    /// A named configuration: `home` (the home pose) or `twist:<angle>`
    /// (the home pose with every free bar turned about the world z axis by
    /// the angle, as the study binding `turn_z.BAR` does: plant2's upper
    /// stage; `20deg`, `0.35rad` or `0.35`). `None` when `spec` names
    /// neither; the error when the network has no home pose or the angle is
    /// not one.
    pub fn pose(&self, spec: &str) -> Option<Result<Vec<f64>, String>> {
        let spec = spec.trim();
        let home = || {
            self.home
                .clone()
                .ok_or_else(|| format!("network `{}` has no home configuration", self.name))
        };
        if spec == "home" {
            return Some(home());
        }
        let angle = spec.strip_prefix("twist:")?;
        Some(
            super::units::parse_quantity(angle, super::units::Kind::Angle).and_then(|a| {
                let mut q = home()?;
                for b in 0..self.bars.len() {
                    if self.bars[b].mount == Mount::Free {
                        self.turn_z(&mut q, b, a);
                    }
                }
                Ok(q)
            }),
        )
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

/// Networks the tests of the submodules share.
#[cfg(test)]
mod test_networks {
    use super::*;

    /// A small network with one bar of each kind and nodes along both.
    pub(super) fn two_bars() -> SpatialNetwork {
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
}
