//! `[layouts] symmetry = "mirror-x"`: the base network is its own mirror
//! image under `x ↦ −x`, so a layout and its mirror image rank alike, and
//! the bounded search evaluates one of each pair on its coarse grid
//! (`taut_rank::search`).
//!
//! **The map.** Mirroring the plane maps chain `c` (base `(x, y)`) to the
//! chain `c'` with base `(−x, y)` and the same bar lengths, and every
//! absolute bar angle `θ` of `c` to `π − θ` on the same bar of `c'`: with
//! the coordinate permutation `P` (bar `i` of `c` ↦ bar `i` of `c'`),
//! `q'_{P(k)} = π − q_k`. A tendon's length is unchanged by the mirror, so
//! with `G = −∂ℓ/∂q` the mirrored tendon's column at `q'` is
//! `g'_{P(k)} = −g_k`, and the generalized forces map as
//! `τ'_{P(k)} = −τ_k`. The mirror of candidate `c` is the candidate whose
//! column at `q'` is that image ([`mirror_x`] finds it numerically at three
//! generic configurations, and requires the same yield and layer), so
//! `S∞(τ; G_L(q)) = S∞(τ'; G_{L'}(q'))` for the mirror layout `L'`, and the
//! same for every metric of the torque box when the box is its own image.
//!
//! **What the study must be** (checked where the search starts,
//! `taut_rank::search`): every workspace grid point
//! has its mirror image among the grid points (its `q'` and `τ'`, gravity
//! included, within `10⁻⁹` of a grid point's), and the torque box is its own
//! image; otherwise the study is refused, saying which point has no image.
//! Then the workspace extremes of a layout and of its mirror are the same
//! numbers up to rounding (the grid's values and the trigonometry are not
//! mirror-exact in floating point), which the search allows for by
//! [`MIRROR_RTOL`].

use crate::model::{AnyNetwork, Tendon, TendonKind};

/// How far (relative, `· max(1, |x|)`) a mirror layout's workspace extreme
/// may be from its image's: the bounded search widens the bound it gives a
/// mirror by it (the values differ by rounding only, ~1e-13).
pub const MIRROR_RTOL: f64 = 1e-6;

/// Tolerance of the geometric checks (relative to the network's size, or to
/// the workspace's largest value).
pub const GEOMETRY_RTOL: f64 = 1e-9;

/// The mirror map of a layout space.
#[derive(Clone, Debug, PartialEq)]
pub struct Mirror {
    /// Coordinate `k` ↦ `P(k)`.
    pub coord: Vec<usize>,
    /// Candidate `c` ↦ its mirror image.
    pub candidate: Vec<usize>,
}

impl Mirror {
    /// `q'`: `q'_{P(k)} = π − q_k`.
    pub fn q(&self, q: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; q.len()];
        for (k, &p) in self.coord.iter().enumerate() {
            out[p] = std::f64::consts::PI - q[k];
        }
        out
    }

    /// `τ'`: `τ'_{P(k)} = −τ_k`.
    pub fn tau(&self, tau: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; tau.len()];
        for (k, &p) in self.coord.iter().enumerate() {
            out[p] = -tau[k];
        }
        out
    }

    /// The mirror image of the candidate subset `s`, ascending.
    pub fn subset(&self, s: &[usize]) -> Vec<usize> {
        let mut m: Vec<usize> = s.iter().map(|&c| self.candidate[c]).collect();
        m.sort_unstable();
        m
    }
}

/// The mirror map of a planar base with straight candidates `cands`
/// (module docs), or why there is none.
pub fn mirror_x(base: &AnyNetwork, cands: &[Tendon], with_base: bool) -> Result<Mirror, String> {
    let AnyNetwork::Planar(net) = base else {
        return Err("`symmetry = \"mirror-x\"` takes a planar base network".into());
    };
    if with_base {
        return Err("`symmetry` with `with_base_tendons = true` is not supported".into());
    }
    if let Some(c) = cands
        .iter()
        .find(|c| !matches!(c.kind, TendonKind::Straight { .. }))
    {
        return Err(format!(
            "`symmetry = \"mirror-x\"` takes straight candidates only; `{}` is a pulley routing",
            c.name
        ));
    }
    let size = net.size().max(f64::MIN_POSITIVE);
    let close = |a: f64, b: f64| (a - b).abs() <= GEOMETRY_RTOL * size;
    // chains: base (x, y) ↦ (−x, y), the same bar lengths
    let mut offsets = Vec::with_capacity(net.chains.len());
    let mut n = 0;
    for c in &net.chains {
        offsets.push(n);
        n += c.bars.len();
    }
    let mut coord = vec![0; n];
    for (ci, c) in net.chains.iter().enumerate() {
        let image = net.chains.iter().position(|d| {
            close(d.base[0], -c.base[0])
                && close(d.base[1], c.base[1])
                && d.bars.len() == c.bars.len()
                && d.bars
                    .iter()
                    .zip(&c.bars)
                    .all(|(a, b)| close(a.length, b.length))
        });
        let Some(di) = image else {
            return Err(format!(
                "the base is not its own mirror image under x ↦ −x: no chain mirrors `{}` (base ({}, {}))",
                c.name, c.base[0], c.base[1]
            ));
        };
        for i in 0..c.bars.len() {
            coord[offsets[ci] + i] = offsets[di] + i;
        }
    }
    let map = Mirror {
        coord,
        candidate: Vec::new(),
    };
    // candidates: the one whose column at q' is the image of c's at q, at
    // three generic configurations
    let full = crate::model::Network {
        name: net.name.clone(),
        chains: net.chains.clone(),
        nodes: net.nodes.clone(),
        tendons: cands.to_vec(),
    };
    let mut columns = Vec::new();
    for t in 0..3 {
        let q: Vec<f64> = (0..n)
            .map(|k| 0.4 + 2.3 * ((k as f64 * 0.618_034 + t as f64 * 0.414_214) % 1.0))
            .collect();
        let at = |q: &[f64]| {
            full.coupling(q).map_err(|e| {
                format!("the candidates' G at a test configuration for the mirror check: {e}")
            })
        };
        columns.push((at(&q)?, at(&map.q(&q))?));
    }
    let mut candidate = Vec::with_capacity(cands.len());
    for (c, ct) in cands.iter().enumerate() {
        let images: Vec<usize> = (0..cands.len())
            .filter(|&d| {
                columns.iter().all(|(g, gm)| {
                    let scale = g.column(c).norm() + 1.0;
                    let want = map.tau(g.column(c).as_slice());
                    (0..n).all(|k| (gm[(k, d)] - want[k]).abs() <= GEOMETRY_RTOL * scale)
                })
            })
            .collect();
        let d = match images[..] {
            [d] => d,
            [] => {
                return Err(format!(
                    "candidate `{}` has no mirror image among the candidates (x ↦ −x)",
                    ct.name
                ))
            }
            _ => {
                return Err(format!(
                    "candidate `{}` has several mirror images ({}): their columns are the same",
                    ct.name,
                    images
                        .iter()
                        .map(|&d| format!("`{}`", cands[d].name))
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            }
        };
        let image = &cands[d];
        if image.yield_force != ct.yield_force || image.layer != ct.layer {
            return Err(format!(
                "candidate `{}` and its mirror image `{}` differ in yield or layer",
                ct.name, image.name
            ));
        }
        candidate.push(d);
    }
    Ok(Mirror { candidate, ..map })
}
